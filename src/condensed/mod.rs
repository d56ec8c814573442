//! The condensed model of eq. (14)–(15): the subsystems in their own modal coordinates,
//! `q_s = ᵐV_s x_s`, stacked into `x`, joined by couplings that act at endpoints (a shaft node,
//! a gear's own rotation, a housing seat).
//!
//! This module builds the **linear** part: `Λ`, `B = diag(V_sᵀ B_s V_s)` (plus modal damping
//! ratios), `G = diag((ω_s/ω₀) V_sᵀ G_s V_s)`, and the coupling matrices `Vᵀ(K_B + K_G)V`,
//! `Vᵀ(B_B + B_G)V` of linear (or linearised) couplings. An [`Endpoint`] holds only the rows of
//! V at one point (6 × m_s): everything the coupling forces need, so the right-hand side never
//! touches a full mode shape.
//!
//! Architecture invariant: nothing here knows what a gear or a bearing is; couplings arrive as
//! endpoint pairs with 6×6 stiffness/damping, or as scalar coupling rows (a mesh's `c_z`).

pub mod excitation;
pub mod gearbox;

use crate::housing::seat::SeatLink;
use crate::modal::sparse::SparseModes;
use crate::modal::ModalBasis;
use crate::subsystem::{StructuralDamping, Subsystem};
use faer::sparse::SparseColMat;
use faer::Mat;

/// One subsystem's block of the condensed coordinates.
#[derive(Debug, Clone)]
pub struct ModalBlock {
    pub name: String,
    /// First index of this block in x.
    pub offset: usize,
    /// λ = ω² of the retained modes, rad²/s².
    pub eigenvalues: Vec<f64>,
    /// Mass-normalised mode shapes (n_s × m_s).
    pub vectors: Mat<f64>,
}

impl ModalBlock {
    pub fn count(&self) -> usize {
        self.eigenvalues.len()
    }

    /// Highest retained frequency, Hz (the validity limit of the condensed model).
    pub fn highest_frequency_hz(&self) -> f64 {
        self.eigenvalues.last().map_or(0.0, |l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
    }
}

/// The rows of V at one point: the point's 6 DOF `[ux, uy, uz, rx, ry, rz]` as linear functions
/// of its block's modal coordinates (a missing DOF has a zero row).
#[derive(Debug, Clone)]
pub struct Endpoint {
    pub block: usize,
    pub offset: usize,
    /// 6 × m_s.
    pub rows: Mat<f64>,
    /// The same rows, row-major and contiguous, for the right-hand side's dot products.
    flat: Vec<f64>,
}

impl Endpoint {
    pub fn new(block: usize, offset: usize, rows: Mat<f64>) -> Self {
        let m = rows.ncols();
        let flat = (0..6).flat_map(|c| (0..m).map(move |j| (c, j))).map(|(c, j)| rows[(c, j)]).collect();
        Self { block, offset, rows, flat }
    }

    fn row(&self, c: usize) -> &[f64] {
        let m = self.rows.ncols();
        &self.flat[c * m..(c + 1) * m]
    }

    /// The point's displacement for condensed coordinates `x`.
    pub fn displacement(&self, x: &[f64]) -> [f64; 6] {
        let xs = &x[self.offset..self.offset + self.rows.ncols()];
        std::array::from_fn(|c| dot(self.row(c), xs))
    }

    /// The point's translations only (what a bearing needs).
    pub fn translation(&self, x: &[f64]) -> [f64; 3] {
        let xs = &x[self.offset..self.offset + self.rows.ncols()];
        std::array::from_fn(|c| dot(self.row(c), xs))
    }

    /// Adds `scale·Rᵀf` for a 6-component generalised force (forces and moments).
    pub fn add_force6(&self, f: &[f64; 6], scale: f64, out: &mut [f64]) {
        let m = self.rows.ncols();
        for (c, &fc) in f.iter().enumerate() {
            if fc == 0.0 {
                continue;
            }
            let (row, a) = (self.row(c), scale * fc);
            for (o, r) in out[self.offset..self.offset + m].iter_mut().zip(row) {
                *o += a * r;
            }
        }
    }

