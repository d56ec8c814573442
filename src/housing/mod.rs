//! The stator subsystem: a flexible housing from sparse FE matrices (SPEC §2, §4).
//!
//! A housing comes either from files (Matrix Market mass/stiffness/damping plus a node table,
//! read by `gearvib-mtx`) or from the built-in generator (`gearvib-solid`). Either way it ends
//! up as a [`HousingSubsystem`]: full symmetric sparse M, K (supports included) and optional B,
//! node positions with their DOF, and named bearing seats as linear maps to 6-DOF centres.
//! Its modal reduction is the sparse shift-invert Lanczos of [`crate::modal::sparse`], cached
//! on disk by [`crate::modal::cache`].
//!
//! Architecture invariant: the housing knows nothing of shafts, meshes or bearings; bearings
//! find it through its seats.

pub mod from_model;
pub mod seat;

use crate::modal::cache::{CacheOutcome, ModeCache};
use crate::modal::sparse::{SparseEigenError, SparseEigenOptions, SparseModes};
use crate::subsystem::StructuralDamping;
use faer::sparse::{SparseColMat, Triplet};
use faer::Side;
use gearvib_mtx::{MtxError, NodeTable, ReadOptions, SparseMatrix, Symmetry};
use gearvib_solid::{Housing as GeneratedMesh, HousingParams};
use seat::{RingNode, SeatError, SeatLink};
use std::path::{Path, PathBuf};

/// Why a housing could not be built.
#[derive(Debug, thiserror::Error)]
pub enum HousingError {
    #[error("{0}")]
    File(#[from] MtxError),
    #[error("generated housing: {0}")]
    Generator(#[from] gearvib_solid::SolidError),
    #[error("the mass matrix {file} is not positive definite (its Cholesky factorisation failed): check for massless DOF or a wrong matrix")]
    MassNotPositiveDefinite { file: String },
    #[error("bearing seat `{seat}`: {source}")]
    Seat { seat: String, source: SeatError },
    #[error("bearing seat `{seat}`: no housing node lies on the ring of radius {} m around [{}] (nearest node at {} m from the axis); check the seat's centre and radius", crate::model::exact(*.radius), .center.iter().map(|c| crate::model::exact(*c)).collect::<Vec<_>>().join(", "), crate::model::short(*.nearest))]
    EmptyRing { seat: String, center: [f64; 3], radius: f64, nearest: f64 },
    #[error("{what}: housing node {id} does not exist (this housing's node ids run from {first} to {last})")]
    UnknownNode { what: String, id: u64, first: u64, last: u64 },
    #[error("the housing needs a node table (--nodes) to place {0}")]
    NodesRequired(String),
    #[error("writing {path}: {message}")]
    Export { path: PathBuf, message: String },
}

/// A housing node: position (m) and the global indices of its DOF `[ux, uy, uz, rx, ry, rz]`.
#[derive(Debug, Clone, PartialEq)]
pub struct HousingNode {
    pub id: u64,
    pub position: [f64; 3],
    pub dofs: [Option<usize>; 6],
}

/// A named bearing seat.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedSeat {
    pub name: String,
    pub link: SeatLink,
}

/// The housing as a sparse linear subsystem.
#[derive(Debug, Clone)]
pub struct HousingSubsystem {
    pub name: String,
    /// Where it came from, for reports (`"generated"` or the mass file's path).
    pub source: String,
    pub mass: SparseColMat<usize, f64>,
    /// Stiffness including the supports to the frame.
    pub stiffness: SparseColMat<usize, f64>,
    /// Damping matrix: the imported one, plus the supports' dampers (added like their
    /// stiffness to K); `None` when neither exists.
    pub damping: Option<SparseColMat<usize, f64>>,
    /// Structural damping applied in the retained modes (modal ratios, or Rayleigh α + βω_k²),
    /// on top of the projection of [`HousingSubsystem::damping`]. Not part of the matrices,
    /// so it does not enter the reduced-basis cache key: changing it reuses the cached modes.
    pub structural_damping: StructuralDamping,
    pub nodes: Vec<HousingNode>,
    pub seats: Vec<NamedSeat>,
}

/// The reduced housing: its lowest modes and how they were obtained.
#[derive(Debug, Clone)]
pub struct HousingModes {
    pub modes: SparseModes,
    pub cache: CacheOutcome,
    pub seconds: f64,
}

/// Reads a housing matrix: Harwell–Boeing for the extensions `.rsa`, `.rua`, `.hb`, `.hbo`,
/// Matrix Market otherwise; FE defaults (square, no duplicates, symmetric within 1e-8).
pub fn read_matrix(path: &Path) -> Result<SparseMatrix, MtxError> {
    let opts = ReadOptions::default();
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("rsa" | "rua" | "hb" | "hbo") => gearvib_mtx::read_harwell_boeing_file(path, &opts),
        _ => gearvib_mtx::read_matrix_market_file(path, &opts),
    }
}

