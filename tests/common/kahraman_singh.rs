//! The exact piecewise solution of the Kahraman–Singh backlash oscillator (J. Sound Vib. 142,
//! 1990), shared by tests/kahraman_singh.rs and tests/kahraman_singh_example.rs:
//!
//!   x'' + 2ζx' + f(x) = F_m + F_a sin(Ωτ + φ),   f(x) = x − 1 (x > 1), 0 (|x| ≤ 1), x + 1 (x < −1),
//!
//! in closed form in each of the three regions, the switches found by bracketing and bisection
//! on that closed form (no Runge–Kutta anywhere). A cosine forcing is φ = π/2.

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Region {
    /// x > 1: tooth contact on the drive flank.
    Front,
    /// |x| ≤ 1: inside the backlash, no force.
    Gap,
    /// x < −1: contact on the back flank (inverse mesh).
    Back,
}

#[derive(Debug, Clone, Copy)]
pub struct Oscillator {
    pub zeta: f64,
    pub fm: f64,
    pub fa: f64,
    pub omega: f64,
    /// φ of the forcing F_a sin(Ωτ + φ), rad.
    pub phase: f64,
}

/// The closed-form solution in one region from (τ₀, x₀, v₀).
struct Piece {
    region: Region,
    tau0: f64,
    /// Particular solution x_p = p0 + p1 (τ − τ₀) + X sin(Ωτ + φ) + Y cos(Ωτ + φ).
    p0: f64,
    p1: f64,
    px: f64,
    py: f64,
    /// Homogeneous coefficients (see `eval`; for the undamped gap `b` is ½F_m).
    a: f64,
    b: f64,
}

impl Oscillator {
    fn piece(&self, region: Region, tau0: f64, x0: f64, v0: f64) -> Piece {
        let (z, w, fa) = (self.zeta, self.omega, self.fa);
        let (s, c) = (w * tau0 + self.phase).sin_cos();
        let (p0, p1, px, py) = match region {
            Region::Gap => {
                // x'' + 2ζx' = F_m + F_a sin: ramp F_m/(2ζ) plus a harmonic part.
                let px = -fa / (w * w + 4.0 * z * z);
                let ramp = if z > 0.0 { self.fm / (2.0 * z) } else { 0.0 };
                (0.0, ramp, px, 2.0 * z * px / w)
            }
            Region::Front | Region::Back => {
                let offset = if region == Region::Front { 1.0 } else { -1.0 };
                let d = (1.0 - w * w).powi(2) + (2.0 * z * w).powi(2);
                (self.fm + offset, 0.0, fa * (1.0 - w * w) / d, -2.0 * z * w * fa / d)
            }
        };
        // Particular value and slope at τ₀ (p0 is fixed later for the gap).
        let xp = px * s + py * c;
        let vp = p1 + w * (px * c - py * s);
        match region {
            Region::Gap if z == 0.0 => {
                // Undamped: x = C1 + C2 u + ½F_m u² + harmonic part.
                Piece { region, tau0, p0: x0 - xp, p1: 0.0, px, py, a: v0 - vp, b: 0.5 * self.fm }
            }
            Region::Gap => {
                // h = C1 + C2 e^{−2ζu}; the ramp's constant is absorbed into p0 = C1.
                let c2 = -(v0 - vp) / (2.0 * z);
                let c1 = x0 - xp - c2;
                Piece { region, tau0, p0: c1, p1, px, py, a: c2, b: 0.0 }
            }
            _ => {
                let wd = (1.0 - z * z).sqrt();
                let a = x0 - p0 - xp;
                let b = (v0 - vp + z * a) / wd;
                Piece { region, tau0, p0, p1, px, py, a, b }
            }
        }
    }

    fn eval(&self, p: &Piece, tau: f64) -> (f64, f64) {
        let (z, w) = (self.zeta, self.omega);
        let u = tau - p.tau0;
        let (s, c) = (w * tau + self.phase).sin_cos();
        let x = p.p0 + p.p1 * u + p.px * s + p.py * c;
        let v = p.p1 + w * (p.px * c - p.py * s);
        match p.region {
            Region::Gap if z == 0.0 => (x + p.a * u + p.b * u * u, v + p.a + 2.0 * p.b * u),
            Region::Gap => {
                let e = (-2.0 * z * u).exp();
                (x + p.a * e, v - 2.0 * z * p.a * e)
            }
            _ => {
                let wd = (1.0 - z * z).sqrt();
                let e = (-z * u).exp();
                let (sd, cd) = (wd * u).sin_cos();
                let h = e * (p.a * cd + p.b * sd);
                let hv = e * (-z * (p.a * cd + p.b * sd) + wd * (-p.a * sd + p.b * cd));
                (x + h, v + hv)
            }
        }
    }

