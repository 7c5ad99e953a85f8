//! `sensor-search deltao`: the Lie-derivative observability coefficient δ_o of a
//! sensor set averaged along the truth, with the Gramian and the structural check.

use std::fmt::Write as _;
use std::time::Instant;

use anyhow::Result;
use clap::Args;
use netobs_dynamics::{SensorSet, VarMask, simulate};
use netobs_observability::{DependencyGraph, global_delta_o, gramian};
use serde::Serialize;

use crate::args::{ModelArgs, WindowArgs};
use crate::output;
use crate::rank::Timing;
use crate::setup::{self, ModelRecord};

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
    /// Write the JSON result here (`-` = stdout, and no table).
    #[arg(long, value_name = "PATH")]
    pub json: Option<std::path::PathBuf>,
}

#[derive(Debug, Serialize)]
struct DeltaoConfig<'a> {
    #[serde(flatten)]
    model: &'a ModelRecord,
    sensors: Vec<usize>,
    variables: Vec<String>,
    transient: f64,
    stride: usize,
}

#[derive(Debug, Serialize)]
struct GramianRecord {
    lambda_min: f64,
    lambda_max: f64,
    trace: f64,
    log_det: Option<f64>,
    ratio: f64,
}

#[derive(Debug, Serialize)]
struct DeltaoDocument<'a> {
    delta_o: f64,
    delta_o_svd: f64,
    resolvable: bool,
    svd_resolvable: bool,
    resolvable_fraction: f64,
    samples: usize,
    gramian: GramianRecord,
    structurally_observable: bool,
    minimum_sensors: usize,
    config: DeltaoConfig<'a>,
    version: &'static str,
    timing: Timing,
}

pub fn run(args: &DeltaoArgs) -> Result<()> {
    let started = Instant::now();
    let model = setup::model_setup(&args.model)?;
    let layout = model.model.layout();
    let measure = match &args.measure {
        Some(spec) => VarMask::parse(spec, &layout)?,
        None => VarMask::parse(&model.default_measure(), &layout)?,
    };
    let set = SensorSet::parse(&setup::sensor_spec(args.sensors.as_deref(), &model)?, measure, &layout)?;
    let dt = model.grid.dt();
    let transient = setup::transient(args.window.transient, &model)?;
    let transient_steps = (transient / dt).round() as usize;
    let truth = simulate(&model.model, &model.x0, model.grid);
    let outputs = set.measured_states(&layout);
    let delta = global_delta_o(&model.model, &truth, &outputs, transient_steps, args.window.stride)?;
    let w = gramian(&model.model, &truth, &outputs, transient_steps..truth.len())?;
    let dependencies = DependencyGraph::from_field(&model.model, model.record.seed)?;
    let structural = dependencies.check(&outputs)?;
    let (sensors, variables) = crate::rank::sensors_and_variables(&set, &layout);
    let document = DeltaoDocument {
        delta_o: delta.delta_o,
        delta_o_svd: delta.delta_o_svd,
        resolvable: delta.resolvable,
        svd_resolvable: delta.svd_resolvable,
        resolvable_fraction: delta.resolvable_fraction,
        samples: delta.samples,
        gramian: GramianRecord {
            lambda_min: w.lambda_min,
            lambda_max: w.lambda_max,
            trace: w.trace,
            log_det: w.log_det,
            ratio: w.ratio,
        },
        structurally_observable: structural.is_observable(),
        minimum_sensors: dependencies.minimum_sensors(),
        config: DeltaoConfig {
            model: &model.record,
            sensors,
            variables,
            transient,
            stride: args.window.stride,
        },
        version: env!("CARGO_PKG_VERSION"),
        timing: Timing {
            wall_seconds: started.elapsed().as_secs_f64(),
            threads: std::thread::available_parallelism().map_or(1, usize::from),
        },
    };
    let json = output::json_bytes(&document)?;
    if let Some(path) = &args.json {
        output::write_to(path, &json)?;
        if output::is_stdout(path) {
            return Ok(());
        }
    }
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
        delta.samples
    );
    let _ = writeln!(
        t,
        "delta_o (eigenvalues)   {:.6e}{}",
        delta.delta_o,
        noise(delta.resolvable)
    );
    let _ = writeln!(
        t,
        "delta_o (SVD)           {:.6e}{}",
        delta.delta_o_svd,
        noise(delta.svd_resolvable)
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
        if structural.is_observable() {
            "observable"
        } else {
            "not observable"
        },
        dependencies.minimum_sensors()
    );
    output::print(&t)
}
