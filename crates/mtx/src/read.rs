//! Matrix Market reader.
//!
//! Supported: `%%MatrixMarket matrix coordinate|array real|integer|double
//! general|symmetric`, which covers what ANSYS (`*EXPORT,...,MMF`), Abaqus
//! (via conversion scripts) and Nastran tool chains write for real FE matrices.
//! `complex`, `pattern`, `hermitian` and `skew-symmetric` are refused with a
//! reason: none of them is a mass, stiffness or damping matrix.
//!
//! The reader streams the file through one reused line buffer and checks
//! everything a corrupt or mismatched export can get wrong, reporting the file,
//! line and column. Declared sizes are checked against the file length (and
//! against each other) *before* anything is allocated for them, so a corrupt
//! header cannot make the reader allocate terabytes.
//!
//! Leniency, where real files need it: banner words are case-insensitive (as the
//! format says), `%` comment lines and blank lines are accepted anywhere after
//! the banner, a UTF-8 byte-order mark is skipped, CRLF line ends are accepted,
//! and values may use a Fortran `D` exponent.

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use crate::error::{shorten, ErrorKind, Location, MtxError};
use crate::lines::{int_error, is_blank_or_comment, parse_f64, parse_i64, parse_u64, split_fields, Field, LineReader};
use crate::matrix::{SparseMatrix, Symmetry};

/// The default [`ReadOptions::max_dimension`]: the largest 32-bit signed
/// integer, the index limit of the Fortran/C tools that write these files.
pub const DEFAULT_MAX_DIMENSION: usize = i32::MAX as usize;

/// What to do with two entries at the same position.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Duplicates {
    /// Refuse the file, naming both lines. FE exporters never repeat an entry, so
    /// a repetition means a corrupt or concatenated file.
    Refuse,
    /// Add them up (in file order), as an assembler would; the entry stays where
    /// it first occurred. For element-by-element dumps.
    Sum,
}

/// Options of the Matrix Market reader. The [`Default`] is meant for FE mass,
/// stiffness and damping matrices.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadOptions {
    /// Refuse non-square matrices (default `true`). With it, a declared row count
    /// larger than the declared entry count is refused too, because a square FE
    /// matrix has an entry on every diagonal position.
    pub require_square: bool,
    /// Duplicate entries (default [`Duplicates::Refuse`]).
    pub duplicates: Duplicates,
    /// For *general* storage: check that the matrix is symmetric,
    /// `|a_ij − a_ji| <= tol · max|a|` for every pair, and report the worst pair
    /// with both line numbers. Default `Some(1e-8)`: exporters write 15–17
    /// significant digits, so a symmetric matrix is symmetric to ~1e-15 relative,
    /// while a genuinely unsymmetric one (wrong file, gyroscopic or follower
    /// terms) is off by far more. `None` reads unsymmetric matrices.
    pub symmetry_tolerance: Option<f64>,
    /// Refuse a declared row or column count above this (default
    /// [`DEFAULT_MAX_DIMENSION`]); indices are stored as `u32`, so values above
    /// `u32::MAX` act as `u32::MAX`.
    pub max_dimension: usize,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            require_square: true,
            duplicates: Duplicates::Refuse,
            symmetry_tolerance: Some(1e-8),
            max_dimension: DEFAULT_MAX_DIMENSION,
        }
    }
}

impl ReadOptions {
    /// Options for arbitrary real matrices: rectangular and unsymmetric allowed,
    /// duplicates summed.
    pub fn permissive() -> Self {
        ReadOptions {
            require_square: false,
            duplicates: Duplicates::Sum,
            symmetry_tolerance: None,
            max_dimension: DEFAULT_MAX_DIMENSION,
        }
    }
}

/// Reads a Matrix Market file. Where the file length can hold the declared
/// entry count (each entry line needs at least 6 bytes), storage is reserved
/// once; otherwise it grows with the entries present.
pub fn read_matrix_market_file(path: impl AsRef<Path>, options: &ReadOptions) -> Result<SparseMatrix, MtxError> {
    let (reader, name, len) = open_buffered(path.as_ref())?;
    read_impl(reader, &name, options, Some(len))
}

