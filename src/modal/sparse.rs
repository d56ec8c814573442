//! The lowest modes of large sparse subsystems (the housing, n ≈ 10⁴–10⁵; SPEC §4).
//!
//! `K v = λ M v` is solved by **block Lanczos in shift-invert mode** with full
//! reorthogonalisation in the M inner product: with `A = K − σM` (σ below the spectrum, so A is
//! positive definite and one sparse Cholesky factorisation serves every step), the operator
//! `T = A⁻¹M` is self-adjoint in ⟨x, y⟩_M and its largest eigenvalues θ = 1/(λ − σ) belong to
//! the lowest λ. A block of b vectors (not one) is carried so that eigenvalues of multiplicity
//! up to b are found together — single-vector restarted Lanczos can silently return an
//! eigenvalue once where it has multiplicity 2 or 3 (symmetric housings).
//!
//! Nothing is trusted blindly: every returned mode has its relative residual
//! `‖K v − λ M v‖ / ‖K v‖` computed explicitly, and a **Sturm count** — the number of negative
//! pivots of an LDLᵀ factorisation of `K − σ' M` with σ' just above the highest returned
//! eigenvalue, i.e. the number of eigenvalues below σ' (Sylvester's law of inertia) — confirms
//! that no mode below it was skipped.

use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, supernodal::SupernodalLdltRef, CholeskySymbolicParams, SymbolicCholeskyRaw,
    SymmetricOrdering,
};
use faer::sparse::{SparseColMat, SparseColMatRef, Triplet};
use faer::{Mat, MatRef, Par, Side};

/// Failure of the sparse eigensolver; every message says what to try.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SparseEigenError {
    #[error("sparse matrices of `{label}` have inconsistent sizes: K is {k}×{k}, M is {m}×{m}")]
    SizeMismatch { label: String, k: usize, m: usize },
    #[error(
        "K − σM of `{label}` is not positive definite for σ = {}: the mass matrix is not positive definite or the stiffness matrix has negative eigenvalues; `gearvib housing check` tests the matrix files (a massless DOF, a sign error in the export)",
        crate::model::short(*.shift)
    )]
    NotPositiveDefinite { label: String, shift: f64 },
    #[error(
        "the LDLᵀ factorisation of K − σ'M of `{label}` for the Sturm check failed at σ' = {} rad²/s² (an eigenvalue right at the shift, or matrices scaled beyond the floating-point range); asking for one mode more or fewer moves the shift (housing.modes in the model, --count of `gearvib housing modes`)",
        crate::model::short(*.shift)
    )]
    SturmFactorization { label: String, shift: f64 },
    #[error(
        "block Lanczos for `{label}` did not converge: {converged} of {wanted} modes below the residual tolerance after a subspace of {subspace} vectors; the subspace grows with the number of modes asked for, so ask for more (housing.modes in the model, --count of `gearvib housing modes`; --max-memory if that exceeds the memory limit) and keep the ones needed, or check the matrices with `gearvib housing check`"
    )]
    NoConvergence { label: String, converged: usize, wanted: usize, subspace: usize },
    #[error(
        "the Sturm count of `{label}` finds {count} eigenvalues below {} rad²/s² but {found} were computed: modes were skipped even with enlarged Lanczos blocks (many repeated eigenvalues, as in a symmetric housing?); ask for a different number of modes (housing.modes in the model, --count of `gearvib housing modes`) so that the cut does not fall inside a group of repeated ones",
        crate::model::short(*.shift)
    )]
    MissedModes { label: String, count: usize, found: usize, shift: f64 },
    #[error("sparse factorisation of `{label}` failed: {message}")]
    Factorization { label: String, message: String },
    /// The request does not fit the memory budget (checked before the Krylov basis exists).
    #[error("{0}")]
    Resources(#[from] crate::resources::ResourceError),
}

/// Default shift as a fraction of −tr(K)/tr(M) (a mean "element frequency" squared): far
/// enough below the structural modes to keep the factorisation well conditioned for a free
/// housing, close enough that the lowest θ = 1/(λ − σ) stay well separated.
const DEFAULT_SHIFT_FRACTION: f64 = 1e-6;

