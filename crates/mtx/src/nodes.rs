//! The node table of an imported FE model (CSV).
//!
//! FE matrices alone are anonymous rows; to attach bearings and supports to a
//! housing, gearvib needs to know which rows belong to which node and where the
//! node is. Every FE program can list nodes with coordinates and its DOF
//! numbering (ANSYS: the `.mapping` file of `*SMAT`/HBMAT; Abaqus: `*NODE` plus
//! the `.mtx` DOF order), so the exchange format is a plain CSV that a short
//! script produces:
//!
//! ```text
//! node,x,y,z,ux,uy,uz,rx,ry,rz
//! 101,0.0,0.0,0.125,1,2,3,4,5,6
//! 102,0.05,0.0,0.125,7,8,9,-,-,-
//! ```
//!
//! Coordinates in m. Each DOF column holds the 1-based matrix row of that DOF (as
//! in the Matrix Market file), or is empty or `-` when the node lacks the DOF
//! (solid elements have no rotations; the rotation columns may then be left out
//! altogether). Blank lines and lines starting with `#` are skipped, so that an
//! export script can record where the table came from.

use std::collections::HashMap;
use std::fs::File;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;

use crate::error::{shorten, ErrorKind, Location, MtxError};
use crate::lines::{int_error, parse_f64, parse_u64, LineReader};
use crate::write::{write_atomic, write_comments};

/// The DOF names in the order of [`Node::dofs`] (SPEC §1: translations, then
/// rotations about x, y, z).
pub const DOF_NAMES: [&str; 6] = ["ux", "uy", "uz", "rx", "ry", "rz"];

const HEADER: [&str; 10] = ["node", "x", "y", "z", "ux", "uy", "uz", "rx", "ry", "rz"];
const LAYOUT_6: &str = "node,x,y,z,ux,uy,uz,rx,ry,rz";
const LAYOUT_3: &str = "node,x,y,z,ux,uy,uz";
const AXES: [&str; 3] = ["x", "y", "z"];
const COORD_FIELDS: [&str; 3] = ["x coordinate", "y coordinate", "z coordinate"];

/// One FE node: id, position and the matrix rows of its DOFs.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// The FE program's node id.
    pub id: u64,
    /// Position in m.
    pub position: [f64; 3],
    /// Matrix row (0-based) of each DOF in the order [`DOF_NAMES`]; `None` where
    /// the node lacks the DOF.
    pub dofs: [Option<usize>; 6],
}

/// The nodes of an FE model with lookup by id.
///
/// Built only through [`NodeTable::new`] or the readers, which guarantee unique
/// ids, finite coordinates and that no matrix row belongs to two DOFs.
#[derive(Debug, Clone, Default)]
pub struct NodeTable {
    nodes: Vec<Node>,
    by_id: HashMap<u64, usize>,
    source: String,
}

impl PartialEq for NodeTable {
    /// Tables are equal when their nodes are, in order (where they came from does
    /// not matter).
    fn eq(&self, other: &Self) -> bool {
        self.nodes == other.nodes
    }
}

/// Where a node was defined, for error messages.
#[derive(Clone, Copy)]
enum Origin {
    Line(u64),
    Entry(usize),
}

impl Origin {
    fn describe(self) -> String {
        match self {
            Origin::Line(l) => format!("line {l}"),
            Origin::Entry(k) => format!("entry {k}"),
        }
    }
}

/// Collects nodes and enforces the table's invariants, for the reader (with
/// line numbers) and for tables built in code.
struct Builder<'a> {
    name: &'a str,
    n_dof: Option<usize>,
    nodes: Vec<Node>,
    by_id: HashMap<u64, (usize, Origin)>,
    rows: HashMap<usize, (u64, usize, Origin)>,
}

impl<'a> Builder<'a> {
    fn new(name: &'a str, n_dof: Option<usize>) -> Self {
        Builder { name, n_dof, nodes: Vec::new(), by_id: HashMap::new(), rows: HashMap::new() }
    }

    fn location(&self, origin: Origin, column: Option<usize>) -> Location {
        match (origin, column) {
            (Origin::Line(l), Some(c)) => Location::at(self.name, l, c),
            (Origin::Line(l), None) => Location::line(self.name, l),
            (Origin::Entry(_), _) => Location::file(self.name),
        }
    }