/// Opens a file for the streaming readers: a large buffer, its display name for error
/// messages, and its length (which bounds what a declared entry count may reserve).
pub(crate) fn open_buffered(path: &Path) -> Result<(BufReader<File>, String, u64), MtxError> {
    let name = path.display().to_string();
    let io_err = |action, e| MtxError::new(Location::file(&name), ErrorKind::Io { action, source: e });
    let file = File::open(path).map_err(|e| io_err("open", e))?;
    let len = file.metadata().map_err(|e| io_err("stat", e))?.len();
    Ok((BufReader::with_capacity(1 << 20, file), name, len))
}

/// Reads Matrix Market data from a stream; `name` is used in error messages.
/// Without a known length the reader cannot bound the declared entry count by
/// the data size, so it grows its storage as entries arrive instead of reserving
/// the declared count.
pub fn read_matrix_market<R: Read>(reader: R, name: &str, options: &ReadOptions) -> Result<SparseMatrix, MtxError> {
    read_impl(BufReader::with_capacity(1 << 20, reader), name, options, None)
}

/// Reads Matrix Market data held in memory; `name` is used in error messages.
pub fn read_matrix_market_bytes(bytes: &[u8], name: &str, options: &ReadOptions) -> Result<SparseMatrix, MtxError> {
    read_impl(bytes, name, options, Some(bytes.len() as u64))
}

/// The storage format of the banner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Coordinate,
    Array,
}

/// The field (value type) of the banner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ValueField {
    Real,
    Integer,
}

const SIZE_COORD: &str = "rows columns entries";
const SIZE_ARRAY: &str = "rows columns";

/// Line numbers of entries without storing one per entry: entries are almost
/// always on consecutive lines, so a new segment starts only where comment or
/// blank lines interrupt them.
#[derive(Debug, Default)]
pub(crate) struct LineMap {
    /// (first entry index, its line) of each run of consecutive entry lines.
    segments: Vec<(usize, u64)>,
}

impl LineMap {
    #[inline]
    pub(crate) fn note(&mut self, entry: usize, line: u64) {
        if let Some(&(e0, l0)) = self.segments.last() {
            if l0 + (entry - e0) as u64 == line {
                return;
            }
        }
        self.segments.push((entry, line));
    }

    pub(crate) fn line_of(&self, entry: usize) -> u64 {
        let i = self.segments.partition_point(|&(e, _)| e <= entry);
        match i.checked_sub(1).map(|i| self.segments[i]) {
            Some((e0, l0)) => l0 + (entry - e0) as u64,
            None => 0,
        }
    }
}

fn err(name: &str, line: u64, kind: ErrorKind) -> MtxError {
    MtxError::new(Location::line(name, line), kind)
}

fn err_at(name: &str, line: u64, column: usize, kind: ErrorKind) -> MtxError {
    MtxError::new(Location::at(name, line, column), kind)
}

/// Refuses options that make no sense (a negative or NaN tolerance would
/// silently accept or refuse everything).
pub(crate) fn validate_options(name: &str, options: &ReadOptions) -> Result<(), MtxError> {
    match options.symmetry_tolerance {
        Some(tol) if !(tol.is_finite() && tol >= 0.0) => Err(MtxError::new(
            Location::file(name),
            ErrorKind::InvalidOptions(format!("symmetry_tolerance must be finite and >= 0, is {tol}")),
        )),
        _ => Ok(()),
    }
}

fn read_impl<R: BufRead>(
    reader: R,
    name: &str,
    options: &ReadOptions,
    len: Option<u64>,
) -> Result<SparseMatrix, MtxError> {
    validate_options(name, options)?;
    let mut lr = LineReader::new(reader, name);
    let (format, field, symmetry) = read_banner(&mut lr)?;
    let size = read_size_line(&mut lr, format)?;
    let header = check_size(&lr, symmetry, options, size, len)?;

    let mut t = Triplets::with_capacity(header.reserve);
    let mut lines = LineMap::default();
    match format {
        Format::Coordinate => read_coordinate(&mut lr, &header, field, symmetry, &mut t, &mut lines)?,
        Format::Array => read_array(&mut lr, &header, field, symmetry, &mut t, &mut lines)?,
    }
    check_entries(name, &header, symmetry, options, &mut t, &|k| lines.line_of(k))?;
    if format == Format::Array {
        // The array format is dense only because it has no other way; the sparse
        // result keeps the nonzeros (after the checks, which need the positions).
        t.retain(|v| v != 0.0);
    }
    Ok(SparseMatrix {
        nrows: header.nrows as usize,
        ncols: header.ncols as usize,
        symmetry,
        rows: t.rows,
        cols: t.cols,
        values: t.values,
    })
}