/// Relative width within which eigenvalues count as one multiplet for the Sturm check. Copies of
/// a repeated eigenvalue agree to ~1e-12 once converged; distinct structural eigenvalues closer
/// than 1e-6 are indistinguishable at the residual tolerances used anyway.
const CLUSTER: f64 = 1e-6;

/// Settings of [`lowest_modes`].
#[derive(Debug, Clone, PartialEq)]
pub struct SparseEigenOptions {
    /// Number of lowest modes wanted.
    pub count: usize,
    /// Largest accepted relative residual ‖Kv − λMv‖/‖Kv‖ of a returned mode.
    pub residual_tolerance: f64,
    /// Lanczos block size b: eigenvalues of multiplicity ≤ b are resolved together.
    pub block_size: usize,
    /// Largest Krylov subspace (number of vectors) before giving up.
    pub max_subspace: usize,
    /// Shift σ < 0 of the factorised `K − σM` in rad²/s²; `None` picks
    /// `−1e-6 · tr(K)/tr(M)`, a value well below the structural modes that keeps A well
    /// conditioned even for a free housing (whose K is singular).
    pub shift: Option<f64>,
    /// When the Sturm check finds skipped modes, retry this many times with the block size
    /// doubled (a larger block resolves higher multiplicities) before reporting the error.
    pub retries: usize,
}

impl SparseEigenOptions {
    pub fn new(count: usize) -> Self {
        Self {
            count,
            residual_tolerance: 1e-8,
            block_size: 4,
            max_subspace: (6 * count).max(count + 200),
            shift: None,
            retries: 2,
        }
    }
}

/// How far a reduction has got: what [`lowest_modes_observed`] reports, for a progress display.
///
/// It is cheap to produce (the solver reports only what it computes anyway: at each phase
/// change, after each block of Krylov vectors, and at each Rayleigh–Ritz check, every
/// `max(size/8, 4b)` vectors) and so says only what is known. [`LanczosProgress::fraction`]
/// is the share of wanted modes whose explicit residual is already below the tolerance. It is
/// not the share of the work: block Lanczos converges the lowest modes first at a roughly
/// steady number of Krylov vectors per mode, but each later vector costs more than an earlier
/// one (it is orthogonalised against the whole, growing basis, and the checks grow with it),
/// so a time left proportional to the modes still to converge would be low. The CLI's estimate
/// (src/cli/progress.rs) therefore extrapolates the subspace size still needed and the time's
/// growth with it; the Sturm check at the end costs about one more factorisation of `K − σM`
/// ([`LanczosProgress::factorisation_seconds`] measures the first).
#[derive(Debug, Clone, PartialEq)]
pub struct LanczosProgress {
    pub phase: LanczosPhase,
    /// Modes wanted (`options.count`, at most the matrix size).
    pub wanted: usize,
    /// Modes below the residual tolerance at the latest check: never fewer than at an earlier
    /// check of the same attempt; `wanted` once the phase is [`LanczosPhase::Done`].
    pub converged: usize,
    /// Krylov vectors so far and the most this attempt may use.
    pub subspace: usize,
    /// Rayleigh–Ritz checks so far (each one updates `converged`), and the subspace size of
    /// the next one: the iteration can end only at a check.
    pub checks: usize,
    pub next_check: usize,
    pub max_subspace: usize,
    /// 0 for the first attempt; a retry (the Sturm check found skipped modes, the block grows)
    /// starts the iteration again, and its progress with it.
    pub attempt: usize,
    /// Wall time of the factorisation of `K − σM` of this attempt, s (0 until it is done).
    pub factorisation_seconds: f64,
}

/// The phases of a reduction, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum LanczosPhase {
    /// Factorising `K − σM` (sparse Cholesky), once per attempt.
    Factorising,
    /// Growing the Krylov basis; `converged` is updated at each Rayleigh–Ritz check.
    Iterating,
    /// The LDLᵀ factorisation of the Sturm count.
    SturmCheck,
    /// Every wanted mode converged and checked.
    Done,
}

