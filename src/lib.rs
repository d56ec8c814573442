//! gearvib: nonlinear vibration analysis of gear drives.
//!
//! The pipeline (see ARCHITECTURE.md): model description ([`model`], the `gearvib-model`
//! crate) → subsystems ([`subsystem`]) → modal analysis ([`modal`]) → couplings → condensed
//! system → integrator → analysis → output (the `gearvib-output` crate).

pub use gearvib_model as model;

pub mod analysis;
pub mod condensed;
pub mod couplings;
pub mod housing;
pub mod linear;
pub mod modal;
pub mod resources;
pub mod simulate;
pub mod subsystem;
pub mod sweep;