    /// The translations of x and of v in one pass over the rows (the bearings need both).
    #[inline]
    pub fn translation_pair(&self, x: &[f64], v: &[f64]) -> ([f64; 3], [f64; 3]) {
        let m = self.rows.ncols();
        let (xs, vs) = (&x[self.offset..self.offset + m], &v[self.offset..self.offset + m]);
        let (r0, r1, r2) = (self.row(0), self.row(1), self.row(2));
        // Two lanes per sum (one SSE2 register each; six independent sums hide the addition
        // latency, and 12 accumulators fit the 16 registers without spilling). Lane l sums
        // the terms j ≡ l (mod 2), each sum its own register: written over pairs of
        // components, the compiler keeps the lanes apart instead of shuffling pairs of
        // different sums together (which cost a third of the time in shuffles).
        let mut acc = [[0.0f64; 2]; 6];
        let pairs = r0
            .chunks_exact(2)
            .zip(r1.chunks_exact(2))
            .zip(r2.chunks_exact(2))
            .zip(xs.chunks_exact(2).zip(vs.chunks_exact(2)));
        for (((a, b), c), (xj, vj)) in pairs {
            for l in 0..2 {
                acc[0][l] += a[l] * xj[l];
                acc[1][l] += b[l] * xj[l];
                acc[2][l] += c[l] * xj[l];
                acc[3][l] += a[l] * vj[l];
                acc[4][l] += b[l] * vj[l];
                acc[5][l] += c[l] * vj[l];
            }
        }
        let chunks = m / 2;
        let mut sums: [f64; 6] = std::array::from_fn(|c| acc[c][0] + acc[c][1]);
        for j in 2 * chunks..m {
            let (xj, vj) = (xs[j], vs[j]);
            sums[0] += r0[j] * xj;
            sums[1] += r1[j] * xj;
            sums[2] += r2[j] * xj;
            sums[3] += r0[j] * vj;
            sums[4] += r1[j] * vj;
            sums[5] += r2[j] * vj;
        }
        ([sums[0], sums[1], sums[2]], [sums[3], sums[4], sums[5]])
    }

    /// `out += scale · R_tᵀ f`: a force `f` on the point's translations as generalised forces.
    pub fn add_translation_force(&self, f: [f64; 3], scale: f64, out: &mut [f64]) {
        let m = self.rows.ncols();
        let (r0, r1, r2) = (self.row(0), self.row(1), self.row(2));
        let (a, b, c) = (scale * f[0], scale * f[1], scale * f[2]);
        for (j, o) in out[self.offset..self.offset + m].iter_mut().enumerate() {
            *o += a * r0[j] + b * r1[j] + c * r2[j];
        }
    }
}

/// A scalar measure of the motion, `d = Σ c_k x_k` (a mesh's gearing deformation), stored per
/// block as dense pieces.
#[derive(Debug, Clone, Default)]
pub struct CouplingRow {
    /// (offset, coefficients) pieces; blocks do not overlap.
    pub pieces: Vec<(usize, Vec<f64>)>,
}

impl CouplingRow {
    /// `d = wᵀ u_a − wᵀ u_b` for 6-vectors `w_a` at `a` and `w_b` at `b` (the mesh's δ_i, δ_j).
    pub fn from_endpoints(a: &Endpoint, w_a: &[f64; 6], b: &Endpoint, w_b: &[f64; 6]) -> Self {
        let piece = |e: &Endpoint, w: &[f64; 6], sign: f64| -> (usize, Vec<f64>) {
            let m = e.rows.ncols();
            (e.offset, (0..m).map(|j| sign * (0..6).map(|c| w[c] * e.rows[(c, j)]).sum::<f64>()).collect())
        };
        let (pa, pb) = (piece(a, w_a, 1.0), piece(b, w_b, -1.0));
        if pa.0 == pb.0 {
            let merged = pa.1.iter().zip(&pb.1).map(|(x, y)| x + y).collect();
            return Self { pieces: vec![(pa.0, merged)] };
        }
        Self { pieces: vec![pa, pb] }
    }