/// The parsed banner: the first line, e.g. `%%MatrixMarket matrix coordinate real symmetric`.
fn read_banner<R: BufRead>(lr: &mut LineReader<'_, R>) -> Result<(Format, ValueField, Symmetry), MtxError> {
    let name = lr.name();
    let Some((line_no, line)) = lr.next_line()? else {
        return Err(err(
            name,
            1,
            ErrorKind::Empty { what: "banner", expected: "%%MatrixMarket matrix coordinate real general" },
        ));
    };
    let line = line.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(line);
    let mut f: [Field<'_>; 5] = [(0, &[]); 5];
    let n = split_fields(line, &mut f);
    let is_banner = n >= 1 && f[0].1.eq_ignore_ascii_case(b"%%MatrixMarket");
    if !is_banner || n != 5 {
        return Err(err(name, line_no, ErrorKind::MissingBanner { found: shorten(line) }));
    }
    let word = |i: usize| f[i].1.to_ascii_lowercase();
    let bad = |i: usize, word: &'static str, expected: &'static str| {
        err_at(name, line_no, f[i].0, ErrorKind::BannerWord { word, found: shorten(f[i].1), expected })
    };
    let unsupported = |i: usize, reason: &'static str| {
        err_at(name, line_no, f[i].0, ErrorKind::Unsupported { found: shorten(f[i].1), reason })
    };
    if word(1) != b"matrix" {
        return Err(bad(1, "object", "`matrix`"));
    }
    let format = match &word(2)[..] {
        b"coordinate" => Format::Coordinate,
        b"array" => Format::Array,
        _ => return Err(bad(2, "format", "`coordinate` or `array`")),
    };
    let field = match &word(3)[..] {
        b"real" | b"double" => ValueField::Real,
        b"integer" => ValueField::Integer,
        b"complex" => {
            return Err(unsupported(
                3,
                "FE mass, stiffness and damping matrices are real; export them with the `real` field",
            ))
        }
        b"pattern" => {
            return Err(unsupported(3, "a pattern file holds positions without values; export the matrix with values"))
        }
        _ => return Err(bad(3, "field", "`real` or `integer`")),
    };
    let symmetry = match &word(4)[..] {
        b"general" => Symmetry::General,
        b"symmetric" => Symmetry::Symmetric,
        b"hermitian" => return Err(unsupported(4, "hermitian storage is for complex matrices; FE matrices are real")),
        b"skew-symmetric" => return Err(unsupported(
            4,
            "FE mass, stiffness and damping matrices are symmetric or general; export `symmetric` or `general` storage",
        )),
        _ => return Err(bad(4, "symmetry", "`general` or `symmetric`")),
    };
    Ok((format, field, symmetry))
}

/// The size line as written: (rows, columns, declared entries or None for array,
/// line number).
struct SizeLine {
    nrows: u64,
    ncols: u64,
    nnz: Option<u64>,
    line: u64,
}

