//! Dense generalized symmetric-definite eigenproblem `K v = λ M v` (SPEC §4).
//!
//! faer has no `sygv`, so the problem is reduced to a standard one with the Cholesky factor of
//! the mass matrix, `M = L Lᵀ`: `C = L⁻¹ K L⁻ᵀ`, `C y = λ y`, `v = L⁻ᵀ y`. The vectors come out
//! mass-normalised (`Vᵀ M V = I`) and K may be singular (free–free subsystems give λ ≈ 0).

use faer::linalg::triangular_solve::{solve_lower_triangular_in_place, solve_upper_triangular_in_place};
use faer::{Mat, MatRef, Par, Side};

/// Failure of a dense eigen solve.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum EigenError {
    #[error(
        "the mass matrix of `{0}` is not positive definite: a DOF without mass or inertia (a zero mass or inertia \
         of a [[body]], [[mass]] or gear?)"
    )]
    MassNotPositiveDefinite(String),
    /// The dense QR iteration failed (or found no memory for its workspace): in practice only
    /// for matrices whose entries span more than the floating-point range.
    #[error(
        "the eigenvalue iteration did not converge for `{0}`: its matrices are likely scaled beyond the \
         floating-point range; `gearvib check` warns about values outside the ranges of steel machines"
    )]
    NoConvergence(String),
    #[error("matrices of `{0}` contain non-finite entries")]
    NonFinite(String),
    /// [`EigenError::NonFinite`] with the part and the model keys that made the entries
    /// non-finite ([`crate::subsystem::Subsystem::non_finite`]).
    #[error("matrices of `{subsystem}` contain non-finite entries: {cause}")]
    NonFiniteMatrices { subsystem: String, cause: String },
}

impl EigenError {
    /// The error with the cause of non-finite entries, when the subsystem knows it.
    pub fn explained(self, non_finite: Option<&String>) -> EigenError {
        match (self, non_finite) {
            (EigenError::NonFinite(subsystem), Some(cause)) => {
                EigenError::NonFiniteMatrices { subsystem, cause: cause.clone() }
            }
            (e, _) => e,
        }
    }

    /// The subsystem a failed solve was about, when the failure lies in its values (non-finite
    /// entries, a failed iteration): what plausibility suspects are looked up for.
    pub fn subsystem_values_at_fault(&self) -> Option<&str> {
        match self {
            EigenError::NonFinite(s) | EigenError::NoConvergence(s) => Some(s),
            EigenError::NonFiniteMatrices { subsystem, .. } => Some(subsystem),
            EigenError::MassNotPositiveDefinite(_) => None,
        }
    }
}

/// Eigenvalues λ (ascending, rad²/s²) and mass-normalised eigenvectors (columns).
#[derive(Debug, Clone)]
pub struct GeneralizedEigen {
    pub eigenvalues: Vec<f64>,
    pub vectors: Mat<f64>,
    /// Number of leading eigenvalues that are rigid-body modes: |λ| below
    /// [`RIGID_BODY_RELATIVE_TOLERANCE`] times the lowest elastic eigenvalue.
    pub rigid_body_count: usize,
}

/// A mode is rigid when |λ| < 1e-6·λ_elastic,min. After the shift-inverted solve with σ at the
/// lowest elastic eigenvalue, rigid modes come out at |λ| ≈ ε·σ ≈ 1e-16·σ, so the margin is
/// ten orders of magnitude on each side.
pub const RIGID_BODY_RELATIVE_TOLERANCE: f64 = 1e-6;