    /// `target += scale · c cᵀ`: a scalar coupling `scale·d` on `d = c·x` in an m × m operator.
    pub fn add_outer_product(&self, scale: f64, target: &mut Mat<f64>) {
        for (oi, ci) in &self.pieces {
            for (oj, cj) in &self.pieces {
                for (i, a) in ci.iter().enumerate() {
                    for (j, b) in cj.iter().enumerate() {
                        target[(oi + i, oj + j)] += scale * a * b;
                    }
                }
            }
        }
    }

    pub fn value(&self, x: &[f64]) -> f64 {
        self.pieces.iter().map(|(o, c)| dot(c, &x[*o..*o + c.len()])).sum()
    }
}

/// A 6-DOF spring/damper between an endpoint and another one (or the ground).
type Spring6 = (Endpoint, Option<Endpoint>, [[f64; 6]; 6], [[f64; 6]; 6]);

/// Collects modal blocks and linear couplings.
#[derive(Debug, Clone, Default)]
pub struct CondensedBuilder {
    blocks: Vec<ModalBlock>,
    // Per block: modal damping and modal gyroscopic matrices (m_s × m_s).
    block_damping: Vec<Mat<f64>>,
    block_gyroscopic: Vec<Mat<f64>>,
    // Linear couplings, applied at `build` when the size is known.
    springs: Vec<Spring6>,
    scalars: Vec<(CouplingRow, f64, f64)>,
}

/// The linear part of eq. (14): `ẍ + (D + ω₀G) ẋ + K x = …`.
#[derive(Debug, Clone)]
pub struct CondensedLinear {
    pub blocks: Vec<ModalBlock>,
    /// Λ + Vᵀ(K_B + K_G)V (m × m).
    pub stiffness: Mat<f64>,
    /// B + Vᵀ(B_B + B_G)V (m × m).
    pub damping: Mat<f64>,
    /// G of eq. (15), per unit speed of the driving shaft (m × m).
    pub gyroscopic: Mat<f64>,
}

impl CondensedLinear {
    pub fn size(&self) -> usize {
        self.stiffness.nrows()
    }
}

impl CondensedBuilder {
    pub fn new() -> Self {
        Self::default()
    }

    /// First index of block `block` in x.
    pub fn block_offset(&self, block: usize) -> usize {
        self.blocks[block].offset
    }

    fn next_offset(&self) -> usize {
        self.blocks.last().map_or(0, |b| b.offset + b.count())
    }

    /// A dense subsystem (shaft, body) with its modal basis: Λ, `VᵀBV` plus the modal damping
    /// ratios `2ζ_kω_k` of elastic modes, and `VᵀGV` (G already carries ω_s/ω₀, eq. 15).
    pub fn add_dense(&mut self, subsystem: &Subsystem, basis: &ModalBasis) -> usize {
        let v = &basis.vectors;
        let mut damping = v.transpose() * &subsystem.damping * v;
        if let Some(ratios) = subsystem.modal_damping_ratios.as_ref().filter(|r| !r.is_empty()) {
            for (k, mode) in basis.modes.iter().enumerate().skip(basis.rigid_body_count) {
                let zeta = ratios[(k - basis.rigid_body_count).min(ratios.len() - 1)];
                damping[(k, k)] += 2.0 * zeta * mode.eigenvalue.max(0.0).sqrt();
            }
        }
        let gyroscopic = v.transpose() * &subsystem.gyroscopic * v;
        let block = ModalBlock {
            name: subsystem.name.clone(),
            offset: self.next_offset(),
            eigenvalues: basis.modes.iter().map(|m| if m.frequency_hz == 0.0 { 0.0 } else { m.eigenvalue }).collect(),
            vectors: v.clone(),
        };
        self.blocks.push(block);
        self.block_damping.push(damping);
        self.block_gyroscopic.push(gyroscopic);
        self.blocks.len() - 1
    }