    /// Adds a node; `columns` are the 1-based columns of its fields (node id,
    /// x, y, z, then the DOFs) when it comes from a file.
    fn add(&mut self, node: Node, origin: Origin, columns: Option<&[usize; 10]>) -> Result<(), MtxError> {
        let col = |i: usize| columns.map(|c| c[i]);
        if let Some(&(_, first)) = self.by_id.get(&node.id) {
            return Err(MtxError::new(
                self.location(origin, col(0)),
                ErrorKind::DuplicateNode { id: node.id, first: first.describe() },
            ));
        }
        for a in 0..3 {
            if !node.position[a].is_finite() {
                return Err(MtxError::new(
                    self.location(origin, col(1 + a)),
                    ErrorKind::NonFiniteCoordinate { id: node.id, axis: AXES[a], value: node.position[a] },
                ));
            }
        }
        for d in 0..6 {
            let Some(row) = node.dofs[d] else { continue };
            if let Some(n_dof) = self.n_dof {
                if row >= n_dof {
                    return Err(MtxError::new(
                        self.location(origin, col(4 + d)),
                        ErrorKind::DofOutOfRange { id: node.id, dof: DOF_NAMES[d], index: row as u64 + 1, n_dof },
                    ));
                }
            }
            if let Some(&(first_id, first_dof, first)) = self.rows.get(&row) {
                return Err(MtxError::new(
                    self.location(origin, col(4 + d)),
                    ErrorKind::DuplicateDof {
                        row: row as u64 + 1,
                        id: node.id,
                        dof: DOF_NAMES[d],
                        first_id,
                        first_dof: DOF_NAMES[first_dof],
                        first: first.describe(),
                    },
                ));
            }
            self.rows.insert(row, (node.id, d, origin));
        }
        self.by_id.insert(node.id, (self.nodes.len(), origin));
        self.nodes.push(node);
        Ok(())
    }

    fn finish(self) -> NodeTable {
        let by_id = self.by_id.into_iter().map(|(id, (i, _))| (id, i)).collect();
        NodeTable { nodes: self.nodes, by_id, source: self.name.to_owned() }
    }
}

impl NodeTable {
    /// Builds a table from nodes made in code, with the checks of the reader:
    /// unique ids, finite coordinates, no matrix row claimed twice.
    pub fn new(nodes: Vec<Node>) -> Result<Self, MtxError> {
        let mut b = Builder::new("<node table>", None);
        for (k, node) in nodes.into_iter().enumerate() {
            b.add(node, Origin::Entry(k), None)?;
        }
        Ok(b.finish())
    }

    /// Reads a node table file. With `n_dof` (the matrix size), DOF indices
    /// beyond it are refused on the line where they occur.
    pub fn read_file(path: impl AsRef<Path>, n_dof: Option<usize>) -> Result<Self, MtxError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let file = File::open(path)
            .map_err(|e| MtxError::new(Location::file(&name), ErrorKind::Io { action: "open", source: e }))?;
        read_table(BufReader::with_capacity(1 << 16, file), &name, n_dof)
    }

    /// Reads a node table from a stream; `name` is used in error messages.
    pub fn read<R: Read>(reader: R, name: &str, n_dof: Option<usize>) -> Result<Self, MtxError> {
        read_table(BufReader::new(reader), name, n_dof)
    }

    /// The nodes, in file order.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The node with this id.
    pub fn get(&self, id: u64) -> Option<&Node> {
        self.by_id.get(&id).map(|&i| &self.nodes[i])
    }

    /// The position of the node with this id in [`NodeTable::nodes`].
    pub fn index_of(&self, id: u64) -> Option<usize> {
        self.by_id.get(&id).copied()
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the table has no nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The file the table was read from (`<node table>` for tables built in code).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Whether any node has a rotational DOF (shell or beam elements).
    pub fn has_rotations(&self) -> bool {
        self.nodes.iter().any(|n| n.dofs[3..].iter().any(Option::is_some))
    }

    /// The matrix rows (0-based) that no node claims, ascending.
    pub fn uncovered_rows(&self, n_dof: usize) -> Vec<usize> {
        let mut covered = vec![false; n_dof];
        for row in self.nodes.iter().flat_map(|n| n.dofs.iter().flatten()) {
            if let Some(c) = covered.get_mut(*row) {
                *c = true;
            }
        }
        (0..n_dof).filter(|&r| !covered[r]).collect()
    }

    /// Checks that the table matches matrices with `n_dof` rows: every DOF index
    /// lies within the matrices and every matrix row belongs to a node. A table
    /// from another mesh, or matrices with constrained DOFs removed, fail here
    /// rather than as nonsense bearing positions later.
    pub fn check_against(&self, n_dof: usize) -> Result<(), MtxError> {
        let loc = || Location::file(&self.source);
        for node in &self.nodes {
            for d in 0..6 {
                if let Some(row) = node.dofs[d] {
                    if row >= n_dof {
                        return Err(MtxError::new(
                            loc(),
                            ErrorKind::DofOutOfRange { id: node.id, dof: DOF_NAMES[d], index: row as u64 + 1, n_dof },
                        ));
                    }
                }
            }
        }
        let uncovered = self.uncovered_rows(n_dof);
        if uncovered.is_empty() {
            return Ok(());
        }
        Err(MtxError::new(
            loc(),
            ErrorKind::UncoveredRows { count: uncovered.len(), n_dof, rows: describe_rows(&uncovered) },
        ))
    }

    /// Writes the table in the format it is read in. The rotation columns are
    /// written only when some node has a rotation. Coordinates are written with
    /// shortest round-trip formatting, so reading gives the same table.
    pub fn write<W: Write>(&self, out: W, comments: &[&str]) -> Result<(), MtxError> {
        write_table(out, "<output>", self, comments)
    }

    /// [`NodeTable::write`] to a file, atomically (temporary sibling + rename).
    pub fn write_file(&self, path: impl AsRef<Path>, comments: &[&str]) -> Result<(), MtxError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        write_atomic(path, |file| write_table(file, &name, self, comments))
    }
}

