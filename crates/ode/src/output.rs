//! What an integration hands back: stored steps, values on an output grid, switch events,
//! and per-step observers.

use crate::system::SwitchEvent;
use crate::SolveError;

/// Times and states, row-major (`y[i*dim..(i+1)*dim]` belongs to `t[i]`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    dim: usize,
    /// The times.
    pub t: Vec<f64>,
    /// The states, one row of `dim` values per time.
    pub y: Vec<f64>,
}

impl Trajectory {
    /// State dimension (0 before the first integration).
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// Number of stored points.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// The state at point `i`.
    pub fn state(&self, i: usize) -> &[f64] {
        &self.y[i * self.dim..(i + 1) * self.dim]
    }
    /// The last point.
    pub fn last(&self) -> Option<(f64, &[f64])> {
        let n = self.len();
        (n > 0).then(|| (self.t[n - 1], self.state(n - 1)))
    }
    /// Iterates over `(t, y)`.
    pub fn iter(&self) -> impl Iterator<Item = (f64, &[f64])> + '_ {
        self.t.iter().copied().zip(self.y.chunks_exact(self.dim.max(1)))
    }
    fn set_dim(&mut self, dim: usize) -> Result<(), SolveError> {
        if self.dim != dim && !self.is_empty() {
            return Err(SolveError::InvalidInput(format!(
                "output holds states of dimension {}, the system has {dim}",
                self.dim
            )));
        }
        self.dim = dim;
        Ok(())
    }
    pub(crate) fn push(&mut self, t: f64, y: &[f64]) {
        self.t.push(t);
        self.y.extend_from_slice(y);
    }
    fn reserve(&mut self, dim: usize, points: usize) {
        self.t.reserve(points);
        self.y.reserve(points * dim);
    }
}

/// The output requested from an integration, filled as it goes. It lives with the caller,
/// so whatever was output before an error stays there.
///
/// * every accepted step (`steps`), including the initial point, and after a switch or time
///   event that changed `y` the post-event state as a second point at the same time;
/// * values on a fixed output grid (`grid_values`), interpolated with the dense output
///   (left limits at switches);
/// * the located switch events (`events`).
///
/// Vectors grow only when a point is stored: with [`Output::reserve`] beforehand (or with
/// only grid output, which reserves its exact size when integration starts) integration
/// does not allocate.
#[derive(Debug, Clone, Default)]
pub struct Output {
    record_steps: bool,
    record_events: bool,
    grid: Vec<f64>,
    next_grid: usize,
    /// Accepted steps, if requested.
    pub steps: Trajectory,
    /// Interpolated values at the grid times output so far.
    pub grid_values: Trajectory,
    /// Located switch events, in time order.
    pub events: Vec<SwitchEvent>,
}

impl Output {
    /// Switch events only.
    pub fn none() -> Self {
        Output { record_events: true, ..Default::default() }
    }
    /// Every accepted step and the switch events.
    pub fn steps() -> Self {
        Output::none().with_steps()
    }
    /// Values at the (sorted) grid times and the switch events.
    pub fn grid(times: Vec<f64>) -> Self {
        Output::none().with_grid(times)
    }
    /// Also store every accepted step.
    pub fn with_steps(mut self) -> Self {
        self.record_steps = true;
        self
    }
    /// Also output at the (sorted) grid times; replaces an earlier grid.
    pub fn with_grid(mut self, times: Vec<f64>) -> Self {
        self.grid = times;
        self.next_grid = 0;
        self
    }
    /// Do not keep the list of switch events.
    pub fn without_events(mut self) -> Self {
        self.record_events = false;
        self
    }
    /// The output grid.
    pub fn grid_times(&self) -> &[f64] {
        &self.grid
    }
    /// Reserves room for `steps` stored steps and `events` switch events of dimension `dim`
    /// (and for the whole grid), so that integration does not allocate.
    pub fn reserve(&mut self, dim: usize, steps: usize, events: usize) {
        if self.record_steps {
            self.steps.reserve(dim, steps);
        }
        self.events.reserve(events);
        let left = self.grid.len() - self.next_grid;
        self.grid_values.reserve(dim, left);
    }

    /// Called when an integration starts at `(t, y)`.
    pub(crate) fn begin(&mut self, t: f64, y: &[f64]) -> Result<(), SolveError> {
        let dim = y.len();
        self.steps.set_dim(dim)?;
        self.grid_values.set_dim(dim)?;
        if self.grid.iter().any(|x| !x.is_finite()) || self.grid.windows(2).any(|w| w[1] < w[0]) {
            return Err(SolveError::InvalidInput("output grid must be finite and sorted".to_string()));
        }
        if self.next_grid < self.grid.len() && self.grid[self.next_grid] < t {
            return Err(SolveError::InvalidInput(format!(
                "output grid time {} lies before the current time {t}",
                self.grid[self.next_grid]
            )));
        }
        let left = self.grid.len() - self.next_grid;
        let need = left * dim;
        if self.grid_values.y.capacity() - self.grid_values.y.len() < need {
            self.grid_values.reserve(dim, left);
        }
        while self.next_grid < self.grid.len() && self.grid[self.next_grid] == t {
            self.grid_values.push(t, y);
            self.next_grid += 1;
        }
        if self.record_steps && self.steps.last().map(|(tl, _)| tl) != Some(t) {
            self.steps.push(t, y);
        }
        Ok(())
    }

