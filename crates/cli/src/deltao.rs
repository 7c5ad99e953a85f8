//! `sensor-search deltao`: the Lie-derivative observability coefficient δ_o of a
//! sensor set averaged along the truth, with the Gramian and the structural check.

use std::fmt::Write as _;

use anyhow::Result;
use clap::Args;
use netobs::{DeltaoOutcome, DeltaoRequest};

use crate::args::{ModelArgs, ResultArgs, WindowArgs};
use crate::output;
use crate::setup::{self, cli_error};

#[derive(Debug, Clone, Args)]
pub struct DeltaoArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Variables measured at each sensor node (default: Kuramoto x, otherwise y).
    #[arg(long, value_name = "VARS")]
    pub measure: Option<String>,
    /// Sensor nodes, e.g. 1,2 (a single system has node 1).
    #[arg(long, value_name = "NODES")]
    pub sensors: Option<String>,
    #[command(flatten)]
    pub window: WindowArgs,
    #[command(flatten)]
    pub output: ResultArgs,
}

pub fn run(args: &DeltaoArgs) -> Result<()> {
    let request = DeltaoRequest {
        model: args.model.settings()?,
        measure: args.measure.clone(),
        sensors: args.sensors.clone(),
        window: args.window.settings(),
    };
    let DeltaoOutcome {
        document,
        set,
        measure,
        model,
    } = netobs::deltao(&request, &setup::plain_session()).map_err(cli_error)?;
    if let Some(dir) = args.output.out.as_deref() {
        netobs::report::write_deltao(dir, &document)?;
    }
    let json = netobs::to_json(&document)?;
    let csv = output::csv_bytes(&netobs::DeltaoDocument::CSV_COLUMNS, document.csv_rows())?;
    setup::write_results(&args.output, json.as_bytes(), &csv)?;
    if !args.output.prints_table() {
        return Ok(());
    }
    let layout = model.model.layout();
    let dt = model.grid.dt();
    let transient = document.config.transient;
    let w = &document.gramian;
    let mut t = String::new();
    let what = if layout.nodes() == 1 {
        format!("{} measuring {}", model.graph.name(), measure.letters(&layout))
    } else {
        format!(
            "{} ({}) sensors {}",
            model.graph.name(),
            model.model.name(),
            set.label(&layout)
        )
    };
    let noise = |resolvable: bool| {
        if resolvable {
            ""
        } else {
            "  (below f64 resolution: not resolvable)"
        }
    };
    let _ = writeln!(
        t,
        "{what} · horizon {} s · dt {dt} · transient {transient} s · {} samples",
        model.grid.horizon(),
        document.samples
    );
    let _ = writeln!(
        t,
        "delta_o (eigenvalues)   {:.6e}{}",
        document.delta_o,
        noise(document.resolvable)
    );
    let _ = writeln!(
        t,
        "delta_o (SVD)           {:.6e}{}",
        document.delta_o_svd,
        noise(document.svd_resolvable)
    );
    let _ = writeln!(
        t,
        "Gramian                 lambda_min {:.4e} · lambda_max {:.4e} · trace {:.4e} · log det {}",
        w.lambda_min,
        w.lambda_max,
        w.trace,
        output::cell(w.log_det, 4)
    );
    let _ = writeln!(
        t,
        "structural              {} (minimum sensors for this model: {})",
        if document.structurally_observable {
            "observable"
        } else {
            "not observable"
        },
        document.minimum_sensors
    );
    output::print(&t)
}