/// Solve `K v = λ M v` for symmetric positive semi-definite K and symmetric positive definite M.
/// `label` names the subsystem in error messages.
///
/// Accuracy: a plain reduction with the Cholesky factor of M gives eigenvalue errors of about
/// ε·λ_max, which for shaft models (λ_max/λ_1 ≈ 10⁸–10¹⁰: stiff axial and shear modes of short
/// elements) costs 6–8 digits of the lowest, most important modes. So the problem is solved in
/// shift-inverted form instead: with `K + σM = L Lᵀ`, `L⁻¹ M L⁻ᵀ y = μ y`, `λ = 1/μ − σ`, which
/// resolves the low end of the spectrum to relative accuracy ≈ ε(λ + σ)²/(σλ). The shift σ is
/// placed at the lowest elastic eigenvalue, found by a first, plain pass; then the lowest modes
/// are accurate to ~1e-14 and a mode 10⁶ times stiffer still to ~1e-10.
pub fn generalized_symmetric_eigen(
    k: MatRef<'_, f64>,
    m: MatRef<'_, f64>,
    label: &str,
) -> Result<GeneralizedEigen, EigenError> {
    let n = k.nrows();
    let finite = |a: MatRef<'_, f64>| (0..n).all(|j| (0..n).all(|i| a[(i, j)].is_finite()));
    if !finite(k) || !finite(m) {
        return Err(EigenError::NonFinite(label.to_string()));
    }
    if n == 0 {
        return Ok(GeneralizedEigen { eigenvalues: Vec::new(), vectors: Mat::zeros(0, 0), rigid_body_count: 0 });
    }
    let first = reduce_with_factor_of(m, k, label)?;
    let lambda_max = first.0.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    if lambda_max == 0.0 {
        // K = 0: every mode is a rigid-body mode.
        return Ok(GeneralizedEigen { eigenvalues: vec![0.0; n], vectors: first.1, rigid_body_count: n });
    }
    // The plain pass places the shift only roughly (its low end is inaccurate); one refinement
    // moves σ onto the lowest elastic eigenvalue once it is resolved.
    let mut sigma = lowest_elastic(&first.0, 1e-9 * lambda_max).max(1e-12 * lambda_max);
    let mut result = None;
    for _ in 0..3 {
        let shifted = Mat::from_fn(n, n, |i, j| k[(i, j)] + sigma * m[(i, j)]);
        let solved = match reduce_with_factor_of(shifted.as_ref(), m, label) {
            Ok(r) => shift_back(r, sigma),
            // K + σM not positive definite: K is indefinite, keep the plain result.
            Err(EigenError::MassNotPositiveDefinite(_)) => break,
            Err(e) => return Err(e),
        };
        let next = lowest_elastic(&solved.0, RIGID_BODY_RELATIVE_TOLERANCE * sigma);
        let settled = (0.5..=2.0).contains(&(next / sigma));
        result = Some(solved);
        if settled {
            break;
        }
        sigma = next;
    }
    let (eigenvalues, vectors) = result.unwrap_or(first);
    let lowest = lowest_elastic(&eigenvalues, RIGID_BODY_RELATIVE_TOLERANCE * sigma);
    let rigid_body_count = eigenvalues.iter().take_while(|l| l.abs() < RIGID_BODY_RELATIVE_TOLERANCE * lowest).count();
    Ok(GeneralizedEigen { eigenvalues, vectors, rigid_body_count })
}

/// The first eigenvalue above `threshold` (the largest one if none is).
fn lowest_elastic(values: &[f64], threshold: f64) -> f64 {
    values
        .iter()
        .copied()
        .find(|&l| l > threshold)
        .unwrap_or_else(|| values.iter().fold(f64::MIN_POSITIVE, |a, &b| a.max(b)))
}

/// From the shift-inverted solution (μ ascending, (K+σM)-normalised y) to λ ascending with
/// mass-normalised vectors: λ = 1/μ − σ, and yᵀMy = μ.
fn shift_back((mu, y): (Vec<f64>, Mat<f64>), sigma: f64) -> (Vec<f64>, Mat<f64>) {
    let n = mu.len();
    let order: Vec<usize> = (0..n).rev().collect();
    let eigenvalues: Vec<f64> = order.iter().map(|&i| 1.0 / mu[i] - sigma).collect();
    let mut vectors = Mat::<f64>::zeros(n, n);
    for (c, &i) in order.iter().enumerate() {
        let scale = 1.0 / mu[i].sqrt();
        for r in 0..n {
            vectors[(r, c)] = y[(r, i)] * scale;
        }
    }
    (eigenvalues, vectors)
}