/// `rows 1..=3, 7, 10..=12` (1-based), at most eight ranges.
fn describe_rows(rows: &[usize]) -> String {
    let mut ranges: Vec<(usize, usize)> = Vec::new();
    for &r in rows {
        match ranges.last_mut() {
            Some((_, end)) if *end + 1 == r => *end = r,
            _ => ranges.push((r, r)),
        }
    }
    let mut parts: Vec<String> = ranges
        .iter()
        .take(8)
        .map(|&(a, b)| if a == b { format!("{}", a + 1) } else { format!("{}..={}", a + 1, b + 1) })
        .collect();
    if ranges.len() > 8 {
        parts.push("…".to_owned());
    }
    format!("row{} {}", if rows.len() == 1 { "" } else { "s" }, parts.join(", "))
}

/// Splits a CSV line at commas into trimmed fields with their 1-based columns.
fn csv_fields(line: &[u8]) -> Vec<(usize, &[u8])> {
    let mut out = Vec::with_capacity(10);
    let mut start = 0;
    for i in 0..=line.len() {
        if i == line.len() || line[i] == b',' {
            let raw = &line[start..i];
            let lead = raw.iter().take_while(|b| b.is_ascii_whitespace()).count();
            let trail = raw[lead..].iter().rev().take_while(|b| b.is_ascii_whitespace()).count();
            out.push((start + lead + 1, &raw[lead..raw.len() - trail]));
            start = i + 1;
        }
    }
    out
}

fn read_table<R: BufRead>(reader: R, name: &str, n_dof: Option<usize>) -> Result<NodeTable, MtxError> {
    let mut lr = LineReader::new(reader, name);
    let skip = |line: &[u8]| {
        let t = line.trim_ascii();
        t.is_empty() || t[0] == b'#'
    };
    // The header.
    let ncols = loop {
        let Some((line_no, line)) = lr.next_line()? else {
            return Err(MtxError::new(
                Location::line(name, lr.line_no + 1),
                ErrorKind::Empty { what: "header", expected: LAYOUT_6 },
            ));
        };
        let line = line.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(line);
        if skip(line) {
            continue;
        }
        let fields = csv_fields(line);
        let n = fields.len();
        let detail = if n != 7 && n != 10 {
            Some(format!(" ({n} columns; expected 7 or 10)"))
        } else {
            fields
                .iter()
                .zip(HEADER)
                .position(|((_, f), h)| !f.eq_ignore_ascii_case(h.as_bytes()))
                .map(|i| format!(" (column {} is `{}`, expected `{}`)", i + 1, shorten(fields[i].1), HEADER[i]))
        };
        if let Some(detail) = detail {
            return Err(MtxError::new(
                Location::line(name, line_no),
                ErrorKind::NodeHeader { found: shorten(line), detail },
            ));
        }
        break n;
    };
    let layout = if ncols == 10 { LAYOUT_6 } else { LAYOUT_3 };
    let mut b = Builder::new(name, n_dof);
    while let Some((line_no, line)) = lr.next_line()? {
        if skip(line) {
            continue;
        }
        let fields = csv_fields(line);
        if fields.len() != ncols {
            return Err(MtxError::new(
                Location::line(name, line_no),
                ErrorKind::FieldCount { expected: ncols, layout, found: fields.len() },
            ));
        }
        let at = |i: usize| Location::at(name, line_no, fields[i].0);
        let id = parse_u64(fields[0].1).map_err(|e| int_error(at(0), "node id", fields[0].1, e))?;
        let mut position = [0.0; 3];
        for a in 0..3 {
            let tok = fields[1 + a].1;
            let v = parse_f64(tok).ok_or_else(|| {
                MtxError::new(
                    at(1 + a),
                    ErrorKind::NotANumber { field: COORD_FIELDS[a], expected: "a real number", found: shorten(tok) },
                )
            })?;
            if !v.is_finite() {
                return Err(MtxError::new(
                    at(1 + a),
                    ErrorKind::NonFinite { field: COORD_FIELDS[a], found: shorten(tok) },
                ));
            }
            position[a] = v;
        }
        let mut dofs = [None; 6];
        for d in 0..ncols - 4 {
            let tok = fields[4 + d].1;
            if tok.is_empty() || tok == b"-" {
                continue;
            }
            let i = parse_u64(tok).map_err(|e| int_error(at(4 + d), DOF_FIELDS[d], tok, e))?;
            if i == 0 {
                return Err(MtxError::new(at(4 + d), ErrorKind::ZeroDof { id, dof: DOF_NAMES[d] }));
            }
            let Ok(row) = usize::try_from(i - 1) else {
                return Err(MtxError::new(
                    at(4 + d),
                    ErrorKind::IntegerOverflow { field: DOF_FIELDS[d], found: shorten(tok) },
                ));
            };
            dofs[d] = Some(row);
        }
        let mut columns = [0usize; 10];
        for (c, f) in columns.iter_mut().zip(&fields) {
            *c = f.0;
        }
        b.add(Node { id, position, dofs }, Origin::Line(line_no), Some(&columns))?;
    }
    Ok(b.finish())
}

