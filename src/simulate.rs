//! Time integration of the condensed gear drive (SPEC §8): the [`Gearbox`] as a switching
//! system for `gearvib-ode`'s DOP853 — every mesh's GD = 0 and GD = −c and every rolling
//! element's δ = 0 are switching functions located by the integrator, Cai's stiffness jumps
//! are scheduled step boundaries, and within a step each mesh stays on one branch of its law.
//!
//! Architecture invariant: the integrator knows nothing of gears; this module is the adapter.

use crate::condensed::gearbox::Gearbox;
use crate::condensed::CouplingRow;
use gearvib_coupling::mesh::{MeshRegime, PairSet};
use gearvib_ode::{Options, Output, SolveError, Solver, SwitchAction, SwitchEvent, System};

/// The gearbox with the branch state the integrator needs.
pub struct GearboxSystem<'a> {
    pub gearbox: &'a Gearbox,
    branch: Vec<(MeshRegime, PairSet)>,
    /// Number of switching functions per bearing (one per rolling element).
    bearing_offsets: Vec<usize>,
    /// Located switches per mesh regime entered: [normal, interruption, inverse] per mesh.
    pub regime_entries: Vec<[u64; 3]>,
    pub bearing_switches: u64,
    deflections: Vec<f64>,
}

impl<'a> GearboxSystem<'a> {
    pub fn new(gearbox: &'a Gearbox, t0: f64, y0: &[f64]) -> Self {
        let mut offsets = Vec::new();
        let mut at = 2 * gearbox.meshes.len();
        for b in &gearbox.bearings {
            offsets.push(at);
            at += b.bearing.element_count();
        }
        let max_elements = gearbox.bearings.iter().map(|b| b.bearing.element_count()).max().unwrap_or(0);
        let mut s = Self {
            gearbox,
            branch: vec![(MeshRegime::Normal, PairSet { youngest: 0, count: 0 }); gearbox.meshes.len()],
            bearing_offsets: offsets,
            regime_entries: vec![[0; 3]; gearbox.meshes.len()],
            bearing_switches: 0,
            deflections: vec![0.0; max_elements],
        };
        s.update_branch(t0, y0);
        s
    }

    fn update_branch(&mut self, t: f64, y: &[f64]) {
        let m = self.gearbox.size();
        for (k, mc) in self.gearbox.meshes.iter().enumerate() {
            let (gd, _) = mc.gearing_deformation(t, y, m);
            let regime = mc.mesh.law().regime(gd);
            if regime != self.branch[k].0 {
                let slot = match regime {
                    MeshRegime::Normal => 0,
                    MeshRegime::Interruption => 1,
                    MeshRegime::Inverse => 2,
                };
                self.regime_entries[k][slot] += 1;
            }
            self.branch[k] = (regime, mc.mesh.stiffness().pairs_at(t));
        }
    }
}

impl GearboxSystem<'_> {
    /// What switching function `index` is, in the gearbox's terms.
    pub fn switching_name(&self, index: usize) -> String {
        let meshes = self.gearbox.meshes.len();
        if index < 2 * meshes {
            let what = if index % 2 == 0 { "GD = 0" } else { "GD = −c" };
            return format!("mesh {} {what}", self.gearbox.meshes[index / 2].name);
        }
        for (b, &offset) in self.gearbox.bearings.iter().zip(&self.bearing_offsets) {
            if index >= offset && index < offset + b.bearing.element_count() {
                return format!("bearing {} element {} contact", b.name, index - offset);
            }
        }
        format!("switching function {index}")
    }
}

