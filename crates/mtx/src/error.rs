//! The single error type of this crate.
//!
//! FE matrices are exported by tools the user does not control (ANSYS, Abaqus,
//! Nastran, scripts) and are far too large to inspect by eye, so an error is only
//! useful when it says *where* the problem is and *what* was expected there. Every
//! error therefore carries a [`Location`] (file, and where it applies line and
//! column, all 1-based as an editor shows them) and a typed [`ErrorKind`] whose
//! fields a program can inspect and whose message a person can act on.

use std::fmt;

/// Where an error was found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The file (as the caller named it; `<stream>` names for in-memory input).
    pub file: String,
    /// The 1-based line, where the error belongs to one line.
    pub line: Option<u64>,
    /// The 1-based byte column of the offending field, where one field is at fault.
    pub column: Option<usize>,
}

impl Location {
    pub(crate) fn file(file: &str) -> Self {
        Location { file: file.to_owned(), line: None, column: None }
    }

    pub(crate) fn line(file: &str, line: u64) -> Self {
        Location { file: file.to_owned(), line: Some(line), column: None }
    }

    pub(crate) fn at(file: &str, line: u64, column: usize) -> Self {
        Location { file: file.to_owned(), line: Some(line), column: Some(column) }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(column) = self.column {
                write!(f, ":{column}")?;
            }
        }
        Ok(())
    }
}

/// Error of every reader, writer and check in this crate: a location and what is wrong.
///
/// It displays as `file:line:column: message`, the form editors and terminals
/// turn into a jump target. Boxed, so that `Result<_, MtxError>` stays one
/// pointer wide on the hot paths.
#[derive(Debug)]
pub struct MtxError {
    inner: Box<(Location, ErrorKind)>,
}

impl MtxError {
    pub(crate) fn new(location: Location, kind: ErrorKind) -> Self {
        MtxError { inner: Box::new((location, kind)) }
    }

    /// Where the problem is.
    pub fn location(&self) -> &Location {
        &self.inner.0
    }

    /// What the problem is.
    pub fn kind(&self) -> &ErrorKind {
        &self.inner.1
    }

    /// The file the error is about.
    pub fn file(&self) -> &str {
        &self.inner.0.file
    }

    /// The 1-based line, where the error belongs to one line.
    pub fn line(&self) -> Option<u64> {
        self.inner.0.line
    }

    /// The 1-based byte column, where the error belongs to one field.
    pub fn column(&self) -> Option<usize> {
        self.inner.0.column
    }
}

impl fmt::Display for MtxError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.inner.0, self.inner.1)
    }
}

impl std::error::Error for MtxError {
    // The kind's message is already part of our Display; chain printers only need
    // the cause below it (an I/O error).
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        std::error::Error::source(&self.inner.1)
    }
}

/// Which matrix of an FE pair an error is about (for [`crate::validate_pair`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The mass matrix M.
    Mass,
    /// The stiffness matrix K.
    Stiffness,
    /// The damping matrix B.
    Damping,
}

impl fmt::Display for Role {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Role::Mass => "mass",
            Role::Stiffness => "stiffness",
            Role::Damping => "damping",
        })
    }
}

