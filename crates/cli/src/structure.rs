//! `sensor-search structure`: a graph's sink components, the structural minimum
//! of sensor nodes and one minimal set, and the sinks a set misses (METHOD.md §13).

use std::fmt::Write as _;

use anyhow::Result;
use clap::Args;
use netobs::{StructureOutcome, StructureRequest};

use crate::args::{ModelArgs, ResultArgs};
use crate::output;
use crate::setup::{self, cli_error};

#[derive(Debug, Clone, Args)]
pub struct StructureArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Sensor nodes to check against the sink components, e.g. 1,15.
    #[arg(long, value_name = "NODES")]
    pub sensors: Option<String>,
    #[command(flatten)]
    pub output: ResultArgs,
}

pub fn run(args: &StructureArgs) -> Result<()> {
    let request = StructureRequest {
        model: args.model.settings()?,
        sensors: args.sensors.clone(),
    };
    let StructureOutcome { document, graph } =
        netobs::structure(&request, &setup::plain_session()).map_err(cli_error)?;
    if let Some(dir) = args.output.out.as_deref() {
        netobs::report::write_structure(dir, &document)?;
    }
    let json = netobs::to_json(&document)?;
    let csv = output::csv_bytes(&netobs::StructureDocument::CSV_COLUMNS, document.csv_rows())?;
    setup::write_results(&args.output, json.as_bytes(), &csv)?;
    let s = &document.structure;
    if !args.output.prints_table() {
        return Ok(());
    }
    let g = &document.graph;
    let kind = match (g.directed, g.weighted) {
        (true, true) => "directed, weighted",
        (true, false) => "directed",
        (false, true) => "undirected, weighted",
        (false, false) => "undirected",
    };
    let links = match g.arcs {
        Some(arcs) => format!("{arcs} arcs"),
        None => format!("{} edges", g.edges),
    };
    let names = |nodes: &[usize]| output::node_names(nodes, &graph);
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{}: {} nodes, {links} ({kind}) · {} strongly connected component{} of the influence graph, {} sink{}",
        g.spec,
        g.nodes,
        s.components,
        if s.components == 1 { "" } else { "s" },
        s.sink_components.len(),
        if s.sink_components.len() == 1 { "" } else { "s" }
    );
    let _ = writeln!(t, "\n sink  nodes (no arc leaves them: each needs a sensor of its own)");
    for (k, nodes) in s.sink_components.iter().enumerate() {
        let _ = writeln!(t, "{:>5}  {}", k + 1, names(nodes));
    }
    let _ = writeln!(
        t,
        "\nminimum sensor nodes: {} (one per sink component); one minimal set: {}",
        s.minimum_sensors,
        names(&s.minimal_set)
    );
    if let Some(set) = &document.set {
        let verdict = if set.structurally_observable {
            "meet every sink component: structurally observable".to_string()
        } else {
            let missed: Vec<String> = set.missed_sinks.iter().map(usize::to_string).collect();
            format!(
                "miss sink component{} {}: structurally unobservable",
                if missed.len() == 1 { "" } else { "s" },
                missed.join(", ")
            )
        };
        let _ = writeln!(t, "sensors {}: {verdict}", names(&set.sensors));
    }
    output::print(&t)
}
