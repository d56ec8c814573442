//! Analysis of periodically forced systems with switching (SPEC §9–10): periodic orbits by
//! shooting, their Floquet multipliers, period-doubling cascades, Lyapunov exponents and the
//! 0–1 test for chaos — over the small trait [`ForcedSystem`], so that the same code serves
//! the gearbox, the driven pendulum of `examples/driven_pendulum.rs` and the test systems.
//!
//! # Method choices
//!
//! * **Shooting on the stroboscopic map, Floquet multipliers from the monodromy matrix.** A
//!   periodic orbit of a T-periodically forced system is a fixed point of the period map
//!   `P^m` (`m` excitation periods). Newton on `P^m(x) − x = 0` needs `∂P^m/∂x`, the
//!   monodromy matrix `M`, which the variational equations `V̇ = J(t, y) V` integrated alongside
//!   the state give to the integration tolerance (no finite-difference step to choose, and
//!   the same accepted steps as the state). The eigenvalues of `M` are the Floquet
//!   multipliers, so the orbit's stability and its bifurcations come with it: a period
//!   doubling is a real multiplier crossing −1, i.e. a sign change of `det(I + M)`, a smooth
//!   function of the parameter that a bracketing secant refines to any tolerance —
//!   unlike bisection on the observed period of a simulated attractor, whose slow
//!   transients near the bifurcation limit it to a few digits ([`shooting`], [`mod@cascade`]).
//! * **Saltation matrices at switches.** Where a switching function `h(t, y)` changes sign the
//!   vector field jumps from `f⁻` to `f⁺` (a tooth leaving contact, a damping jump). The
//!   flow's derivative then jumps too: a perturbation `δy` reaches the surface `δt =
//!   −∇h·δy/(∇h·f⁻ + ∂h/∂t)` earlier or later and spends that time under the other law, so
//!   `δy⁺ = S δy⁻` with `S = I + (f⁺ − f⁻) ∇hᵀ / (∇h·f⁻ + ∂h/∂t)` (Aizerman & Gantmakher
//!   1958; Leine & Nijmeijer, *Dynamics and Bifurcations of Non-Smooth Mechanical Systems*,
//!   2004, §3.5). Without it the variational equations give the derivative of a different
//!   map and the multipliers are wrong by O(|f⁺ − f⁻|); [`variational`] applies `S` at every
//!   located state event. Time events (Cai's stiffness jumps) with a continuous state need
//!   none: their surface `t = tₑ` has `∇_y h = 0`, so `S = I`. A state that jumps at a
//!   switch (an impact law) would need the reset map's Jacobian as well and is refused
//!   ([`AnalysisError::StateJump`]). Near grazing (`∇h·f⁻ → 0`) `S` is unbounded, as the
//!   true sensitivity is: the multipliers are then meaningless, and
//!   [`variational::SaltationStats::min_crossing_rate`] says how close a run came.
//! * **Lyapunov exponents** ([`lyapunov`]): the variational equations (with saltation) for
//!   `k` tangent vectors, re-orthonormalised by Gram–Schmidt every renormalisation interval
//!   (Benettin et al. 1980); the logarithms of the norms, summed and divided by the time, are
//!   the `k` largest exponents. The interval is one excitation period by default: short
//!   enough that the tangent vectors neither overflow nor collapse onto the leading
//!   direction before the next orthonormalisation (growth per interval `e^{λ₁τ}`, small for
//!   the systems here), and it keeps the samples stroboscopic. The two-trajectory estimate
//!   follows a neighbour at distance `d₀` and rescales it every interval — independent of
//!   the Jacobians and of saltation, so it cross-checks them.
//! * **0–1 test** ([`chaos01`]): Gottwald & Melbourne's correlation method on a scalar
//!   observable sampled at the stroboscopic times: K ≈ 0 for regular, ≈ 1 for chaotic motion.
//!
//! Jacobian-vector products are analytic where a system provides them
//! ([`ForcedSystem::jvp`]), otherwise central differences of the right-hand side on the
//! *current branch*: the system holds its branch between switches, so the perturbed
//! evaluations never mix force laws (which differencing across a switch would).

pub mod cascade;
pub mod chaos01;
pub mod gearbox;
pub mod linalg;
pub mod lyapunov;
pub mod shooting;
pub mod variational;

pub use cascade::{cascade, cascade_family, Cascade, CascadeOptions, CascadeRow, Family, RowKind, Setter};
pub use chaos01::zero_one_test;
pub use linalg::DMat;
pub use lyapunov::{lyapunov_spectrum, lyapunov_two_trajectory, Divergence, LyapunovOptions, LyapunovResult};
pub use shooting::{period_map, shoot, PeriodicOrbit, ShootingOptions};
pub use variational::{Propagator, SaltationStats};

