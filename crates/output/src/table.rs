//! Column tables written as CSV and NPY.
//!
//! Every numeric result of gearvib (Campbell data, frequency responses, time
//! courses, bifurcation points) is also written as data so that figures can be
//! re-made in other tools. CSV is for people and spreadsheets, NPY for exact
//! binary round trips into numpy.
//!
//! CSV conventions, chosen so that `numpy.loadtxt(f, delimiter=',', skiprows=1)`,
//! `pandas.read_csv(f)` and MATLAB `readmatrix(f)` all read the file:
//! * one header row with the column names (units belong in the name, e.g.
//!   `speed_rpm`), then one row per record, `\n` line endings;
//! * numbers are the shortest text that parses back to the identical value, plain
//!   where that is short and with an exponent outside 1e-5 ≤ |x| < 1e16
//!   (`5.8607e-33`, not 33 zeros): [`gearvib_mtx::format_number`], the one form of
//!   every CSV file gearvib writes;
//! * non-finite values are written `NaN`, `Inf` and `-Inf`, spellings all three
//!   readers accept;
//! * text fields (and headers) are quoted per RFC 4180 only when they contain a
//!   comma, a double quote, CR or LF; embedded quotes are doubled.
//!
//! `numpy.loadtxt` only reads all-numeric tables; tables with text columns need
//! `pandas.read_csv` or `usecols`.

use std::path::Path;

use crate::atomic::write_atomic;
use crate::OutputError;

/// The values of one column.
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnData {
    /// Floating-point values (written to CSV and NPY).
    Numeric(Vec<f64>),
    /// Text values such as a whirl direction (`"forward"`/`"backward"`); written
    /// to CSV only, skipped by the NPY writer.
    Text(Vec<String>),
}

impl ColumnData {
    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            ColumnData::Numeric(v) => v.len(),
            ColumnData::Text(v) => v.len(),
        }
    }

    /// True when the column has no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A named column.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Header, including the unit, e.g. `"speed_rpm"` or `"frequency_hz"`.
    pub name: String,
    /// The values.
    pub data: ColumnData,
}

/// A table of equally long columns, kept in insertion order.
///
/// ```
/// use gearvib_output::Table;
/// let t = Table::new()
///     .with_column("speed_rpm", vec![1000.0, 2000.0])
///     .with_column("frequency_hz", vec![312.5, f64::NAN])
///     .with_text_column("whirl", vec!["forward".into(), "backward".into()]);
/// assert_eq!(
///     t.to_csv_string().unwrap(),
///     "speed_rpm,frequency_hz,whirl\n1000,312.5,forward\n2000,NaN,backward\n"
/// );
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// The columns, in output order.
    pub columns: Vec<Column>,
}

impl Table {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends a numeric column (builder style).
    pub fn with_column(mut self, name: impl Into<String>, values: Vec<f64>) -> Self {
        self.push_column(name, values);
        self
    }

    /// Appends a text column (builder style).
    pub fn with_text_column(mut self, name: impl Into<String>, values: Vec<String>) -> Self {
        self.push_text_column(name, values);
        self
    }

    /// Appends a numeric column.
    pub fn push_column(&mut self, name: impl Into<String>, values: Vec<f64>) {
        self.columns.push(Column { name: name.into(), data: ColumnData::Numeric(values) });
    }

    /// Appends a text column.
    pub fn push_text_column(&mut self, name: impl Into<String>, values: Vec<String>) {
        self.columns.push(Column { name: name.into(), data: ColumnData::Text(values) });
    }

    /// Number of rows, or a description of the mismatch when the columns differ
    /// in length. A table without columns has zero rows.
    pub fn n_rows(&self) -> Result<usize, String> {
        let Some(first) = self.columns.first() else {
            return Ok(0);
        };
        let n = first.data.len();
        for c in &self.columns[1..] {
            if c.data.len() != n {
                return Err(format!(
                    "column '{}' has {} values but column '{}' has {}",
                    c.name,
                    c.data.len(),
                    first.name,
                    n
                ));
            }
        }
        Ok(n)
    }

    /// Names of the numeric columns, i.e. the column order of [`Table::write_npy`].
    pub fn numeric_names(&self) -> Vec<&str> {
        self.columns.iter().filter(|c| matches!(c.data, ColumnData::Numeric(_))).map(|c| c.name.as_str()).collect()
    }

    /// The CSV text (see the module docs for the conventions).
    pub fn to_csv_string(&self) -> Result<String, String> {
        let n = self.n_rows()?;
        let mut out = String::with_capacity(16 * (n + 1) * self.columns.len().max(1));
        for (j, c) in self.columns.iter().enumerate() {
            if j > 0 {
                out.push(',');
            }
            push_csv_field(&mut out, &c.name);
        }
        out.push('\n');
        for i in 0..n {
            for (j, c) in self.columns.iter().enumerate() {
                if j > 0 {
                    out.push(',');
                }
                match &c.data {
                    ColumnData::Numeric(v) => push_f64(&mut out, v[i]),
                    ColumnData::Text(v) => push_csv_field(&mut out, &v[i]),
                }
            }
            out.push('\n');
        }
        Ok(out)
    }