impl LanczosProgress {
    /// Share of the wanted modes converged (see the type's docs), 0 to 1; 1 once all have
    /// converged (the Sturm check may still be running) and when done.
    pub fn fraction(&self) -> f64 {
        match self.phase {
            LanczosPhase::Done => 1.0,
            _ if self.wanted == 0 => 0.0,
            _ => (self.converged as f64 / self.wanted as f64).min(1.0),
        }
    }
}

/// The lowest modes of a sparse subsystem with their quality figures.
#[derive(Debug, Clone)]
pub struct SparseModes {
    /// λ = ω², ascending, rad²/s².
    pub eigenvalues: Vec<f64>,
    /// Mass-normalised mode shapes, one per column.
    pub vectors: Mat<f64>,
    /// ‖K v − λ M v‖ / ‖K v‖ of each mode (‖M v‖·|λ| scale for rigid-body modes, where Kv ≈ 0).
    pub residuals: Vec<f64>,
    /// σ' of the Sturm check and the number of eigenvalues below it (the returned modes plus any
    /// further copies of the highest one, which were converged and checked too).
    pub sturm_shift: f64,
    pub sturm_count: usize,
    /// Number of Lanczos vectors used and of factorisations done.
    pub subspace_size: usize,
}

impl SparseModes {
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.eigenvalues.iter().map(|l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)).collect()
    }
}

/// y = A x for a sparse symmetric matrix stored with both triangles (CSC).
fn sp_mul(a: SparseColMatRef<'_, usize, f64>, x: MatRef<'_, f64>) -> Mat<f64> {
    let mut y = Mat::<f64>::zeros(a.nrows(), x.ncols());
    let (cp, ri, v) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
    for c in 0..x.ncols() {
        let xc = x.col(c);
        let yc = y.col_mut(c).try_as_col_major_mut().expect("contiguous column").as_slice_mut();
        for j in 0..a.ncols() {
            let xj = xc[j];
            if xj == 0.0 {
                continue;
            }
            for p in cp[j]..cp[j + 1] {
                yc[ri[p]] += v[p] * xj;
            }
        }
    }
    y
}

/// `K − σM` on the union of both patterns.
fn shifted(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    sigma: f64,
) -> Result<SparseColMat<usize, f64>, String> {
    let mut t = Vec::with_capacity(k.compute_nnz() + m.compute_nnz());
    for (a, scale) in [(k, 1.0), (m, -sigma)] {
        let (cp, ri, v) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
        for j in 0..a.ncols() {
            for p in cp[j]..cp[j + 1] {
                t.push(Triplet::new(ri[p], j, scale * v[p]));
            }
        }
    }
    SparseColMat::try_new_from_triplets(k.nrows(), k.ncols(), &t).map_err(|e| format!("{e:?}"))
}

fn trace(a: SparseColMatRef<'_, usize, f64>) -> f64 {
    let (cp, ri, v) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
    (0..a.ncols()).map(|j| (cp[j]..cp[j + 1]).filter(|&p| ri[p] == j).map(|p| v[p]).sum::<f64>()).sum()
}

/// Number of eigenvalues of `K v = λ M v` below σ: the negative pivots of LDLᵀ(K − σM).
pub fn sturm_count(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    sigma: f64,
    label: &str,
) -> Result<usize, SparseEigenError> {
    let err = || SparseEigenError::SturmFactorization { label: label.to_string(), shift: sigma };
    let a = shifted(k, m, sigma).map_err(|_| err())?;
    let symbolic = factorize_symbolic_cholesky(
        a.symbolic(),
        Side::Lower,
        SymmetricOrdering::Amd,
        CholeskySymbolicParams::default(),
    )
    .map_err(|_| err())?;
    let mut values = vec![0.0f64; symbolic.len_val()];
    let par = Par::Seq;
    let mut mem =
        faer::dyn_stack::MemBuffer::try_new(symbolic.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()))
            .map_err(|_| err())?;
    let stack = faer::dyn_stack::MemStack::new(&mut mem);
    symbolic
        .factorize_numeric_ldlt(
            &mut values,
            a.as_ref(),
            Side::Lower,
            LdltRegularization::default(),
            par,
            stack,
            Default::default(),
        )
        .map_err(|_| err())?;
    let negative = match symbolic.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => {
            let (cp, ri) = (s.col_ptr(), s.row_idx());
            let mut count = 0;
            for j in 0..s.ncols() {
                for p in cp[j]..cp[j + 1] {
                    if ri[p] == j && values[p] < 0.0 {
                        count += 1;
                    }
                }
            }
            count
        }
        SymbolicCholeskyRaw::Supernodal(s) => {
            let ldlt = SupernodalLdltRef::new(s, &values);
            let mut count = 0;
            for sn in 0..s.n_supernodes() {
                let block = ldlt.supernode(sn).val();
                for i in 0..block.ncols() {
                    if block[(i, i)] < 0.0 {
                        count += 1;
                    }
                }
            }
            count
        }
    };
    Ok(negative)
}