fn faer_from_triplets(n: usize, t: &[(usize, usize, f64)]) -> SparseColMat<usize, f64> {
    let triplets: Vec<Triplet<usize, usize, f64>> = t.iter().map(|&(i, j, v)| Triplet::new(i, j, v)).collect();
    SparseColMat::try_new_from_triplets(n, n, &triplets).expect("indices checked by the reader")
}

/// `a` with `values` added on its diagonal at the given indices (a new matrix: faer's sparse
/// matrices have a fixed structure).
fn add_diagonal(a: &SparseColMat<usize, f64>, values: &[(usize, f64)]) -> SparseColMat<usize, f64> {
    let (cp, ri, v) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
    let mut t: Vec<Triplet<usize, usize, f64>> = values.iter().map(|&(d, x)| Triplet::new(d, d, x)).collect();
    for j in 0..a.ncols() {
        for p in cp[j]..cp[j + 1] {
            t.push(Triplet::new(ri[p], j, v[p]));
        }
    }
    SparseColMat::try_new_from_triplets(a.nrows(), a.ncols(), &t).expect("indices in range")
}

/// Lower triangle of a full symmetric faer matrix as a Matrix Market matrix.
fn to_mtx(a: &SparseColMat<usize, f64>) -> SparseMatrix {
    let (cp, ri, v) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
    let (mut rows, mut cols, mut values) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..a.ncols() {
        for p in cp[j]..cp[j + 1] {
            if ri[p] >= j && v[p] != 0.0 {
                rows.push(ri[p] as u32);
                cols.push(j as u32);
                values.push(v[p]);
            }
        }
    }
    SparseMatrix { nrows: a.nrows(), ncols: a.ncols(), symmetry: Symmetry::Symmetric, rows, cols, values }
}

impl HousingSubsystem {
    pub fn dof_count(&self) -> usize {
        self.mass.nrows()
    }

    /// The built-in housing with the generator's defaults (about 15 000 DOF, two shafts, four
    /// bores, supported on four feet). Its seats are named `bore-1` … `bore-4` in the order of
    /// [`HousingParams::bores`].
    pub fn generated_default() -> Result<Self, HousingError> {
        Self::generate("housing", &HousingParams::default())
    }

    /// A generated box housing; the bores become RBE3 seats `bore-1`, `bore-2`, … and the feet
    /// are springs to the frame.
    pub fn generate(name: &str, params: &HousingParams) -> Result<Self, HousingError> {
        let g = GeneratedMesh::generate(params)?;
        let nodes = g
            .mesh
            .nodes
            .iter()
            .enumerate()
            .map(|(i, p)| HousingNode {
                id: i as u64 + 1,
                position: *p,
                dofs: [Some(3 * i), Some(3 * i + 1), Some(3 * i + 2), None, None, None],
            })
            .collect::<Vec<_>>();
        let mut seats = Vec::new();
        for (b, bore) in g.bores.iter().enumerate() {
            let seat_name = format!("bore-{}", b + 1);
            let ring: Vec<RingNode> = bore
                .nodes
                .iter()
                .zip(&bore.weights)
                .map(|(&n, &w)| RingNode { dofs: [3 * n, 3 * n + 1, 3 * n + 2], position: g.mesh.nodes[n], weight: w })
                .collect();
            let link = SeatLink::ring(bore.centre, &ring)
                .map_err(|source| HousingError::Seat { seat: seat_name.clone(), source })?;
            seats.push(NamedSeat { name: seat_name, link });
        }
        Ok(Self {
            name: name.to_string(),
            source: "generated".into(),
            mass: g.mass.to_faer_full(),
            stiffness: g.stiffness_with_supports().to_faer_full(),
            damping: None,
            structural_damping: StructuralDamping::None,
            nodes,
            seats,
        })
    }

