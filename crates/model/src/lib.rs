//! # gearvib-model
//!
//! The first stage of the gearvib pipeline (model file → subsystems → modal reduction → ...):
//! the TOML model schema, parsing with source spans, and validation into a resolved, plain-data
//! [`Model`]. The reference of every key is `docs/model-reference.md`; the physics behind the
//! keys is `SPEC.md`.
//!
//! ```
//! use gearvib_model::Model;
//!
//! let src = r#"
//! name = "rotor"
//! [[material]]
//! name = "steel"
//! density = 7850
//! youngs_modulus = 2.1e11
//! [[shaft]]
//! name = "input"
//! nodes = [0.0, 0.1, 0.2]
//! material = "steel"
//! [[shaft.section]]
//! from = 0
//! to = 2
//! outer_diameter = 0.04
//! "#;
//! let model = Model::from_toml_str(src, "rotor.toml").unwrap();
//! assert_eq!(model.shafts[0].elements.len(), 2);
//!
//! let err = Model::from_toml_str(&src.replace("0.04", "-0.04"), "rotor.toml").unwrap_err();
//! assert!(err.to_string().contains("outer_diameter must be positive"));
//! ```
//!
//! Architecture invariant: nothing downstream of this crate reads TOML or sees a span; the
//! [`Model`] holds SI values, resolved indices and applied defaults only, and it is returned only
//! when the file had no error at all.

#![warn(missing_docs)]

pub mod error;
pub mod file;
pub mod keypath;
pub mod model;
mod parse;
pub mod plausibility;
mod speeds;
mod validate;

pub use error::{exact, short, ModelError, ModelErrors, ModelWarning};

/// The most nodes a shaft may have (1000 beam elements, 6006 DOF): its subsystem matrices are
/// dense, four n×n matrices of 1.15 GB together at this size; shaft models of 10–200 elements
/// resolve every mode of interest. More is refused at validation (key and line).
pub const MAX_SHAFT_NODES: usize = 1001;

/// The most rolling elements a bearing may have. Real bearings have 6–60; every element is a
/// switching function of the integration, so more only costs time.
pub const MAX_ROLLING_ELEMENTS: usize = 10_000;
pub use file::ModelFile;
pub use keypath::{get_number, model_hash, numeric_keys, parse_assignment, set_number, KeyPathError};
pub use model::*;