/// The growing Krylov basis, preallocated: Q (M-orthonormal), MQ, and Y = A⁻¹MQ, plus the
/// projections T = (MQ)ᵀY = QᵀMA⁻¹MQ and G = YᵀMY maintained block by block, so that a
/// Rayleigh–Ritz step and its residual estimates cost only small dense work.
struct Krylov {
    q: Mat<f64>,
    mq: Mat<f64>,
    y: Mat<f64>,
    t: Mat<f64>,
    g: Mat<f64>,
    size: usize,
}

impl Krylov {
    fn new(n: usize, capacity: usize) -> Self {
        Self {
            q: Mat::zeros(n, capacity),
            mq: Mat::zeros(n, capacity),
            y: Mat::zeros(n, capacity),
            t: Mat::zeros(capacity, capacity),
            g: Mat::zeros(capacity, capacity),
            size: 0,
        }
    }

    /// W ← W − Q(QᵀMW), twice (classical Gram–Schmidt with reorthogonalisation), as two
    /// large matrix products.
    fn orthogonalise(&self, w: &mut Mat<f64>) {
        if self.size == 0 {
            return;
        }
        let q = self.q.subcols(0, self.size);
        let mq = self.mq.subcols(0, self.size);
        for _ in 0..2 {
            let c = mq.transpose() * &*w;
            *w -= q * &c;
        }
    }

    /// Append an M-orthonormal block `w` (with `mw = M w`) and its image `y = A⁻¹ M w`
    /// (`my = M y`), updating T and G.
    fn push(&mut self, w: &Mat<f64>, mw: &Mat<f64>, y: &Mat<f64>, my: &Mat<f64>) {
        let (s, b) = (self.size, w.ncols());
        self.q.subcols_mut(s, b).copy_from(w);
        self.mq.subcols_mut(s, b).copy_from(mw);
        self.y.subcols_mut(s, b).copy_from(y);
        let all = s + b;
        // T[:, new] = (MQ)ᵀ Y_new and T[new, :] = MQ_newᵀ Y; symmetrised on use.
        let col = self.mq.subcols(0, all).transpose() * y;
        let row = mw.transpose() * self.y.subcols(0, all);
        let gcol = self.y.subcols(0, all).transpose() * my;
        for i in 0..all {
            for j in 0..b {
                let tij = 0.5 * (col[(i, j)] + row[(j, i)]);
                self.t[(i, s + j)] = tij;
                self.t[(s + j, i)] = tij;
                self.g[(i, s + j)] = gcol[(i, j)];
                self.g[(s + j, i)] = gcol[(i, j)];
            }
        }
        self.size = all;
    }