impl System for GearboxSystem<'_> {
    fn dim(&self) -> usize {
        2 * self.gearbox.size()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.gearbox.rhs_on_branch(t, y, dy, &self.branch);
    }

    fn switching_count(&self) -> usize {
        2 * self.gearbox.meshes.len() + self.gearbox.bearings.iter().map(|b| b.bearing.element_count()).sum::<usize>()
    }

    fn switching(&mut self, t: f64, y: &[f64], g: &mut [f64]) {
        let m = self.gearbox.size();
        for (k, mc) in self.gearbox.meshes.iter().enumerate() {
            let (gd, _) = mc.gearing_deformation(t, y, m);
            let [a, b] = mc.mesh.switching_functions(gd);
            g[2 * k] = a;
            g[2 * k + 1] = b;
        }
        for (b, &offset) in self.gearbox.bearings.iter().zip(&self.bearing_offsets) {
            let n = b.bearing.element_count();
            let delta = b.relative_displacement(&y[..m]);
            b.bearing.deflections(t, &delta, &mut self.deflections[..n]);
            g[offset..offset + n].copy_from_slice(&self.deflections[..n]);
        }
    }

    fn on_switch(&mut self, t: f64, y: &mut [f64], events: &[SwitchEvent]) -> SwitchAction {
        let mesh_switches = 2 * self.gearbox.meshes.len();
        self.bearing_switches += events.iter().filter(|e| e.index >= mesh_switches).count() as u64;
        self.update_branch(t, y);
        SwitchAction::Continue
    }

    fn next_time_event(&self, t: f64) -> Option<f64> {
        let next = self.gearbox.meshes.iter().map(|m| m.mesh.next_jump_after(t)).fold(f64::INFINITY, f64::min);
        next.is_finite().then_some(next)
    }

    fn on_time_event(&mut self, t: f64, y: &mut [f64]) -> SwitchAction {
        self.update_branch(t, y);
        SwitchAction::Continue
    }
}

/// Settings of a simulation.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SimulationOptions {
    /// Start time, s: a run continued from an earlier `final_state` starts where that one
    /// ended, so the transmission error, Cai's stiffness and the cage keep their phase.
    pub t_start: f64,
    pub t_end: f64,
    pub rtol: f64,
    pub atol: f64,
    /// Output points per mesh period of the first mesh.
    pub points_per_mesh_period: usize,
    /// Linear functionals of the displacement recorded on the output grid (e.g. one DOF of a
    /// node, in physical units: a row of the modal matrix).
    #[serde(skip)]
    pub probes: Vec<CouplingRow>,
    /// Step attempts before the run gives up with "too many steps" (what was computed is
    /// kept); `None`: 10⁷.
    pub max_steps: Option<u64>,
}

impl Default for SimulationOptions {
    /// From t = 0, tolerances 1e-8 / 1e-12, 20 points per mesh period; `t_end` must be set.
    fn default() -> Self {
        SimulationOptions {
            t_start: 0.0,
            t_end: 0.0,
            rtol: 1e-8,
            atol: 1e-12,
            points_per_mesh_period: 20,
            probes: Vec::new(),
            max_steps: None,
        }
    }
}

/// Time courses on the output grid.
#[derive(Debug, Clone)]
pub struct Simulation {
    pub t: Vec<f64>,
    /// GD of every mesh at every output time: `gd[mesh][i]`, m.
    pub gearing_deformation: Vec<Vec<f64>>,
    /// Normal force of every mesh, N.
    pub mesh_force: Vec<Vec<f64>>,
    /// Force of every rolling bearing on its inner race (x, y, z), N: `bearing_force[b][c][i]`.
    pub bearing_force: Vec<[Vec<f64>; 3]>,
    /// The probes of the options at every output time.
    pub probe_values: Vec<Vec<f64>>,
    pub regime_entries: Vec<[u64; 3]>,
    pub mesh_switches: u64,
    /// Located mesh switches: (time s, mesh, function) with function 0 for GD = 0 and 1 for
    /// GD = −c.
    pub mesh_events: Vec<(f64, usize, usize)>,
    pub bearing_switches: u64,
    pub steps: u64,
    pub rhs_evaluations: u64,
    /// The integrator's full counters (rejected steps, dense outputs, switching evaluations).
    pub solver_stats: gearvib_ode::Stats,
    /// The error that ended the run early, if any (what was computed is kept).
    pub error: Option<SolveError>,
    /// Final state (to continue from) and its time, s (t_end unless the run stopped early).
    pub final_state: Vec<f64>,
    pub final_time: f64,
    /// The last (up to 5) located switches, oldest first: (time s, which coupling and
    /// function) — where a run that fails was chattering.
    pub last_switches: Vec<(f64, String)>,
}

