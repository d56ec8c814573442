//! Time integration of the condensed gear drive (SPEC §8): the [`Gearbox`] as a switching
//! system for `gearvib-ode`'s DOP853 — every mesh's GD = 0 and GD = −c and every rolling
//! bearing contact's δ = 0 (each element line, each rib) are switching functions located by
//! the integrator, Cai's stiffness jumps are scheduled step boundaries, and within a step each
//! mesh stays on one branch of its law.
//!
//! Architecture invariant: the integrator knows nothing of gears; this module is the adapter.

use crate::condensed::gearbox::Gearbox;
use crate::condensed::CouplingRow;
use gearvib_coupling::mesh::{Contact, MeshRegime, PairSet};
use gearvib_ode::{
    Crossing, Observer, Options, Output, RootFinder, SolveError, Solver, Step, SwitchAction, SwitchEvent, System,
};

/// The gearbox with the branch state the integrator needs.
#[derive(Debug, Clone)]
pub struct GearboxSystem<'a> {
    pub gearbox: &'a Gearbox,
    branch: Vec<(Contact, PairSet)>,
    /// Per rolling-bearing contact (bearing after bearing): in contact on the current branch.
    loaded: Vec<bool>,
    /// Offset of each bearing's switching functions (one per contact: element lines, ribs).
    bearing_offsets: Vec<usize>,
    /// Located switches per mesh regime entered: [normal, interruption, inverse] per mesh (the
    /// regime at the start is not counted).
    pub regime_entries: Vec<[u64; 3]>,
    pub bearing_switches: u64,
    deflections: Vec<f64>,
    /// From this time on, `min_loaded` follows every bearing switch.
    record_from: f64,
    /// The fewest rolling elements in contact, per bearing, at the bearing switches since
    /// `record_from` (the count changes only there).
    pub min_loaded: Vec<usize>,
}

impl<'a> GearboxSystem<'a> {
    pub fn new(gearbox: &'a Gearbox, t0: f64, y0: &[f64]) -> Self {
        let mut offsets = Vec::new();
        let mut at = 2 * gearbox.meshes.len();
        for b in &gearbox.bearings {
            offsets.push(at);
            at += b.bearing.contact_count();
        }
        let max_elements = gearbox.bearings.iter().map(|b| b.bearing.contact_count()).max().unwrap_or(0);
        let mut s = Self {
            gearbox,
            branch: vec![(Contact::NONE, PairSet { youngest: 0, count: 0 }); gearbox.meshes.len()],
            loaded: vec![false; gearbox.bearings.iter().map(|b| b.bearing.contact_count()).sum()],
            bearing_offsets: offsets,
            regime_entries: vec![[0; 3]; gearbox.meshes.len()],
            bearing_switches: 0,
            deflections: vec![0.0; max_elements],
            record_from: f64::NEG_INFINITY,
            min_loaded: gearbox.bearings.iter().map(|b| b.bearing.element_count()).collect(),
        };
        s.update_branch(t0, y0);
        // The state at the start is where the run begins, not a switch into it.
        s.regime_entries.iter_mut().for_each(|e| *e = [0; 3]);
        s
    }

    fn update_branch(&mut self, t: f64, y: &[f64]) {
        let m = self.gearbox.size();
        for (k, mc) in self.gearbox.meshes.iter().enumerate() {
            let contact = Contact::from_switching_functions(mc.switching_functions(t, y, m));
            let regime = contact.regime();
            if regime != self.branch[k].0.regime() {
                let slot = match regime {
                    MeshRegime::Normal => 0,
                    MeshRegime::Interruption => 1,
                    MeshRegime::Inverse => 2,
                };
                self.regime_entries[k][slot] += 1;
            }
            self.branch[k] = (contact, mc.mesh.stiffness().pairs_at(t));
        }
        // The elements' sides: at a located switch the crossed function already has its new
        // sign (the event time is the bracket's far end).
        let mut at = 0;
        for b in &self.gearbox.bearings {
            let deflections = b.element_deflections(t, &y[..m], &mut self.deflections);
            for (flag, &d) in self.loaded[at..at + deflections.len()].iter_mut().zip(deflections) {
                *flag = d > 0.0;
            }
            at += deflections.len();
        }
    }
}

