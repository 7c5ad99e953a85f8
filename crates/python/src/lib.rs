//! `netobs._netobs`: the native half of the Python package. Each function takes
//! a request as JSON (the pure-Python layer builds it from keyword arguments),
//! calls one function of the `netobs` crate on a worker thread with the GIL
//! released, and returns the result document as JSON plus numpy arrays.
//!
//! The calling thread wakes every [`POLL`] to check for signals (Ctrl-C becomes
//! a stop request, then `KeyboardInterrupt` once the runs in flight finish) and
//! to report progress to a Python callback; rayon workers never touch Python.
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// How often the calling thread checks for Ctrl-C and reports progress.
const POLL: Duration = Duration::from_millis(50);

/// (set, run) items done and expected, read by the polling thread.
#[derive(Debug, Default)]
struct Counter {
    done: AtomicU64,
    total: AtomicU64,
}

impl netobs::engine::Progress for Counter {
    fn advance(&self) {
        self.done.fetch_add(1, Ordering::Relaxed);
    }
    fn advance_by(&self, items: u64) {
        self.done.fetch_add(items, Ordering::Relaxed);
    }
    fn set_total(&self, total: u64) {
        self.total.store(total, Ordering::Relaxed);
    }
}

/// Where a request's journal goes and how it reports.
struct Supervision<'py> {
    py: Python<'py>,
    threads: usize,
    journal: Option<PathBuf>,
    resume: bool,
    progress: Option<Bound<'py, PyAny>>,
}

/// A library error as a Python exception: bad input → ValueError, a failed run
/// → RuntimeError, an interrupt → KeyboardInterrupt; settings are named as
/// keyword arguments.
fn exception(e: netobs::Error) -> PyErr {
    let message = e.render(&|s| s.to_string(), &|s, v| format!("{s}='{v}'"));
    match e {
        netobs::Error::Interrupted { journal } => PyKeyboardInterrupt::new_err(interrupted(journal.as_deref())),
        e if e.is_input_error() => PyValueError::new_err(message),
        _ => PyRuntimeError::new_err(message),
    }
}

fn interrupted(journal: Option<&std::path::Path>) -> String {
    match journal {
        Some(path) => format!(
            "interrupted; finished runs are kept in {}; continue with resume={:?}",
            path.display(),
            path.parent().map(|d| d.display().to_string()).unwrap_or_default()
        ),
        None => "interrupted; nothing was kept (no out= directory)".into(),
    }
}

/// Rows of `columns` values each as a 2-D numpy array.
fn matrix(py: Python<'_>, rows: Vec<Vec<f64>>, columns: usize) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let flat: Vec<f64> = rows.into_iter().flatten().collect();
    let array = Array2::from_shape_vec((flat.len() / columns.max(1), columns), flat)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(array.into_pyarray(py))
}

/// `request` (JSON) as the request type `T`; a bad value names its setting.
fn request<T: DeserializeOwned>(json: &str) -> PyResult<T> {
    let mut de = serde_json::Deserializer::from_str(json);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let setting = e.path().iter().next_back().map(|s| s.to_string()).unwrap_or_default();
        PyValueError::new_err(format!("{setting}: {}", e.inner()))
    })
}

impl<'py> Supervision<'py> {
    fn new(
        py: Python<'py>,
        threads: usize,
        journal: Option<PathBuf>,
        resume: bool,
        progress: Option<Bound<'py, PyAny>>,
    ) -> Self {
        Supervision {
            py,
            threads,
            journal,
            resume,
            progress,
        }
    }

