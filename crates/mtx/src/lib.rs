//! Import and export of the FE matrices of a flexible gearbox housing.
//!
//! A housing enters gearvib as matrices exported from an FE program (ANSYS
//! `*EXPORT,...,MMF`, Abaqus, Nastran): mass and stiffness, optionally
//! damping, plus a node table that maps node ids to coordinates and matrix rows
//! (SPEC §2). This crate reads and writes those files and nothing more: it knows
//! no mechanics beyond "a square FE matrix" and no linear-algebra library, so
//! the solver side can change without touching file handling.
//!
//! * [`read_matrix_market_file`] / [`read_matrix_market`]: Matrix Market
//!   coordinate and array, real or integer, general or symmetric; streaming, with
//!   size guards before allocation and errors that name file, line and column.
//! * [`write_matrix_market_file`]: coordinate real, shortest round-trip values,
//!   atomic.
//! * [`validate_pair`]: the matrices of one model have one size.
//! * [`NodeTable`]: the CSV node table (`node,x,y,z,ux,uy,uz[,rx,ry,rz]`).
//! * [`read_harwell_boeing_file`]: assembled real Harwell–Boeing (RSA/RUA/RRA).
//!
//! ```
//! use gearvib_mtx::{read_matrix_market_bytes, ReadOptions, Symmetry};
//!
//! let text = b"%%MatrixMarket matrix coordinate real symmetric\n\
//!              2 2 3\n1 1 4.0\n2 1 -1.0\n2 2 4.0\n";
//! let k = read_matrix_market_bytes(text, "k.mtx", &ReadOptions::default())?;
//! assert_eq!((k.nrows, k.symmetry, k.nnz()), (2, Symmetry::Symmetric, 3));
//! assert_eq!(k.to_dense(), vec![4.0, -1.0, -1.0, 4.0]);
//! # Ok::<(), gearvib_mtx::MtxError>(())
//! ```

mod error;
mod hb;
mod lines;
mod matrix;
mod nodes;
mod number;
mod pair;
mod read;
mod write;

pub use error::{ErrorKind, Location, MtxError, Role};
pub use hb::{read_harwell_boeing, read_harwell_boeing_file};
pub use matrix::{Entry, SparseMatrix, Symmetry};
pub use nodes::{Node, NodeTable, DOF_NAMES};
pub use number::{format_number, push_number};
pub use pair::validate_pair;
pub use read::{
    read_matrix_market, read_matrix_market_bytes, read_matrix_market_file, Duplicates, ReadOptions,
    DEFAULT_MAX_DIMENSION,
};
pub use write::{write_matrix_market, write_matrix_market_file};