    /// A housing from Matrix Market files (and a node table, needed for seats and supports).
    /// Validates sizes, symmetry and finiteness (in the reader) and that M is positive definite
    /// (by factorising it).
    pub fn import(
        name: &str,
        mass: &Path,
        stiffness: &Path,
        damping: Option<&Path>,
        nodes: Option<&Path>,
    ) -> Result<Self, HousingError> {
        let m = read_matrix(mass)?;
        let k = read_matrix(stiffness)?;
        let b = damping.map(read_matrix).transpose()?;
        let label = |p: &Path| p.display().to_string();
        let (ml, kl) = (label(mass), label(stiffness));
        let bl = damping.map(label);
        let n = gearvib_mtx::validate_pair((&ml, &m), (&kl, &k), b.as_ref().zip(bl.as_deref()).map(|(b, l)| (l, b)))?;
        let table = nodes.map(|p| NodeTable::read_file(p, Some(n))).transpose()?;
        if let Some(t) = &table {
            t.check_against(n)?;
        }
        let mass_matrix = faer_from_triplets(n, &m.to_full_triplets());
        if mass_matrix.sp_cholesky(Side::Lower).is_err() {
            return Err(HousingError::MassNotPositiveDefinite { file: ml });
        }
        Ok(Self {
            name: name.to_string(),
            source: ml,
            mass: mass_matrix,
            stiffness: faer_from_triplets(n, &k.to_full_triplets()),
            damping: b.map(|b| faer_from_triplets(n, &b.to_full_triplets())),
            structural_damping: StructuralDamping::None,
            nodes: table
                .map(|t| {
                    t.nodes().iter().map(|n| HousingNode { id: n.id, position: n.position, dofs: n.dofs }).collect()
                })
                .unwrap_or_default(),
            seats: Vec::new(),
        })
    }

    /// Adds a seat at one node (its DOF become the seat's).
    pub fn add_node_seat(&mut self, name: &str, id: u64) -> Result<(), HousingError> {
        let node = self.node(id, &format!("bearing seat `{name}`"))?.clone();
        self.seats.push(NamedSeat { name: name.into(), link: SeatLink::single_node(node.position, node.dofs) });
        Ok(())
    }

    /// Adds an RBE3 seat on the nodes lying on a circle of `radius` about the axis through
    /// `center` parallel to z, within the wall (|z − z_c| ≤ `half_width`) and within 2 % of the
    /// radius (FE bores are polygons with their nodes on the circle).
    pub fn add_ring_seat(
        &mut self,
        name: &str,
        center: [f64; 3],
        radius: f64,
        half_width: f64,
    ) -> Result<(), HousingError> {
        if self.nodes.is_empty() {
            return Err(HousingError::NodesRequired(format!("bearing seat `{name}`")));
        }
        let mut ring = Vec::new();
        let mut nearest = f64::INFINITY;
        for n in &self.nodes {
            let (dx, dy) = (n.position[0] - center[0], n.position[1] - center[1]);
            let r = (dx * dx + dy * dy).sqrt();
            if (n.position[2] - center[2]).abs() > half_width {
                continue;
            }
            nearest = nearest.min((r - radius).abs());
            if (r - radius).abs() <= 0.02 * radius {
                if let [Some(x), Some(y), Some(z), ..] = n.dofs {
                    ring.push(RingNode { dofs: [x, y, z], position: n.position, weight: 1.0 });
                }
            }
        }
        if ring.is_empty() {
            return Err(HousingError::EmptyRing { seat: name.into(), center, radius, nearest });
        }
        let link = SeatLink::ring(center, &ring).map_err(|source| HousingError::Seat { seat: name.into(), source })?;
        self.seats.push(NamedSeat { name: name.into(), link });
        Ok(())
    }

    /// Adds a spring and damper to the frame (translational and, where the node has them,
    /// rotational DOF): the stiffness goes into K, the damping into the damping matrix (created
    /// when the housing has none), each on the diagonal of the node's DOF.
    pub fn add_support(&mut self, id: u64, stiffness: [f64; 6], damping: [f64; 6]) -> Result<(), HousingError> {
        let node = self.node(id, "housing support")?.clone();
        let n = self.dof_count();
        let diagonal = |values: &[f64; 6]| -> Vec<(usize, f64)> {
            values.iter().enumerate().filter_map(|(c, &v)| node.dofs[c].filter(|_| v != 0.0).map(|d| (d, v))).collect()
        };
        let (k, c) = (diagonal(&stiffness), diagonal(&damping));
        if !k.is_empty() {
            self.stiffness = add_diagonal(&self.stiffness, &k);
        }
        if !c.is_empty() {
            self.damping = Some(match &self.damping {
                Some(b) => add_diagonal(b, &c),
                None => add_diagonal(&SparseColMat::try_new_from_triplets(n, n, &[]).expect("empty"), &c),
            });
        }
        Ok(())
    }

