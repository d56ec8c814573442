//! Root bracketing for event location.
//!
//! The zero of `φ(t) = side · gᵢ(t, u(t))`, with `u` the dense output of the step, is
//! bracketed by `[a, b]` with `φ(a) ≥ 0 > φ(b)` and shrunk by the Anderson–Björck variant of
//! regula falsi (Anderson & Björck 1973; recommended for event location by Shampine &
//! Thompson 2000): superlinear like the secant method, but it keeps a bracket. Two
//! safeguards make the width reach the tolerance: a trial point closer than the tolerance
//! to an end is moved a tolerance inwards (which closes the bracket when the zero is that
//! close), and a bisection step is forced whenever three iterations together failed to
//! halve the bracket.
//!
//! The event time is the right end `b`: the state there lies strictly on the new side, so
//! after the switch callback the system starts its new regime consistently (the side of
//! each switching function is read off its sign there).

/// A switching function with a sign change in `(ta, tb]` of a step: between two samples, or
/// between a sample and a point of the graze search (see `Solver::graze_search`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Candidate {
    /// Index of the switching function.
    pub index: usize,
    /// Side (±1) before the sign change.
    pub side: i8,
    /// Bracket ends and `side · g` there (`fa ≥ 0 > fb`).
    pub ta: f64,
    pub fa: f64,
    pub tb: f64,
    pub fb: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Last {
    None,
    A,
    B,
}

/// Anderson–Björck bracketing on `[a, b]` with `f(a) ≥ 0 > f(b)`, driven from outside
/// (the caller evaluates `f`): `while let Some(t) = rf.next_point() { rf.update(t, f(t)) }`.
#[derive(Debug, Clone)]
pub struct RootFinder {
    a: f64,
    fa: f64,
    b: f64,
    fb: f64,
    tol: f64,
    last: Last,
    /// Width at the last safeguard check, and iterations since.
    width_ref: f64,
    since: usize,
    bisect: bool,
    /// The point handed out last was a forced midpoint.
    bisecting: bool,
    iter: usize,
}

/// Iterations between safeguard checks: if the bracket has not halved over this many, the
/// next point is the midpoint, after which a new window starts. Superlinear phases are
/// left alone (smooth zeros converge in 7–10 evaluations to 1e-14 relative), and the width
/// halves at least every 4 evaluations.
const CHECK_EVERY: usize = 3;

/// Hard cap: with halving every 4 evaluations this covers a bracket 2⁷⁵ times the
/// tolerance; any realistic step over the location tolerance is far below that.
const MAX_ITER: usize = 300;

impl RootFinder {
    pub fn new(a: f64, fa: f64, b: f64, fb: f64, tol: f64) -> Self {
        debug_assert!(a < b && fa >= 0.0 && fb < 0.0);
        RootFinder {
            a,
            fa,
            b,
            fb,
            tol,
            last: Last::None,
            width_ref: b - a,
            since: 0,
            bisect: false,
            bisecting: false,
            iter: 0,
        }
    }

    /// The next point to evaluate, or `None` when the bracket is narrow enough.
    pub fn next_point(&mut self) -> Option<f64> {
        let w = self.b - self.a;
        if w <= self.tol || self.iter >= MAX_ITER {
            return None;
        }
        let mid = self.a + 0.5 * w;
        if mid <= self.a || mid >= self.b {
            return None; // adjacent floating-point numbers
        }
        self.bisecting = std::mem::take(&mut self.bisect);
        let c = if self.bisecting || self.fa == self.fb {
            mid
        } else {
            // fa ≥ 0 > fb, so the secant point lies in [a, b]. Within a tolerance of an end,
            // step a (slightly less than a) full tolerance inwards: if the zero is that
            // close to the end, this closes the bracket at once.
            let c = self.a + self.fa * w / (self.fa - self.fb);
            let d = 0.99 * self.tol;
            if c - self.a < d {
                self.a + d
            } else if self.b - c < d {
                self.b - d
            } else {
                c
            }
        };
        Some(if c > self.a && c < self.b { c } else { mid })
    }

    /// Records `f(c)`.
    pub fn update(&mut self, c: f64, fc: f64) {
        self.iter += 1;
        if fc < 0.0 {
            if self.last == Last::B {
                // b replaced twice in a row: scale the retained end (Anderson–Björck).
                let m = 1.0 - fc / self.fb;
                self.fa *= if m > 0.0 { m } else { 0.5 };
            }
            self.b = c;
            self.fb = fc;
            self.last = Last::B;
        } else if fc >= 0.0 {
            if self.last == Last::A {
                let m = if self.fa > 0.0 { 1.0 - fc / self.fa } else { 0.5 };
                self.fb *= if m > 0.0 { m } else { 0.5 };
            }
            self.a = c;
            self.fa = fc;
            self.last = Last::A;
        } else {
            // NaN: no information about the sign; bisect next.
            self.bisect = true;
            return;
        }
        if self.bisecting {
            // A new check window starts after each forced bisection.
            self.width_ref = self.b - self.a;
            self.since = 0;
            return;
        }
        self.since += 1;
        if self.since == CHECK_EVERY {
            let w = self.b - self.a;
            self.bisect = w > 0.5 * self.width_ref;
            self.width_ref = w;
            self.since = 0;
        }
    }

    /// The final bracket `(a, b)`.
    pub fn bracket(&self) -> (f64, f64) {
        (self.a, self.b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solve(f: impl Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> (f64, f64, usize) {
        let mut rf = RootFinder::new(a, f(a), b, f(b), tol);
        let mut n = 0;
        while let Some(c) = rf.next_point() {
            rf.update(c, f(c));
            n += 1;
        }
        let (a, b) = rf.bracket();
        (a, b, n)
    }

    #[test]
    fn brackets_simple_and_hard_roots() {
        // Smooth root: superlinear convergence, few evaluations.
        let r = 0.3f64;
        let (a, b, n) = solve(|t| r - t * t.sqrt(), 0.0, 1.0, 1e-14);
        let root = r.powf(2.0 / 3.0);
        assert!(a <= root && root <= b && b - a <= 1e-14, "{a} {b}");
        assert!(n <= 10, "{n} evaluations");
        let (a, b, n) = solve(|t| 0.01 - (t - 0.5) * (t - 0.5), 0.5, 1.0, 1e-14);
        assert!(a <= 0.6 && 0.6 <= b && b - a <= 1e-14 && n <= 12, "{a} {b} {n}");
        // A 9-fold zero (regula falsi's worst case): the bisection safeguard still shrinks
        // the bracket around it, halving at least every 4 evaluations.
        let (a, b, n) = solve(|t| (0.7 - t).powi(9), 0.0, 1.0, 1e-12);
        assert!(a <= 0.7 + 1e-15 && 0.7 - 1e-15 <= b && b - a <= 1e-12, "{a} {b}");
        assert!(n <= 4 * 40 + 4, "{n} evaluations");
        // Step function: pure bracketing.
        let (a, b, _) = solve(|t| if t < 0.123 { 1.0 } else { -1.0 }, 0.0, 1.0, 1e-12);
        assert!(a < 0.123 && 0.123 <= b && b - a <= 1e-12);
    }
}