    /// Runs `work` on a worker thread with the GIL released, polling for Ctrl-C
    /// and reporting progress until it ends. Returns its value and its warnings.
    fn run<T: Send>(
        self,
        work: impl FnOnce(&netobs::Session<'_>) -> netobs::Result<T> + Send,
    ) -> PyResult<(T, Vec<String>)> {
        let stop = AtomicBool::new(false);
        let counter = Counter::default();
        let warnings = Mutex::new(Vec::new());
        let warn = |w: &str| {
            if let Ok(mut list) = warnings.lock() {
                list.push(netobs::render_names(w, &|s| s.to_string()));
            }
        };
        let session = netobs::Session {
            threads: self.threads,
            journal: self.journal.as_deref(),
            resume: self.resume,
            progress: &counter,
            stop: &stop,
            warn: &warn,
        };
        let mut signal: Option<PyErr> = None;
        let result = std::thread::scope(|scope| {
            let worker = scope.spawn(|| work(&session));
            while !worker.is_finished() {
                self.py.detach(|| std::thread::sleep(POLL));
                if signal.is_none()
                    && let Err(e) = self.py.check_signals()
                {
                    stop.store(true, Ordering::SeqCst);
                    signal = Some(e);
                }
                if let Some(callback) = &self.progress {
                    let done = counter.done.load(Ordering::Relaxed);
                    let total = counter.total.load(Ordering::Relaxed);
                    if let Err(e) = callback.call1((done, total)) {
                        stop.store(true, Ordering::SeqCst);
                        signal.get_or_insert(e);
                    }
                }
            }
            worker.join()
        });
        let warnings = warnings.into_inner().unwrap_or_default();
        match result {
            Err(_) => Err(PyRuntimeError::new_err("the netobs worker thread panicked")),
            Ok(Ok(value)) => match signal {
                // A signal after the last run: the work is complete; re-raise it.
                Some(e) => Err(e),
                None => Ok((value, warnings)),
            },
            Ok(Err(netobs::Error::Interrupted { journal })) => Err(match signal {
                Some(e) if e.is_instance_of::<PyKeyboardInterrupt>(self.py) => {
                    PyKeyboardInterrupt::new_err(interrupted(journal.as_deref()))
                }
                Some(e) => e,
                None => PyKeyboardInterrupt::new_err(interrupted(journal.as_deref())),
            }),
            Ok(Err(e)) => Err(exception(e)),
        }
    }
}

/// The default request of `kind` (`eval`, `rank`, `greedy`, `deltao`, `simulate`, `benchmarks`,
/// `tune`, `sweep`, `intervention`, `structure`)
/// as JSON: the settings a caller may give and their defaults.
#[pyfunction]
fn defaults(kind: &str) -> PyResult<String> {
    let value = match kind {
        "eval" => serde_json::to_string(&netobs::EvalRequest::default()),
        "rank" => serde_json::to_string(&netobs::RankRequest::default()),
        "greedy" => serde_json::to_string(&netobs::GreedyRequest::default()),
        "deltao" => serde_json::to_string(&netobs::DeltaoRequest::default()),
        "simulate" => serde_json::to_string(&netobs::ModelSettings::default()),
        "benchmarks" => serde_json::to_string(&netobs::BenchmarksRequest::default()),
        "sweep" => serde_json::to_string(&netobs::SweepRequest::default()),
        "intervention" => serde_json::to_string(&netobs::InterventionRequest::default()),
        "tune" => serde_json::to_string(&netobs::TuneRequest::default()),
        "structure" => serde_json::to_string(&netobs::StructureRequest::default()),
        other => return Err(PyValueError::new_err(format!("no request kind `{other}`"))),
    };
    value.map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

type Document = (String, Vec<String>);

/// `evaluate`: (document JSON, warnings, runs × nodes NRMSE matrix).
#[pyfunction]
#[pyo3(signature = (request_json, threads=0, journal=None, resume=false, progress=None))]
fn evaluate<'py>(
    py: Python<'py>,
    request_json: &str,
    threads: usize,
    journal: Option<PathBuf>,
    resume: bool,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<(String, Vec<String>, Bound<'py, PyArray2<f64>>)> {
    let request: netobs::EvalRequest = request(request_json)?;
    let supervision = Supervision::new(py, threads, journal.clone(), resume, progress);
    let (evaluation, warnings) = supervision.run(|session| netobs::evaluate(&request, session))?;
    if let Some(dir) = &journal {
        netobs::report::write_eval(dir, &evaluation.document).map_err(exception)?;
    }
    let errors = matrix(py, evaluation.errors(), evaluation.layout.nodes())?;
    let json = netobs::to_json(&evaluation.document).map_err(exception)?;
    Ok((json, warnings, errors))
}

/// `save`: the folder of the result document `document_json` (of `kind` eval,
/// rank, greedy, benchmarks, tune with its `tuned_config`, deltao or structure)
/// written in `dir`, as `out=DIR` and the CLI's `--out DIR` write it.
#[pyfunction]
#[pyo3(signature = (kind, document_json, dir, tuned_config=None))]
fn save(kind: &str, document_json: &str, dir: PathBuf, tuned_config: Option<&str>) -> PyResult<()> {
    fn read<T: DeserializeOwned>(json: &str) -> PyResult<T> {
        serde_json::from_str(json).map_err(|e| PyValueError::new_err(format!("not a result document: {e}")))
    }
    match kind {
        "eval" => netobs::report::write_eval(&dir, &read(document_json)?),
        "rank" => netobs::report::write_rank(&dir, &read(document_json)?, false),
        "greedy" => netobs::report::write_greedy(&dir, &read(document_json)?),
        "benchmarks" => netobs::report::write_benchmarks(&dir, &read(document_json)?),
        "tune" => {
            let tuned = tuned_config.ok_or_else(|| PyValueError::new_err("a tune folder needs its tuned_config"))?;
            netobs::report::write_tune(&dir, &read(document_json)?, tuned)
        }
        "deltao" => netobs::report::write_deltao(&dir, &read(document_json)?),
        "structure" => netobs::report::write_structure(&dir, &read(document_json)?),
        other => return Err(PyValueError::new_err(format!("no folder for {other} results"))),
    }
    .map_err(exception)
}

/// Runs `work` on the request in `request_json` under `supervision`; writes the
/// results folder of the document `document` picks from its outcome with
/// `folder` into `out` (the journal's directory), if any; returns the document
/// as JSON, with the warnings.
fn document<R: DeserializeOwned + Sync, T: Send, D: Serialize>(
    supervision: Supervision<'_>,
    request_json: &str,
    work: fn(&R, &netobs::Session<'_>) -> netobs::Result<T>,
    document: fn(&T) -> &D,
    out: Option<PathBuf>,
    folder: fn(&std::path::Path, &D) -> netobs::Result<()>,
) -> PyResult<Document> {
    let request: R = request(request_json)?;
    let (outcome, warnings) = supervision.run(|session| work(&request, session))?;
    if let Some(dir) = &out {
        folder(dir, document(&outcome)).map_err(exception)?;
    }
    Ok((netobs::to_json(document(&outcome)).map_err(exception)?, warnings))
}

/// `rank`: (document JSON, warnings, result.csv's columns).
#[pyfunction]
#[pyo3(signature = (request_json, threads=0, journal=None, resume=false, progress=None))]
fn rank<'py>(
    py: Python<'py>,
    request_json: &str,
    threads: usize,
    journal: Option<PathBuf>,
    resume: bool,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<(String, Vec<String>, Vec<&'static str>)> {
    let request: netobs::RankRequest = request(request_json)?;
    let supervision = Supervision::new(py, threads, journal.clone(), resume, progress);
    let (outcome, warnings) = supervision.run(|session| netobs::rank(&request, session))?;
    if let Some(dir) = &journal {
        netobs::report::write_rank(dir, &outcome.document, false).map_err(exception)?;
    }
    let json = netobs::to_json(&outcome.document).map_err(exception)?;
    Ok((json, warnings, outcome.document.csv_columns()))
}

/// `merge`: the shards journalled in `shards` joined in `out`, ranked from the
/// merged journal: (document JSON, warnings, result.csv's columns) as `rank`.
#[pyfunction]
#[pyo3(signature = (shards, out, threads=0, progress=None))]
fn merge<'py>(
    py: Python<'py>,
    shards: Vec<PathBuf>,
    out: PathBuf,
    threads: usize,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<(String, Vec<String>, Vec<&'static str>)> {
    let supervision = Supervision::new(py, threads, Some(out.clone()), true, progress);
    let (outcome, warnings) = supervision.run(|session| netobs::merge(&shards, &out, session))?;
    netobs::report::write_rank(&out, &outcome.document, false).map_err(exception)?;
    let json = netobs::to_json(&outcome.document).map_err(exception)?;
    Ok((json, warnings, outcome.document.csv_columns()))
}

/// `greedy`: (document JSON, warnings).
#[pyfunction]
#[pyo3(signature = (request_json, threads=0, journal=None, resume=false, progress=None))]
fn greedy<'py>(
    py: Python<'py>,
    request_json: &str,
    threads: usize,
    journal: Option<PathBuf>,
    resume: bool,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Document> {
    let supervision = Supervision::new(py, threads, journal.clone(), resume, progress);
    document(
        supervision,
        request_json,
        netobs::greedy,
        |o| &o.document,
        journal,
        netobs::report::write_greedy,
    )
}

/// `sweep`: (document JSON, warnings); a ranking in each draw.
#[pyfunction]
#[pyo3(signature = (request_json, threads=0, journal=None, resume=false, progress=None))]
fn sweep<'py>(
    py: Python<'py>,
    request_json: &str,
    threads: usize,
    journal: Option<PathBuf>,
    resume: bool,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Document> {
    let supervision = Supervision::new(py, threads, journal.clone(), resume, progress);
    document(
        supervision,
        request_json,
        netobs::sweep,
        |d| d,
        journal,
        netobs::report::write_sweep,
    )
}

/// `intervention`: (document JSON, warnings); one set before and after a change, in each draw.
#[pyfunction]
#[pyo3(signature = (request_json, threads=0, journal=None, resume=false, progress=None))]
fn intervention<'py>(
    py: Python<'py>,
    request_json: &str,
    threads: usize,
    journal: Option<PathBuf>,
    resume: bool,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Document> {
    let supervision = Supervision::new(py, threads, journal.clone(), resume, progress);
    document(
        supervision,
        request_json,
        netobs::intervention,
        |d| d,
        journal,
        netobs::report::write_intervention,
    )
}

/// `deltao`: (document JSON, warnings).
#[pyfunction]
fn deltao(py: Python<'_>, request_json: &str) -> PyResult<Document> {
    let supervision = Supervision::new(py, 0, None, false, None);
    document(
        supervision,
        request_json,
        netobs::deltao,
        |o| &o.document,
        None,
        |_, _| Ok(()),
    )
}

/// `structure`: (document JSON, warnings).
#[pyfunction]
fn structure(py: Python<'_>, request_json: &str) -> PyResult<Document> {
    let supervision = Supervision::new(py, 0, None, false, None);
    document(
        supervision,
        request_json,
        netobs::structure,
        |o| &o.document,
        None,
        |_, _| Ok(()),
    )
}

/// `benchmarks`: (document JSON, warnings).
#[pyfunction]
#[pyo3(signature = (request_json, threads=0, progress=None))]
fn benchmarks<'py>(
    py: Python<'py>,
    request_json: &str,
    threads: usize,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Document> {
    let supervision = Supervision::new(py, threads, None, false, progress);
    document(
        supervision,
        request_json,
        netobs::benchmarks,
        |d| d,
        None,
        |_, _| Ok(()),
    )
}

/// `tune`: (document JSON, the tuned benchmarks config as TOML, warnings).
#[pyfunction]
#[pyo3(signature = (request_json, threads=0, progress=None))]
fn tune<'py>(
    py: Python<'py>,
    request_json: &str,
    threads: usize,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<(String, String, Vec<String>)> {
    let request: netobs::TuneRequest = request(request_json)?;
    let supervision = Supervision::new(py, threads, None, false, progress);
    let (outcome, warnings) = supervision.run(|session| netobs::tune(&request, session))?;
    let json = netobs::to_json(&outcome.document).map_err(exception)?;
    Ok((json, outcome.tuned_config, warnings))
}

type Trajectory<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
    Vec<String>,
    Option<Vec<String>>,
    Vec<String>,
);

/// `simulate`: (times, states as samples × variables, each node's variable
/// names, a graph file's node labels, warnings); writes the trajectory's folder
/// into `out`, if given.
#[pyfunction]
#[pyo3(signature = (request_json, out=None))]
fn simulate<'py>(py: Python<'py>, request_json: &str, out: Option<PathBuf>) -> PyResult<Trajectory<'py>> {
    let settings: netobs::ModelSettings = request(request_json)?;
    let supervision = Supervision::new(py, 0, None, false, None);
    let (simulation, warnings) = supervision.run(|session| netobs::simulate(&settings, session))?;
    if let Some(dir) = &out {
        netobs::report::write_simulation(dir, &simulation).map_err(exception)?;
    }
    let states = matrix(py, simulation.states, simulation.names.len())?;
    Ok((
        simulation.times.into_pyarray(py),
        states,
        simulation.node_variables,
        simulation.labels,
        warnings,
    ))
}

#[pymodule]
fn _netobs(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", netobs::VERSION)?;
    m.add_function(wrap_pyfunction!(defaults, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(save, m)?)?;
    m.add_function(wrap_pyfunction!(rank, m)?)?;
    m.add_function(wrap_pyfunction!(merge, m)?)?;
    m.add_function(wrap_pyfunction!(greedy, m)?)?;
    m.add_function(wrap_pyfunction!(deltao, m)?)?;
    m.add_function(wrap_pyfunction!(structure, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(benchmarks, m)?)?;
    m.add_function(wrap_pyfunction!(tune, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(intervention, m)?)?;
    Ok(())
}
