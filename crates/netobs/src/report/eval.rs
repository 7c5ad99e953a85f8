//! An evaluation's folder: result.json, result.csv (η_i per node) and
//! boxplot.svg (η_i over the runs per node, sensors marked, the node parameter
//! beneath) when the filter ran.

use std::path::Path;

use super::plots::{self, NodeBox};
use super::{csv_bytes, write_document, write_file};
use crate::error::Result;
use crate::eval::EvalDocument;

/// Writes the evaluation's folder in `dir`.
pub fn write_eval(dir: &Path, doc: &EvalDocument) -> Result<()> {
    write_document(dir, "result", doc, &csv_bytes(&doc.csv_columns(), doc.csv_rows())?)?;
    let e = &doc.eta;
    if e.runs == 0 {
        return Ok(());
    }
    let boxes: Vec<NodeBox> = (0..e.eta_nodes.len())
        .map(|i| NodeBox {
            node: i + 1,
            min: doc.eta_nodes_min[i],
            q1: e.eta_nodes_q1[i],
            median: e.eta_nodes[i],
            q3: e.eta_nodes_q3[i],
            max: doc.eta_nodes_max[i],
            sensor: e.sensors.contains(&(i + 1)),
        })
        .collect();
    let title = format!(
        "{} ({}), sensors {{{}}}: η_i over {} runs",
        doc.graph.spec,
        doc.config.model.dynamics,
        super::set_label(e),
        e.runs - e.diverged
    );
    let parameter = doc.config.model.node_parameter.as_ref();
    let svg = plots::node_boxplot(
        &title,
        &boxes,
        parameter.map(|p| (p.name.as_str(), p.values.as_slice())),
        doc.graph.labels.as_deref(),
    )?;
    write_file(&dir.join("boxplot.svg"), svg.as_bytes())
}