/// What went wrong. Indices in messages and fields are 1-based, as in the files.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ErrorKind {
    /// Reading or writing failed at the operating-system level.
    #[error("{action} failed: {source}")]
    Io {
        /// `read`, `write`, `create`, `rename`, ...
        action: &'static str,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file is empty.
    #[error("the file is empty; expected the {what} `{expected}`")]
    Empty {
        /// `banner` or `header`.
        what: &'static str,
        /// The banner or header that should come first.
        expected: &'static str,
    },
    /// The first line is not a Matrix Market banner.
    #[error("expected the banner `%%MatrixMarket matrix coordinate real general` (or `symmetric`, or `array`) on the first line, found `{found}`")]
    MissingBanner {
        /// The first line, shortened.
        found: String,
    },
    /// One of the banner's words is not a valid Matrix Market word.
    #[error("the banner's {word} word is `{found}`; expected {expected}")]
    BannerWord {
        /// `object`, `format`, `field` or `symmetry`.
        word: &'static str,
        /// What the file says.
        found: String,
        /// The accepted words.
        expected: &'static str,
    },
    /// A valid Matrix Market variant that FE matrices never use and this crate refuses.
    #[error("`{found}` matrices are not supported: {reason}")]
    Unsupported {
        /// The banner word (`complex`, `pattern`, `hermitian`, `skew-symmetric`).
        found: String,
        /// Why it is refused, and what to export instead.
        reason: &'static str,
    },
    /// The file ends before the size line.
    #[error("the file ends before the size line `{expected}`")]
    MissingSizeLine {
        /// The expected form of the size line.
        expected: &'static str,
    },
    /// The size line has the wrong number of fields.
    #[error("expected the size line `{expected}` ({count} integers), found {found} field(s): `{text}`")]
    SizeLine {
        /// The expected form of the size line.
        expected: &'static str,
        /// How many integers it must hold.
        count: usize,
        /// How many fields it holds.
        found: usize,
        /// The line, shortened.
        text: String,
    },
    /// A field that must be a non-negative integer (index, size) is not one.
    #[error("the {field} must be a non-negative integer, found `{found}`")]
    NotAnInteger {
        /// Which field (`row index`, `number of rows`, ...).
        field: &'static str,
        /// The token, shortened.
        found: String,
    },
    /// An integer field does not fit in 64 bits.
    #[error("the {field} `{found}` is too large (more than 64 bits)")]
    IntegerOverflow {
        /// Which field.
        field: &'static str,
        /// The token, shortened.
        found: String,
    },
    /// A line is longer than any text FE format writes.
    #[error("the line is longer than {limit} bytes; this is not a text matrix file (binary or corrupt?)")]
    LineTooLong {
        /// The limit in bytes.
        limit: usize,
    },
    /// A declared dimension is zero.
    #[error("the matrix is declared {nrows} × {ncols}; a matrix needs at least one row and one column")]
    EmptyDimension {
        /// Declared rows.
        nrows: u64,
        /// Declared columns.
        ncols: u64,
    },
    /// The options handed to a reader are inconsistent.
    #[error("invalid read options: {0}")]
    InvalidOptions(String),
    /// A value field is not a number.
    #[error("the {field} must be {expected}, found `{found}`")]
    NotANumber {
        /// Which field (`value`, `x coordinate`, ...).
        field: &'static str,
        /// `a real number` or `an integer`.
        expected: &'static str,
        /// The token, shortened.
        found: String,
    },
    /// A value is NaN or infinite (or overflows a 64-bit float).
    #[error("the {field} `{found}` is not finite; FE matrices and coordinates must hold finite numbers")]
    NonFinite {
        /// Which field.
        field: &'static str,
        /// The token, shortened.
        found: String,
    },
    /// A data line has the wrong number of fields.
    #[error("expected {expected} field(s) ({layout}), found {found}")]
    FieldCount {
        /// How many fields the line must have.
        expected: usize,
        /// What they are.
        layout: &'static str,
        /// How many it has.
        found: usize,
    },
    /// A declared size is refused before anything is allocated for it.
    #[error("{what} is {declared}, {reason}")]
    TooLarge {
        /// What was declared (`the number of rows`, `the number of entries`).
        what: &'static str,
        /// The declared value.
        declared: u64,
        /// Why it cannot be right.
        reason: String,
    },
    /// The matrix is not square but must be.
    #[error("the matrix is {nrows} × {ncols}; {why}")]
    NotSquare {
        /// Declared rows.
        nrows: u64,
        /// Declared columns.
        ncols: u64,
        /// Why a square matrix is required here.
        why: &'static str,
    },
    /// An index lies outside the declared size.
    #[error("{field} {index} is out of range: the matrix has {limit} {plural}, so it must lie in 1..={limit}")]
    IndexOutOfRange {
        /// `row index` or `column index`.
        field: &'static str,
        /// The index as written (1-based).
        index: u64,
        /// The number of rows or columns.
        limit: u64,
        /// `rows` or `columns`.
        plural: &'static str,
    },
    /// An entry above the diagonal in symmetric storage.
    #[error("entry ({row}, {col}) lies above the diagonal; symmetric storage holds the lower triangle only (row >= column). A file that stores the upper triangle must be transposed (swap its row and column fields); unsymmetric data needs `general` storage")]
    AboveDiagonal {
        /// Row (1-based).
        row: u64,
        /// Column (1-based).
        col: u64,
    },
    /// Two entries for the same position.
    #[error("duplicate entry ({row}, {col}): it was already given on line {first_line}. Duplicates are refused because FE exports never repeat an entry: export the matrix again, assembled (one entry per position)")]
    Duplicate {
        /// Row (1-based).
        row: u64,
        /// Column (1-based).
        col: u64,
        /// The line of the first occurrence.
        first_line: u64,
    },
    /// The file has fewer entries than its size line declares.
    #[error("the file ends after {found} of the {declared} entries declared on line {size_line}")]
    Truncated {
        /// Declared entries.
        declared: u64,
        /// Entries found.
        found: u64,
        /// The size line.
        size_line: u64,
    },
    /// The file has more entries than its size line declares.
    #[error("more entries than the {declared} declared on line {size_line}")]
    ExtraEntry {
        /// Declared entries.
        declared: u64,
        /// The size line.
        size_line: u64,
    },
    /// General storage of a matrix that should be symmetric but is not.
    #[error("the matrix is not symmetric: a({row}, {col}) = {a_ij:e} ({line_ij}) but a({col}, {row}) = {a_ji:e} ({line_ji}); |difference| = {diff:e} exceeds the tolerance {tolerance:e} × max|a| = {limit:e}. This is the worst pair: FE mass, stiffness and damping matrices are symmetric, so check the export (a wrong matrix, or rows and columns swapped in one block)")]
    Asymmetric {
        /// Row of the first entry (1-based).
        row: u64,
        /// Column of the first entry (1-based).
        col: u64,
        /// a(row, col).
        a_ij: f64,
        /// a(col, row).
        a_ji: f64,
        /// `line N` or `not stored, i.e. 0`.
        line_ij: String,
        /// `line N` or `not stored, i.e. 0`.
        line_ji: String,
        /// |a_ij - a_ji|.
        diff: f64,
        /// The relative tolerance.
        tolerance: f64,
        /// tolerance · max|a|.
        limit: f64,
    },
    /// A matrix handed to a writer or check is inconsistent.
    #[error("invalid matrix: {0}")]
    InvalidMatrix(String),
    /// A matrix of an FE set is not square.
    #[error("the {role} matrix is {nrows} × {ncols}; FE mass, stiffness and damping matrices must be square")]
    PairNotSquare {
        /// Which matrix.
        role: Role,
        /// Rows.
        nrows: usize,
        /// Columns.
        ncols: usize,
    },
    /// Matrices of one FE set differ in size.
    #[error("the {role} matrix is {n} × {n} but the {other_role} matrix `{other_file}` is {other_n} × {other_n}; the matrices of one FE model must have equal sizes (exported from the same model with the same DOF numbering)")]
    PairSizeMismatch {
        /// Which matrix the location is about.
        role: Role,
        /// Its size.
        n: usize,
        /// The matrix it is compared with.
        other_role: Role,
        /// That matrix's file.
        other_file: String,
        /// That matrix's size.
        other_n: usize,
    },
    /// The header of a node table is wrong.
    #[error("expected the header `node,x,y,z,ux,uy,uz,rx,ry,rz` (the rotation columns rx,ry,rz are optional), found `{found}`{detail}")]
    NodeHeader {
        /// The header line, shortened.
        found: String,
        /// Which column differs, if one does.
        detail: String,
    },
    /// A node id appears twice in a node table.
    #[error("node {id} is defined twice: first on {first}")]
    DuplicateNode {
        /// The node id.
        id: u64,
        /// Where it was defined first (`line 4`, or `entry 3` for tables built in code).
        first: String,
    },
    /// A matrix row is claimed by two DOFs of a node table.
    #[error("matrix row {row} is assigned to node {id} {dof}, but already to node {first_id} {first_dof} on {first}; each matrix row belongs to one DOF")]
    DuplicateDof {
        /// The matrix row (1-based).
        row: u64,
        /// The node of this line.
        id: u64,
        /// The DOF name of this line.
        dof: &'static str,
        /// The node that claimed it first.
        first_id: u64,
        /// Its DOF name.
        first_dof: &'static str,
        /// Where (`line 4`, or `entry 3`).
        first: String,
    },
    /// A node table's DOF index is 0.
    #[error("the {dof} index of node {id} is 0; matrix rows are numbered from 1 (like the Matrix Market rows); leave the field empty or write `-` for a missing DOF")]
    ZeroDof {
        /// The node.
        id: u64,
        /// The DOF name.
        dof: &'static str,
    },
    /// A node coordinate is NaN or infinite.
    #[error("node {id} has the non-finite {axis} coordinate {value}")]
    NonFiniteCoordinate {
        /// The node.
        id: u64,
        /// `x`, `y` or `z`.
        axis: &'static str,
        /// The value.
        value: f64,
    },
    /// A node table's DOF index is 0 or beyond the matrix size.
    #[error("the {dof} index of node {id} is {index}, out of range: the matrices have {n_dof} rows, so it must lie in 1..={n_dof} (1-based like the Matrix Market rows), or be empty or `-` for a missing DOF")]
    DofOutOfRange {
        /// The node.
        id: u64,
        /// The DOF name.
        dof: &'static str,
        /// The index as written (1-based).
        index: u64,
        /// The matrix size.
        n_dof: usize,
    },
    /// Matrix rows that no node of the table claims.
    #[error("the node table does not match the matrices: {count} of the {n_dof} matrix rows belong to no node ({rows}); every DOF of the FE model must appear in the node table")]
    UncoveredRows {
        /// How many rows are uncovered.
        count: usize,
        /// The matrix size.
        n_dof: usize,
        /// The first uncovered rows as 1-based ranges, e.g. `rows 7..=9, 12`.
        rows: String,
    },
    /// A Harwell–Boeing file is malformed.
    #[error("{0}")]
    HarwellBoeing(String),
}

/// Shortens a token or line for a message: files can hold megabyte lines of
/// garbage, and the message must stay readable.
pub(crate) fn shorten(bytes: &[u8]) -> String {
    const MAX: usize = 60;
    let s = String::from_utf8_lossy(bytes);
    let s = s.trim();
    if s.chars().count() <= MAX {
        s.to_owned()
    } else {
        let mut t: String = s.chars().take(MAX).collect();
        t.push('…');
        t
    }
}