impl GearboxSystem<'_> {
    /// Puts every mesh and rolling element on the branch of state `y` at `t` (a restart from
    /// an arbitrary state: shooting, a perturbed neighbour), without counting regime entries.
    pub fn sync_branch(&mut self, t: f64, y: &[f64]) {
        let entries = self.regime_entries.clone();
        self.update_branch(t, y);
        self.regime_entries = entries;
    }

    /// Rolling elements of bearing `b` in contact (deflection > 0) in state y at t.
    pub fn loaded_elements(&mut self, b: usize, t: f64, y: &[f64]) -> usize {
        let m = self.gearbox.size();
        self.gearbox.bearings[b].loaded_elements(t, &y[..m], &mut self.deflections)
    }

    /// `(f(y + h w) − f(y − h w)) / (2h)` on the current branch, by structure
    /// ([`Gearbox::rhs_difference_on_branch`]): the variational equations' Jacobian-vector
    /// product at the cost of about one right-hand side instead of two.
    pub fn rhs_difference(&self, t: f64, y: &[f64], w: &[f64], h: f64, out: &mut [f64]) {
        self.gearbox.rhs_difference_on_branch(t, y, w, h, &self.branch, &self.loaded, out);
    }

    /// What switching function `index` is, in the gearbox's terms.
    pub fn switching_name(&self, index: usize) -> String {
        let meshes = self.gearbox.meshes.len();
        if index < 2 * meshes {
            let what = if index % 2 == 0 { "GD = 0" } else { "GD = −c" };
            return format!("mesh {} {what}", self.gearbox.meshes[index / 2].name);
        }
        for (b, &offset) in self.gearbox.bearings.iter().zip(&self.bearing_offsets) {
            if index >= offset && index < offset + b.bearing.contact_count() {
                return format!("bearing {} {} contact", b.name, b.bearing.contact_name(index - offset));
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
        self.gearbox.rhs_on_branch(t, y, dy, &self.branch, &self.loaded);
    }

    fn switching_count(&self) -> usize {
        2 * self.gearbox.meshes.len() + self.gearbox.bearings.iter().map(|b| b.bearing.contact_count()).sum::<usize>()
    }

    fn switching(&mut self, t: f64, y: &[f64], g: &mut [f64]) {
        let m = self.gearbox.size();
        for (k, mc) in self.gearbox.meshes.iter().enumerate() {
            let [a, b] = mc.switching_functions(t, y, m);
            g[2 * k] = a;
            g[2 * k + 1] = b;
        }
        for (b, &offset) in self.gearbox.bearings.iter().zip(&self.bearing_offsets) {
            let deflections = b.element_deflections(t, &y[..m], &mut self.deflections);
            g[offset..offset + deflections.len()].copy_from_slice(deflections);
        }
    }

    fn on_switch(&mut self, t: f64, y: &mut [f64], events: &[SwitchEvent]) -> SwitchAction {
        let mesh_switches = 2 * self.gearbox.meshes.len();
        let bearing_events = events.iter().filter(|e| e.index >= mesh_switches).count();
        self.bearing_switches += bearing_events as u64;
        if bearing_events > 0 && t >= self.record_from {
            for b in 0..self.gearbox.bearings.len() {
                let loaded = self.loaded_elements(b, t, y);
                self.min_loaded[b] = self.min_loaded[b].min(loaded);
            }
        }
        self.update_branch(t, y);
        SwitchAction::Continue
    }

    fn next_time_event(&self, t: f64) -> Option<f64> {
        let next = self.gearbox.meshes.iter().map(|m| m.mesh.next_jump_after(t)).fold(f64::INFINITY, f64::min);
        // An interrupt (crate::interrupt) ends the integration at a time event just ahead, where
        // `on_time_event` stops it: a stopping point within one step, with any stiffness law.
        if crate::interrupt::requested() {
            return Some(next.min(t + 1e-9 * (1.0 + t.abs())));
        }
        next.is_finite().then_some(next)
    }

    fn on_time_event(&mut self, t: f64, y: &mut [f64]) -> SwitchAction {
        self.update_branch(t, y);
        if crate::interrupt::requested() {
            return SwitchAction::Stop;
        }
        SwitchAction::Continue
    }
}

/// What a probe measures at its point: the displacement or the velocity of a linear
/// functional of x (a node DOF, a seat's motion).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ProbeQuantity {
    #[default]
    Displacement,
    Velocity,
}

