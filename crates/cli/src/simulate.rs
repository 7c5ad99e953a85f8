//! `sensor-search simulate`: the RK4 truth trajectory as CSV (on stdout unless
//! `--json`, `--csv` or `--out` says where; the JSON adds the settings).

use anyhow::Result;

use crate::args::SimulateArgs;
use crate::output;
use crate::setup::{self, cli_error};

pub fn run(args: &SimulateArgs) -> Result<()> {
    let simulation = netobs::simulate(&args.model.settings()?, &setup::plain_session()).map_err(cli_error)?;
    // The trajectory's CSV is n × K numbers: built only where it is written.
    let csv = || output::csv_bytes(&simulation.csv_columns(), simulation.csv_rows());
    let out = &args.output;
    let to_files = out.json.is_some() || out.csv.is_some();
    if !to_files && out.out.is_none() {
        return output::write_to(std::path::Path::new("-"), &csv()?);
    }
    if let Some(dir) = out.out.as_deref() {
        netobs::report::write_simulation(dir, &simulation)?;
    }
    if to_files {
        setup::write_results(out, netobs::to_json(&simulation)?.as_bytes(), &csv()?)?;
    }
    Ok(())
}
