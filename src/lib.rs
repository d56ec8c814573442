//! gearvib: nonlinear vibration analysis of gear drives.
//!
//! The pipeline (see ARCHITECTURE.md): model description ([`model`], the `gearvib-model`
//! crate) → subsystems ([`subsystem`]) → modal analysis ([`modal`]) → couplings → condensed
//! system → integrator → analysis → output (the `gearvib-output` crate).

// The command layer (`cli`) names the library `gearvib::…`, as the binary it was written for
// did; this alias keeps those paths valid inside the library.
extern crate self as gearvib;

pub use gearvib_model as model;

pub mod analysis;
/// The `gearvib` command line (argument parsing, progress, file output), here rather than in
/// the binary so that the Python package (python/) runs the very same commands in-process:
/// results, files and `summary.json` equal the CLI's by construction. Not a stable API.
#[doc(hidden)]
pub mod cli;

pub mod condensed;
pub mod couplings;
pub mod housing;
pub mod interrupt;
pub mod linear;
pub mod modal;
pub mod resources;
pub mod simulate;
pub mod spectrum;
pub mod subsystem;
pub mod sweep;