/// A linear functional of the state recorded on the output grid.
#[derive(Debug, Clone)]
pub struct Probe {
    pub row: CouplingRow,
    pub quantity: ProbeQuantity,
}

impl Probe {
    fn value(&self, x: &[f64], v: &[f64]) -> f64 {
        match self.quantity {
            ProbeQuantity::Displacement => self.row.value(x),
            ProbeQuantity::Velocity => self.row.value(v),
        }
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
    /// Output points per mesh period of the first mesh; 0: no time courses (a sweep needs
    /// only the extrema and stroboscopic samples).
    pub points_per_mesh_period: usize,
    /// Linear functionals of the state recorded on the output grid (e.g. one DOF of a node,
    /// in physical units: a row of the modal matrix, or its velocity).
    #[serde(skip)]
    pub probes: Vec<Probe>,
    /// Step attempts before the run gives up with "too many steps" (what was computed is
    /// kept); `None`: 10⁷.
    pub max_steps: Option<u64>,
    /// Start of the record window, s: GD extrema, stroboscopic samples and the contact
    /// regimes seen are kept from here on (a sweep's transient lies before it). `None`: from
    /// the start.
    pub record_from: Option<f64>,
    /// Keep the stroboscopic (Poincaré) samples of every mesh at the multiples of its own mesh
    /// period, t = kT (the phase of its excitation is the same at each).
    pub stroboscopic: bool,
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
            record_from: None,
            stroboscopic: false,
        }
    }
}

/// Whether a located extremum of GD is a maximum or a minimum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ExtremumKind {
    Maximum,
    Minimum,
}

/// A local extremum of a mesh's GD, located where dGD/dt changes sign on the dense output:
/// its value does not depend on the output grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremum {
    /// s
    pub t: f64,
    /// GD there, m.
    pub value: f64,
    pub kind: ExtremumKind,
}

/// GD and dGD/dt of one mesh at t = kT (T its mesh period): one point of its Poincaré map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StroboscopicSample {
    /// s
    pub t: f64,
    /// m
    pub gd: f64,
    /// m/s
    pub gd_rate: f64,
}

/// Which contact regimes a mesh passed through in the record window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RegimesSeen {
    pub normal: bool,
    pub interruption: bool,
    pub inverse: bool,
}

impl RegimesSeen {
    fn note(&mut self, regime: MeshRegime) {
        match regime {
            MeshRegime::Normal => self.normal = true,
            MeshRegime::Interruption => self.interruption = true,
            MeshRegime::Inverse => self.inverse = true,
        }
    }

    /// The mesh regime of SPEC §9 over the window: constant mesh, interruption only
    /// (single-sided impacts), or with inverse mesh (double-sided impacts).
    pub fn summary(&self) -> MeshRegime {
        if self.inverse {
            MeshRegime::Inverse
        } else if self.interruption {
            MeshRegime::Interruption
        } else {
            MeshRegime::Normal
        }
    }
}

/// A located change of one mesh's contact: the front (driving) or the back flanks coming into
/// or out of contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactChange {
    /// s
    pub t: f64,
    pub mesh: usize,
    /// The back flanks (GD_b = c); else the front flanks (GD = 0).
    pub back: bool,
    /// Contact made (else lost).
    pub touch: bool,
}

/// A mesh's contact over a time window, replayed from its state at the run's start and the
/// located contact changes: what the regime label and the switch counts of a summary come
/// from, so that they always agree.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactWindow {
    /// The contact state at the window's start.
    pub at_start: Contact,
    pub front_made: u64,
    pub front_lost: u64,
    pub back_made: u64,
    pub back_lost: u64,
    /// The window saw the front flanks touching, the back flanks touching, free flight.
    pub front_seen: bool,
    pub back_seen: bool,
    pub free_seen: bool,
}

impl ContactWindow {
    fn see(&mut self, c: Contact) {
        self.front_seen |= c.front;
        self.back_seen |= c.back;
        self.free_seen |= !c.front && !c.back;
    }