    /// The next grid time not yet output.
    pub(crate) fn next_grid_time(&self) -> Option<f64> {
        self.grid.get(self.next_grid).copied()
    }

    pub(crate) fn push_grid(&mut self, y: &[f64]) {
        let t = self.grid[self.next_grid];
        self.grid_values.push(t, y);
        self.next_grid += 1;
    }

    pub(crate) fn record_step(&mut self, t: f64, y: &[f64]) {
        if self.record_steps {
            self.steps.push(t, y);
        }
    }

    pub(crate) fn record_events(&mut self, ev: &[SwitchEvent]) {
        if self.record_events {
            self.events.extend_from_slice(ev);
        }
    }
}

/// Dense output of the current step (Hairer's nested form, see
/// [`crate::Tableau::dense_weights`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct DenseRef<'a> {
    pub rcont: &'a [f64],
    pub rows: usize,
    pub t0: f64,
    pub h: f64,
}

impl DenseRef<'_> {
    /// `out = u(t)`; `t` should lie in the step.
    pub fn eval(&self, t: f64, out: &mut [f64]) {
        let n = out.len();
        let th = (t - self.t0) / self.h;
        let th1 = 1.0 - th;
        let r = self.rcont;
        let rows = self.rows;
        // Nested form r₀ + θ(r₁ + θ'(r₂ + θ(r₃ + …))), evaluated row by row from the
        // innermost row outwards (one vectorisable pass per row).
        out.copy_from_slice(&r[(rows - 1) * n..rows * n]);
        for j in (1..rows - 1).rev() {
            // Row j is followed by θ' for odd j, θ for even j.
            let f = if j % 2 == 1 { th1 } else { th };
            for (o, &rv) in out.iter_mut().zip(&r[j * n..(j + 1) * n]) {
                *o = rv + f * *o;
            }
        }
        for (o, &rv) in out.iter_mut().zip(&r[..n]) {
            *o = rv + th * *o;
        }
    }
}

/// One accepted step, as seen by an [`Observer`].
#[derive(Debug, Clone, Copy)]
pub struct Step<'a> {
    /// Start of the step.
    pub t_start: f64,
    /// End of the step (a switch point if the step was truncated there).
    pub t: f64,
    /// State at `t` (before any switch callback).
    pub y: &'a [f64],
    pub(crate) dense: Option<DenseRef<'a>>,
}

impl Step<'_> {
    /// Interpolates the state at `t ∈ [t_start, t]` into `out` with the dense output.
    /// Returns `false` (and leaves `out` alone) if `t` lies outside the step or the
    /// observer did not ask for dense output ([`Observer::needs_dense`]).
    pub fn interpolate(&self, t: f64, out: &mut [f64]) -> bool {
        if !(t >= self.t_start && t <= self.t) || out.len() != self.y.len() {
            return false;
        }
        if t == self.t {
            out.copy_from_slice(self.y);
            return true;
        }
        match self.dense {
            Some(d) => {
                d.eval(t, out);
                true
            }
            None => false,
        }
    }
}

/// Receives every accepted step. Implemented for closures `FnMut(f64, &[f64])`.
pub trait Observer {
    /// The state at the end of an accepted step.
    fn observe(&mut self, t: f64, y: &[f64]);

    /// Whether [`Observer::observe_step`] wants to interpolate within steps (Poincaré
    /// sections, say). For DOP853 this costs three stages per step.
    fn needs_dense(&self) -> bool {
        false
    }

    /// Whether this step, from `t_start` to `(t, y)`, needs the dense output — asked before
    /// every [`Observer::observe_step`]. An observer that interpolates only in some steps (an
    /// extremum bracketed by the end values, a sample time inside the step) says so here and
    /// spares the other steps the extra stages. Defaults to [`Observer::needs_dense`].
    fn needs_dense_for(&mut self, t_start: f64, t: f64, y: &[f64]) -> bool {
        let _ = (t_start, t, y);
        self.needs_dense()
    }

    /// The whole step; by default forwards its end to [`Observer::observe`].
    fn observe_step(&mut self, step: &Step<'_>) {
        self.observe(step.t, step.y);
    }
}

impl<F: FnMut(f64, &[f64])> Observer for F {
    fn observe(&mut self, t: f64, y: &[f64]) {
        self(t, y)
    }
}
