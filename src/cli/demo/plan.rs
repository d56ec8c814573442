//! Every operating point, parameter range and grid of `gearvib demo`, in one place.
//!
//! The points and ranges are those docs/reference-gearbox.md recommends for the calibrated
//! reference gearbox (issue 14, item 6); re-tuning the demo is an edit of the tables below and
//! nothing else. The report's texts (which point, which range, how fine) are written from
//! these values, so they cannot disagree with what ran.

/// The paper's reference damping of G1, b₁^ref = 1.63·10³ N s/m (its §3.2).
pub const B1_REF: f64 = 1.63e3;

/// One operating point simulated from the static state (time courses and single-point views).
#[derive(Debug, Clone, Copy)]
pub struct Point {
    /// Sub-folder of the demo folder ("" = the folder itself).
    pub folder: &'static str,
    pub rpm: f64,
    /// Static twist Δφ, rad.
    pub load: f64,
    /// What the point is meant to show (the report adds what it did show).
    pub what: &'static str,
}

/// Mesh stiffness of the first mesh during a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stiffness {
    /// As in the model file (constant k̄ for the reference gearbox).
    Model,
    /// Cai's time-varying law on the first mesh, no phase shift to the transmission error (the
    /// paper's Fig. 8: "time varying meshing stiffness … in the gear mesh G₁ only").
    Cai,
}

/// One bifurcation diagram: a `gearvib sweep` run inside the demo folder.
#[derive(Debug, Clone, Copy)]
pub struct SweepPlan {
    /// Sub-folder of the demo folder.
    pub folder: &'static str,
    /// Heading in the report.
    pub title: &'static str,
    /// The paper's figure it corresponds to.
    pub paper: &'static str,
    /// `--param` of `gearvib sweep`.
    pub param: &'static str,
    /// Unit of the parameter as the report prints it.
    pub unit: &'static str,
    pub from: f64,
    pub to: f64,
    /// Points per direction, full demo and `--quick`.
    pub steps: usize,
    pub quick_steps: usize,
    /// Up and down (hysteresis), or up only.
    pub both: bool,
    /// The fixed operating point (the swept one of the two is ignored).
    pub rpm: f64,
    pub load: f64,
    pub stiffness: Stiffness,
    /// The full demo's periods per point for this sweep, where they differ from the plan's
    /// (`--quick` always uses its own grid).
    pub grid: Option<Grid>,
}

/// Periods per sweep point (`--transient`, `--record`, `--max-transient`, `--max-period`).
#[derive(Debug, Clone, Copy)]
pub struct Grid {
    pub transient: u64,
    pub record: u64,
    pub max_transient: u64,
    pub max_period: usize,
}

/// The time courses of the paper's Figs. 9–10: G1's damping varied at one operating point.
#[derive(Debug, Clone)]
pub struct DampingStudy {
    pub rpm: f64,
    pub load: f64,
    /// b₁/b₁^ref of each run.
    pub ratios: &'static [f64],
    /// Simulated time, s.
    pub t_end: f64,
}

/// The regime map: speed (from, to, points) × load Δφ (from, to, points).
#[derive(Debug, Clone, Copy)]
pub struct MapPlan {
    pub rpm: (f64, f64, usize),
    pub load: (f64, f64, usize),
}

/// The cascade of the built-in single-mesh pair (examples/ks-cascade.toml), rpm.
#[derive(Debug, Clone, Copy)]
pub struct CascadePlan {
    pub from: f64,
    pub to: f64,
}

/// The whole demo.
#[derive(Debug, Clone)]
pub struct Plan {
    pub quick: bool,
    /// Simulated time of each operating point, s.
    pub t_end: f64,
    pub points: &'static [Point],
    pub sweeps: &'static [SweepPlan],
    pub grid: Grid,
    pub damping: DampingStudy,
    pub map: MapPlan,
    pub cascade: CascadePlan,
    /// Speeds of the rotor's Campbell diagram: from, to (rpm), count.
    pub rotor_rpm: (f64, f64, usize),
    /// Mesh periods the largest Lyapunov exponent of each operating point is averaged over
    /// (`simulate --lyapunov`); `None`: not computed.
    pub lyapunov_periods: Option<u64>,
}

/// The operating points, one per regime of G1 that the paper's Fig. 6 shows versus load (docs/reference-gearbox.md, "Recommended demo points", read from the
/// calibrated gearbox's full-length sweeps; tests/cli.rs checks the regimes of the quick run).
const POINTS: &[Point] = &[
    Point { folder: "", rpm: 2300.0, load: 0.03, what: "the paper's load: G1 loses contact (mesh interruption)" },
    // At 2300 rpm the inverse mesh of the sweeps (0.005 rad) needs the warm start of a chain;
    // from the static state within the demo's run it shows at very light load and 3500 rpm.
    Point {
        folder: "inverse-mesh",
        rpm: 3500.0,
        load: 0.001,
        what: "very light load: G1 strikes its back flanks (inverse mesh)",
    },
    Point {
        folder: "interruption",
        rpm: 2300.0,
        load: 0.05,
        what: "medium load: periodic motion with impacts (mesh interruption)",
    },
    Point { folder: "constant-mesh", rpm: 2300.0, load: 0.10, what: "high load: G1 in constant mesh" },
];