    /// Located switches in the window.
    pub fn switches(&self) -> u64 {
        self.front_made + self.front_lost + self.back_made + self.back_lost
    }

    /// The regime's name: constant mesh (front flanks only), no contact (free flight only),
    /// mesh interruption (front flanks and free flight), inverse mesh (both flanks), or
    /// contact on the back flanks only (with or without free flight).
    pub fn label(&self) -> &'static str {
        match (self.front_seen, self.back_seen, self.free_seen) {
            (true, true, _) => "inverse mesh (double-sided impacts)",
            (true, false, true) => "mesh interruption (single-sided impacts)",
            (true, false, false) => "constant mesh",
            (false, true, true) => "back-flank impacts only (single-sided impacts on the back flanks)",
            (false, true, false) => "constant back-flank mesh",
            (false, false, _) => "no contact (the flanks never touched)",
        }
    }
}

/// Time courses on the output grid.
#[derive(Debug, Clone)]
pub struct Simulation {
    pub t: Vec<f64>,
    /// GD of every mesh at every output time: `gd[mesh][i]`, m.
    pub gearing_deformation: Vec<Vec<f64>>,
    /// dGD/dt of every mesh at every output time, m/s (phase portraits).
    pub gearing_deformation_rate: Vec<Vec<f64>>,
    /// Normal force of every mesh, N: the front flanks' force minus the back flanks' (negative
    /// in inverse mesh, as in the torsional law).
    pub mesh_force: Vec<Vec<f64>>,
    /// Force of every rolling bearing on its inner race (x, y, z), N: `bearing_force[b][c][i]`.
    pub bearing_force: Vec<[Vec<f64>; 3]>,
    /// The probes of the options at every output time.
    pub probe_values: Vec<Vec<f64>>,
    /// Every located extremum of every mesh's GD in the record window, in time order.
    pub extrema: Vec<Vec<Extremum>>,
    /// The stroboscopic samples of every mesh in the record window (if requested).
    pub stroboscopic: Vec<Vec<StroboscopicSample>>,
    /// The contact regimes each mesh passed through in the record window (from the state at
    /// its start and the located switches in it, not from samples).
    pub regimes_seen: Vec<RegimesSeen>,
    /// The fewest rolling elements in contact per bearing in the record window (0: the
    /// bearing lost contact on all its elements).
    pub bearing_min_loaded: Vec<usize>,
    pub regime_entries: Vec<[u64; 3]>,
    pub mesh_switches: u64,
    /// Located mesh switches: (time s, mesh, function) with function 0 for the front flanks
    /// (GD = 0) and 1 for the back flanks (GD = −c in torsion).
    pub mesh_events: Vec<(f64, usize, usize)>,
    /// Every mesh's contact state at the start of the run.
    pub initial_contact: Vec<Contact>,
    /// The located mesh switches as contact changes, in time order.
    pub contact_changes: Vec<ContactChange>,
    pub bearing_switches: u64,
    pub steps: u64,
    pub rhs_evaluations: u64,
    /// The integrator's full counters (rejected steps, dense outputs, switching evaluations).
    pub solver_stats: gearvib_ode::Stats,
    /// The error that ended the run early, if any (what was computed is kept).
    pub error: Option<SolveError>,
    /// The run was stopped early by a request of [`crate::interrupt`] (Ctrl-C in the Python
    /// package or the binary): it ended at `final_time` < `t_end`, with everything up to there
    /// kept, and no error.
    pub interrupted: bool,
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
///
/// Everything is recorded from the accepted steps and their dense output by one observer
/// (time courses, extrema, stroboscopic samples), never by cutting steps: the step sequence,
/// and so every recorded number, is the same whatever the output grid.
pub fn simulate_with_progress(
    gearbox: &Gearbox,
    y0: &[f64],
    options: &SimulationOptions,
    progress: &mut dyn FnMut(f64),
) -> Simulation {
    let t0 = options.t_start;
    let mut system = GearboxSystem::new(gearbox, t0, y0);
    system.record_from = options.record_from.unwrap_or(t0).max(t0);
    let opts = Options {
        rtol: gearvib_ode::Tolerance::Scalar(options.rtol),
        atol: gearvib_ode::Tolerance::Scalar(options.atol),
        max_steps: options.max_steps.unwrap_or(Options::default().max_steps),
        ..Options::default()
    };
    let mut record = Recorder::new(gearbox, options, progress);
    record.begin(t0, y0);
    if system.record_from <= t0 {
        for b in 0..gearbox.bearings.len() {
            system.min_loaded[b] = system.loaded_elements(b, t0, y0);
        }
    }
    let mut output = Output::none();
    let (result, stats, final_state, final_time) = match Solver::new(&system, opts) {
        Ok(mut solver) => {
            let result = solver
                .init(t0, y0)
                .and_then(|_| solver.integrate_observed(&mut system, options.t_end, &mut output, &mut record));
            (result, solver.stats(), solver.y().to_vec(), solver.t())
        }
        Err(e) => (Err(e), Default::default(), y0.to_vec(), t0),
    };
    let meshes = gearbox.meshes.len();
    let mut mesh_events = Vec::new();
    let mut contact_changes = Vec::new();
    let m = gearbox.size();
    let initial_contact: Vec<Contact> =
        gearbox.meshes.iter().map(|mc| Contact::from_switching_functions(mc.switching_functions(t0, y0, m))).collect();
    let mut last_switches = std::collections::VecDeque::with_capacity(6);
    for e in &output.events {
        if e.index < 2 * meshes {
            let (mesh, function) = (e.index / 2, e.index % 2);
            mesh_events.push((e.t, mesh, function));
            // The front function GD rises through 0 into contact; the back one, c − GD_b,
            // falls through 0 into contact.
            let touch = (function == 0) == (e.direction == Crossing::Rising);
            contact_changes.push(ContactChange { t: e.t, mesh, back: function == 1, touch });
            if e.t >= record.record_from {
                // Front flanks: GD falling through 0 leaves contact; back flanks: their
                // switching function falling through 0 makes contact.
                let regime = match (function, e.direction) {
                    (0, Crossing::Rising) => MeshRegime::Normal,
                    (0, Crossing::Falling) => MeshRegime::Interruption,
                    (_, Crossing::Falling) => MeshRegime::Inverse,
                    (_, Crossing::Rising) => MeshRegime::Interruption,
                };
                record.regimes_seen[mesh].note(regime);
            }
        }
        if last_switches.len() == 5 {
            last_switches.pop_front();
        }
        last_switches.push_back((e.t, e.index));
    }
    Simulation {
        t: record.t,
        gearing_deformation: record.gd,
        gearing_deformation_rate: record.gd_rate,
        mesh_force: record.force,
        bearing_force: record.bearing_force,
        probe_values: record.probe_values,
        extrema: record.extrema,
        stroboscopic: record.stroboscopic,
        regimes_seen: record.regimes_seen,
        bearing_min_loaded: system
            .min_loaded
            .iter()
            .zip(&record.loaded_at_start)
            .map(|(&a, b)| b.map_or(a, |b| a.min(b)))
            .collect(),
        regime_entries: system.regime_entries.clone(),
        mesh_switches: mesh_events.len() as u64,
        mesh_events,
        initial_contact,
        contact_changes,
        bearing_switches: system.bearing_switches,
        steps: stats.accepted,
        rhs_evaluations: stats.rhs_evals,
        solver_stats: stats,
        // Only an interrupt returns SwitchAction::Stop (GearboxSystem::on_time_event).
        interrupted: matches!(result, Ok(gearvib_ode::Outcome::Stopped { .. })),
        error: result.err(),
        final_state,
        final_time,
        last_switches: last_switches.into_iter().map(|(t, i)| (t, system.switching_name(i))).collect(),
    }
}

/// What a simulation keeps, gathered step by step from the integrator: the time courses on
/// the output grid, and in the record window the located extrema of GD, the stroboscopic
/// samples and the regimes at the window's start. Holds no full states beyond one scratch
/// vector, so memory grows only with what is recorded.
struct Recorder<'a> {
    gearbox: &'a Gearbox,
    probes: &'a [Probe],
    progress: &'a mut dyn FnMut(f64),
    m: usize,
    /// Output grid k·dt, k in `next_grid..=last_grid` (absolute multiples, so that a continued
    /// run samples where an uninterrupted one does); no grid if `dt` is 0.
    dt: f64,
    next_grid: u64,
    last_grid: u64,
    record_from: f64,
    /// Next multiple k of each mesh's period to sample (stroboscopic), if requested.
    next_strobe: Option<Vec<u64>>,
    /// dGD/dt at the last accepted step's end, and the sign it last had (0 keeps the sign).
    rate: Vec<f64>,
    sign: Vec<f64>,
    end_rate: Vec<f64>,
    scratch: Vec<f64>,
    t: Vec<f64>,
    gd: Vec<Vec<f64>>,
    gd_rate: Vec<Vec<f64>>,
    force: Vec<Vec<f64>>,
    bearing_force: Vec<[Vec<f64>; 3]>,
    probe_values: Vec<Vec<f64>>,
    extrema: Vec<Vec<Extremum>>,
    stroboscopic: Vec<Vec<StroboscopicSample>>,
    regimes_seen: Vec<RegimesSeen>,
    /// Loaded rolling elements of each bearing at the window's start (once it is reached).
    loaded_at_start: Vec<Option<usize>>,
    deflections: Vec<f64>,
}