/// Integrate the gearbox from `y0` at `options.t_start` to `options.t_end`.
pub fn simulate(gearbox: &Gearbox, y0: &[f64], options: &SimulationOptions) -> Simulation {
    simulate_with_progress(gearbox, y0, options, &mut |_| {})
}

/// [`simulate`], calling `progress(t)` after every accepted step (for a progress display).
pub fn simulate_with_progress(
    gearbox: &Gearbox,
    y0: &[f64],
    options: &SimulationOptions,
    progress: &mut dyn FnMut(f64),
) -> Simulation {
    let period = gearbox.meshes.first().map_or(1e-3, |m| m.mesh.period());
    let dt = period / options.points_per_mesh_period.max(1) as f64;
    // The grid is k·dt in absolute time, so a continued run samples at the same instants as an
    // uninterrupted one would (the 1e-9 keeps a start at an exact multiple of dt on it).
    let t0 = options.t_start;
    let (first, last) = ((t0 / dt - 1e-9).ceil().max(0.0) as usize, (options.t_end / dt + 1e-9).floor() as usize);
    let grid: Vec<f64> = (first..=last).map(|k| k as f64 * dt).filter(|&t| t >= t0 && t <= options.t_end).collect();
    let mut system = GearboxSystem::new(gearbox, t0, y0);
    let opts = Options {
        rtol: gearvib_ode::Tolerance::Scalar(options.rtol),
        atol: gearvib_ode::Tolerance::Scalar(options.atol),
        max_steps: options.max_steps.unwrap_or(Options::default().max_steps),
        ..Options::default()
    };

    let mut observer = |t: f64, _: &[f64]| progress(t);
    let mut record = Recorder::new(gearbox, &options.probes, grid.len());
    // The grid in chunks: only one chunk's full states are held at a time (a 10⁴-period run at
    // 40 points per period would otherwise keep ~1 GB of states for a few time courses).
    const CHUNK: usize = 4096;
    let (result, stats, final_state, final_time) = match Solver::new(&system, opts) {
        Ok(mut solver) => {
            let mut result = solver.init(t0, y0);
            let mut start = 0;
            while result.is_ok() {
                let end = (start + CHUNK).min(grid.len());
                let chunk_end = if end == grid.len() { options.t_end } else { grid[end - 1] };
                let mut output = Output::grid(grid[start..end].to_vec());
                let step = solver.integrate_observed(&mut system, chunk_end, &mut output, &mut observer);
                record.absorb(gearbox, &options.probes, &output);
                result = step.map(|_| ());
                if end == grid.len() {
                    break;
                }
                start = end;
            }
            (result, solver.stats(), solver.y().to_vec(), solver.t())
        }
        Err(e) => (Err(e), Default::default(), y0.to_vec(), t0),
    };
    let mesh_switches = record.mesh_events.len() as u64;
    Simulation {
        t: record.t,
        gearing_deformation: record.gd,
        mesh_force: record.force,
        bearing_force: record.bearing_force,
        probe_values: record.probes,
        regime_entries: system.regime_entries.clone(),
        mesh_switches,
        mesh_events: record.mesh_events,
        bearing_switches: system.bearing_switches,
        steps: stats.accepted,
        rhs_evaluations: stats.rhs_evals,
        solver_stats: stats,
        error: result.err(),
        final_state,
        final_time,
        last_switches: record.last_switches.into_iter().map(|(t, i)| (t, system.switching_name(i))).collect(),
    }
}

/// The time courses a simulation keeps, filled chunk by chunk from the integrator's grid
/// output.
struct Recorder {
    t: Vec<f64>,
    gd: Vec<Vec<f64>>,
    force: Vec<Vec<f64>>,
    bearing_force: Vec<[Vec<f64>; 3]>,
    probes: Vec<Vec<f64>>,
    mesh_events: Vec<(f64, usize, usize)>,
    /// The last 5 located switches: (time, switching function).
    last_switches: std::collections::VecDeque<(f64, usize)>,
}

