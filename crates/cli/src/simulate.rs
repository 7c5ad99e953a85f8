//! `sensor-search simulate`: the RK4 truth trajectory as CSV (on stdout unless
//! `--json`, `--csv` or `--out` says where; the JSON adds the settings).

use anyhow::Result;

use crate::args::SimulateArgs;
use crate::output;
use crate::setup::{self, cli_error};

pub fn run(args: &SimulateArgs) -> Result<()> {
    let simulation = netobs::simulate(&args.model.settings()?, &setup::plain_session()).map_err(cli_error)?;
    let mut header = vec!["t"];
    header.extend(simulation.names.iter().map(String::as_str));
    let decimals = step_decimals(simulation.dt);
    let rows = simulation.times.iter().zip(&simulation.states).map(|(t, x)| {
        let mut row = Vec::with_capacity(x.len() + 1);
        row.push(format!("{t:.decimals$}"));
        row.extend(x.iter().map(f64::to_string));
        row
    });
    let csv = output::csv_bytes(&header, rows)?;
    let out = &args.output;
    if out.json.is_none() && out.csv.is_none() && out.out.is_none() {
        return output::write_to(std::path::Path::new("-"), &csv);
    }
    let json = netobs::to_json(&simulation)?;
    setup::write_results(out, out.out.as_deref(), "trajectory", json.as_bytes(), &csv)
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