impl<'a> Recorder<'a> {
    fn new(gearbox: &'a Gearbox, options: &'a SimulationOptions, progress: &'a mut dyn FnMut(f64)) -> Self {
        let n = gearbox.meshes.len();
        let m = gearbox.size();
        let period = gearbox.meshes.first().map_or(1e-3, |mc| mc.mesh.period());
        let (dt, next_grid, last_grid) = if options.points_per_mesh_period == 0 {
            (0.0, 1, 0)
        } else {
            let dt = period / options.points_per_mesh_period as f64;
            // The 1e-9 keeps a start or end at an exact multiple of dt on the grid.
            let first = (options.t_start / dt - 1e-9).ceil().max(0.0) as u64;
            (dt, first, (options.t_end / dt + 1e-9).floor().max(0.0) as u64)
        };
        // Reserved up front up to 2²⁰ samples, grown by the vectors beyond: a request of an
        // absurd length never reserves its whole size at once (the CLI refuses it before).
        let count = if dt > 0.0 { (last_grid + 1).saturating_sub(next_grid).min(1 << 20) as usize } else { 0 };
        let record_from = options.record_from.unwrap_or(options.t_start).max(options.t_start);
        let next_strobe = options.stroboscopic.then(|| {
            gearbox.meshes.iter().map(|mc| (record_from / mc.mesh.period() - 1e-9).ceil().max(0.0) as u64).collect()
        });
        Recorder {
            gearbox,
            probes: &options.probes,
            progress,
            m,
            dt,
            next_grid,
            last_grid,
            record_from,
            next_strobe,
            rate: vec![0.0; n],
            sign: vec![0.0; n],
            end_rate: vec![0.0; n],
            scratch: vec![0.0; 2 * m],
            t: Vec::with_capacity(count),
            gd: vec![Vec::with_capacity(count); n],
            gd_rate: vec![Vec::with_capacity(count); n],
            force: vec![Vec::with_capacity(count); n],
            bearing_force: gearbox
                .bearings
                .iter()
                .map(|_| std::array::from_fn(|_| Vec::with_capacity(count)))
                .collect(),
            probe_values: vec![Vec::with_capacity(count); options.probes.len()],
            extrema: vec![Vec::new(); n],
            stroboscopic: vec![Vec::new(); n],
            regimes_seen: vec![RegimesSeen::default(); n],
            loaded_at_start: vec![None; gearbox.bearings.len()],
            deflections: Vec::new(),
        }
    }