use gearvib_ode::{SolveError, System};

/// A (periodically forced) system with switching, as the analysis sees it.
///
/// The integrator's [`System`] gives the right-hand side of the current branch, the
/// switching functions and what happens at a switch (`on_switch` moves the system to the
/// branch on the other side; the state must stay continuous there), plus any scheduled time
/// events. This trait adds what the analysis needs on top:
///
/// * the excitation period `T` ([`ForcedSystem::period`]; `None` for an autonomous system
///   such as Lorenz's, for which only the Lyapunov exponents and the 0–1 test apply);
/// * a state to restart from ([`ForcedSystem::start`]) and a way to put the system on the
///   branch that belongs to an arbitrary state ([`ForcedSystem::sync_branch`]) — shooting
///   restarts the integration from trial states;
/// * optionally an analytic Jacobian-vector product and switching-function gradients; by
///   default they are differenced on the current branch.
pub trait ForcedSystem: System {
    /// Excitation period `T` in s, `None` if the system is autonomous.
    fn period(&self) -> Option<f64>;

    /// A time and state to start from (the initial condition of the analysis).
    fn start(&self) -> (f64, Vec<f64>);

    /// Puts the system on the branch (regime) that state `y` at time `t` lies on, as if the
    /// integration started there. Called before every restart from a new state.
    fn sync_branch(&mut self, t: f64, y: &[f64]);

    /// `out = J(t, y)·v` with `J = ∂f/∂y` on the current branch. Return `false` (the
    /// default) to have the analysis difference the right-hand side instead.
    fn jvp(&mut self, t: f64, y: &[f64], v: &[f64], out: &mut [f64]) -> bool {
        let _ = (t, y, v, out);
        false
    }

    /// `out = (f(t, y + h v) − f(t, y − h v)) / (2h)` on the current branch, the central
    /// difference the analysis uses without [`ForcedSystem::jvp`], where the system can form
    /// it cheaper than two full right-hand sides (by its structure: exact linear parts,
    /// differenced nonlinear laws on their own few coordinates). Return `false` (the
    /// default) to have the analysis evaluate the two right-hand sides.
    fn rhs_difference(&mut self, t: f64, y: &[f64], v: &[f64], h: f64, out: &mut [f64]) -> bool {
        let _ = (t, y, v, h, out);
        false
    }

    /// The gradient `∂hᵢ/∂y` of switching function `index` into `grad`, and `∂hᵢ/∂t` as the
    /// return value; `None` (the default) to have the analysis difference the switching
    /// functions (which must be the same continuous functions on all branches).
    fn switching_gradient(&mut self, t: f64, y: &[f64], index: usize, grad: &mut [f64]) -> Option<f64> {
        let _ = (t, y, index, grad);
        None
    }
}

impl<S: ForcedSystem + ?Sized> ForcedSystem for &mut S {
    fn period(&self) -> Option<f64> {
        (**self).period()
    }
    fn start(&self) -> (f64, Vec<f64>) {
        (**self).start()
    }
    fn sync_branch(&mut self, t: f64, y: &[f64]) {
        (**self).sync_branch(t, y)
    }
    fn jvp(&mut self, t: f64, y: &[f64], v: &[f64], out: &mut [f64]) -> bool {
        (**self).jvp(t, y, v, out)
    }
    fn rhs_difference(&mut self, t: f64, y: &[f64], v: &[f64], h: f64, out: &mut [f64]) -> bool {
        (**self).rhs_difference(t, y, v, h, out)
    }
    fn switching_gradient(&mut self, t: f64, y: &[f64], index: usize, grad: &mut [f64]) -> Option<f64> {
        (**self).switching_gradient(t, y, index, grad)
    }
}

/// What can go wrong in the analysis.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    #[error("integration failed: {0}")]
    Integration(#[from] SolveError),
    #[error("the system stopped the integration at t = {t} s")]
    Stopped { t: f64 },
    #[error(
        "the state jumps at the switch at t = {t} s (an impact law): the saltation matrices here \
         need a state that is continuous through switches"
    )]
    StateJump { t: f64 },
    #[error("{0} needs a periodically forced system, and this one has no excitation period")]
    NotPeriodic(&'static str),
    #[error("shooting did not converge in {iterations} Newton iterations (last correction {correction:e})")]
    NoConvergence { iterations: usize, correction: f64 },
    #[error("singular or non-finite matrix in {0}")]
    Singular(&'static str),
    #[error("invalid input: {0}")]
    InvalidInput(String),
    #[error("no period doubling found between {from} and {to} (followed a period-{periods} orbit)")]
    NoDoubling { from: f64, to: f64, periods: usize },
    #[error("continuation failed at parameter {param}: {reason}")]
    ContinuationFailed { param: f64, reason: String },
}