    /// Rayleigh–Ritz: the `keep` largest θ with their coefficient vectors, and for each the
    /// Lanczos residual ‖A⁻¹Mv − θv‖_M = √(sᵀGs − θ²) (v = Qs is M-normalised).
    fn ritz(&self, keep: usize) -> Option<(Vec<f64>, Mat<f64>, Vec<f64>)> {
        let k = self.size;
        let t = self.t.submatrix(0, 0, k, k).to_owned();
        let (sv, u) = super::eigen::symmetric_eigen(t.as_ref())?;
        let keep = keep.min(k);
        let order: Vec<usize> = (0..k).rev().take(keep).collect();
        let theta: Vec<f64> = order.iter().map(|&i| sv[i]).collect();
        let mut coeffs = Mat::<f64>::zeros(k, keep);
        for (c, &i) in order.iter().enumerate() {
            coeffs.col_mut(c).copy_from(u.col(i));
        }
        if std::env::var_os("GEARVIB_LANCZOS_TRACE").is_some() {
            let ts = &t * &coeffs;
            let mut worst = 0.0f64;
            for c in 0..keep {
                let r: f64 = (0..k).map(|i| (ts[(i, c)] - theta[c] * coeffs[(i, c)]).powi(2)).sum::<f64>().sqrt();
                worst = worst.max(r / theta[c].abs());
            }
            let smax = sv[k - 1];
            let smin = sv[0];
            eprintln!("ritz: k {k} small-EVD worst relative residual {worst:e}, theta range {smin:e}..{smax:e}");
        }
        let gs = self.g.submatrix(0, 0, k, k) * &coeffs;
        let residual = (0..keep)
            .map(|c| {
                let sgs: f64 = (0..k).map(|i| coeffs[(i, c)] * gs[(i, c)]).sum();
                (sgs - theta[c] * theta[c]).max(0.0).sqrt()
            })
            .collect();
        Some((theta, coeffs, residual))
    }

    fn vectors(&self, coeffs: &Mat<f64>) -> Mat<f64> {
        self.q.subcols(0, self.size) * coeffs
    }
}

/// M-orthonormalise the columns of `w` (already M-orthogonal to the basis) by Cholesky QR in
/// the M inner product, twice for stability; returns M w. Columns that have collapsed (an
/// invariant subspace was found) make the block be replaced by fresh pseudo-random directions.
fn m_orthonormalise(w: &mut Mat<f64>, m: SparseColMatRef<'_, usize, f64>, krylov: &Krylov, seed: &mut u64) -> Mat<f64> {
    let (mut pass, mut refills) = (0, 0);
    while pass < 2 {
        let mw = sp_mul(m, w.as_ref());
        let gram = w.transpose() * &mw;
        let gram = Mat::from_fn(gram.nrows(), gram.ncols(), |i, j| 0.5 * (gram[(i, j)] + gram[(j, i)]));
        let scale = (0..gram.nrows()).map(|i| gram[(i, i)]).fold(0.0f64, f64::max);
        let ok = scale > 0.0 && (0..gram.nrows()).all(|i| gram[(i, i)] > 1e-20 * scale);
        match gram.llt(Side::Lower) {
            Ok(llt) if ok => {
                // W ← W R⁻¹ with Gram = Rᵀ R = L Lᵀ, R = Lᵀ.
                let l = llt.L().to_owned();
                let mut wt = w.transpose().to_owned();
                faer::linalg::triangular_solve::solve_lower_triangular_in_place(l.as_ref(), wt.as_mut(), Par::Seq);
                *w = wt.transpose().to_owned();
                pass += 1;
            }
            _ if refills < 3 => {
                refills += 1;
                refill_random(w, seed);
                krylov.orthogonalise(w);
                pass = 0;
            }
            _ => break,
        }
    }
    sp_mul(m, w.as_ref())
}

fn refill_random(w: &mut Mat<f64>, seed: &mut u64) {
    for j in 0..w.ncols() {
        for i in 0..w.nrows() {
            w[(i, j)] = next_random(seed);
        }
    }
}