    /// The initial point: grid and stroboscopic samples at t₀, the rates' signs, the regimes
    /// at the window's start if it starts here.
    fn begin(&mut self, t0: f64, y0: &[f64]) {
        for (k, mc) in self.gearbox.meshes.iter().enumerate() {
            let (_, rate) = mc.gearing_deformation(t0, y0, self.m);
            self.rate[k] = rate;
            self.sign[k] = rate.signum() * (rate != 0.0) as u8 as f64;
        }
        if self.record_from <= t0 {
            self.note_regimes(t0, y0);
        }
        self.sample_at(t0, y0);
    }

    /// The state at the window's start: each mesh's contact regime and each bearing's loaded
    /// rolling elements.
    fn note_regimes(&mut self, t: f64, y: &[f64]) {
        for (k, mc) in self.gearbox.meshes.iter().enumerate() {
            let contact = Contact::from_switching_functions(mc.switching_functions(t, y, self.m));
            self.regimes_seen[k].note(contact.regime());
        }
        let x = &y[..self.m];
        for (b, count) in self.gearbox.bearings.iter().zip(&mut self.loaded_at_start) {
            self.deflections.resize(self.deflections.len().max(b.bearing.contact_count()), 0.0);
            *count = Some(b.loaded_elements(t, x, &mut self.deflections));
        }
    }

