use std::path::PathBuf;

use thiserror::Error;

/// Everything a request can fail with. Messages name settings by their
/// neutral names (`runs`, `sigma_w`: the Python keywords and the TOML keys);
/// [`Error::render`] lets a front end name them its own way.
#[derive(Debug, Error)]
pub enum Error {
    /// Input the caller can fix, with the reason (settings marked by [`setting`]).
    #[error("{}", render_names(.0, &|s| s.to_string()))]
    Input(String),
    /// A required setting was not given.
    #[error("{}", self.render(&|s| s.to_string(), &|s, v| format!("{s} = {v}")))]
    Missing {
        setting: &'static str,
        /// A value that would do.
        example: &'static str,
        /// Another setting that serves instead, and what for.
        instead: Option<(&'static str, &'static str)>,
    },
    /// A stop was requested; the finished blocks are in the journal (if any).
    #[error("interrupted")]
    Interrupted { journal: Option<PathBuf> },
    /// A fresh run would overwrite an unfinished journal.
    #[error("{}", unfinished(.dir, *.blocks, &|setting, value| format!("{setting} {value}")))]
    Unfinished { dir: PathBuf, blocks: usize },
    /// A file could not be read or written (not the caller's input).
    #[error("{context}: {cause}")]
    Io { context: String, cause: std::io::Error },
    #[error(transparent)]
    Topology(#[from] netobs_topology::TopologyError),
    #[error(transparent)]
    Dynamics(#[from] netobs_dynamics::DynamicsError),
    #[error(transparent)]
    Filter(#[from] netobs_filter::FilterError),
    #[error(transparent)]
    Search(netobs_search::SearchError),
    #[error(transparent)]
    Observability(#[from] netobs_observability::ObservabilityError),
    #[error("cannot encode JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// A results file could not be rendered (a figure drawn, a table encoded).
    #[error("{0}")]
    Render(String),
}

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>> for Error {
    fn from(e: plotters::drawing::DrawingAreaErrorKind<E>) -> Self {
        Error::Render(format!("cannot draw a figure: {e}"))
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl From<netobs_search::SearchError> for Error {
    fn from(e: netobs_search::SearchError) -> Self {
        match e {
            netobs_search::SearchError::Interrupted => Error::Interrupted { journal: None },
            other => Error::Search(other),
        }
    }
}

impl Error {
    /// True when the request itself is wrong (the caller can fix it); false for
    /// an interrupt, an I/O failure or a failed journal.
    pub fn is_input_error(&self) -> bool {
        match self {
            Error::Input(_) | Error::Missing { .. } | Error::Unfinished { .. } => true,
            Error::Topology(_) | Error::Dynamics(_) => true,
            Error::Filter(e) => e.is_input_error(),
            Error::Search(e) => e.is_input_error(),
            Error::Observability(e) => e.is_input_error(),
            Error::Interrupted { .. } | Error::Io { .. } | Error::Json(_) | Error::Render(_) => false,
        }
    }

    /// The message with settings named by `name` (e.g. `--runs`) and an example
    /// written by `example(setting, value)` (e.g. `--graph chain15`).
    pub fn render(&self, name: &dyn Fn(&str) -> String, example: &dyn Fn(&str, &str) -> String) -> String {
        match self {
            Error::Missing {
                setting,
                example: value,
                instead,
            } => {
                let or = instead.map_or_else(String::new, |(other, what)| format!(", or {} for {what}", name(other)));
                format!("{} is required (e.g. {}){or}", name(setting), example(setting, value))
            }
            Error::Input(message) => render_names(message, name),
            Error::Unfinished { dir, blocks } => unfinished(dir, *blocks, example),
            other => other.to_string(),
        }
    }

    pub(crate) fn io(context: impl Into<String>) -> impl FnOnce(std::io::Error) -> Error {
        let context = context.into();
        move |cause| Error::Io { context, cause }
    }
}

/// [`Error::Unfinished`]'s message, resuming as the front end spells it (`example("resume", dir)`).
fn unfinished(dir: &std::path::Path, blocks: usize, example: &dyn Fn(&str, &str) -> String) -> String {
    let shown = dir.display().to_string();
    let file = crate::journal::FILE;
    format!(
        "{shown} holds an unfinished run ({blocks} finished blocks in {file}); continue it with {} (or delete {file} \
         to start over)",
        example("resume", &shown)
    )
}

/// An [`Error::Input`].
pub(crate) fn input(message: impl Into<String>) -> Error {
    Error::Input(message.into())
}

const OPEN: char = '\u{2}';
const CLOSE: char = '\u{3}';

/// A setting's name inside a message or a warning, for each front end to name
/// its own way ([`render_names`]).
pub(crate) fn setting(name: &str) -> String {
    format!("{OPEN}{name}{CLOSE}")
}

/// `text` with every setting marked by the library named by `name` (the CLI
/// gives `--runs`, Python `runs`).
pub fn render_names(text: &str, name: &dyn Fn(&str) -> String) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find(OPEN) {
        out.push_str(&rest[..start]);
        let after = &rest[start + OPEN.len_utf8()..];
        match after.find(CLOSE) {
            Some(end) => {
                out.push_str(&name(&after[..end]));
                rest = &after[end + CLOSE.len_utf8()..];
            }
            None => {
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marked_settings_are_named_by_the_front_end() {
        let e = input(format!(
            "{} = 0: need at least one run; see {}",
            setting("runs"),
            setting("sigma_w")
        ));
        assert_eq!(e.to_string(), "runs = 0: need at least one run; see sigma_w");
        let flags = e.render(&|s| format!("--{}", s.replace('_', "-")), &|s, v| format!("--{s} {v}"));
        assert_eq!(flags, "--runs = 0: need at least one run; see --sigma-w");
        let missing = Error::Missing {
            setting: "graph",
            example: "chain15",
            instead: Some(("system", "a single system")),
        };
        assert_eq!(
            missing.render(&|s| format!("--{s}"), &|s, v| format!("--{s} {v}")),
            "--graph is required (e.g. --graph chain15), or --system for a single system"
        );
        assert_eq!(
            missing.to_string(),
            "graph is required (e.g. graph = chain15), or system for a single system"
        );
    }
}