    /// Writes the table as CSV, atomically.
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<(), OutputError> {
        let path = path.as_ref();
        let text = self.to_csv_string().map_err(|m| OutputError::data(path, m))?;
        write_atomic(path, text.as_bytes())
    }

    /// Writes the numeric columns as a 2-D little-endian float64 NPY array of
    /// shape `(rows, numeric columns)` in C order; text columns are skipped
    /// (their order is given by [`Table::numeric_names`]).
    pub fn write_npy(&self, path: impl AsRef<Path>) -> Result<(), OutputError> {
        let path = path.as_ref();
        let rows = self.n_rows().map_err(|m| OutputError::data(path, m))?;
        let numeric: Vec<&[f64]> = self
            .columns
            .iter()
            .filter_map(|c| match &c.data {
                ColumnData::Numeric(v) => Some(v.as_slice()),
                ColumnData::Text(_) => None,
            })
            .collect();
        let cols = numeric.len();
        let rows = if cols == 0 { 0 } else { rows };
        let mut data = Vec::with_capacity(rows * cols);
        for i in 0..rows {
            data.extend(numeric.iter().map(|c| c[i]));
        }
        write_npy_matrix(path, rows, cols, &data)
    }
}

/// Writes a row-major (`C` order) `rows x cols` float64 matrix as NPY.
pub fn write_npy_matrix(path: impl AsRef<Path>, rows: usize, cols: usize, data: &[f64]) -> Result<(), OutputError> {
    let path = path.as_ref();
    if rows.checked_mul(cols) != Some(data.len()) {
        return Err(OutputError::data(
            path,
            format!("a {rows} x {cols} matrix needs {} values, got {}", rows as u128 * cols as u128, data.len()),
        ));
    }
    write_npy_shaped(path, &[rows as u64, cols as u64], data)
}

/// Writes a 1-D float64 array as NPY.
pub fn write_npy_vector(path: impl AsRef<Path>, data: &[f64]) -> Result<(), OutputError> {
    let path = path.as_ref();
    write_npy_shaped(path, &[data.len() as u64], data)
}

/// Reads a 1-D float64 NPY array (as [`write_npy_vector`] writes it; any byte order): the
/// way a run's final state comes back for a continuation.
pub fn read_npy_vector(path: impl AsRef<Path>) -> Result<Vec<f64>, OutputError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| OutputError::io(path, e))?;
    read_npy_vector_bytes(&bytes, path)
}

/// The longest NPY header [`read_npy_vector_bytes`] accepts, in bytes: NumPy's own default
/// limit (`max_header_size`); the headers gearvib writes are 128 bytes.
pub const MAX_NPY_HEADER: usize = 10_000;

/// [`read_npy_vector`] on the bytes of a file (`path` names it in errors). Before the NPY
/// parser sees the header, its declared length must fit in the file and in
/// [`MAX_NPY_HEADER`], its brackets must nest at most 8 deep and its shape must be one
/// dimension whose values fit in the file, so no header makes the reader allocate more than
/// the file's size or recurse deeply.
pub fn read_npy_vector_bytes(bytes: &[u8], path: &Path) -> Result<Vec<f64>, OutputError> {
    let header = npy_header_text(bytes).map_err(|why| OutputError::data(path, format!("not an NPY file: {why}")))?;
    check_npy_header(header, bytes.len()).map_err(|why| OutputError::data(path, why))?;
    let npy = npyz::NpyFile::new(bytes).map_err(|e| OutputError::data(path, format!("not an NPY file: {e}")))?;
    if npy.shape().len() != 1 {
        return Err(OutputError::data(path, format!("expected a 1-D array, the shape is {:?}", npy.shape())));
    }
    npy.into_vec::<f64>().map_err(|e| OutputError::data(path, format!("expected float64 values: {e}")))
}

/// The header text of an NPY file, after checking its magic, version and declared length.
fn npy_header_text(bytes: &[u8]) -> Result<&[u8], String> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err("no NPY magic string".into());
    }
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12),
        2 | 3 => return Err("the file ends inside the header length".into()),
        v => return Err(format!("unknown format version {v}.{}", bytes[7])),
    };
    if len > MAX_NPY_HEADER {
        return Err(format!("the header declares {len} bytes, more than the {MAX_NPY_HEADER} accepted"));
    }
    bytes.get(start..start + len).ok_or_else(|| {
        format!("the header declares {len} bytes, the file holds {} after the header length", bytes.len() - start)
    })
}