    /// Grid and stroboscopic samples that fall exactly on t (the state there is y).
    fn sample_at(&mut self, t: f64, y: &[f64]) {
        if self.dt > 0.0 && self.next_grid <= self.last_grid && self.next_grid as f64 * self.dt <= t {
            self.grid_point(t, y);
            self.next_grid += 1;
        }
        self.strobe_until(t, t, y, None);
    }

    fn grid_point(&mut self, t: f64, y: &[f64]) {
        let (x, v) = y.split_at(self.m);
        self.t.push(t);
        for (k, mc) in self.gearbox.meshes.iter().enumerate() {
            let e = mc.evaluate(t, x, v);
            self.gd[k].push(e.gearing_deformation);
            self.gd_rate[k].push(e.gearing_deformation_rate);
            self.force[k].push(e.force - e.back_force);
        }
        for (b, out) in self.gearbox.bearings.iter().zip(&mut self.bearing_force) {
            let f = b.force(t, x, v);
            for c in 0..3 {
                out[c].push(f[c]);
            }
        }
        for (p, out) in self.probes.iter().zip(&mut self.probe_values) {
            out.push(p.value(x, v));
        }
    }

    /// Stroboscopic samples at multiples kT ≤ `t_end` of each mesh's period (in the record
    /// window), from the step's dense output or, at its end, from `y`.
    fn strobe_until(&mut self, t_end: f64, t: f64, y: &[f64], step: Option<&Step<'_>>) {
        let Some(next) = self.next_strobe.as_mut() else { return };
        for (k, mc) in self.gearbox.meshes.iter().enumerate() {
            let period = mc.mesh.period();
            loop {
                let ts = next[k] as f64 * period;
                if ts > t_end {
                    break;
                }
                next[k] += 1;
                if ts < self.record_from {
                    continue;
                }
                let state: &[f64] = if ts == t {
                    y
                } else if let Some(step) = step {
                    if !step.interpolate(ts, &mut self.scratch) {
                        continue;
                    }
                    &self.scratch
                } else {
                    continue;
                };
                let (gd, gd_rate) = mc.gearing_deformation(ts, state, self.m);
                self.stroboscopic[k].push(StroboscopicSample { t: ts, gd, gd_rate });
            }
        }
    }

    /// Locates the zero of dGD/dt of mesh `k` in the step (its sign differs at the two ends)
    /// on the dense output and records the extremum there.
    fn locate_extremum(&mut self, k: usize, step: &Step<'_>) {
        let mc = &self.gearbox.meshes[k];
        let (fa, fb) = (self.rate[k], self.end_rate[k]);
        // RootFinder wants f(a) ≥ 0 > f(b): a maximum as it is, a minimum with −dGD/dt.
        let (kind, orient) =
            if self.sign[k] > 0.0 { (ExtremumKind::Maximum, 1.0) } else { (ExtremumKind::Minimum, -1.0) };
        let tol = 1e-12 * (step.t - step.t_start).max(step.t.abs() * 1e-4);
        let mut finder = RootFinder::new(step.t_start, orient * fa, step.t, orient * fb, tol);
        while let Some(c) = finder.next_point() {
            if !step.interpolate(c, &mut self.scratch) {
                return;
            }
            let (_, rate) = mc.gearing_deformation(c, &self.scratch, self.m);
            finder.update(c, orient * rate);
        }
        let (a, b) = finder.bracket();
        let t = 0.5 * (a + b);
        if t < self.record_from || !step.interpolate(t, &mut self.scratch) {
            return;
        }
        let (value, _) = mc.gearing_deformation(t, &self.scratch, self.m);
        self.extrema[k].push(Extremum { t, value, kind });
    }
}