impl Recorder {
    fn new(gearbox: &Gearbox, probes: &[CouplingRow], count: usize) -> Self {
        let n = gearbox.meshes.len();
        Recorder {
            t: Vec::with_capacity(count),
            gd: vec![Vec::with_capacity(count); n],
            force: vec![Vec::with_capacity(count); n],
            bearing_force: gearbox
                .bearings
                .iter()
                .map(|_| std::array::from_fn(|_| Vec::with_capacity(count)))
                .collect(),
            probes: vec![Vec::with_capacity(count); probes.len()],
            mesh_events: Vec::new(),
            last_switches: std::collections::VecDeque::with_capacity(6),
        }
    }

    fn absorb(&mut self, gearbox: &Gearbox, probes: &[CouplingRow], output: &Output) {
        let traj = &output.grid_values;
        let m = gearbox.size();
        for (i, &t) in traj.t.iter().enumerate() {
            let (x, v) = traj.y[i * 2 * m..(i + 1) * 2 * m].split_at(m);
            self.t.push(t);
            for (k, mc) in gearbox.meshes.iter().enumerate() {
                let e = mc.mesh.evaluate(t, mc.row.value(x), mc.row.value(v));
                self.gd[k].push(e.gearing_deformation);
                self.force[k].push(e.force);
            }
            for (b, out) in gearbox.bearings.iter().zip(&mut self.bearing_force) {
                let f = b.force(t, x, v);
                for c in 0..3 {
                    out[c].push(f[c]);
                }
            }
            for (p, out) in probes.iter().zip(&mut self.probes) {
                out.push(p.value(x));
            }
        }
        let meshes = gearbox.meshes.len();
        for e in &output.events {
            if e.index < 2 * meshes {
                self.mesh_events.push((e.t, e.index / 2, e.index % 2));
            }
            if self.last_switches.len() == 5 {
                self.last_switches.pop_front();
            }
            self.last_switches.push_back((e.t, e.index));
        }
    }
}

impl Simulation {
    /// Where a failed run stood, in the gearbox's terms: the time, what the integrator reported
    /// (a non-finite state component is named by its block and mode), every mesh's GD and
    /// force and every bearing's force at the last state, and the coupling carrying the largest
    /// force — the usual suspect when a contact law drives the step size down. `None` for a
    /// run that completed.
    pub fn failure_report(&self, gearbox: &Gearbox) -> Option<String> {
        let error = self.error.as_ref()?;
        let m = gearbox.size();
        let (x, v) = self.final_state.split_at(m);
        let t = self.final_time;
        let mut text = format!("{error}");
        if let SolveError::NonFinite { component, .. } = error {
            let (k, what) = if *component < m { (*component, "displacement") } else { (component - m, "velocity") };
            if let Some(b) = gearbox.linear.blocks.iter().find(|b| k >= b.offset && k < b.offset + b.count()) {
                text += &format!(" — the {what} of mode {} of `{}`", k - b.offset + 1, b.name);
            }
        }
        let mut parts = Vec::new();
        let mut largest: Option<(f64, String)> = None;
        let mut note = |force: f64, name: String| {
            if !force.is_finite() || largest.as_ref().is_none_or(|(f, _)| force.abs() > *f) {
                largest = Some((if force.is_finite() { force.abs() } else { f64::INFINITY }, name));
            }
        };
        for mc in &gearbox.meshes {
            let e = mc.mesh.evaluate(t, mc.row.value(x), mc.row.value(v));
            parts.push(format!("mesh {} GD = {:.4e} m, F = {:.4e} N", mc.name, e.gearing_deformation, e.force));
            note(e.force, format!("mesh {}", mc.name));
        }
        for b in &gearbox.bearings {
            let f = b.force(t, x, v);
            let size = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
            parts.push(format!("bearing {} |F| = {size:.4e} N", b.name));
            note(size, format!("bearing {}", b.name));
        }
        text += &format!("; state at t = {t:e} s: {}", parts.join(", "));
        if let Some((_, name)) = largest {
            text += &format!("; the largest coupling force is in {name}");
        }
        if !self.last_switches.is_empty() {
            let list: Vec<String> = self.last_switches.iter().map(|(t, n)| format!("{n} at {t:e} s")).collect();
            text += &format!("; last located switches: {}", list.join(", "));
        }
        Some(text)
    }
}