/// xorshift64*: reproducible start vectors without a dependency.
fn next_random(seed: &mut u64) -> f64 {
    *seed ^= *seed >> 12;
    *seed ^= *seed << 25;
    *seed ^= *seed >> 27;
    let r = seed.wrapping_mul(0x2545_F491_4F6C_DD1D);
    (r >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

/// The `options.count` lowest eigenpairs of `K v = λ M v` (K symmetric positive
/// semi-definite, M symmetric positive definite, both stored with both triangles).
pub fn lowest_modes(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    options: &SparseEigenOptions,
    label: &str,
) -> Result<SparseModes, SparseEigenError> {
    lowest_modes_observed(k, m, options, label, &mut |_| {})
}

/// [`lowest_modes`], telling `observer` how far it has got ([`LanczosProgress`]): at the start
/// of each phase and at each Rayleigh–Ritz check, last with [`LanczosPhase::Done`] when it
/// succeeds. The observer does not change the result.
pub fn lowest_modes_observed(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    options: &SparseEigenOptions,
    label: &str,
    observer: &mut dyn FnMut(&LanczosProgress),
) -> Result<SparseModes, SparseEigenError> {
    let mut attempt = options.clone();
    let mut retries = options.retries;
    let mut number = 0;
    loop {
        let result = lowest_modes_once(k, m, &attempt, label, &mut |p: &mut LanczosProgress| {
            p.attempt = number;
            observer(p)
        });
        number += 1;
        match result {
            Err(SparseEigenError::MissedModes { count, found, .. }) if retries > 0 => {
                // A block of b vectors resolves multiplicities up to b: grow it by at least the
                // number of copies that were missed.
                retries -= 1;
                attempt.block_size = (2 * attempt.block_size).max(attempt.block_size + count.saturating_sub(found) + 1);
                attempt.max_subspace += attempt.block_size * 8;
            }
            other => return other,
        }
    }
}

fn lowest_modes_once(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    options: &SparseEigenOptions,
    label: &str,
    observer: &mut dyn FnMut(&mut LanczosProgress),
) -> Result<SparseModes, SparseEigenError> {
    let n = k.nrows();
    if k.ncols() != n || m.nrows() != n || m.ncols() != n {
        return Err(SparseEigenError::SizeMismatch { label: label.into(), k: n, m: m.nrows() });
    }
    let wanted = options.count.min(n);
    if wanted == 0 {
        let phase = LanczosPhase::Done;
        observer(&mut LanczosProgress {
            phase,
            wanted,
            converged: 0,
            subspace: 0,
            checks: 0,
            next_check: 0,
            max_subspace: 0,
            attempt: 0,
            factorisation_seconds: 0.0,
        });
        return Ok(SparseModes {
            eigenvalues: vec![],
            vectors: Mat::zeros(n, 0),
            residuals: vec![],
            sturm_shift: 0.0,
            sturm_count: 0,
            subspace_size: 0,
        });
    }
    let b = options.block_size.max(1).min(n);
    let max_subspace = options.max_subspace.max(wanted + 2 * b).min(n);
    let mut progress = LanczosProgress {
        phase: LanczosPhase::Factorising,
        wanted,
        converged: 0,
        subspace: 0,
        checks: 0,
        next_check: 0,
        max_subspace,
        attempt: 0,
        factorisation_seconds: 0.0,
    };
    observer(&mut progress);
    let factorising = std::time::Instant::now();
    let sigma = options.shift.unwrap_or_else(|| -DEFAULT_SHIFT_FRACTION * trace(k) / trace(m).max(f64::MIN_POSITIVE));
    let a = shifted(k, m, sigma).map_err(|message| SparseEigenError::Factorization { label: label.into(), message })?;
    let llt = a
        .sp_cholesky(Side::Lower)
        .map_err(|_| SparseEigenError::NotPositiveDefinite { label: label.into(), shift: sigma })?;
    progress.factorisation_seconds = factorising.elapsed().as_secs_f64();
    progress.phase = LanczosPhase::Iterating;
    observer(&mut progress);

    let mut krylov = Krylov::new(n, max_subspace + b);
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    let mut w = Mat::<f64>::zeros(n, b);
    refill_random(&mut w, &mut seed);
    let mut mw = m_orthonormalise(&mut w, m, &krylov, &mut seed);
    // Ritz residuals in the shift-inverted problem relate to the original one by
    // K v − λ M v = −A r / θ; a Lanczos residual ‖r‖_M/θ a little below the requested
    // tolerance × |λ − σ| is a cheap pre-test before the explicit check on K and M.
    let mut next_check = wanted + 2 * b;
    progress.next_check = next_check.min(max_subspace);
    let result = loop {
        // Next block of the Krylov sequence: Y = A⁻¹ M Q_j.
        let mut y = mw.clone();
        llt.solve_in_place_with_conj(faer::Conj::No, y.as_mut());
        let my = sp_mul(m, y.as_ref());
        krylov.push(&w, &mw, &y, &my);
        let size = krylov.size;
        progress.subspace = size;
        observer(&mut progress);
        let last = size + b > max_subspace;
        if size >= next_check || last {
            next_check = size + (size / 8).max(4 * b);
            progress.next_check = next_check.min(max_subspace);
            if let Some((theta, coeffs, lanczos)) = krylov.ritz(wanted + b + 1) {
                let eigenvalues: Vec<f64> = theta.iter().map(|t| sigma + 1.0 / t).collect();
                // A multiplet cut by `wanted` is taken whole: the Sturm count below cannot
                // tell its copies apart, so all of them must be converged and counted.
                let top = eigenvalues[wanted - 1];
                let target = (wanted
                    + eigenvalues[wanted..].iter().take_while(|&&l| l - top <= CLUSTER * top.abs()).count())
                .min(eigenvalues.len().saturating_sub(1).max(wanted));
                let _ = &lanczos;
                let vectors = krylov.vectors(&coeffs);
                let res = residuals(k, m, &eigenvalues[..target], vectors.as_ref(), sigma);
                let done = res.iter().all(|&r| r <= options.residual_tolerance);
                let conv = res.iter().filter(|&&r| r <= options.residual_tolerance).count();
                if std::env::var_os("GEARVIB_LANCZOS_TRACE").is_some() {
                    eprintln!("lanczos: sigma {sigma:e} size {size}: {conv}/{target} converged");
                }
                // Of the wanted modes (a multiplet taken whole counts up to `wanted`), never
                // fewer than before: a mode's residual can rise again between checks.
                progress.converged = progress.converged.max(conv.min(wanted));
                progress.checks += 1;
                observer(&mut progress);
                if done || last {
                    break (eigenvalues, vectors, res, target, done);
                }
            }
        }
        if last {
            return Err(SparseEigenError::NoConvergence { label: label.into(), converged: 0, wanted, subspace: size });
        }
        // Orthogonalise the new block against the whole basis and normalise it.
        krylov.orthogonalise(&mut y);
        mw = m_orthonormalise(&mut y, m, &krylov, &mut seed);
        w = y;
    };
    let (eigenvalues, vectors, residuals, target, done) = result;
    if !done {
        let converged = residuals.iter().filter(|&&r| r <= options.residual_tolerance).count();
        return Err(SparseEigenError::NoConvergence { label: label.into(), converged, wanted, subspace: krylov.size });
    }

    // Sturm check just above the highest converged eigenvalue (the whole top multiplet).
    let top = eigenvalues[target - 1];
    let sturm_shift = top + CLUSTER * top.abs().max(1e-6 * sigma.abs());
    progress.phase = LanczosPhase::SturmCheck;
    progress.converged = wanted;
    progress.subspace = krylov.size;
    observer(&mut progress);
    let count = sturm_count(k, m, sturm_shift, label)?;
    if count != target {
        return Err(SparseEigenError::MissedModes { label: label.into(), count, found: target, shift: sturm_shift });
    }
    progress.phase = LanczosPhase::Done;
    observer(&mut progress);
    Ok(SparseModes {
        eigenvalues: eigenvalues[..wanted].to_vec(),
        vectors: vectors.subcols(0, wanted).to_owned(),
        residuals: residuals[..wanted].to_vec(),
        sturm_shift,
        sturm_count: count,
        subspace_size: krylov.size,
    })
}

/// ‖K v − λ M v‖ / ‖K v‖ per column. Rigid-body modes have K v ≈ 0; they are measured against
/// |σ|·‖M v‖, the scale of the factorised operator.
fn residuals(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    eigenvalues: &[f64],
    vectors: MatRef<'_, f64>,
    sigma: f64,
) -> Vec<f64> {
    let vectors = vectors.subcols(0, eigenvalues.len());
    let kv = sp_mul(k, vectors);
    let mv = sp_mul(m, vectors);
    (0..eigenvalues.len())
        .map(|j| {
            let (mut r2, mut kv2, mut mv2) = (0.0, 0.0, 0.0);
            for i in 0..vectors.nrows() {
                let r = kv[(i, j)] - eigenvalues[j] * mv[(i, j)];
                r2 += r * r;
                kv2 += kv[(i, j)] * kv[(i, j)];
                mv2 += mv[(i, j)] * mv[(i, j)];
            }
            r2.sqrt() / kv2.sqrt().max(sigma.abs() * mv2.sqrt()).max(f64::MIN_POSITIVE)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The progress a reduction reports: phases in order, the converged count never falling
    /// within an attempt and never above `wanted`, the subspace growing, and a last report of
    /// 100 % — on a spring chain large enough to need several Rayleigh–Ritz checks. Observing
    /// does not change the result (same bits as unobserved).
    #[test]
    fn progress_is_monotonic_and_ends_at_one() {
        let n = 600;
        let (mut tk, mut tm) = (Vec::new(), Vec::new());
        for i in 0..n {
            tk.push(Triplet::new(i, i, 2e4));
            tm.push(Triplet::new(i, i, 1.0 + 0.01 * i as f64));
            if i + 1 < n {
                tk.push(Triplet::new(i, i + 1, -1e4));
                tk.push(Triplet::new(i + 1, i, -1e4));
            }
        }
        let k = SparseColMat::try_new_from_triplets(n, n, &tk).unwrap();
        let m = SparseColMat::try_new_from_triplets(n, n, &tm).unwrap();
        let options = SparseEigenOptions::new(40);
        let mut seen: Vec<LanczosProgress> = Vec::new();
        let observed = lowest_modes_observed(k.as_ref(), m.as_ref(), &options, "chain", &mut |p| seen.push(p.clone()))
            .expect("a spring chain reduces");
        let plain = lowest_modes(k.as_ref(), m.as_ref(), &options, "chain").unwrap();
        assert_eq!(observed.eigenvalues, plain.eigenvalues);

        let checks = seen.iter().map(|p| p.checks).max().unwrap();
        assert!(checks >= 3, "{checks} Rayleigh–Ritz checks: {seen:?}");
        assert_eq!(seen[0].phase, LanczosPhase::Factorising);
        for pair in seen.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            if a.attempt == b.attempt {
                assert!(b.phase >= a.phase, "{a:?} then {b:?}");
                assert!(b.converged >= a.converged && b.subspace >= a.subspace, "{a:?} then {b:?}");
                assert!(b.checks >= a.checks && (b.converged == a.converged || b.checks > a.checks));
                assert!(b.fraction() >= a.fraction(), "{a:?} then {b:?}");
            }
        }
        for p in &seen {
            assert!(p.converged <= p.wanted && p.wanted == 40, "{p:?}");
            assert!((0.0..=1.0).contains(&p.fraction()), "{p:?}");
        }
        let last = seen.last().unwrap();
        assert_eq!(last.phase, LanczosPhase::Done);
        assert_eq!(last.fraction(), 1.0);
        assert_eq!(last.subspace, observed.subspace_size);
        assert!(last.factorisation_seconds > 0.0);
        // Some report lies strictly between 0 and 1: the display has something to extrapolate.
        assert!(seen.iter().any(|p| p.fraction() > 0.0 && p.fraction() < 1.0), "{seen:?}");
    }

    /// What a failed reduction suggests is something a CLI user can change (the number of
    /// modes, the memory limit, the matrix files), never a field of [`SparseEigenOptions`];
    /// shifts print short.
    #[test]
    fn failures_suggest_what_the_command_line_can_change() {
        let label = || "housing".to_string();
        let errors = [
            SparseEigenError::NoConvergence { label: label(), converged: 3, wanted: 40, subspace: 240 },
            SparseEigenError::MissedModes { label: label(), count: 41, found: 40, shift: 1.0 / 3.0 * 1e300 },
            SparseEigenError::SturmFactorization { label: label(), shift: 1e308 },
            SparseEigenError::NotPositiveDefinite { label: label(), shift: -1e-300 },
        ];
        for e in errors {
            let text = e.to_string();
            assert!(text.contains("`housing`"), "{text}");
            assert!(text.contains("housing.modes") || text.contains("gearvib housing check"), "{text}");
            for library in ["block size", "subspace limit", "loosen the tolerance", "retries", "max_subspace"] {
                assert!(!text.contains(library), "{library}: {text}");
            }
            assert!(!text.contains("00000000"), "{text}");
        }
    }
}