impl Observer for Recorder<'_> {
    fn observe(&mut self, t: f64, _: &[f64]) {
        (self.progress)(t);
    }

    /// Dense output only where something lies inside the step: a sign change of a mesh's
    /// dGD/dt between its ends, a grid or stroboscopic time, the window's start.
    fn needs_dense_for(&mut self, t_start: f64, t: f64, y: &[f64]) -> bool {
        let mut needs = false;
        for (k, mc) in self.gearbox.meshes.iter().enumerate() {
            let (_, rate) = mc.gearing_deformation(t, y, self.m);
            self.end_rate[k] = rate;
            needs |= rate * self.sign[k] < 0.0;
        }
        if self.dt > 0.0 && self.next_grid <= self.last_grid && (self.next_grid as f64 * self.dt) < t {
            needs = true;
        }
        if let Some(next) = &self.next_strobe {
            needs |= self.gearbox.meshes.iter().zip(next).any(|(mc, &k)| (k as f64 * mc.mesh.period()) < t);
        }
        needs || (self.record_from > t_start && self.record_from < t)
    }

    fn observe_step(&mut self, step: &Step<'_>) {
        let (t, y) = (step.t, step.y);
        if self.record_from > step.t_start && self.record_from <= t {
            let at = self.record_from;
            if at == t {
                self.note_regimes(t, y);
            } else if step.interpolate(at, &mut self.scratch) {
                let state = std::mem::take(&mut self.scratch);
                self.note_regimes(at, &state);
                self.scratch = state;
            }
        }
        for k in 0..self.gearbox.meshes.len() {
            if self.end_rate[k] * self.sign[k] < 0.0 {
                self.locate_extremum(k, step);
            }
            self.rate[k] = self.end_rate[k];
            if self.end_rate[k] != 0.0 {
                self.sign[k] = self.end_rate[k].signum();
            }
        }
        while self.dt > 0.0 && self.next_grid <= self.last_grid {
            let tg = self.next_grid as f64 * self.dt;
            if tg > t {
                break;
            }
            self.next_grid += 1;
            if tg == t {
                self.grid_point(t, y);
            } else if step.interpolate(tg, &mut self.scratch) {
                let state = std::mem::take(&mut self.scratch);
                self.grid_point(tg, &state);
                self.scratch = state;
            }
        }
        self.strobe_until(t, t, y, Some(step));
        (self.progress)(t);
    }
}

impl Simulation {
    /// The contact of mesh `k` from time `from` to the run's end, replayed from its state at
    /// the start and the located contact changes.
    pub fn contact_window(&self, k: usize, from: f64) -> ContactWindow {
        let mut state = self.initial_contact.get(k).copied().unwrap_or(Contact::NONE);
        let mut w = ContactWindow::default();
        let mut started = false;
        for c in self.contact_changes.iter().filter(|c| c.mesh == k) {
            if c.t >= from && !started {
                started = true;
                w.at_start = state;
                w.see(state);
            }
            if c.back {
                state.back = c.touch;
            } else {
                state.front = c.touch;
            }
            if started {
                match (c.back, c.touch) {
                    (false, true) => w.front_made += 1,
                    (false, false) => w.front_lost += 1,
                    (true, true) => w.back_made += 1,
                    (true, false) => w.back_lost += 1,
                }
                w.see(state);
            }
        }
        if !started {
            w.at_start = state;
            w.see(state);
        }
        w
    }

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
            let e = mc.evaluate(t, x, v);
            let force = e.force - e.back_force;
            parts.push(format!("mesh {} GD = {:.4e} m, F = {force:.4e} N", mc.name, e.gearing_deformation));
            note(force, format!("mesh {}", mc.name));
        }
        for b in &gearbox.bearings {
            let f = b.force(t, x, v);
            let size = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
            parts.push(format!("bearing {} |F| = {size:.4e} N", b.name));
            note(size, format!("bearing {}", b.name));
        }
        text += &format!("; state at t = {} s: {}", crate::model::short(t), parts.join(", "));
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
