//! `sensor-search`: the netobs command line. The only crate that reads files,
//! writes files, formats JSON/CSV and prints.
#![forbid(unsafe_code)]

mod args;
mod benchmarks;
mod deltao;
mod eval;
mod greedy;
mod interrupt;
mod merge;
mod output;
mod rank;
mod report;
mod run;
mod setup;
mod simulate;
mod slurm;
mod structure;
mod sweep;
mod tune;

use std::process::ExitCode;

use clap::Parser;

use args::{Cli, Command};

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_exit(&e),
    };
    interrupt::install();
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            output::print_error(&e);
            ExitCode::from(exit_code(&e))
        }
    }
}

/// `--help` and `--version` print as clap prints them (exit 0); any other clap
/// error is one line, `error: …`, with exit code 2.
fn clap_exit(e: &clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let _ = e.print();
            ExitCode::SUCCESS
        }
        _ => {
            output::print_error(&anyhow::anyhow!(setup::clap_message(e)));
            ExitCode::from(2)
        }
    }
}

/// Runs the parsed command line (`run` parses its config into these too). The
/// checks that must come before any work (an unwritable output, `--bootstrap`,
/// `--runs` of benchmarks) run here, for every command that has them.
pub fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Some(Command::Rank(args)) => {
            setup::preflight_rank(&args)?;
            rank::run(&args)
        }
        Some(Command::Eval(args)) => {
            setup::check_output(&args.output)?;
            eval::run(&args)
        }
        Some(Command::Simulate(args)) => {
            setup::check_result(&args.output, false)?;
            simulate::run(&args)
        }
        Some(Command::Structure(args)) => {
            setup::check_result(&args.output, false)?;
            structure::run(&args)
        }
        Some(Command::Deltao(args)) => {
            setup::check_result(&args.output, false)?;
            deltao::run(&args)
        }
        Some(Command::Benchmarks(args)) => {
            if let Some(runs) = args.runs.filter(|&r| r > setup::MAX_RUNS) {
                setup::check_runs(runs)?;
            }
            setup::check_output(&args.output)?;
            benchmarks::run(&args)
        }
        Some(Command::Tune(args)) => {
            if let Some(runs) = args.runs.filter(|&r| r > setup::MAX_RUNS) {
                setup::check_runs(runs)?;
            }
            setup::check_output(&args.output)?;
            tune::run(&args)
        }
        Some(Command::Greedy(args)) => {
            setup::check_output(&args.output)?;
            greedy::run(&args)
        }
        Some(Command::Sweep(args)) => {
            setup::check_output(&args.output)?;
            sweep::run(&args)
        }
        Some(Command::Run(args)) => run::run(&args),
        Some(Command::Report(args)) => report::run(&args),
        Some(Command::Merge(args)) => merge::run(&args),
        Some(Command::Slurm(args)) => slurm::run(&args),
        None => {
            setup::preflight_rank(&cli.rank)?;
            rank::run(&cli.rank)
        }
    }
}

/// 2 for input the user can fix, 1 for failures at run time, 130 after an interrupt.
fn exit_code(e: &anyhow::Error) -> u8 {
    if e.chain().any(|cause| cause.is::<interrupt::Interrupted>()) {
        return interrupt::EXIT_CODE;
    }
    let input = e.chain().any(|cause| {
        cause.is::<setup::InputError>()
            || cause
                .downcast_ref::<netobs::Error>()
                .is_some_and(netobs::Error::is_input_error)
    });
    if input { 2 } else { 1 }
}
