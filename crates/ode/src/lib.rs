//! Time integration of the condensed gear-drive model `ẏ = f(t, y)` (SPEC §8).
//!
//! Explicit embedded Runge–Kutta pairs with error control, dense output, event location at
//! every contact switch and scheduled time events, working entirely in preallocated
//! buffers.
//!
//! * **Methods** ([`Method`]): DOP853, the Dormand–Prince 8(5,3) pair with its 7th-order
//!   continuous extension (default), and Dormand–Prince 5(4) with Shampine's 4th-order dense
//!   output — both as in Hairer's codes (Hairer, Nørsett & Wanner, *Solving Ordinary
//!   Differential Equations I*, 2nd ed., Springer 1993, §II.4–II.6, §II.10; cited as HNW93).
//!   Coefficients in [`tableau`], checked against all rooted-tree order conditions.
//! * **Step-size control**: Hairer's weighted error norm with `atol + rtol·max(|y₀|,|y₁|)`,
//!   his combined 5th/3rd-order estimate for DOP853, the I/PI controller with safety and
//!   factor limits ([`Controller`]), the starting step `hinit`, `h_max`, `h_min`,
//!   `max_steps`; or a fixed step for convergence studies.
//! * **Switches** ([`System::switching`]): after each accepted trial step the switching
//!   functions are checked at the step end and at a few interior points; the earliest sign
//!   change that passes its [`Direction`] filter is located on the dense output by
//!   Anderson–Björck bracketing to `max(tol, 1e-15·|t|)` (default 1e-14 s), the step is
//!   truncated there, [`System::on_switch`] runs, and integration restarts from the switch
//!   point with a fresh FSAL stage (Shampine & Thompson, "Event location for ordinary
//!   differential equations", *Comput. Math. Appl.* 39 (2000) 43–54). So no accepted step
//!   straddles a change of the force law, which an explicit method cannot integrate
//!   accurately (HNW93 §II.6).
//! * **Time events**: steps end exactly on [`System::next_time_event`] and
//!   [`Options::tstops`] (tooth-pair entry and exit, where the mesh stiffness jumps), and
//!   [`System::on_time_event`] runs there.
//! * **Output** ([`Output`]): every step, a fixed grid (dense interpolation), a per-step
//!   [`Observer`] (`FnMut(t, &[f64])`, optionally with the step's dense output), and the
//!   list of [`SwitchEvent`]s.
//! * **Errors** ([`SolveError`]): step-size underflow, non-finite values (with the
//!   component), too many steps — each with the time reached; what was output so far stays
//!   in the caller's [`Output`].
//! * **Restart** ([`SolverState`]): time, state, step size, FSAL stage and controller memory
//!   can be taken and resumed, so sweeps continue from the previous end state.
//!
//! # What event detection catches, and what not
//!
//! A switch is seen when the sign of `gᵢ` differs between the side it had at the step
//! start and its value at the step end, or at one of [`EventOptions::samples`] equally
//! spaced interior points (cubic Hermite by default, confirmed on the dense output before
//! it counts). The first step after a restart (a switch or time event) also gets a sample
//! 1000 location tolerances after its start, which shows where the trajectory goes from
//! the switch surface — so an immediate return, or a bouncing ball's whole flight inside
//! one long step, is not missed. Caught, therefore: sign changes at the step end; double
//! crossings inside one step (a short tooth separation) when a sample falls between them.
//!
//! Double crossings between two samples are caught by the **graze check**: every step also
//! samples `g` a hundredth of the sample spacing before its end (so the slope at the end is
//! known there, and at the next step's start), and wherever the samples of `side · g` have
//! an interior minimum whose parabola through it and its neighbours dips below half the
//! sampled value, that minimum is followed on the dense output by successive parabolic
//! interpolation; a negative value found there brackets the first crossing (or the
//! second, where the direction filter takes only that one). On the reference gearbox this
//! found a 1.7 µs grazing contact of a roller that the samples straddled once the steps
//! grew. Not caught: an excursion so narrow against the sample spacing that `g` is far
//! from a parabola around it (several extrema between two samples); a tangential touch
//! (`g` reaching 0 without changing sign); sign changes smaller than the interpolation
//! error. A value exactly 0 counts as "no side" and keeps the previous side; a function
//! whose side is not yet known (exactly 0 at the start) takes its first non-zero sign
//! without an event.
//!
//! Each zero is located to `max(tol, 1e-15·|t|)` on the dense output, and the step ends at
//! the right end of the final bracket, so the state there lies strictly on the new side and
//! the sign bookkeeping after the switch is unambiguous; the price is a one-sided bias of at
//! most that tolerance per switch (e.g. 2·10⁴ switches × 1e-14 s = 2e-10 s of phase).
//!
//! # Step size after a restart, non-finite values
//!
//! After a switch the step size proposed in the old regime is tried first, but no longer
//! than the step the last restart at the same switching function and direction allowed
//! (remembered per function and direction, grown by the error it left): a roller at the
//! edge of its load zone restarts on the same singular point of the Hertz law again and
//! again. If the first step is rejected, the reduction may go down to 1/100 (instead of
//! the controller's `fac_min`), since a step size carried over from free flight can be far
//! too long, and a second rejection uses the error order the two attempts measured
//! (`h^2.8` where a roller enters contact, not `h^8`). A rejected trial step that ended
//! past a switch is retried just after the switch predicted on its Hermite interpolant,
//! where the controller would have straddled it again: the error of a step across a
//! singular switch (a roller leaving contact) grows steeply with how far it overshoots.
//! None of this changes the acceptance test (`err ≤ 1`). A trial step with a
//! non-finite value is rejected with a ten times smaller step; only when the step size has
//! shrunk to the time resolution is [`SolveError::NonFinite`] returned, so the time reached
//! is where the solution really breaks down.
//!
//! # Allocation
//!
//! [`Solver::new`] allocates all buffers; [`Solver::integrate`] allocates only when the
//! [`Output`] stores a point beyond its reserved capacity. `tests/alloc.rs` checks with a
//! counting global allocator that stepping, event location and callbacks allocate nothing.

mod error;
mod events;
mod options;
mod output;
mod solver;
mod system;
pub mod tableau;

pub use error::SolveError;
pub use events::RootFinder;
pub use options::{Controller, EventOptions, Options, Sampling, Tolerance};
pub use output::{Observer, Output, Step, Trajectory};
pub use solver::{solve, Outcome, Solution, Solver, SolverState, Stats};
pub use system::{Crossing, Direction, SwitchAction, SwitchEvent, System};
pub use tableau::{Method, Tableau};