const DOF_FIELDS: [&str; 6] =
    ["ux row index", "uy row index", "uz row index", "rx row index", "ry row index", "rz row index"];

/// A coordinate in the CSV number form of every gearvib table ([`crate::format_number`]).
fn format_coordinate(x: f64) -> String {
    crate::format_number(x)
}

fn write_table<W: Write>(out: W, name: &str, t: &NodeTable, comments: &[&str]) -> Result<(), MtxError> {
    let io_err = |e| MtxError::new(Location::file(name), ErrorKind::Io { action: "write", source: e });
    let mut w = std::io::BufWriter::new(out);
    write_comments(&mut w, comments, "#").map_err(io_err)?;
    let rot = t.has_rotations();
    let ndof = if rot { 6 } else { 3 };
    writeln!(w, "{}", if rot { LAYOUT_6 } else { LAYOUT_3 }).map_err(io_err)?;
    for n in &t.nodes {
        let mut line = format!(
            "{},{},{},{}",
            n.id,
            format_coordinate(n.position[0]),
            format_coordinate(n.position[1]),
            format_coordinate(n.position[2])
        );
        for d in 0..ndof {
            line.push(',');
            if let Some(r) = n.dofs[d] {
                line.push_str(&(r + 1).to_string());
            }
        }
        writeln!(w, "{line}").map_err(io_err)?;
    }
    w.flush().map_err(io_err)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(id: u64, dofs: [Option<usize>; 6]) -> Node {
        Node { id, position: [0.1 * id as f64, -2.5e-9, 0.0], dofs }
    }

    #[test]
    fn rows_are_described_as_ranges() {
        assert_eq!(describe_rows(&[0, 1, 2, 6, 9, 10]), "rows 1..=3, 7, 10..=11");
        assert_eq!(describe_rows(&[4]), "row 5");
        let many: Vec<usize> = (0..40).step_by(2).collect();
        assert!(describe_rows(&many).ends_with(", …"));
    }

    #[test]
    fn csv_fields_trim_and_keep_columns() {
        let f = csv_fields(b" 1, 2.5 ,,-");
        assert_eq!(f, vec![(2, &b"1"[..]), (5, &b"2.5"[..]), (10, &b""[..]), (11, &b"-"[..])]);
    }

    #[test]
    fn coordinates_round_trip() {
        for x in [0.0, -0.0, 0.1, 1.0 / 3.0, -2.5e-9, 1e-5, 123456.789, 1e300, f64::MIN_POSITIVE] {
            let s = format_coordinate(x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
        }
    }

    #[test]
    fn new_checks_invariants() {
        let a = node(1, [Some(0), Some(1), Some(2), None, None, None]);
        let b = node(2, [Some(3), Some(1), None, None, None, None]);
        let e = NodeTable::new(vec![a.clone(), b]).unwrap_err();
        assert!(
            e.to_string().contains("matrix row 2 is assigned to node 2 uy, but already to node 1 uy on entry 0"),
            "{e}"
        );
        let e = NodeTable::new(vec![a.clone(), a.clone()]).unwrap_err();
        assert!(e.to_string().contains("node 1 is defined twice"), "{e}");
        let mut c = node(3, [None; 6]);
        c.position[2] = f64::NAN;
        assert!(NodeTable::new(vec![c]).is_err());
        let t = NodeTable::new(vec![a]).unwrap();
        assert_eq!(t.get(1).unwrap().dofs[2], Some(2));
        assert_eq!(t.index_of(1), Some(0));
        assert!(t.get(2).is_none());
        assert!(!t.has_rotations());
        assert_eq!(t.uncovered_rows(5), vec![3, 4]);
    }
}