    /// The node with this id, or the node nearest to a position.
    pub fn node(&self, id: u64, what: &str) -> Result<&HousingNode, HousingError> {
        self.nodes.iter().find(|n| n.id == id).ok_or_else(|| HousingError::UnknownNode {
            what: what.into(),
            id,
            first: self.nodes.iter().map(|n| n.id).min().unwrap_or(0),
            last: self.nodes.iter().map(|n| n.id).max().unwrap_or(0),
        })
    }

    pub fn nearest_node(&self, position: [f64; 3]) -> Option<&HousingNode> {
        let d2 = |n: &HousingNode| (0..3).map(|c| (n.position[c] - position[c]).powi(2)).sum::<f64>();
        self.nodes.iter().min_by(|a, b| d2(a).total_cmp(&d2(b)))
    }

    /// The `count` lowest modes, from the cache when possible.
    pub fn reduce(&self, count: usize, cache: Option<&ModeCache>) -> Result<HousingModes, SparseEigenError> {
        self.reduce_observed(count, cache, &mut |_| {})
    }

    /// [`HousingSubsystem::reduce`], telling `observer` how far the block Lanczos solver has
    /// got (crate::modal::sparse::lowest_modes_observed; nothing on a cache hit).
    pub fn reduce_observed(
        &self,
        count: usize,
        cache: Option<&ModeCache>,
        observer: &mut dyn FnMut(&crate::modal::sparse::LanczosProgress),
    ) -> Result<HousingModes, SparseEigenError> {
        let n = self.dof_count();
        crate::resources::require(
            format!("{count} modes of the housing `{}` ({n} DOF, block Lanczos)", self.name),
            crate::resources::lanczos_bytes(n, count).saturating_add(crate::resources::sparse_housing_bytes(n)),
        )?;
        let options = SparseEigenOptions::new(count);
        let start = std::time::Instant::now();
        let (modes, outcome) = match cache {
            Some(c) => {
                c.lowest_modes_observed(self.stiffness.as_ref(), self.mass.as_ref(), &options, &self.name, observer)?
            }
            None => (
                crate::modal::sparse::lowest_modes_observed(
                    self.stiffness.as_ref(),
                    self.mass.as_ref(),
                    &options,
                    &self.name,
                    observer,
                )?,
                CacheOutcome::Uncached("caching is off".into()),
            ),
        };
        Ok(HousingModes { modes, cache: outcome, seconds: start.elapsed().as_secs_f64() })
    }

    /// Writes `mass.mtx`, `stiffness.mtx` (supports included), `damping.mtx` if any, and
    /// `nodes.csv` to `dir`: readable back by [`HousingSubsystem::import`] and by other tools.
    pub fn export(&self, dir: &Path) -> Result<Vec<PathBuf>, HousingError> {
        std::fs::create_dir_all(dir)
            .map_err(|e| HousingError::Export { path: dir.to_path_buf(), message: e.to_string() })?;
        let header = format!("gearvib {} housing `{}` ({})", env!("CARGO_PKG_VERSION"), self.name, self.source);
        let mut written = Vec::new();
        let mut files = vec![("mass.mtx", &self.mass), ("stiffness.mtx", &self.stiffness)];
        if let Some(b) = &self.damping {
            files.push(("damping.mtx", b));
        }
        for (file, matrix) in files {
            let path = dir.join(file);
            gearvib_mtx::write_matrix_market_file(
                &path,
                &to_mtx(matrix),
                &[&header, "SI units: kg, N/m (lower triangle)"],
            )?;
            written.push(path);
        }
        if !self.nodes.is_empty() {
            let table = NodeTable::new(
                self.nodes.iter().map(|n| gearvib_mtx::Node { id: n.id, position: n.position, dofs: n.dofs }).collect(),
            )?;
            let path = dir.join("nodes.csv");
            table.write_file(&path, &[&header, "positions in m; DOF columns are 1-based matrix rows"])?;
            written.push(path);
        }
        Ok(written)
    }
}
