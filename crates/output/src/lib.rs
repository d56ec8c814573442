//! Output adapters of gearvib: figures (PNG and SVG), tables (CSV and NPY) and
//! JSON summaries. There is no physics here; analysis code hands over plain
//! numbers and gets consistent, robust files back.
//!
//! Design rules shared by all writers:
//! * every file is written atomically (temporary sibling, then rename), so an
//!   interrupted run never leaves a truncated file under its final name;
//! * a run's folder is written as a whole ([`OutputDir`]: locked, staged beside the target and
//!   moved into place at the end), so a failed or killed rerun leaves the previous result;
//! * missing output directories are created;
//! * every error names the path it is about ([`OutputError`]);
//! * bad numbers (NaN, infinities) never cause a panic: plots skip them, CSV
//!   writes `NaN`/`Inf`/`-Inf`, NPY stores them bit-exactly.
//!
//! ```no_run
//! use gearvib_output::plot::{Color, Figure, Series};
//! use gearvib_output::{write_summary, Table};
//!
//! let t: Vec<f64> = (0..1000).map(|i| i as f64 * 1e-4).collect();
//! let f: Vec<f64> = t.iter().map(|t| 1e3 + 50.0 * (2.0 * 3.1416 * 400.0 * t).sin()).collect();
//!
//! Figure::new("Mesh force", "Time (s)", "Force (N)")
//!     .with_series(Series::line("mesh 1", t.clone(), f.clone(), Color::Blue))
//!     .write_all("out", "mesh_force")?;
//! Table::new()
//!     .with_column("time_s", t)
//!     .with_column("force_n", f)
//!     .write_csv("out/mesh_force.csv")?;
//! write_summary("out", &serde_json::json!({ "max_force_n": 1050.0 }))?;
//! # Ok::<(), gearvib_output::OutputError>(())
//! ```

mod atomic;
mod error;
mod folder;
mod font;
pub mod plot;
pub mod summary;
pub mod table;

pub use atomic::{ensure_dir, write_atomic, write_atomic_with};
pub use error::OutputError;
pub use folder::{process_alive, remove_stale_temporaries, DirLock, InPlaceDir, OutputDir, MANIFEST};
pub use plot::{
    BandCategory, BandStrip, Cell, Color, Figure, FigureLayout, Legend, LineKind, Marker, MarkerShape, Panel,
    PixelRect, RefLine, Series, Style, VLine,
};
pub use summary::{write_json, write_summary};
pub use table::{
    read_npy_vector, read_npy_vector_bytes, write_npy_matrix, write_npy_vector, Column, ColumnData, Table,
    MAX_NPY_HEADER,
};