/// Eigen-decomposition of a dense symmetric matrix, eigenvalues ascending.
///
/// faer's default switches to divide and conquer above n = 128, which on the graded spectra met
/// here (Lanczos projections and shift-inverted shaft problems spanning 10⁵–10⁸) returned
/// eigenpairs with relative residuals up to 1e-4 (measured: 1.8e-7 at n = 160 on a Lanczos
/// projection). Forcing the implicit QR iteration on the tridiagonal form for every size costs
/// a few times more but keeps residuals at round-off.
pub fn symmetric_eigen(a: MatRef<'_, f64>) -> Option<(Vec<f64>, Mat<f64>)> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{self, ComputeEigenvectors, SelfAdjointEvdParams};
    let n = a.nrows();
    let mut params = <SelfAdjointEvdParams as faer::Auto<f64>>::auto();
    params.recursion_threshold = usize::MAX;
    let mut s = faer::diag::Diag::<f64>::zeros(n);
    let mut u = Mat::<f64>::zeros(n, n);
    let mut mem =
        MemBuffer::try_new(evd::self_adjoint_evd_scratch::<f64>(n, ComputeEigenvectors::Yes, Par::Seq, params.into()))
            .ok()?;
    evd::self_adjoint_evd(a, s.as_mut(), Some(u.as_mut()), Par::Seq, MemStack::new(&mut mem), params.into()).ok()?;
    let values = s.column_vector().iter().copied().collect();
    Some((values, u))
}

/// `A v = λ B v` with B = L Lᵀ positive definite: eigenvalues ascending and B-normalised vectors.
fn reduce_with_factor_of(
    b: MatRef<'_, f64>,
    a: MatRef<'_, f64>,
    label: &str,
) -> Result<(Vec<f64>, Mat<f64>), EigenError> {
    let n = a.nrows();
    let llt = b.llt(Side::Lower).map_err(|_| EigenError::MassNotPositiveDefinite(label.to_string()))?;
    let l = llt.L();
    // X = L⁻¹ A, then C = L⁻¹ Xᵀ = L⁻¹ A L⁻ᵀ (A symmetric).
    let mut x = a.to_owned();
    solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
    let mut c = x.transpose().to_owned();
    solve_lower_triangular_in_place(l, c.as_mut(), Par::Seq);
    // Symmetrise away the round-off of the two solves before the symmetric solver.
    let c = Mat::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    let (values, mut vectors) =
        symmetric_eigen(c.as_ref()).ok_or_else(|| EigenError::NoConvergence(label.to_string()))?;
    solve_upper_triangular_in_place(l.transpose(), vectors.as_mut(), Par::Seq);
    Ok((values, vectors))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_mass_chain_matches_closed_form_and_is_mass_normalised() {
        // m1 = 1, m2 = 2 joined by k = 3, m1 grounded by k = 1.
        let k = Mat::from_fn(2, 2, |i, j| [[4.0, -3.0], [-3.0, 3.0]][i][j]);
        let m = Mat::from_fn(2, 2, |i, j| [[1.0, 0.0], [0.0, 2.0]][i][j]);
        let e = generalized_symmetric_eigen(k.as_ref(), m.as_ref(), "chain").unwrap();
        // det(K − λM) = 2λ² − 11λ + 3 = 0
        let disc = (121.0f64 - 24.0).sqrt();
        let exact = [(11.0 - disc) / 4.0, (11.0 + disc) / 4.0];
        for (a, b) in e.eigenvalues.iter().zip(exact) {
            assert!((a - b).abs() < 1e-13 * b);
        }
        let vtmv = e.vectors.transpose() * &m * &e.vectors;
        for i in 0..2 {
            for j in 0..2 {
                let expected = if i == j { 1.0 } else { 0.0 };
                assert!((vtmv[(i, j)] - expected).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn massless_dof_is_reported_not_panicking() {
        let k = Mat::<f64>::identity(2, 2);
        let m = Mat::from_fn(2, 2, |i, j| if i == 0 && j == 0 { 1.0 } else { 0.0 });
        let err = generalized_symmetric_eigen(k.as_ref(), m.as_ref(), "s").unwrap_err();
        assert_eq!(err, EigenError::MassNotPositiveDefinite("s".into()));
    }
}