/// Bounds the header before the NPY parser sees it: bracket nesting at most 8 deep, and a
/// `'shape'` of one dimension whose float64 values fit in the `file_len` bytes.
fn check_npy_header(header: &[u8], file_len: usize) -> Result<(), String> {
    let mut depth = 0usize;
    for &b in header {
        match b {
            b'(' | b'[' | b'{' => {
                depth += 1;
                if depth > 8 {
                    return Err("the NPY header nests brackets more than 8 deep".into());
                }
            }
            b')' | b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    let text = std::str::from_utf8(header).map_err(|_| "the NPY header is not UTF-8".to_string())?;
    let Some(at) = text.find("'shape'").or_else(|| text.find("\"shape\"")) else {
        return Err("the NPY header has no shape".into());
    };
    let rest = text[at + 7..].trim_start();
    let tuple = rest
        .strip_prefix(':')
        .map(str::trim_start)
        .and_then(|r| r.strip_prefix('('))
        .and_then(|r| r.split_once(')'))
        .map(|(t, _)| t)
        .ok_or_else(|| "the NPY header's shape is not a tuple".to_string())?;
    let dims: Vec<&str> = tuple.split(',').map(str::trim).filter(|d| !d.is_empty()).collect();
    if dims.len() != 1 {
        return Err(format!("expected a 1-D array, the shape is ({tuple})"));
    }
    let n: u64 = dims[0].parse().map_err(|_| format!("the shape ({tuple}) is not a length"))?;
    if n.saturating_mul(8) > file_len as u64 {
        return Err(format!("the shape declares {n} float64 values, more than the file's {file_len} bytes hold"));
    }
    Ok(())
}

fn write_npy_shaped(path: &Path, shape: &[u64], data: &[f64]) -> Result<(), OutputError> {
    use npyz::WriterBuilder;
    let mut bytes = Vec::with_capacity(128 + 8 * data.len());
    let io = |e| OutputError::io(path, e);
    {
        let mut w =
            npyz::WriteOptions::<f64>::new().default_dtype().shape(shape).writer(&mut bytes).begin_nd().map_err(io)?;
        w.extend(data.iter().copied()).map_err(io)?;
        w.finish().map_err(io)?;
    }
    write_atomic(path, &bytes)
}

/// Appends `x` in the CSV number form of the module docs.
fn push_f64(out: &mut String, x: f64) {
    gearvib_mtx::push_number(out, x);
}

/// Appends a text field, quoting it per RFC 4180 when needed.
fn push_csv_field(out: &mut String, s: &str) {
    if s.contains([',', '"', '\r', '\n']) {
        out.push('"');
        for ch in s.chars() {
            if ch == '"' {
                out.push('"');
            }
            out.push(ch);
        }
        out.push('"');
    } else {
        out.push_str(s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting() {
        let mut s = String::new();
        push_csv_field(&mut s, "a,b \"c\"\nd");
        assert_eq!(s, "\"a,b \"\"c\"\"\nd\"");
        let mut s = String::new();
        push_csv_field(&mut s, "plain text");
        assert_eq!(s, "plain text");
    }

    #[test]
    fn floats_round_trip() {
        for x in [0.1, -0.0, 1.0 / 3.0, 1e-12, 123456789.123, f64::MAX, f64::MIN_POSITIVE, 5e-324] {
            let mut s = String::new();
            push_f64(&mut s, x);
            // Exponent form exactly outside the plain range (the CSV convention).
            assert_eq!(s.contains('e'), x != 0.0 && !(1e-5..1e16).contains(&x.abs()), "{s}");
            assert!(s.len() <= 24, "{s}");
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
        }
    }

    #[test]
    fn unequal_columns_rejected() {
        let t = Table::new().with_column("a", vec![1.0]).with_column("b", vec![]);
        let err = t.write_csv("/nonexistent-dir-gearvib/x.csv").unwrap_err();
        assert!(err.to_string().contains("x.csv"), "{err}");
        assert!(matches!(err, OutputError::Data { .. }));
    }
}

#[cfg(test)]
mod npy_read_tests {
    use super::*;

    #[test]
    fn a_written_vector_reads_back_and_bad_files_are_refused() {
        let dir = std::env::temp_dir().join(format!("gearvib-npy-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("v.npy");
        let v = vec![1.5, -2.25e-300, f64::MAX, 0.0];
        write_npy_vector(&p, &v).unwrap();
        assert_eq!(read_npy_vector(&p).unwrap(), v);
        let m = dir.join("m.npy");
        write_npy_matrix(&m, 2, 2, &v).unwrap();
        assert!(read_npy_vector(&m).unwrap_err().to_string().contains("1-D"));
        let bad = dir.join("bad.npy");
        std::fs::write(&bad, b"not numpy").unwrap();
        assert!(read_npy_vector(&bad).unwrap_err().to_string().contains("not an NPY file"));
        assert!(read_npy_vector(dir.join("missing.npy")).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
