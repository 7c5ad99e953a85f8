//! How a long request runs: its worker threads, the journal that keeps finished
//! runs, and what it reports to (progress, warnings) and asks of (a stop flag).

use std::path::Path;
use std::sync::atomic::AtomicBool;

use netobs_dynamics::StateLayout;
use netobs_search::{Control, NoJournal, Progress, SearchError, Silent};

use crate::error::Error;
use crate::journal::{Header, JournalFile};

/// The caller's side of a request.
#[derive(Clone, Copy)]
pub struct Session<'a> {
    /// Worker threads (0 = every core); results do not depend on it.
    pub threads: usize,
    /// The directory whose `progress.jsonl` journals every finished block of runs.
    pub journal: Option<&'a Path>,
    /// Continue the journal in `journal` (its settings must match) instead of starting one.
    pub resume: bool,
    /// Hears (set, run) items finish; its total is set when the work is known.
    pub progress: &'a dyn Progress,
    /// Set to stop starting new runs; the request then fails with [`Error::Interrupted`].
    pub stop: &'a AtomicBool,
    /// Hears warnings (a disconnected graph, diverged runs, a collapsed filter).
    pub warn: &'a (dyn Fn(&str) + Sync),
}

impl std::fmt::Debug for Session<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session")
            .field("threads", &self.threads)
            .field("journal", &self.journal)
            .field("resume", &self.resume)
            .finish_non_exhaustive()
    }
}

static NEVER: AtomicBool = AtomicBool::new(false);

impl Session<'static> {
    /// Every core, no journal, no progress, no stop, warnings dropped.
    pub fn quiet() -> Self {
        Session {
            threads: 0,
            journal: None,
            resume: false,
            progress: &Silent,
            stop: &NEVER,
            warn: &|_| {},
        }
    }
}

impl<'a> Session<'a> {
    /// The journal of a request described by `header` (none without a directory).
    pub(crate) fn open_journal(&self, header: &Header, layout: &StateLayout) -> Result<Option<JournalFile>, Error> {
        let Some(dir) = self.journal else { return Ok(None) };
        let journal = JournalFile::open(dir, header, self.resume, layout)?;
        if self.resume {
            (self.warn)(&format!(
                "resuming {}: {} finished blocks are not run again",
                journal.path().display(),
                journal.recalled()
            ));
        }
        Ok(Some(journal))
    }

    /// What a search reports to and asks of.
    pub(crate) fn control<'b>(&'b self, progress: &'b dyn Progress, journal: &'b Option<JournalFile>) -> Control<'b> {
        Control {
            progress,
            journal: match journal {
                Some(c) => c,
                None => &NoJournal,
            },
            stop: self.stop,
        }
    }

    /// A search's error, an interrupt naming the journal that kept the finished runs.
    pub(crate) fn error(&self, e: SearchError) -> Error {
        match Error::from(e) {
            Error::Interrupted { .. } => Error::Interrupted {
                journal: self.journal.map(|d| d.join(crate::journal::FILE)),
            },
            other => other,
        }
    }

    pub(crate) fn warn_all(&self, warnings: &[String]) {
        for w in warnings {
            (self.warn)(w);
        }
    }
}
