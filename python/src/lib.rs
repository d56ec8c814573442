//! `gearvib._gearvib`: the native part of the Python package.
//!
//! It only forwards to the library: [`run`] runs a `gearvib` command in-process through
//! [`gearvib::cli::run_from`] (the very code of the binary, so every file it writes and every
//! number in them equal the CLI's), [`validate`] and [`set_number`] are the model file's
//! validation and key-path edit of `--set`. Reading the written files into NumPy arrays is the
//! Python side's (python/gearvib/_results.py).

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use std::path::Path;
use std::time::Duration;

create_exception!(
    _gearvib,
    GearvibError,
    PyException,
    "An error of gearvib: an invalid model (with its file, line, column and key), a refused option or a failed run; the message is the one the command line prints."
);

/// The message of a command-line error without the `error: ` the binary prints before it.
fn message(e: &gearvib::cli::CliError) -> String {
    let text = e.to_string();
    text.strip_prefix("error: ").map(str::to_string).unwrap_or(text)
}

/// How often a waiting call looks for Ctrl-C.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Runs the gearvib command `args` (without the program name, e.g. `["simulate", "m.toml",
/// "--out", "dir"]`) in-process, with the GIL released.
///
/// The command runs on a thread of its own while this one looks for signals every 50 ms: on
/// Ctrl-C it asks the run to stop ([`gearvib::interrupt`]: a simulation after its step in
/// progress, a sweep dropping its points in progress), waits for it and raises
/// `KeyboardInterrupt`.
///
/// With `progress`, a callable, it is called as `progress(stage, fraction, detail)` at each
/// poll where the run's progress changed ([`gearvib::cli::latest_progress`]: the stage's name,
/// its share done from 0 to 1 or `None` where the stage does not know, and what the share is
/// made of), with the GIL held, and once more when the run ends. An exception it raises stops
/// the run as Ctrl-C does and is raised in its place.
#[pyfunction]
#[pyo3(signature = (args, progress = None))]
fn run(py: Python<'_>, args: Vec<String>, progress: Option<Py<PyAny>>) -> PyResult<()> {
    gearvib::interrupt::clear();
    let argv: Vec<String> = std::iter::once("gearvib".to_string()).chain(args).collect();
    let worker = std::thread::Builder::new()
        .name("gearvib".into())
        .spawn(move || gearvib::cli::run_from(argv))
        .map_err(|e| GearvibError::new_err(format!("cannot start the run's thread: {e}")))?;
    let mut seen = 0;
    // The progress of the run, if it changed since the last call.
    let mut report = |py: Python<'_>| -> PyResult<()> {
        let Some(callback) = &progress else { return Ok(()) };
        let (serial, snapshot) = gearvib::cli::latest_progress();
        match snapshot {
            Some(s) if serial != seen => {
                seen = serial;
                callback.call1(py, (s.stage, s.fraction, s.detail)).map(drop)
            }
            _ => Ok(()),
        }
    };
    while !worker.is_finished() {
        py.detach(|| std::thread::park_timeout(SIGNAL_POLL));
        if let Err(interrupt) = py.check_signals().and_then(|()| report(py)) {
            gearvib::interrupt::request();
            let _ = py.detach(|| worker.join());
            gearvib::interrupt::clear();
            return Err(interrupt);
        }
    }
    report(py)?;
    match py.detach(|| worker.join()) {
        Ok(Ok(())) => Ok(()),
        Ok(Err(e)) => Err(GearvibError::new_err(message(&e))),
        Err(_) => Err(GearvibError::new_err("internal error: the run panicked (its message is on stderr)")),
    }
}

/// Validates model text as the file `path` (named in every error, the base of its relative
/// paths) and returns `(canonical TOML, warnings)`: the model as validated, every default
/// explicit, and the plausibility warnings (each a located report).
#[pyfunction]
#[pyo3(signature = (text, path, plausibility = true))]
fn validate(py: Python<'_>, text: String, path: String, plausibility: bool) -> PyResult<(String, Vec<String>)> {
    let options = gearvib::model::ValidateOptions { plausibility };
    let model = py
        .detach(|| gearvib::model::Model::from_toml_str_at_with(&text, Path::new(&path), options))
        .map_err(|e| GearvibError::new_err(e.to_string()))?;
    Ok((model.to_toml_string(), model.warnings.iter().map(|w| w.to_string()).collect()))
}

/// Sets the numeric key `key` (a path as in `--set`, e.g. `mesh.G1.backlash`) of model text to
/// `value` and returns the edited text (comments and layout kept); not validated.
#[pyfunction]
fn set_number(text: &str, key: &str, value: f64) -> PyResult<String> {
    gearvib::model::keypath::set_number(text, key, value).map_err(|e| GearvibError::new_err(e.to_string()))
}

/// The numeric key paths of model text (what `set` accepts).
#[pyfunction]
fn numeric_keys(text: &str) -> PyResult<Vec<String>> {
    gearvib::model::keypath::numeric_keys(text).map_err(|e| GearvibError::new_err(e.to_string()))
}

#[pymodule]
fn _gearvib(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("GearvibError", m.py().get_type::<GearvibError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(set_number, m)?)?;
    m.add_function(wrap_pyfunction!(numeric_keys, m)?)?;
    Ok(())
}
