//! Errors of the command line, rendered as plain sentences (no backtrace).

use gearvib::modal::EigenError;
use gearvib::model::ModelErrors;
use gearvib_output::OutputError;

#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The model file is invalid; the errors render themselves with file, line and key.
    #[error("{0}")]
    Model(ModelErrors),
    #[error("error: {0}")]
    Eigen(#[from] EigenError),
    #[error("error: {0}")]
    Output(#[from] OutputError),
    #[error("error: {0}")]
    Usage(String),
    /// The run was stopped by Ctrl-C ([`gearvib::interrupt`]) after writing what it had; the
    /// binary exits with 130 (128 + SIGINT), as a shell does for a command ended by Ctrl-C.
    #[error("interrupted: {0}")]
    Interrupted(String),
    #[error("error: {0}")]
    Mtx(gearvib_mtx::MtxError),
    #[error("error: {0}")]
    Housing(#[from] gearvib::housing::HousingError),
    #[error("error: {0}")]
    Resources(#[from] gearvib::resources::ResourceError),
    #[error("error: {0}")]
    SparseEigen(#[from] gearvib::modal::sparse::SparseEigenError),
    #[error("error: {0}")]
    Linear(#[from] gearvib::linear::LinearError),
    #[error("error: {0}")]
    Gearbox(#[from] gearvib::condensed::gearbox::GearboxError),
}