    /// A sparse subsystem (housing) with its lowest modes: `VᵀBV` of its damping matrix, if
    /// any (an imported one and the supports' dampers), plus its structural damping in the
    /// retained modes — `2ζ_kω_k` for modal ratios, `α + βω_k²` for Rayleigh damping, which is
    /// `Vᵀ(αM + βK)V` exactly because the modes are mass-normalised (`VᵀMV = I`, `VᵀKV = Λ`)
    /// and so needs neither a matrix product nor the matrices. A stator has no gyroscopic term
    /// (ω = 0).
    pub fn add_sparse(
        &mut self,
        name: &str,
        modes: &SparseModes,
        damping: Option<&SparseColMat<usize, f64>>,
        structural: &StructuralDamping,
    ) -> usize {
        let m = modes.eigenvalues.len();
        let mut damping = match damping {
            Some(b) => {
                let bv = b.as_ref() * modes.vectors.as_ref();
                modes.vectors.transpose() * bv
            }
            None => Mat::zeros(m, m),
        };
        for (k, &lambda) in modes.eigenvalues.iter().enumerate() {
            // λ of a rigid-body mode (a housing without supports) is round-off around 0: no
            // stiffness-proportional or modal damping (αM still damps its absolute velocity).
            let lambda = lambda.max(0.0);
            damping[(k, k)] += match structural {
                StructuralDamping::None => 0.0,
                StructuralDamping::Proportional { alpha, beta } => alpha + beta * lambda,
                StructuralDamping::Modal { ratios } if !ratios.is_empty() => {
                    2.0 * ratios[k.min(ratios.len() - 1)] * lambda.sqrt()
                }
                StructuralDamping::Modal { .. } => 0.0,
            };
        }
        self.blocks.push(ModalBlock {
            name: name.into(),
            offset: self.next_offset(),
            eigenvalues: modes.eigenvalues.clone(),
            vectors: modes.vectors.clone(),
        });
        self.block_damping.push(damping);
        self.block_gyroscopic.push(Mat::zeros(m, m));
        self.blocks.len() - 1
    }

    /// The endpoint at the given DOF of block `block` (e.g. a shaft node's 6 DOF; the rz of a
    /// free-rotating gear is its own DOF).
    pub fn node_endpoint(&self, block: usize, dofs: [Option<usize>; 6]) -> Endpoint {
        let b = &self.blocks[block];
        let mut rows = Mat::<f64>::zeros(6, b.count());
        for (c, d) in dofs.iter().enumerate() {
            if let Some(d) = d {
                for j in 0..b.count() {
                    rows[(c, j)] = b.vectors[(*d, j)];
                }
            }
        }
        Endpoint::new(block, b.offset, rows)
    }

    /// The endpoint of a bearing seat on block `block` (RBE3 average of its ring).
    pub fn seat_endpoint(&self, block: usize, link: &SeatLink) -> Endpoint {
        let b = &self.blocks[block];
        let mut rows = Mat::<f64>::zeros(6, b.count());
        for (c, terms) in link.rows.iter().enumerate() {
            for &(d, a) in terms {
                for j in 0..b.count() {
                    rows[(c, j)] += a * b.vectors[(d, j)];
                }
            }
        }
        Endpoint::new(block, b.offset, rows)
    }

    /// A linear spring/damper on the relative motion `u_a − u_b` (or `u_a` against the
    /// ground), 6×6 matrices in the point DOF order.
    pub fn add_spring(&mut self, a: Endpoint, b: Option<Endpoint>, stiffness: [[f64; 6]; 6], damping: [[f64; 6]; 6]) {
        self.springs.push((a, b, stiffness, damping));
    }

    /// A scalar coupling `k d² / 2` with `d = row · x` (a mesh at its mean stiffness, eq. 6).
    pub fn add_scalar(&mut self, row: CouplingRow, stiffness: f64, damping: f64) {
        self.scalars.push((row, stiffness, damping));
    }

    /// The linear operator without the scalar couplings (meshes), kept in its structure for
    /// the right-hand side: see [`StructuredLinear`].
    pub fn structured(&self, omega0: f64) -> StructuredLinear {
        let blocks = self
            .blocks
            .iter()
            .zip(&self.block_damping)
            .zip(&self.block_gyroscopic)
            .map(|((b, d), g)| {
                let n = b.count();
                let off_diagonal = |a: &Mat<f64>| (0..n).any(|i| (0..n).any(|j| i != j && a[(i, j)] != 0.0));
                let dense = off_diagonal(d) || off_diagonal(g);
                let mut op = BlockOperator {
                    offset: b.offset,
                    stiffness: b.eigenvalues.clone(),
                    own_damping: d.clone(),
                    gyroscopic: g.clone(),
                    damping: if dense {
                        BlockDamping::Dense(vec![0.0; n * n])
                    } else {
                        BlockDamping::Diagonal(vec![0.0; n])
                    },
                };
                op.set_speed(omega0);
                op
            })
            .collect();
        StructuredLinear { blocks, springs: self.springs.clone() }
    }

