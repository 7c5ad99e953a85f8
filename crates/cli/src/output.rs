//! Where output goes: stdout or files (written atomically), the progress bar,
//! and number formatting shared by the tables.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Whether `path` means standard output.
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Writes to stdout; a closed pipe (e.g. `| head`) is not an error.
pub fn print(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => other.context("cannot write to standard output"),
    }
}

/// A warning line on stderr.
pub fn warn(text: &str) {
    let _ = writeln!(std::io::stderr().lock(), "warning: {text}");
}

/// True for an existing path that is neither a regular file nor a directory
/// (`/dev/null`, a FIFO, `/dev/stdout`): written in place, never renamed onto.
pub fn is_device(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

/// Writes `bytes` to `path` (`-` = stdout) via a temporary file and a rename, so a
/// reader never sees half a file; a device or FIFO is written directly.
pub fn write_to(path: &Path, bytes: &[u8]) -> Result<()> {
    if is_stdout(path) {
        return print(std::str::from_utf8(bytes).context("output is not UTF-8")?);
    }
    if is_device(path) {
        return std::fs::write(path, bytes).with_context(|| format!("cannot write `{}`", path.display()));
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create directory `{}`", dir.display()))?;
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).with_context(|| format!("cannot write `{}`", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write `{}`", path.display()))?;
    Ok(())
}

/// A table as CSV ([`netobs::report::csv_bytes`]).
pub fn csv_bytes(header: &[&str], rows: impl IntoIterator<Item = Vec<String>>) -> Result<Vec<u8>> {
    Ok(netobs::report::csv_bytes(header, rows)?)
}

/// A progress bar on stderr with ETA, hidden when stderr is not a terminal or `quiet`.
pub fn progress_bar(total: u64, quiet: bool, message: &str) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template("{msg} [{wide_bar}] {pos}/{len} · {elapsed} · ETA {eta}")
        .expect("valid template")
        .progress_chars("=> ");
    bar.set_style(style);
    bar.set_message(message.to_string());
    bar
}

/// The progress bar as the search crate's progress sink.
#[derive(Debug)]
pub struct Bar(pub ProgressBar);

impl netobs::engine::Progress for Bar {
    fn advance(&self) {
        self.0.inc(1);
    }
    fn advance_by(&self, items: u64) {
        self.0.inc(items);
    }
    fn set_total(&self, total: u64) {
        self.0.set_length(total);
    }
}

pub use netobs::report::particles;

/// The column of the filter's health in tables: the particle filter's median
/// N_eff/N_p, or the EnKF's median spread-to-error ratio.
pub fn health_head(filter: &str) -> &'static str {
    if filter == "enkf" { "spread/err" } else { "N_eff/N_p" }
}

/// A sensor set as tables and plots show it: `set.label` (`1,15`, `1:xz,15:y`),
/// or the nodes' labels on a graph file's graph.
pub fn set_name(
    set: &netobs::engine::SensorSet,
    layout: &netobs::engine::StateLayout,
    graph: &netobs::engine::Graph,
) -> String {
    if graph.labels().is_none() {
        return set.label(layout);
    }
    set.sensors()
        .iter()
        .map(|s| graph.node_name(s.node))
        .collect::<Vec<_>>()
        .join(",")
}

/// 1-based `nodes` as tables show them: numbers, or labels on a graph file's graph.
pub fn node_names(nodes: &[usize], graph: &netobs::engine::Graph) -> String {
    nodes
        .iter()
        .map(|&n| graph.node_name(n - 1))
        .collect::<Vec<_>>()
        .join(",")
}

/// The particle-count check's block: every checked set's η at N_p and 4·N_p with
/// their paired ratio, then the verdict.
pub fn convergence_table(c: &netobs::ConvergenceRecord, graph: &netobs::engine::Graph) -> String {
    use std::fmt::Write as _;
    let names: Vec<String> = c.sets.iter().map(|s| node_names(&s.sensors, graph)).collect();
    let w = column_width(&names, 7);
    let mut t = format!(
        "\nparticle-count check: the same {} runs with {} particles ({}× {})\n{:>5}  {:<w$} {:>10} {:>10}  {:<24} {:>5}\n",
        c.runs,
        c.check_particles,
        c.check_particles / c.particles.max(1),
        c.particles,
        "order",
        "sensors",
        format!("eta@{}", c.particles),
        format!("eta@{}", c.check_particles),
        "ratio [95% CI]",
        "order"
    );
    for (s, name) in c.sets.iter().zip(&names) {
        let ratio = match (s.ratio, s.ratio_ci) {
            (Some(r), Some([lo, hi])) => format!("{r:.3} [{lo:.3}, {hi:.3}]"),
            _ => "-".into(),
        };
        let _ = writeln!(
            t,
            "{:>5}  {:<w$} {:>10} {:>10}  {:<24} {:>5}",
            s.order,
            name,
            cell(s.eta, 5),
            cell(s.eta_check, 5),
            ratio,
            s.order_check
        );
    }
    let spearman = c
        .spearman
        .map_or(String::new(), |r| format!("Spearman rho of the two orders {r:.3}; "));
    let _ = writeln!(t, "{spearman}{}", c.verdict);
    t
}

/// A set's note that it misses sink components (numbered from 1).
pub fn unobservable_note(missed: &[usize]) -> String {
    let sinks: Vec<String> = missed.iter().map(usize::to_string).collect();
    format!("unobservable: no sensor in sink {}", sinks.join(", "))
}

/// The width of a table column holding `cells`: the longest cell, at least `min`
/// (the heading's slot).
pub fn column_width<'a>(cells: impl IntoIterator<Item = &'a String>, min: usize) -> usize {
    cells.into_iter().map(|c| c.chars().count()).fold(min, usize::max)
}

/// A table's closing timing line: `wall time 12.3 s on 2 threads`.
pub fn wall_time(timing: &netobs::Timing) -> String {
    let plural = if timing.threads == 1 { "" } else { "s" };
    format!(
        "wall time {:.1} s on {} thread{plural}",
        timing.wall_seconds, timing.threads
    )
}

/// A number for a table cell, or `-` when undefined.
pub fn cell(value: Option<f64>, decimals: usize) -> String {
    value.map_or_else(|| "-".into(), |v| format!("{v:.decimals$}"))
}

/// The one-line error message: `error: outer: cause: …`.
pub fn print_error(e: &anyhow::Error) {
    let _ = writeln!(std::io::stderr().lock(), "error: {e:#}");
}

/// `word` as one shell word (quoted when it holds anything but safe characters).
pub fn shell_quote(word: &str) -> String {
    if !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./:=,+@%".contains(c))
    {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', "'\\''"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_time_says_thread_for_one_and_threads_for_more() {
        let timing = |threads| netobs::Timing {
            wall_seconds: 12.34,
            threads,
        };
        assert_eq!(wall_time(&timing(1)), "wall time 12.3 s on 1 thread");
        assert_eq!(wall_time(&timing(2)), "wall time 12.3 s on 2 threads");
    }
}
