//! The single error type of this crate.
//!
//! Every variant carries the path of the file (or directory) that was being
//! written, because the caller usually writes dozens of artefacts per run and an
//! error without the path is useless for finding out what went wrong.

use std::path::{Path, PathBuf};

/// Error returned by every writer in `gearvib-output`.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A file-system operation (create directory, write, sync, rename) failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file or directory involved.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The plotting backend failed while rendering a figure.
    #[error("cannot render plot {}: {message}", path.display())]
    Plot {
        /// The image file that was being produced.
        path: PathBuf,
        /// What the backend reported.
        message: String,
    },
    /// The data handed to a writer is inconsistent (e.g. columns of unequal
    /// length, or `rows * cols != data.len()`).
    #[error("invalid data for {}: {message}", path.display())]
    Data {
        /// The file that was to be written.
        path: PathBuf,
        /// What is wrong with the data.
        message: String,
    },
    /// An output path that exists and is not a folder (a file, `/dev/null`), or a parent that
    /// is not one.
    #[error("{}: not a directory", path.display())]
    NotADirectory {
        /// The path that should be a folder.
        path: PathBuf,
    },
    /// A folder the run cannot write into (permissions, a read-only file system).
    #[error("{}: not writable ({source})", path.display())]
    NotWritable {
        /// The folder.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// Another process holds the lock of the output folder.
    #[error(
        "{} is being written by another gearvib run ({}lock {}); wait for it to finish or choose another output folder",
        path.display(),
        pid.map_or(String::new(), |p| format!("pid {p}, ")),
        lock.display()
    )]
    Locked {
        /// The output folder.
        path: PathBuf,
        /// The pid written into the lock file, when it could be read.
        pid: Option<u32>,
        /// The lock file.
        lock: PathBuf,
    },
    /// A non-empty folder that gearvib did not write: a run replaces its output folder as a
    /// whole, so it is not used.
    #[error(
        "{} is not empty and holds no gearvib results (a run replaces its output folder as a whole); \
         choose another output folder or empty this one",
        path.display()
    )]
    NotOutputFolder {
        /// The folder.
        path: PathBuf,
    },
    /// A folder another command writes in place (a sweep, resumable): a run that replaces its
    /// folder as a whole does not replace it.
    #[error(
        "{} holds results written in place (a sweep, which --resume continues); choose another output folder",
        path.display()
    )]
    InPlaceFolder {
        /// The folder.
        path: PathBuf,
    },
    /// Serialising a value to JSON failed (e.g. a map with non-string keys).
    #[error("cannot serialise JSON for {}: {source}", path.display())]
    Json {
        /// The file that was to be written.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: serde_json::Error,
    },
}

impl OutputError {
    /// The path the failed operation was about.
    pub fn path(&self) -> &Path {
        match self {
            OutputError::Io { path, .. }
            | OutputError::Plot { path, .. }
            | OutputError::Data { path, .. }
            | OutputError::Json { path, .. }
            | OutputError::NotADirectory { path }
            | OutputError::NotWritable { path, .. }
            | OutputError::Locked { path, .. }
            | OutputError::NotOutputFolder { path }
            | OutputError::InPlaceFolder { path } => path,
        }
    }

    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        OutputError::Io { path: path.to_path_buf(), source }
    }

    pub(crate) fn data(path: &Path, message: impl Into<String>) -> Self {
        OutputError::Data { path: path.to_path_buf(), message: message.into() }
    }
}