    pub fn build(self) -> CondensedLinear {
        let m = self.next_offset();
        let mut stiffness = Mat::<f64>::zeros(m, m);
        let mut damping = Mat::<f64>::zeros(m, m);
        let mut gyroscopic = Mat::<f64>::zeros(m, m);
        for ((b, d), g) in self.blocks.iter().zip(&self.block_damping).zip(&self.block_gyroscopic) {
            for i in 0..b.count() {
                stiffness[(b.offset + i, b.offset + i)] += b.eigenvalues[i];
                for j in 0..b.count() {
                    damping[(b.offset + i, b.offset + j)] += d[(i, j)];
                    gyroscopic[(b.offset + i, b.offset + j)] += g[(i, j)];
                }
            }
        }
        for (a, b, k, c) in &self.springs {
            // Relative displacement u = R_a x_a − R_b x_b: K += Rᵀ k R over the stacked R.
            let mut parts: Vec<(usize, Mat<f64>)> = vec![(a.offset, a.rows.clone())];
            if let Some(b) = b {
                parts.push((b.offset, -&b.rows));
            }
            for (oi, ri) in &parts {
                for (oj, rj) in &parts {
                    for (target, mat) in [(&mut stiffness, k), (&mut damping, c)] {
                        let km = Mat::from_fn(6, 6, |p, q| mat[p][q]);
                        let block = ri.transpose() * (&km * rj);
                        for i in 0..block.nrows() {
                            for j in 0..block.ncols() {
                                target[(oi + i, oj + j)] += block[(i, j)];
                            }
                        }
                    }
                }
            }
        }
        for (row, k, c) in &self.scalars {
            row.add_outer_product(*k, &mut stiffness);
            row.add_outer_product(*c, &mut damping);
        }
        CondensedLinear { blocks: self.blocks, stiffness, damping, gyroscopic }
    }
}

/// The damping of one modal block: diagonal (modal or Rayleigh damping, no gyroscopic
/// coupling) or dense (gyroscopic term, damping from a file).
#[derive(Debug, Clone)]
enum BlockDamping {
    Diagonal(Vec<f64>),
    /// Column-major n × n.
    Dense(Vec<f64>),
}

#[derive(Debug, Clone)]
struct BlockOperator {
    offset: usize,
    /// Λ of the block (its modal stiffness is diagonal).
    stiffness: Vec<f64>,
    /// The block's own damping and speed-weighted gyroscopic matrix, kept for speed changes.
    own_damping: Mat<f64>,
    gyroscopic: Mat<f64>,
    /// D + ω₀G as applied.
    damping: BlockDamping,
}

impl BlockOperator {
    fn set_speed(&mut self, omega0: f64) {
        let (d, g) = (&self.own_damping, &self.gyroscopic);
        match &mut self.damping {
            BlockDamping::Diagonal(v) => {
                for (i, vi) in v.iter_mut().enumerate() {
                    *vi = d[(i, i)] + omega0 * g[(i, i)];
                }
            }
            BlockDamping::Dense(v) => {
                let n = d.nrows();
                for j in 0..n {
                    for i in 0..n {
                        v[j * n + i] = d[(i, j)] + omega0 * g[(i, j)];
                    }
                }
            }
        }
    }
}

/// The linear condensed operator by its structure: each subsystem's modal block (diagonal
/// stiffness Λ, damping and ω₀G per block) and the linear springs between subsystems through
/// their endpoint rows. Applying it costs O(m + Σ m_b² over gyroscopic blocks + 6·rows per
/// spring) instead of the O(m²) of the assembled matrices — the dense K and D are coupled
/// everywhere only through low-rank coupling terms, which the right-hand side evaluates at
/// their endpoints anyway.
#[derive(Debug, Clone)]
pub struct StructuredLinear {
    blocks: Vec<BlockOperator>,
    springs: Vec<Spring6>,
}

impl StructuredLinear {
    /// The blocks' damping at another driving speed ω₀ (the gyroscopic part scales with it).
    pub fn set_speed(&mut self, omega0: f64) {
        for b in &mut self.blocks {
            b.set_speed(omega0);
        }
    }