/// The paper's Fig. 7: G1's damping ratio with constant stiffness; Fig. 8 is the same sweep with
/// Cai's law.
const DAMPING_CONSTANT: SweepPlan = SweepPlan {
    folder: "damping-constant",
    title: "GD versus G1's damping ratio, constant stiffness",
    paper: "Fig. 7",
    param: "damping:G1",
    unit: "",
    from: 0.25,
    to: 2.0,
    steps: 15,
    quick_steps: 4,
    both: false,
    rpm: 2300.0,
    load: 0.03,
    stiffness: Stiffness::Model,
    grid: None,
};

/// The bifurcation diagrams (the paper's Figs. 4–8), in the report's order.
const SWEEPS: &[SweepPlan] = &[
    SweepPlan {
        folder: "speed",
        title: "GD versus speed, wide range",
        paper: "Fig. 4",
        param: "rpm",
        unit: "rpm",
        from: 1500.0,
        to: 3500.0,
        steps: 21,
        quick_steps: 5,
        both: true,
        rpm: 2300.0,
        load: 0.03,
        stiffness: Stiffness::Model,
        grid: None,
    },
    SweepPlan {
        folder: "speed-zoom",
        title: "GD versus speed, zoomed on the range of the paper's period doubling",
        paper: "Fig. 5",
        param: "rpm",
        unit: "rpm",
        from: 2200.0,
        to: 2600.0,
        // 25 rpm: three points in each of the windows with a 4- and a 2-revolution cycle
        // (2260–2330 and 2490–2570 rpm, docs/reference-gearbox.md, "The drive period").
        steps: 17,
        quick_steps: 5,
        both: true,
        rpm: 2300.0,
        load: 0.03,
        stiffness: Stiffness::Model,
        // 16 revolutions of the driving shaft recorded (23 G1 periods each): the drive
        // section shows cycles of up to 8 revolutions, where the sweeps' 64 periods hold under
        // 3 revolutions. About 10 s per point on a core.
        grid: Some(Grid { transient: 100, record: 368, max_transient: 100, max_period: 32 }),
    },
    SweepPlan {
        folder: "load",
        title: "GD versus load",
        paper: "Fig. 6",
        param: "load",
        unit: "rad",
        from: 0.005,
        to: 0.12,
        steps: 24,
        quick_steps: 6,
        both: true,
        rpm: 2300.0,
        load: 0.03,
        stiffness: Stiffness::Model,
        grid: None,
    },
    DAMPING_CONSTANT,
    SweepPlan {
        folder: "damping-cai",
        title: "GD versus G1's damping ratio, Cai's time-varying stiffness",
        paper: "Fig. 8",
        stiffness: Stiffness::Cai,
        ..DAMPING_CONSTANT
    },
];

impl Plan {
    /// The full case study (under 15 minutes on two cores; see README, "Set-up").
    pub fn full() -> Self {
        Plan {
            quick: false,
            t_end: 0.03,
            points: POINTS,
            sweeps: SWEEPS,
            // `gearvib sweep`'s defaults.
            grid: Grid { transient: 100, record: 64, max_transient: 200, max_period: 32 },
            damping: DampingStudy { rpm: 2300.0, load: 0.03, ratios: &[0.5, 1.0, 1.5, 2.0], t_end: 0.1 },
            // The region docs/reference-gearbox.md recommends: all four regimes of G1.
            map: MapPlan { rpm: (2000.0, 2600.0, 7), load: (0.005, 0.12, 6) },
            // The example's cascade (docs/sweeps.md): 2 → 4 → … → 64 at 2855–2860 rpm.
            cascade: CascadePlan { from: 2800.0, to: 2870.0 },
            rotor_rpm: (0.0, 10_000.0, 101),
            // 100 periods (+25 to align): λ₁T to about ±0.01, the chaos threshold, at about
            // 15 s per point on the reference gearbox — enough to tell the chaotic points
            // (λ₁T ≈ 0.05–0.5 on this drive) from the others (λ₁ < 0; its size there is not
            // converged: docs/reference-gearbox.md, "What a negative λ₁ means here").
            lyapunov_periods: Some(100),
        }
    }

    /// `--quick`: the same figures on coarse grids and short runs (under a minute on two
    /// cores): periods up to 8 only, transients of 20 periods, so "aperiodic" there often means
    /// "not settled yet"; no Lyapunov exponents at the operating points.
    pub fn quick() -> Self {
        let full = Plan::full();
        Plan {
            quick: true,
            t_end: 0.01,
            grid: Grid { transient: 20, record: 16, max_transient: 20, max_period: 8 },
            damping: DampingStudy { t_end: 0.01, ..full.damping },
            map: MapPlan { rpm: (2000.0, 2600.0, 3), load: (0.005, 0.12, 3) },
            rotor_rpm: (0.0, 10_000.0, 21),
            lyapunov_periods: None,
            ..full
        }
    }

    /// Periods per point of a sweep under this plan.
    pub fn grid(&self, sweep: &SweepPlan) -> Grid {
        match sweep.grid {
            Some(g) if !self.quick => g,
            _ => self.grid,
        }
    }

    /// Points per direction of a sweep under this plan.
    pub fn steps(&self, sweep: &SweepPlan) -> usize {
        if self.quick {
            sweep.quick_steps
        } else {
            sweep.steps
        }
    }
}
