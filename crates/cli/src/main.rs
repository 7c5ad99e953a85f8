//! `sensor-search`: the netobs command line. The only crate that reads files,
//! writes files, formats JSON/CSV and prints.

mod args;
mod benchmarks;
mod checkpoint;
mod deltao;
mod eval;
mod greedy;
mod interrupt;
mod merge;
mod output;
mod plots;
mod rank;
mod report;
mod run;
mod setup;
mod simulate;
mod slurm;

use std::process::ExitCode;

use clap::Parser;

use args::{Cli, Command};

fn main() -> ExitCode {
    let cli = Cli::parse();
    interrupt::install();
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            output::print_error(&e);
            ExitCode::from(exit_code(&e))
        }
    }
}

/// Runs the parsed command line (`run` parses its config into these too).
pub fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Some(Command::Rank(args)) => rank::run(&args),
        Some(Command::Eval(args)) => eval::run(&args),
        Some(Command::Simulate(args)) => simulate::run(&args),
        Some(Command::Deltao(args)) => deltao::run(&args),
        Some(Command::Benchmarks(args)) => benchmarks::run(&args),
        Some(Command::Greedy(args)) => greedy::run(&args),
        Some(Command::Run(args)) => run::run(&args),
        Some(Command::Report(args)) => report::run(&args),
        Some(Command::Merge(args)) => merge::run(&args),
        Some(Command::Slurm(args)) => slurm::run(&args),
        None => rank::run(&cli.rank),
    }
}

/// 2 for input the user can fix, 1 for failures at run time, 130 after an interrupt.
fn exit_code(e: &anyhow::Error) -> u8 {
    if e.chain().any(|cause| cause.is::<interrupt::Interrupted>()) {
        return interrupt::EXIT_CODE;
    }
    let input = e.chain().any(|cause| {
        cause.is::<setup::InputError>()
            || cause.is::<netobs_topology::TopologyError>()
            || cause.is::<netobs_dynamics::DynamicsError>()
            || cause
                .downcast_ref::<netobs_search::SearchError>()
                .is_some_and(|s| s.is_input_error())
            || cause
                .downcast_ref::<netobs_observability::ObservabilityError>()
                .is_some_and(|o| o.is_input_error())
            || cause
                .downcast_ref::<netobs_filter::FilterError>()
                .is_some_and(|f| f.is_input_error())
    });
    if input { 2 } else { 1 }
}