    /// `out −= K_s x + D_s v` (allocation-free).
    pub fn subtract(&self, x: &[f64], v: &[f64], out: &mut [f64]) {
        for b in &self.blocks {
            let n = b.stiffness.len();
            let (xs, vs) = (&x[b.offset..b.offset + n], &v[b.offset..b.offset + n]);
            let o = &mut out[b.offset..b.offset + n];
            for ((oi, l), xi) in o.iter_mut().zip(&b.stiffness).zip(xs) {
                *oi -= l * xi;
            }
            match &b.damping {
                BlockDamping::Diagonal(d) => {
                    for ((oi, di), vi) in o.iter_mut().zip(d).zip(vs) {
                        *oi -= di * vi;
                    }
                }
                BlockDamping::Dense(d) => dense_subtract(d, vs, o),
            }
        }
        for (a, b, k, c) in &self.springs {
            let (mut u, mut w) = (a.displacement(x), a.displacement(v));
            if let Some(b) = b {
                let (ub, wb) = (b.displacement(x), b.displacement(v));
                for i in 0..6 {
                    u[i] -= ub[i];
                    w[i] -= wb[i];
                }
            }
            let f: [f64; 6] = std::array::from_fn(|i| (0..6).map(|j| k[i][j] * u[j] + c[i][j] * w[j]).sum());
            a.add_force6(&f, -1.0, out);
            if let Some(b) = b {
                b.add_force6(&f, 1.0, out);
            }
        }
    }
}

/// Rows per register block of [`dense_subtract`]: eight accumulators (four SSE2 registers).
const DENSE_ROWS: usize = 8;

/// `o −= D v` for a column-major n × n `D`, each `o_i` reduced over the columns in order
/// `j = 0, 1, …` (the same sums, bit for bit, as a column-by-column update) but held in
/// registers for a block of [`DENSE_ROWS`] rows: a column-by-column update loads and stores
/// all of `o` once per column, and that load–store traffic was the block's whole cost.
#[inline]
fn dense_subtract(d: &[f64], v: &[f64], o: &mut [f64]) {
    let n = v.len();
    debug_assert!(d.len() == n * n && o.len() == n);
    let full = n / DENSE_ROWS * DENSE_ROWS;
    for i0 in (0..full).step_by(DENSE_ROWS) {
        let ob: &mut [f64; DENSE_ROWS] = (&mut o[i0..i0 + DENSE_ROWS]).try_into().expect("block of rows");
        let mut acc = *ob;
        for (col, &vj) in d.chunks_exact(n).zip(v) {
            let c: &[f64; DENSE_ROWS] = col[i0..i0 + DENSE_ROWS].try_into().expect("block of rows");
            for (a, &dij) in acc.iter_mut().zip(c) {
                *a -= dij * vj;
            }
        }
        *ob = acc;
    }
    for (i, oi) in o.iter_mut().enumerate().skip(full) {
        for (col, &vj) in d.chunks_exact(n).zip(v) {
            *oi -= col[i] * vj;
        }
    }
}

/// `a·b` with eight independent partial sums: a plain `zip().sum()` is one dependent chain of
/// additions (the compiler may not reorder floating-point sums), latency-bound at ~4 cycles per
/// term; eight lanes let it vectorise. The coupling rows (30–100 long) are the right-hand
/// side's hot loop.
#[inline(always)]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    let mut lanes = [0.0f64; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..8 {
            lanes[l] += x[l] * y[l];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (lanes[0] + lanes[4]) + (lanes[1] + lanes[5]) + (lanes[2] + lanes[6]) + (lanes[3] + lanes[7]) + tail
}