fn read_size_line<R: BufRead>(lr: &mut LineReader<'_, R>, format: Format) -> Result<SizeLine, MtxError> {
    let name = lr.name();
    let (expected, count) = match format {
        Format::Coordinate => (SIZE_COORD, 3),
        Format::Array => (SIZE_ARRAY, 2),
    };
    loop {
        let Some((line_no, line)) = lr.next_line()? else {
            return Err(err(name, lr.line_no + 1, ErrorKind::MissingSizeLine { expected }));
        };
        if is_blank_or_comment(line, b'%') {
            continue;
        }
        let mut f: [Field<'_>; 3] = [(0, &[]); 3];
        let n = split_fields(line, &mut f);
        if n != count {
            return Err(err(name, line_no, ErrorKind::SizeLine { expected, count, found: n, text: shorten(line) }));
        }
        const NAMES: [&str; 3] = ["number of rows", "number of columns", "number of entries"];
        let mut v = [0u64; 3];
        for i in 0..count {
            v[i] =
                parse_u64(f[i].1).map_err(|e| int_error(Location::at(name, line_no, f[i].0), NAMES[i], f[i].1, e))?;
        }
        return Ok(SizeLine { nrows: v[0], ncols: v[1], nnz: (count == 3).then_some(v[2]), line: line_no });
    }
}

/// What the entry loops need to know, after the size checks.
pub(crate) struct Header {
    pub(crate) nrows: u64,
    pub(crate) ncols: u64,
    /// Entry lines to read.
    pub(crate) entries: u64,
    /// Line of the size line.
    pub(crate) size_line: u64,
    /// Entries to reserve storage for up front.
    pub(crate) reserve: usize,
}

/// Storage grows from this many entries when the data size is unknown, so that a
/// stream with a corrupt count cannot make the reader reserve the count.
const STREAM_RESERVE: usize = 1 << 16;

/// The size guards: everything that can be refused from the header alone is
/// refused here, before storage is reserved.
fn check_size<R>(
    lr: &LineReader<'_, R>,
    symmetry: Symmetry,
    options: &ReadOptions,
    size: SizeLine,
    len: Option<u64>,
) -> Result<Header, MtxError> {
    let name = lr.name();
    let (nrows, ncols) = (size.nrows, size.ncols);
    check_declared(name, size.line, nrows, ncols, size.nnz, symmetry, options)?;
    let (entries, min_line) = match size.nnz {
        // `i j v` plus a newline.
        Some(nnz) => (nnz, 6),
        None => {
            let Ok(count) = u64::try_from(positions(nrows, ncols, symmetry)) else {
                return Err(err(
                    name,
                    size.line,
                    ErrorKind::TooLarge {
                        what: "the number of array entries",
                        declared: u64::MAX,
                        reason: format!("{nrows} × {ncols} does not fit in 64 bits"),
                    },
                ));
            };
            // `v` plus a newline.
            (count, 2)
        }
    };
    let remaining = len.map(|len| len.saturating_sub(lr.consumed));
    let reserve = reserve_for(entries, min_line, remaining);
    Ok(Header { nrows, ncols, entries, size_line: size.line, reserve })
}

/// Positions a matrix has (lower triangle for symmetric storage); u128 because
/// 2^32 × 2^32 overflows u64.
fn positions(nrows: u64, ncols: u64, symmetry: Symmetry) -> u128 {
    match symmetry {
        Symmetry::General => u128::from(nrows) * u128::from(ncols),
        Symmetry::Symmetric => u128::from(nrows) * (u128::from(nrows) + 1) / 2,
    }
}

/// The checks of a declared size that need no data: dimensions against the
/// limits, squareness, and for sparse formats (`nnz`) the entry count against
/// the positions and the rows. Shared by the Matrix Market and Harwell–Boeing
/// readers; errors point at `line`, the line that declares the size.
pub(crate) fn check_declared(
    name: &str,
    line: u64,
    nrows: u64,
    ncols: u64,
    nnz: Option<u64>,
    symmetry: Symmetry,
    options: &ReadOptions,
) -> Result<(), MtxError> {
    let at = |kind| err(name, line, kind);
    if nrows == 0 || ncols == 0 {
        return Err(at(ErrorKind::EmptyDimension { nrows, ncols }));
    }
    let max_dim = options.max_dimension.min(u32::MAX as usize) as u64;
    for (what, declared) in [("the number of rows", nrows), ("the number of columns", ncols)] {
        if declared > max_dim {
            return Err(at(ErrorKind::TooLarge {
                what,
                declared,
                reason: format!("more than the largest accepted dimension {max_dim}"),
            }));
        }
    }
    if symmetry == Symmetry::Symmetric && nrows != ncols {
        return Err(at(ErrorKind::NotSquare { nrows, ncols, why: "symmetric storage needs a square matrix" }));
    }
    if options.require_square && nrows != ncols {
        return Err(at(ErrorKind::NotSquare { nrows, ncols, why: "FE matrices must be square" }));
    }
    let Some(nnz) = nnz else { return Ok(()) };
    let positions = positions(nrows, ncols, symmetry);
    if options.duplicates == Duplicates::Refuse && u128::from(nnz) > positions {
        return Err(at(ErrorKind::TooLarge {
            what: "the number of entries",
            declared: nnz,
            reason: format!(
                "more than the {positions} positions of a {nrows} × {ncols} matrix{} can hold without duplicates",
                if symmetry == Symmetry::Symmetric { " (lower triangle)" } else { "" }
            ),
        }));
    }
    if options.require_square && nrows > nnz {
        return Err(at(ErrorKind::TooLarge {
            what: "the number of rows",
            declared: nrows,
            reason: format!(
                "but only {nnz} {} declared: a square FE matrix has an entry on every diagonal position, so it needs at least as many entries as rows",
                if nnz == 1 { "entry is" } else { "entries are" }
            ),
        }));
    }
    Ok(())
}

/// How many entries to reserve storage for. The declared count is trusted only
/// where the remaining data (`remaining` bytes, at least `min_bytes` per entry)
/// can hold it. Otherwise (a truncated file, a corrupt count, a stream of
/// unknown length) storage grows with the entries actually present, and the
/// reader reports the truncation with the number found: refusing a corrupt
/// count never costs more memory than the file's real content.
pub(crate) fn reserve_for(entries: u64, min_bytes: u64, remaining: Option<u64>) -> usize {
    match remaining {
        Some(remaining) => {
            // The last line may lack its newline.
            let max_entries = (remaining + 1) / min_bytes.max(1);
            if entries <= max_entries {
                entries as usize
            } else {
                (max_entries as usize).min(STREAM_RESERVE)
            }
        }
        None => (entries as usize).min(STREAM_RESERVE),
    }
}

/// Entries as read, before the duplicate and symmetry checks.
#[derive(Debug, Default)]
pub(crate) struct Triplets {
    pub(crate) rows: Vec<u32>,
    pub(crate) cols: Vec<u32>,
    pub(crate) values: Vec<f64>,
}

impl Triplets {
    pub(crate) fn with_capacity(n: usize) -> Self {
        Triplets { rows: Vec::with_capacity(n), cols: Vec::with_capacity(n), values: Vec::with_capacity(n) }
    }

    #[inline]
    pub(crate) fn push(&mut self, r: u32, c: u32, v: f64) {
        self.rows.push(r);
        self.cols.push(c);
        self.values.push(v);
    }

    pub(crate) fn len(&self) -> usize {
        self.values.len()
    }

    /// Keeps the entries whose value passes `keep`, in order.
    fn retain(&mut self, keep: impl Fn(f64) -> bool) {
        self.retain_index(|_, v| keep(v));
    }

    pub(crate) fn retain_index(&mut self, keep: impl Fn(usize, f64) -> bool) {
        let mut w = 0;
        for k in 0..self.values.len() {
            if keep(k, self.values[k]) {
                self.rows[w] = self.rows[k];
                self.cols[w] = self.cols[k];
                self.values[w] = self.values[k];
                w += 1;
            }
        }
        self.rows.truncate(w);
        self.cols.truncate(w);
        self.values.truncate(w);
    }
}

/// Parses a value field; non-numbers and non-finite values are refused.
#[inline]
fn parse_value(name: &str, line: u64, f: Field<'_>, field: ValueField) -> Result<f64, MtxError> {
    let (col, tok) = f;
    let v = match field {
        ValueField::Real => parse_f64(tok).ok_or_else(|| {
            err_at(
                name,
                line,
                col,
                ErrorKind::NotANumber { field: "value", expected: "a real number", found: shorten(tok) },
            )
        })?,
        ValueField::Integer => parse_i64(tok).map_err(|_| {
            err_at(
                name,
                line,
                col,
                ErrorKind::NotANumber { field: "value", expected: "an integer", found: shorten(tok) },
            )
        })? as f64,
    };
    if !v.is_finite() {
        return Err(err_at(name, line, col, ErrorKind::NonFinite { field: "value", found: shorten(tok) }));
    }
    Ok(v)
}

/// Parses a 1-based index and checks its range; returns it 0-based.
#[inline]
fn parse_index(name: &str, line: u64, f: Field<'_>, field: &'static str, limit: u64) -> Result<u32, MtxError> {
    let (col, tok) = f;
    let i = parse_u64(tok).map_err(|e| int_error(Location::at(name, line, col), field, tok, e))?;
    if i == 0 || i > limit {
        let plural = if field == "row index" { "rows" } else { "columns" };
        return Err(err_at(name, line, col, ErrorKind::IndexOutOfRange { field, index: i, limit, plural }));
    }
    // limit <= u32::MAX, so i - 1 fits.
    Ok((i - 1) as u32)
}

fn read_coordinate<R: BufRead>(
    lr: &mut LineReader<'_, R>,
    h: &Header,
    field: ValueField,
    symmetry: Symmetry,
    t: &mut Triplets,
    lines: &mut LineMap,
) -> Result<(), MtxError> {
    let name = lr.name();
    let symmetric = symmetry == Symmetry::Symmetric;
    let mut found: u64 = 0;
    while let Some((line_no, line)) = lr.next_line()? {
        let mut f: [Field<'_>; 3] = [(0, &[]); 3];
        let n = split_fields(line, &mut f);
        if n == 0 || f[0].1[0] == b'%' {
            continue;
        }
        if found == h.entries {
            return Err(err(name, line_no, ErrorKind::ExtraEntry { declared: h.entries, size_line: h.size_line }));
        }
        if n != 3 {
            return Err(err(
                name,
                line_no,
                ErrorKind::FieldCount { expected: 3, layout: "row column value", found: n },
            ));
        }
        let r = parse_index(name, line_no, f[0], "row index", h.nrows)?;
        let c = parse_index(name, line_no, f[1], "column index", h.ncols)?;
        if symmetric && c > r {
            return Err(err_at(
                name,
                line_no,
                f[1].0,
                ErrorKind::AboveDiagonal { row: u64::from(r) + 1, col: u64::from(c) + 1 },
            ));
        }
        let v = parse_value(name, line_no, f[2], field)?;
        lines.note(t.len(), line_no);
        t.push(r, c, v);
        found += 1;
    }
    if found < h.entries {
        return Err(err(
            name,
            lr.line_no + 1,
            ErrorKind::Truncated { declared: h.entries, found, size_line: h.size_line },
        ));
    }
    Ok(())
}

fn read_array<R: BufRead>(
    lr: &mut LineReader<'_, R>,
    h: &Header,
    field: ValueField,
    symmetry: Symmetry,
    t: &mut Triplets,
    lines: &mut LineMap,
) -> Result<(), MtxError> {
    let name = lr.name();
    let symmetric = symmetry == Symmetry::Symmetric;
    let mut found: u64 = 0;
    // Position of the next value: column-major; for symmetric storage the lower
    // triangle column by column (the format's definition).
    let (mut r, mut c) = (0u64, 0u64);
    while let Some((line_no, line)) = lr.next_line()? {
        let mut f: [Field<'_>; 1] = [(0, &[])];
        let n = split_fields(line, &mut f);
        if n == 0 || f[0].1[0] == b'%' {
            continue;
        }
        if found == h.entries {
            return Err(err(name, line_no, ErrorKind::ExtraEntry { declared: h.entries, size_line: h.size_line }));
        }
        if n != 1 {
            return Err(err(
                name,
                line_no,
                ErrorKind::FieldCount { expected: 1, layout: "one value per line in array format", found: n },
            ));
        }
        let v = parse_value(name, line_no, f[0], field)?;
        lines.note(t.len(), line_no);
        t.push(r as u32, c as u32, v);
        found += 1;
        r += 1;
        if r == h.nrows {
            c += 1;
            r = if symmetric { c } else { 0 };
        }
    }
    if found < h.entries {
        return Err(err(
            name,
            lr.line_no + 1,
            ErrorKind::Truncated { declared: h.entries, found, size_line: h.size_line },
        ));
    }
    Ok(())
}

/// Whether the entries are strictly increasing in row-major or in column-major
/// order. Then no position repeats and the duplicate check needs no sort; FE
/// exporters write sorted files, so this is the common, fast case.
fn strictly_sorted(rows: &[u32], cols: &[u32]) -> bool {
    let (mut by_row, mut by_col) = (true, true);
    for k in 1..rows.len() {
        let (a, b) = ((rows[k - 1], cols[k - 1]), (rows[k], cols[k]));
        by_row &= a < b;
        by_col &= (a.1, a.0) < (b.1, b.0);
        if !by_row && !by_col {
            return false;
        }
    }
    true
}

fn describe_line(line_of: &dyn Fn(usize) -> u64, entry: Option<usize>) -> String {
    match entry {
        Some(k) => format!("line {}", line_of(k)),
        None => "not stored, i.e. 0".to_owned(),
    }
}

/// Duplicate and symmetry checks, which need all entries: one sort of the
/// positions (normalised to the lower triangle when the symmetry of general
/// storage is checked, so that a(i,j) and a(j,i) fall into one group) finds
/// repeated positions and mirror pairs together. Sums duplicates when asked.
/// `line_of` gives the line of an entry, for the messages.
pub(crate) fn check_entries(
    name: &str,
    h: &Header,
    symmetry: Symmetry,
    options: &ReadOptions,
    t: &mut Triplets,
    line_of: &dyn Fn(usize) -> u64,
) -> Result<(), MtxError> {
    let tolerance = match symmetry {
        Symmetry::General => options.symmetry_tolerance,
        Symmetry::Symmetric => None,
    };
    if tolerance.is_some() && h.nrows != h.ncols {
        return Err(err(
            name,
            h.size_line,
            ErrorKind::NotSquare { nrows: h.nrows, ncols: h.ncols, why: "a symmetry check needs a square matrix" },
        ));
    }
    if tolerance.is_none() && strictly_sorted(&t.rows, &t.cols) {
        return Ok(());
    }
    let n = t.len();
    let mut keys: Vec<(u64, usize)> = (0..n)
        .map(|k| {
            let (r, c) = (u64::from(t.rows[k]), u64::from(t.cols[k]));
            let key = if tolerance.is_some() { (r.max(c) << 32) | r.min(c) } else { (r << 32) | c };
            (key, k)
        })
        .collect();
    // Ties are broken by entry index, so each group lists its entries in file order.
    keys.sort_unstable();

    struct Worst {
        diff: f64,
        lower: Option<usize>,
        upper: Option<usize>,
        a_ij: f64,
        a_ji: f64,
        key: u64,
    }
    let mut duplicate: Option<(usize, usize)> = None;
    let mut summed_away: Vec<usize> = Vec::new();
    let mut worst: Option<Worst> = None;
    let mut max_abs = 0.0f64;
    let mut g = 0;
    while g < n {
        let key = keys[g].0;
        let mut end = g + 1;
        while end < n && keys[end].0 == key {
            end += 1;
        }
        // [lower triangle incl. diagonal, upper triangle]: first entry and sum.
        let mut first: [Option<usize>; 2] = [None, None];
        let mut sum = [0.0f64; 2];
        for &(_, k) in &keys[g..end] {
            let o = usize::from(t.rows[k] < t.cols[k]);
            match first[o] {
                None => {
                    first[o] = Some(k);
                    sum[o] = t.values[k];
                }
                Some(f) => match options.duplicates {
                    Duplicates::Refuse => {
                        if duplicate.is_none_or(|(_, d)| k < d) {
                            duplicate = Some((f, k));
                        }
                    }
                    Duplicates::Sum => {
                        sum[o] += t.values[k];
                        t.values[f] = sum[o];
                        summed_away.push(k);
                    }
                },
            }
        }
        max_abs = max_abs.max(sum[0].abs()).max(sum[1].abs());
        if tolerance.is_some() && (key >> 32) != (key & 0xffff_ffff) {
            let diff = (sum[0] - sum[1]).abs();
            if worst.as_ref().is_none_or(|w| diff > w.diff) {
                worst = Some(Worst { diff, lower: first[0], upper: first[1], a_ij: sum[0], a_ji: sum[1], key });
            }
        }
        g = end;
    }
    if let Some((f, d)) = duplicate {
        return Err(err(
            name,
            line_of(d),
            ErrorKind::Duplicate {
                row: u64::from(t.rows[d]) + 1,
                col: u64::from(t.cols[d]) + 1,
                first_line: line_of(f),
            },
        ));
    }
    if let (Some(tol), Some(w)) = (tolerance, worst) {
        let limit = tol * max_abs;
        // Summed duplicates can sum to a non-finite value; that too is refused.
        if w.diff > limit || !w.diff.is_finite() {
            let line = line_of(w.lower.or(w.upper).unwrap_or(0));
            return Err(err(
                name,
                line,
                ErrorKind::Asymmetric {
                    row: (w.key >> 32) + 1,
                    col: (w.key & 0xffff_ffff) + 1,
                    a_ij: w.a_ij,
                    a_ji: w.a_ji,
                    line_ij: describe_line(line_of, w.lower),
                    line_ji: describe_line(line_of, w.upper),
                    diff: w.diff,
                    tolerance: tol,
                    limit,
                },
            ));
        }
    }
    if !summed_away.is_empty() {
        let mut gone = vec![false; n];
        for k in summed_away {
            gone[k] = true;
        }
        t.retain_index(|k, _| !gone[k]);
        if let Some(k) = t.values.iter().position(|v| !v.is_finite()) {
            return Err(err(
                name,
                h.size_line,
                ErrorKind::InvalidMatrix(format!(
                    "the duplicates at ({}, {}) sum to {}, which is not finite",
                    t.rows[k] + 1,
                    t.cols[k] + 1,
                    t.values[k]
                )),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<SparseMatrix, MtxError> {
        read_matrix_market_bytes(text.as_bytes(), "t.mtx", &ReadOptions::default())
    }

    #[test]
    fn line_map_follows_interruptions() {
        let mut m = LineMap::default();
        for (k, l) in [(0, 3), (1, 4), (2, 7), (3, 8), (4, 9), (5, 20)] {
            m.note(k, l);
        }
        assert_eq!(m.segments.len(), 3);
        assert_eq!([0, 1, 2, 3, 4, 5].map(|k| m.line_of(k)), [3, 4, 7, 8, 9, 20]);
    }

    #[test]
    fn sorted_detection() {
        // Row-major, column-major, neither, a repetition.
        assert!(strictly_sorted(&[0, 1, 1], &[0, 0, 1]));
        assert!(strictly_sorted(&[0, 1, 0], &[0, 0, 1]));
        assert!(!strictly_sorted(&[1, 0, 0], &[0, 1, 0]));
        assert!(!strictly_sorted(&[0, 0], &[0, 0]));
    }

    #[test]
    fn summed_duplicates_stay_at_their_first_position() {
        let text = "%%MatrixMarket matrix coordinate real symmetric\n2 2 4\n2 2 1\n1 1 2\n2 2 0.5\n2 1 -1\n";
        let opts = ReadOptions { duplicates: Duplicates::Sum, ..ReadOptions::default() };
        let m = read_matrix_market_bytes(text.as_bytes(), "t", &opts).unwrap();
        assert_eq!((m.rows, m.cols, m.values), (vec![1, 0, 1], vec![1, 0, 0], vec![1.5, 2.0, -1.0]));
    }

    #[test]
    fn summed_duplicates_enter_the_symmetry_check() {
        // a(2,1) = 1 + 1 = 2 = a(1,2): symmetric only after summing.
        let text = "%%MatrixMarket matrix coordinate real general\n2 2 5\n1 1 1\n2 1 1\n1 2 2\n2 2 1\n2 1 1\n";
        let opts = ReadOptions { duplicates: Duplicates::Sum, ..ReadOptions::default() };
        let m = read_matrix_market_bytes(text.as_bytes(), "t", &opts).unwrap();
        assert_eq!(m.nnz(), 4);
        assert_eq!(m.to_dense(), vec![1.0, 2.0, 2.0, 1.0]);
    }

    #[test]
    fn integer_field_reads_as_real() {
        let m = read("%%MatrixMarket matrix coordinate integer symmetric\n2 2 2\n1 1 -3\n2 2 4\n").unwrap();
        assert_eq!(m.values, vec![-3.0, 4.0]);
        let e = read("%%MatrixMarket matrix coordinate integer symmetric\n2 2 2\n1 1 -3\n2 2 4.5\n").unwrap_err();
        assert_eq!((e.line(), e.column()), (Some(4), Some(5)));
        assert!(e.to_string().ends_with("the value must be an integer, found `4.5`"), "{e}");
    }

    #[test]
    fn bad_tolerance_is_refused() {
        let opts = ReadOptions { symmetry_tolerance: Some(f64::NAN), ..ReadOptions::default() };
        let e = read_matrix_market_bytes(b"", "t", &opts).unwrap_err();
        assert!(matches!(e.kind(), ErrorKind::InvalidOptions(_)), "{e}");
    }
}
