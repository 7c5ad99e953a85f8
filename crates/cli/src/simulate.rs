//! `sensor-search simulate`: the RK4 truth trajectory as CSV.

use anyhow::Result;
use netobs_dynamics::simulate;

use crate::args::SimulateArgs;
use crate::output;
use crate::setup;

pub fn run(args: &SimulateArgs) -> Result<()> {
    let model = setup::model_setup(&args.model)?;
    setup::report_graph(&model.graph);
    let trajectory = simulate(&model.model, &model.x0, model.grid);
    let names = model.model.layout().state_names();
    let mut header = vec!["t"];
    header.extend(names.iter().map(String::as_str));
    let decimals = step_decimals(model.grid.dt());
    let rows = trajectory.states().enumerate().map(|(k, x)| {
        let mut row = Vec::with_capacity(x.len() + 1);
        row.push(format!("{:.decimals$}", trajectory.time(k)));
        row.extend(x.iter().map(f64::to_string));
        row
    });
    output::write_to(&args.csv, &output::csv_bytes(&header, rows)?)
}

/// Decimals that print every multiple of `dt` exactly (0.1 → 1, 0.025 → 3).
fn step_decimals(dt: f64) -> usize {
    (0..12)
        .find(|&p| {
            let scaled = dt * 10f64.powi(p as i32);
            (scaled - scaled.round()).abs() < 1e-9 * scaled.max(1.0)
        })
        .unwrap_or(12)
}