    /// The switching function of a region: its sign changes where the region is left.
    fn boundary(region: Region, x: f64) -> f64 {
        match region {
            Region::Front => x - 1.0,
            Region::Back => -1.0 - x,
            Region::Gap => (1.0 - x).min(x + 1.0),
        }
    }

    pub fn region_of(x: f64, v: f64) -> Region {
        if x > 1.0 || (x == 1.0 && v > 0.0) {
            Region::Front
        } else if x < -1.0 || (x == -1.0 && v < 0.0) {
            Region::Back
        } else {
            Region::Gap
        }
    }

    /// Integrates from (x₀, v₀) at τ = 0 to `tau_end`, returning x at the (increasing)
    /// `samples` and the final (x, v). Switches: the boundary function is scanned on a grid
    /// of 1/64 of the shorter of the forcing and natural periods; a sign change, or an
    /// extremum inside an interval that crosses the boundary (found by bisection on the
    /// slope), is refined by bisection to the last bit.
    pub fn run(&self, x0: f64, v0: f64, tau_end: f64, samples: &[f64]) -> (Vec<f64>, (f64, f64), usize) {
        let h = (2.0 * std::f64::consts::PI / self.omega.max(1.0)) / 64.0;
        let mut region = Self::region_of(x0, v0);
        let mut piece = self.piece(region, 0.0, x0, v0);
        let mut out = Vec::with_capacity(samples.len());
        let mut next_sample = 0;
        let mut tau = 0.0;
        let mut switches = 0;
        while tau < tau_end {
            let t1 = (tau + h).min(tau_end);
            let g = |t: f64| Self::boundary(region, self.eval(&piece, t).0);
            let (g0, g1) = (g(tau), g(t1));
            // Where does this interval leave the region, if at all?
            let mut exit = None;
            if g1 < 0.0 {
                exit = Some(bisect(tau, t1, |t| g(t) >= 0.0));
            } else {
                let v0 = self.eval(&piece, tau).1;
                let v1 = self.eval(&piece, t1).1;
                if v0 * v1 < 0.0 {
                    let tm = bisect(tau, t1, |t| self.eval(&piece, t).1 * v0 > 0.0);
                    if g(tm) < 0.0 && g0 >= 0.0 {
                        exit = Some(bisect(tau, tm, |t| g(t) >= 0.0));
                    }
                }
            }
            let t_stop = exit.unwrap_or(t1);
            while next_sample < samples.len() && samples[next_sample] <= t_stop {
                out.push(self.eval(&piece, samples[next_sample]).0);
                next_sample += 1;
            }
            tau = t_stop;
            if exit.is_some() {
                let (x, v) = self.eval(&piece, tau);
                // Leaving contact always enters the gap; leaving the gap enters the flank
                // that was reached.
                region = match region {
                    Region::Front | Region::Back => Region::Gap,
                    Region::Gap if x > 0.0 => Region::Front,
                    Region::Gap => Region::Back,
                };
                piece = self.piece(region, tau, x, v);
                switches += 1;
            }
        }
        (out, self.eval(&piece, tau), switches)
    }
}

/// The last τ in [a, b] for which `inside` holds (inside(a) is assumed), to the last bit.
fn bisect(mut a: f64, mut b: f64, inside: impl Fn(f64) -> bool) -> f64 {
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if inside(m) {
            a = m;
        } else {
            b = m;
        }
    }
    b
}

/// Extremes of x over a record and the period of the motion.
#[derive(Debug, Clone, Copy)]
pub struct Response {
    pub min: f64,
    pub max: f64,
    /// The least k ≤ 4 with x(t + kT) = x(t) to 1e-6 over the record (T the forcing period),
    /// `None` for irregular motion.
    pub period: Option<usize>,
}

impl Response {
    /// From x sampled `points` times per forcing period.
    pub fn of(x: &[f64], points: usize) -> Self {
        let (min, max) = x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        let period = (1..=4).find(|k| {
            let lag = k * points;
            (lag..x.len()).all(|i| (x[i] - x[i - lag]).abs() < 1e-6)
        });
        Response { min, max, period }
    }

    pub fn amplitude(&self) -> f64 {
        0.5 * (self.max - self.min)
    }

    /// 0: no impact (always in contact), 1: single-sided impacts (contact lost, the back flank
    /// never reached), 2: double-sided impacts (back-flank contact).
    pub fn impacts(&self) -> u8 {
        if self.min < -1.0 {
            2
        } else if self.min < 1.0 {
            1
        } else {
            0
        }
    }
}
