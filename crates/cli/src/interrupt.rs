//! Ctrl-C and SIGTERM: the first asks the evaluation to start no new runs (the
//! runs in flight finish, their blocks reach the journal, the command says how
//! to resume); a second one exits at once.

use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);

/// Exit status of an interrupted command (128 + SIGINT, as shells report it).
pub const EXIT_CODE: u8 = 130;

/// Installs the handler; without it (an error) Ctrl-C kills the process, which
/// loses only the blocks in flight.
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            std::process::exit(i32::from(EXIT_CODE));
        }
        crate::output::warn("interrupt: finishing the runs in flight (again to quit at once)");
    });
}

/// The flag the evaluation polls.
pub fn flag() -> &'static AtomicBool {
    &STOP
}

/// A command stopped by a signal; finished work is in the journal (if any).
#[derive(Debug)]
pub struct Interrupted {
    kept: String,
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "interrupted; {}", self.kept)
    }
}

impl std::error::Error for Interrupted {}

impl Interrupted {
    /// `dir`: the results directory whose progress.jsonl holds the finished blocks.
    pub fn new(dir: Option<&std::path::Path>) -> Self {
        Interrupted { kept: Self::kept(dir) }
    }

    fn kept(dir: Option<&std::path::Path>) -> String {
        match dir {
            Some(dir) => format!(
                "finished runs are kept in {}; resume with: {}",
                dir.join(netobs::journal::FILE).display(),
                resume_command(dir)
            ),
            None => "nothing was kept (no --out DIR)".into(),
        }
    }
}

/// This process's command line with `--out DIR` turned into `--resume DIR`
/// (`run CONFIG` gets `--resume`).
pub fn resume_command(dir: &std::path::Path) -> String {
    let args: Vec<String> = std::env::args().collect();
    let mut out: Vec<String> = Vec::with_capacity(args.len() + 2);
    let is_run = args.get(1).is_some_and(|a| a == "run");
    for a in &args {
        if a == "--out" {
            out.push("--resume".into());
        } else if let Some(value) = a.strip_prefix("--out=") {
            out.push(format!("--resume={value}"));
        } else {
            out.push(a.clone());
        }
    }
    let has_resume = out.iter().any(|a| a == "--resume" || a.starts_with("--resume="));
    if is_run && !has_resume {
        let at = out.iter().position(|a| a == "--").unwrap_or(out.len());
        out.insert(at, "--resume".into());
    } else if !is_run && !has_resume {
        out.push("--resume".into());
        out.push(dir.display().to_string());
    }
    out.iter()
        .map(|a| crate::output::shell_quote(a))
        .collect::<Vec<_>>()
        .join(" ")
}
