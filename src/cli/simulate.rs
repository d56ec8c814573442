//! `gearvib simulate MODEL`: time courses of the condensed gear drive from its static state.

use super::CliError;
use gearvib::condensed::gearbox::{Gearbox, GearboxOptions};
use gearvib::condensed::CouplingRow;
use gearvib::model::plausibility::LOOSEST_RTOL;
use gearvib::model::{short, Model};
use gearvib::simulate::{simulate_with_progress, ExtremumKind, Probe, ProbeQuantity, Simulation, SimulationOptions};
use gearvib_output::{Color, Figure, Legend, Panel, RefLine, Series, Table};
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args, serde::Serialize)]
pub struct SimulateArgs {
    /// The model file (TOML, see docs/model-reference.md).
    pub model: PathBuf,
    /// Accept physically implausible models (contact ratio below 1, elements shorter than d/50,
    /// bearing seats off their shaft's axis, no operating speed): each refusal becomes a warning.
    /// For research models; see "Plausibility" in docs/model-reference.md.
    #[arg(long)]
    pub no_plausibility: bool,
    /// Speed of the driving shaft, rpm [default: the model's operating.speed_rpm].
    #[arg(long)]
    pub rpm: Option<f64>,
    /// Static twist Δφ of the torsional couplings, rad: the model's operating.load_twist
    /// [default: its value in the model]. (`--load` is the former name, still accepted.)
    #[arg(long, alias = "load", value_name = "RAD")]
    pub load_twist: Option<f64>,
    /// Simulated time of this run, s [default: the model's analysis.t_end]; a continued run
    /// (--continue) goes on for this long from where the earlier one ended.
    #[arg(long)]
    pub t_end: Option<f64>,
    /// Relative tolerance of the integrator [default: analysis.rtol].
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of the integrator [default: analysis.atol].
    #[arg(long)]
    pub atol: Option<f64>,
    /// Output points per mesh period of the first mesh.
    #[arg(long, default_value_t = 40)]
    pub points_per_period: usize,
    /// Also record one DOF of a shaft or body node, of a housing seat or of a housing node (by
    /// its id: a sensor on the wall), `<subsystem>:<node, seat or node id>:<component>[:vel]`
    /// with the component one of ux, uy, uz (m) or rx, ry, rz (rad), e.g. `driving:7:uy`,
    /// `housing:B1:ux` or `housing:1200:uz`; append `:vel` for its velocity (m/s, rad/s), e.g.
    /// `driving:7:uy:vel`; repeatable.
    #[arg(long = "dof", value_name = "SUBSYSTEM:NODE:COMPONENT[:vel]")]
    pub dofs: Vec<String>,
    /// Folder for time_courses.csv/.npy (GD, dGD/dt and force of every mesh, force of every
    /// rolling bearing, requested DOFs), extrema.csv/.npy (every local maximum and minimum of
    /// every mesh's GD, located where dGD/dt = 0 on the integrator's dense output, so they do
    /// not depend on --points-per-period), gearing_deformation.png/.svg, bearing_forces.png/.svg,
    /// dofs.png/.svg (with --dof), final_state.npy (for --continue) and summary.json; with
    /// --analysis also the views listed there.
    #[arg(long, default_value = "gearvib-out/simulate")]
    pub out: PathBuf,
    /// Continue from the final state of an earlier run (its output folder, which holds
    /// final_state.npy and summary.json): start at its end time and state instead of the static
    /// state. The state is checked against its checksum, and the model (its content hash), the
    /// speed, the load and the excitation must be those of the earlier run; --force continues
    /// anyway (a deliberate sweep step or cross-model start; the size must still match).
    #[arg(long = "continue", value_name = "DIR")]
    pub continue_from: Option<PathBuf>,
    /// With --continue: start from a state of another model, speed, load or excitation, or one
    /// without a restart record (the differences are printed as warnings).
    #[arg(long, requires = "continue_from")]
    pub force: bool,
    /// Give up after this many step attempts (what was computed is written) [default: 10⁷].
    #[arg(long)]
    pub max_steps: Option<u64>,
    /// Set a numeric model key for this run, `PATH=VALUE` (repeatable), e.g.
    /// `--set mesh.G1.backlash=1.5e-5` (see docs/model-reference.md, "Key paths").
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    /// Also write the single-point views of the run's steady part, from --analysis-from (default:
    /// the second half of the run) to its end: spectrum.csv/.npy and spectrum.png/.svg (the
    /// amplitude spectrum of every mesh's GD in m versus Hz, mean removed, Hann window with its
    /// amplitude correction over the last whole number of periods of the first mesh, so its
    /// harmonics fall on bins: exact there, at most 15 % low half-way between bins; log
    /// amplitude axis, marked at the mesh harmonics k/T, which are also Cai's stiffness-jump
    /// frequencies, the bearings' cage and ball-pass frequencies and the model's
    /// [[excitation]]s); poincare.csv/.npy (GD and dGD/dt of every mesh at the multiples t = kT
    /// of its own mesh period); phase_portrait_<mesh>.png/.svg (GD versus dGD/dt with those
    /// points); and results.analysis in summary.json (window, peak, Poincaré spread).
    #[arg(long)]
    pub analysis: bool,
    /// Start of the --analysis window, s of simulated time (of a continued run too: its
    /// time goes on from the earlier run's end) [default: half-way through the run].
    #[arg(long, value_name = "T", requires = "analysis")]
    pub analysis_from: Option<f64>,
    /// With --analysis: also the largest Lyapunov exponent λ₁ (1/s) of the operating point,
    /// from the run's end state over --lyapunov-periods more mesh periods of the first mesh
    /// (after a quarter as many in which the tangent vector aligns; variational equations with
    /// the saltation matrix at every located switch, as `sweep --lyapunov`), the 0–1 test for
    /// chaos on the first mesh's Poincaré GD samples of the window (null with fewer than 100)
    /// and the motion type (periodic-N, noisy-periodic-N, banded-N, periodic-long,
    /// quasi-periodic, not-chaotic, chaotic, unknown; docs/sweeps.md): results.analysis.lyapunov
    /// in summary.json, with λ₁'s standard error and its drift between the window's halves.
    /// Costs about four times the run's integration per mesh period.
    #[arg(long, requires = "analysis")]
    pub lyapunov: bool,
    /// Mesh periods λ₁ is averaged over; its error in λ₁·T is of order 1/this.
    #[arg(long, default_value_t = gearvib::sweep::point::DEFAULT_LYAPUNOV_PERIODS, requires = "lyapunov")]
    pub lyapunov_periods: u64,
    #[command(flatten)]
    pub cache: super::housing::CacheArgs,
    #[command(flatten)]
    pub memory: super::MemoryArgs,
}

/// What a continued run must share with the run that wrote its state, stored in that run's
/// summary.json (`results.restart`) beside final_state.npy.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct RestartRecord {
    /// The state's file in the same folder.
    pub state_file: String,
    /// Values in it (2 × the condensed size).
    pub values: usize,
    /// The time of the state, s.
    pub t: f64,
    /// The model's content hash ([`gearvib::model::model_hash`] of the model as run, with the
    /// speed, load and integration settings left out: they are compared on their own).
    pub model_hash: String,
    pub speed_rpm: f64,
    pub load_twist: f64,
    /// Every `[[excitation]]` as run.
    pub excitation: Vec<String>,
    /// BLAKE3 of the state file's bytes and of every field above.
    pub checksum: String,
}

impl RestartRecord {
    fn new(model: &Model, t: f64, state_bytes: &[u8], values: usize) -> Self {
        let mut r = RestartRecord {
            state_file: STATE_FILE.into(),
            values,
            t,
            model_hash: restart_model_hash(model),
            speed_rpm: model.operating.speed_rpm,
            load_twist: model.operating.load_twist,
            excitation: excitation_of(model),
            checksum: String::new(),
        };
        r.checksum = r.digest(state_bytes);
        r
    }

    fn digest(&self, state_bytes: &[u8]) -> String {
        let mut h = blake3::Hasher::new();
        h.update(b"gearvib restart state v1\0");
        h.update(&(state_bytes.len() as u64).to_le_bytes());
        h.update(state_bytes);
        for text in [&self.state_file, &self.model_hash] {
            h.update(&(text.len() as u64).to_le_bytes());
            h.update(text.as_bytes());
        }
        for v in [self.values as f64, self.t, self.speed_rpm, self.load_twist] {
            h.update(&v.to_bits().to_le_bytes());
        }
        for e in &self.excitation {
            h.update(&(e.len() as u64).to_le_bytes());
            h.update(e.as_bytes());
        }
        h.finalize().to_hex().to_string()
    }
}

const STATE_FILE: &str = "final_state.npy";

/// The model's content hash without what a continued run may set on its own: the operating
/// point (compared separately, by value) and the integration settings of `[analysis]`.
fn restart_model_hash(model: &Model) -> String {
    let text = model.to_toml_string();
    let Ok(mut tree) = text.parse::<toml::Table>() else {
        return format!("unparsed:{}", blake3::hash(text.as_bytes()));
    };
    for (section, keys) in
        [("operating", &["speed_rpm", "load_twist"][..]), ("analysis", &["t_end", "rtol", "atol"][..])]
    {
        if let Some(toml::Value::Table(t)) = tree.get_mut(section) {
            for k in keys {
                t.remove(*k);
            }
        }
    }
    let canonical = toml::to_string(&tree).unwrap_or(text);
    gearvib::model::model_hash(&canonical).unwrap_or_else(|_| blake3::hash(canonical.as_bytes()).to_hex().to_string())
}

fn excitation_of(model: &Model) -> Vec<String> {
    model.excitations.iter().map(|e| format!("{e:?}")).collect()
}

/// The state an earlier run ended in, read and checked before any work.
#[derive(Debug)]
pub struct Restart {
    pub dir: PathBuf,
    pub t: f64,
    pub y: Vec<f64>,
}

/// Reads the end time and final state of the run in `dir` and checks them against their
/// record: the checksum, the model's content hash, the speed, load and excitation (`model` is
/// the one about to run). With `force` every failed check is a warning; the size and finite
/// values are checked even then.
fn earlier_run(dir: &Path, model: &Model, force: bool) -> Result<Restart, CliError> {
    let refuse = |why: String| CliError::Usage(format!("--continue {}: {why}", dir.display()));
    let summary_path = dir.join("summary.json");
    let text = std::fs::read_to_string(&summary_path)
        .map_err(|e| CliError::Usage(format!("--continue: cannot read {}: {e}", summary_path.display())))?;
    let summary: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| CliError::Usage(format!("--continue: {} is not JSON: {e}", summary_path.display())))?;
    let t = summary["results"]["t_reached"].as_f64().filter(|t| t.is_finite()).ok_or_else(|| {
        CliError::Usage(format!(
            "--continue: {} has no results.t_reached (not a simulate run?)",
            summary_path.display()
        ))
    })?;
    let state_path = dir.join(STATE_FILE);
    let bytes = std::fs::read(&state_path)
        .map_err(|e| CliError::Usage(format!("--continue: cannot read {}: {e}", state_path.display())))?;
    let y = gearvib_output::read_npy_vector(&state_path).map_err(|e| CliError::Usage(format!("--continue: {e}")))?;
    if let Some(v) = y.iter().find(|v| !v.is_finite()) {
        return Err(CliError::Usage(format!("--continue: {} holds non-finite values ({v})", state_path.display())));
    }
    let record = match summary["results"].get("restart").filter(|r| !r.is_null()) {
        None if force => {
            say!("warning: --continue {}: no restart record (checksum, model); continuing (--force)", dir.display());
            return Ok(Restart { dir: dir.to_path_buf(), t, y });
        }
        None => {
            return Err(refuse(format!(
                "{} has no restart record (results.restart: checksum, model hash, speed, load), so its \
                 state cannot be checked; add --force to continue from it anyway",
                summary_path.display()
            )))
        }
        Some(r) => serde_json::from_value::<RestartRecord>(r.clone())
            .map_err(|e| refuse(format!("{}: results.restart is not a restart record: {e}", summary_path.display())))?,
    };
    if y.len() != record.values {
        return Err(refuse(format!(
            "{} holds {} values, its record in summary.json says {}: not the state that run wrote",
            state_path.display(),
            y.len(),
            record.values
        )));
    }
    let mut differences = Vec::new();
    if record.digest(&bytes) != record.checksum || record.t != t {
        let what = format!(
            "checksum mismatch: {} or its record in summary.json was changed or damaged after the run wrote them",
            state_path.display()
        );
        if !force {
            return Err(refuse(format!("{what}; add --force to start from it anyway")));
        }
        differences.push(what);
    }
    let hash = restart_model_hash(model);
    if hash != record.model_hash {
        differences.push(format!(
            "the model differs (content hash {}… there, {}… here)",
            &record.model_hash[..record.model_hash.len().min(12)],
            &hash[..hash.len().min(12)]
        ));
    }
    if record.speed_rpm != model.operating.speed_rpm {
        differences.push(format!(
            "the speed differs ({} rpm there, {} rpm here)",
            gearvib::model::exact(record.speed_rpm),
            gearvib::model::exact(model.operating.speed_rpm)
        ));
    }
    if record.load_twist != model.operating.load_twist {
        differences.push(format!(
            "the load differs (Δφ = {} rad there, {} rad here)",
            gearvib::model::exact(record.load_twist),
            gearvib::model::exact(model.operating.load_twist)
        ));
    }
    if record.excitation != excitation_of(model) {
        differences.push(format!(
            "the excitation differs ({} [[excitation]] there, {} here, or other values)",
            record.excitation.len(),
            model.excitations.len()
        ));
    }
    if !differences.is_empty() {
        if !force {
            return Err(refuse(format!(
                "the state was written by another run: {}; add --force to continue from it deliberately",
                differences.join("; ")
            )));
        }
        for d in &differences {
            say!("warning: --continue {}: {d}; continuing (--force)", dir.display());
        }
    }
    Ok(Restart { dir: dir.to_path_buf(), t, y })
}

#[derive(Debug, Serialize)]
struct Settings {
    speed_rpm: f64,
    load_twist: f64,
    t_start: f64,
    t_end: f64,
    rtol: f64,
    atol: f64,
    points_per_mesh_period: usize,
    method: &'static str,
    continued_from: Option<String>,
}

#[derive(Debug, Serialize)]
struct MeshResult {
    mesh: String,
    #[serde(rename = "backlash_m")]
    backlash: f64,
    #[serde(rename = "gd_min_m")]
    gd_min: f64,
    #[serde(rename = "gd_max_m")]
    gd_max: f64,
    /// GD range over the second half of the run (after the start from the static state).
    #[serde(rename = "gd_min_second_half_m")]
    gd_min_second_half: f64,
    #[serde(rename = "gd_max_second_half_m")]
    gd_max_second_half: f64,
    /// Located switches into normal mesh, interruption and inverse mesh over the whole run
    /// (the regime at the start is not a switch).
    entries_normal: u64,
    entries_interruption: u64,
    entries_inverse: u64,
    /// The contact over the second half of the run: its state at the half, the located
    /// switches after it.
    second_half: ContactCounts,
    /// The regime over the second half of the run, from `second_half` (the located switches
    /// and the contact states), not from sampled values.
    regime: &'static str,
}

#[derive(Debug, Serialize)]
struct ContactCounts {
    /// `front`, `back` or `none`: which flanks touch at the start of the second half.
    contact_at_start: &'static str,
    front_contact_made: u64,
    front_contact_lost: u64,
    back_contact_made: u64,
    back_contact_lost: u64,
}

#[derive(Debug, Serialize)]
struct Results {
    condensed_size: usize,
    static_residual: f64,
    steps: u64,
    rejected_steps: u64,
    rhs_evaluations: u64,
    switching_evaluations: u64,
    /// The time the run reached (t_end unless it stopped early), s; its state is in
    /// final_state.npy ([x; ẋ] in condensed coordinates), ready for --continue.
    t_reached: f64,
    /// Stopped early by Ctrl-C (then `completed` is false and `error` says what was kept).
    interrupted: bool,
    mesh_switches: u64,
    bearing_switches: u64,
    wall_seconds: f64,
    simulated_seconds_per_wall_second: f64,
    completed: bool,
    error: Option<String>,
    meshes: Vec<MeshResult>,
    /// What `--continue` checks against (final_state.npy).
    restart: RestartRecord,
    /// The single-point views (--analysis).
    #[serde(skip_serializing_if = "Option::is_none")]
    analysis: Option<super::views::AnalysisResult>,
}

/// Values that override the model's operating point and analysis settings.
#[derive(Debug, Clone, Copy, Default)]
pub struct Overrides {
    pub rpm: Option<f64>,
    pub load: Option<f64>,
    pub t_end: Option<f64>,
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
}

const COMPONENTS: [&str; 6] = ["ux", "uy", "uz", "rx", "ry", "rz"];

/// A requested DOF: its column name and the row of the modal matrix that gives it, or its
/// velocity with a `:vel` suffix.
pub(crate) fn dof_probe(
    model: &Model,
    subsystems: &[gearvib::subsystem::Subsystem],
    gearbox: &Gearbox,
    spec: &str,
) -> Result<(String, Probe), CliError> {
    let bad = |why: String| CliError::Usage(format!("--dof {spec}: {why}"));
    let (base, quantity) = match spec.strip_suffix(":vel") {
        Some(base) => (base, ProbeQuantity::Velocity),
        None => (spec, ProbeQuantity::Displacement),
    };
    let (node, component) =
        base.rsplit_once(':').ok_or_else(|| bad("expected <subsystem>:<node>:<component>[:vel]".into()))?;
    let c = COMPONENTS
        .iter()
        .position(|&n| n == component)
        .ok_or_else(|| bad(format!("component `{component}` is not one of {}", COMPONENTS.join(", "))))?;
    let (name, node) = node.rsplit_once(':').ok_or_else(|| bad("expected <subsystem>:<node>:<component>".into()))?;
    let index = model
        .subsystem_index(name)
        .ok_or_else(|| bad(format!("no subsystem `{name}` (the model has {})", model.subsystem_names().join(", "))))?;
    let (offset, row) = match subsystems.get(index) {
        Some(sub) => {
            let k: usize = node.parse().map_err(|_| bad(format!("node `{node}` is not a node index of `{name}`")))?;
            let dof = sub.dof_index(k, c).ok_or_else(|| {
                bad(format!("`{name}` has no DOF {component} at node {k} (it has {} nodes)", sub.node_count()))
            })?;
            let block = &gearbox.linear.blocks[index];
            (block.offset, (0..block.count()).map(|j| block.vectors[(dof, j)]).collect::<Vec<f64>>())
        }
        None => {
            // The housing: a seat by name (its RBE3 motion) or a node by its id.
            let block = gearbox.linear.blocks.last().filter(|_| !gearbox.housing_nodes.is_empty());
            if let (Ok(id), Some(block)) = (node.parse::<u64>(), block) {
                let n = gearbox.housing_nodes.iter().find(|n| n.id == id).ok_or_else(|| {
                    bad(format!("`{name}` has no node {id} (node ids run from 1 to {})", gearbox.housing_nodes.len()))
                })?;
                let dof = n.dofs[c]
                    .ok_or_else(|| bad(format!("housing node {id} has no {component} (solid nodes translate only)")))?;
                (block.offset, (0..block.count()).map(|j| block.vectors[(dof, j)]).collect::<Vec<f64>>())
            } else {
                let (_, seat) = gearbox.seats.iter().find(|(n, _)| n == node).ok_or_else(|| {
                    let names: Vec<&str> = gearbox.seats.iter().map(|(n, _)| n.as_str()).collect();
                    bad(format!("`{name}` has no seat `{node}` (its seats: {}; or give a node id)", names.join(", ")))
                })?;
                (seat.offset, seat.rows.row(c).iter().copied().collect())
            }
        }
    };
    let unit = match (c < 3, quantity) {
        (true, ProbeQuantity::Displacement) => "m",
        (false, ProbeQuantity::Displacement) => "rad",
        (true, ProbeQuantity::Velocity) => "m_per_s",
        (false, ProbeQuantity::Velocity) => "rad_per_s",
    };
    let kind = if quantity == ProbeQuantity::Velocity { "_vel" } else { "" };
    Ok((
        format!("dof_{name}_{node}_{component}{kind}_{unit}"),
        Probe { row: CouplingRow { pieces: vec![(offset, row)] }, quantity },
    ))
}

/// What to run (the command-line options of `simulate`).
pub struct Request<'a> {
    pub overrides: Overrides,
    /// Output points per mesh period of the first mesh.
    pub points: usize,
    /// `--dof` specifications.
    pub dofs: &'a [String],
    /// Folder of an earlier run to continue from.
    pub continue_from: Option<&'a Path>,
    /// Continue from another model's or operating point's state (`--force`).
    pub force: bool,
    pub max_steps: Option<u64>,
    /// `--analysis`: write the single-point views, from this time (`Some(None)`: the second half).
    pub analysis: Option<Option<f64>>,
    /// `--lyapunov` (with `analysis`): the mesh periods λ₁ is averaged over.
    pub lyapunov: Option<u64>,
}

/// A request checked before any work: the model at its operating point, the integration
/// settings and the state to continue from.
pub struct Plan {
    model: Model,
    t_start: f64,
    t_end: f64,
    rtol: f64,
    atol: f64,
    restart: Option<Restart>,
}

/// Checks every option of `request` on `model` (and the state to continue from) without
/// condensing anything, so that a bad option is reported before any work.
pub fn plan(model: &Model, request: &Request) -> Result<Plan, CliError> {
    let Request { overrides, points, dofs, continue_from, force, .. } = *request;
    let Overrides { rpm, load, t_end, rtol, atol } = overrides;
    let mut model = model.clone();
    if let Some(r) = rpm {
        if !(r.is_finite() && r > 0.0) {
            return Err(CliError::Usage(format!("--rpm must be positive, got {}", short(r))));
        }
        model.operating.speed_rpm = r;
    }
    if let Some(l) = load {
        if !(l.is_finite() && l >= 0.0) {
            return Err(CliError::Usage(format!("--load must be a non-negative twist in rad, got {}", short(l))));
        }
        model.operating.load_twist = l;
    }
    super::require_speed(&model, "--rpm")?;
    let duration = t_end.unwrap_or(model.analysis.t_end);
    let rtol = rtol.unwrap_or(model.analysis.rtol);
    let atol = atol.unwrap_or(model.analysis.atol);
    // The values may come from the model's [analysis] section or from the command line.
    if !(duration.is_finite() && duration > 0.0) {
        return Err(CliError::Usage(format!(
            "--t-end (or analysis.t_end) must be a positive time in s, got {}",
            short(duration)
        )));
    }
    if !(rtol > 0.0 && rtol < 1.0) {
        return Err(CliError::Usage(format!("--rtol (or analysis.rtol) must lie in (0, 1), got {}", short(rtol))));
    }
    if !(atol.is_finite() && atol > 0.0) {
        return Err(CliError::Usage(format!("--atol (or analysis.atol) must be positive, got {}", short(atol))));
    }
    if let Some(r) = overrides.rtol.filter(|&r| r > LOOSEST_RTOL) {
        // analysis.rtol is warned about when the model is loaded.
        eprintln!(
            "warning: --rtol {} is looser than {}: contact switches are located coarsely\n",
            short(r),
            short(LOOSEST_RTOL)
        );
    }
    if points == 0 {
        return Err(CliError::Usage("--points-per-period must be at least 1".into()));
    }
    if let Some(twice) = dofs.iter().enumerate().find_map(|(i, d)| dofs[..i].contains(d).then_some(d)) {
        return Err(CliError::Usage(format!("--dof {twice} is given twice")));
    }
    let restart = continue_from.map(|dir| earlier_run(dir, &model, force)).transpose()?;
    let t_start = restart.as_ref().map_or(0.0, |r| r.t);
    let t_end = t_start + duration;
    if t_end <= t_start {
        return Err(CliError::Usage(format!(
            "--t-end {duration:?} s does not reach beyond the start at t = {t_start:?} s (in floating point, \
             {t_start:?} + {duration:?} = {t_end:?}): nothing would be simulated"
        )));
    }
    check_run_size(&model, duration, points, dofs.len(), request.max_steps)?;
    if let Some(Some(from)) = request.analysis {
        if !(from.is_finite() && from >= t_start && from < t_end) {
            return Err(CliError::Usage(format!(
                "--analysis-from {} s lies outside the run, which goes from t = {} s to {} s",
                short(from),
                short(t_start),
                short(t_end)
            )));
        }
    }
    Ok(Plan { model, t_start, t_end, rtol, atol, restart })
}

/// The most mesh periods a run may span without an explicit `--max-steps` of at least as many
/// steps: a longer run is a mistake in `--t-end` or `--rpm` far more often than an intent.
pub const MAX_PERIODS: f64 = 1e9;

/// Refuses, before anything is built, a run whose length or recorded output cannot fit: more
/// than [`MAX_PERIODS`] mesh periods (unless `--max-steps` allows them), fewer steps allowed
/// than Cai's stiffness jumps (one per mesh period at least, each ends a step), or time
/// courses and extrema beyond the memory budget.
fn check_run_size(
    model: &Model,
    duration: f64,
    points: usize,
    probes: usize,
    max_steps: Option<u64>,
) -> Result<(), CliError> {
    let gear_speeds = model.gear_speeds();
    // Each mesh's period T = 2π / (|ω| z) of its driving gear (the simulation's mesh period).
    let periods: Vec<(&str, f64, bool)> = model
        .meshes
        .iter()
        .filter_map(|m| {
            let omega = gear_speeds.get(m.driving.shaft)?.get(m.driving.gear)?.abs();
            let z = model.shafts.get(m.driving.shaft)?.gears.get(m.driving.gear)?.teeth as f64;
            let t = 2.0 * std::f64::consts::PI / (omega * z);
            (t.is_finite() && t > 0.0).then_some((
                m.name.as_str(),
                t,
                m.stiffness_model == gearvib::model::StiffnessModel::Cai,
            ))
        })
        .collect();
    let Some(&(first, first_period, _)) = periods.first() else { return Ok(()) };
    let rpm = model.operating.speed_rpm;
    let count = duration / first_period;
    let steps_allowed = max_steps.unwrap_or(gearvib_ode::Options::default().max_steps) as f64;
    if count > MAX_PERIODS && !(max_steps.is_some() && steps_allowed >= count) {
        return Err(CliError::Usage(format!(
            "the run would span {} mesh periods of `{first}` (t_end {} s at {} rpm, mesh period {} s), more than \
             the {} a run may span: check --t-end and --rpm, or give --max-steps of at least {} to run it anyway",
            short(count),
            short(duration),
            short(rpm),
            short(first_period),
            short(MAX_PERIODS),
            short(count.ceil())
        )));
    }
    if let Some((name, t, _)) = periods.iter().filter(|p| p.2).min_by(|a, b| a.1.total_cmp(&b.1)) {
        let jumps = duration / t;
        if jumps > steps_allowed {
            return Err(CliError::Usage(format!(
                "the run would need at least {} integration steps (Cai's stiffness of `{name}` jumps at least once \
                 per mesh period, {} periods of {} s at {} rpm), more than the limit of {} steps: shorten --t-end \
                 or raise --max-steps",
                short(jumps.ceil()),
                short(jumps),
                short(*t),
                short(rpm),
                short(steps_allowed)
            )));
        }
    }
    let rolling = model.bearings.iter().filter(|b| matches!(b.model, gearvib::model::BearingModel::Rolling(_))).count();
    let columns = 1 + 3 * model.meshes.len() + 3 * rolling + probes;
    let samples = count * points as f64 + 1.0;
    // Extrema: a maximum and a minimum of GD per mesh period and mesh at least (24 bytes each,
    // kept and copied into their table).
    let extrema: f64 = periods.iter().map(|p| 2.0 * (duration / p.1) * 24.0 * 2.0).sum();
    let need =
        gearvib::resources::time_course_bytes(samples, columns).saturating_add(extrema.min(u64::MAX as f64) as u64);
    gearvib::resources::require(
        format!(
            "the time courses of this run ({} samples × {columns} columns: {} mesh periods of `{first}` in {} s \
             at {} rpm, {points} points per period)",
            short(samples),
            short(count),
            short(duration),
            short(rpm)
        ),
        need,
    )?;
    Ok(())
}

/// Warns about a mesh whose static deformation exceeds a tooth depth, 2.25·m_n (ISO 53 basic
/// rack: addendum m_n plus dedendum 1.25·m_n): teeth that deform by more than their own height
/// mean a load or a stiffness off by orders of magnitude (or a unit), and the linear contact law
/// has long left its range. Plausibility, docs/model-reference.md.
fn warn_static_deformation(gearbox: &Gearbox, x: &[f64], t: f64) {
    let m = gearbox.size();
    let mut y = vec![0.0; 2 * m];
    y[..m].copy_from_slice(x);
    for mc in &gearbox.meshes {
        let gd = mc.gearing_deformation(t, &y, m).0;
        let depth = TOOTH_DEPTH_PER_MODULE * mc.mesh.geometry().data().normal_module;
        if gd.abs() > depth {
            eprintln!(
                "warning: the static load deforms mesh `{}` by {} m, more than a tooth depth (2.25·m_n = {} m): is \
                 operating.load_twist, a stiffness or a unit off?\n",
                mc.name,
                short(gd),
                short(depth)
            );
        }
    }
}

/// Tooth depth of the ISO 53 basic rack per normal module.
const TOOTH_DEPTH_PER_MODULE: f64 = 2.25;

/// How a run that wrote its files ended.
pub enum Outcome {
    Completed,
    /// Stopped by an interrupt (Ctrl-C) at `reached` < t_end; what was computed is written.
    Interrupted {
        reached: f64,
    },
    /// The integration stopped early (what was computed is written): the report and the time
    /// reached.
    Failed {
        report: String,
        reached: f64,
    },
}

/// Simulate and write every output into `out`; used by `simulate` and `demo`.
pub fn run_model(
    plan: &Plan,
    summary: super::summary::Summary<'_>,
    request: &Request,
    out: &Path,
    cache: Option<gearvib::modal::cache::ModeCache>,
) -> Result<Outcome, CliError> {
    let Request { points, dofs, max_steps, .. } = *request;
    let Plan { ref model, t_start, t_end, rtol, atol, ref restart } = *plan;
    let start = std::time::Instant::now();
    let options = GearboxOptions { shaft_modes: None, housing_modes: None, cache };
    let (gearbox, state) = super::progress::timed(super::progress::CONDENSING, || {
        Gearbox::from_model_observed(model, &options, &mut super::progress::housing_observer)
    })
    .map_err(|e| super::gearbox_error(model, e))?;
    say!("condensed model: m = {}, static state residual {:.2e} N", gearbox.size(), state.residual);
    let m = gearbox.size();
    warn_static_deformation(&gearbox, &state.x, t_start);
    let y0 = match restart {
        Some(r) => {
            check_restart_state(r, &gearbox, &state.x, request.force)?;
            say!("continuing from t = {:.6} s ({})", r.t, r.dir.display());
            r.y.clone()
        }
        None => {
            let mut y0 = vec![0.0; 2 * m];
            y0[..m].copy_from_slice(&state.x);
            y0
        }
    };
    let duration = t_end - t_start;
    let mut names = Vec::new();
    let mut probes = Vec::new();
    // The subsystems give each node's DOF numbering; built once, and only when asked for.
    let subsystems = if dofs.is_empty() { Vec::new() } else { gearvib::subsystem::from_model::build_subsystems(model) };
    for spec in dofs {
        let (name, row) = dof_probe(model, &subsystems, &gearbox, spec)?;
        names.push(name);
        probes.push(row);
    }
    let options = SimulationOptions {
        t_start,
        t_end,
        rtol,
        atol,
        points_per_mesh_period: points,
        probes,
        max_steps,
        stroboscopic: request.analysis.is_some(),
        ..Default::default()
    };
    let sim_start = std::time::Instant::now();
    // Progress with the time left (src/cli/progress.rs): on a terminal as it runs, else one
    // line at the end of a long run.
    let mut stage = super::progress::Stage::start("simulating");
    let mut progress = |t: f64| stage.update((t - t_start) / duration, &format!("t = {t:.4} s"));
    let sim = simulate_with_progress(&gearbox, &y0, &options, &mut progress);
    stage.finish();
    let wall = sim_start.elapsed().as_secs_f64();
    let reached = sim.t.last().copied().unwrap_or(t_start).max(sim.final_time);

    write_outputs(out, &gearbox, &sim, &names)?;
    let state_bytes = std::fs::read(out.join(STATE_FILE)).map_err(|e| CliError::Usage(format!("{STATE_FILE}: {e}")))?;
    let restart_record = RestartRecord::new(model, sim.final_time, &state_bytes, sim.final_state.len());
    // Extremes from the located extrema and the run's end states (where GD may still be
    // rising or falling), not from the output samples; the end states are always there, even
    // when no output sample falls into a short run.
    let half = 0.5 * (t_start + reached);
    let mut analysis = match request.analysis {
        Some(from) => super::views::write_views(out, model, &gearbox, &sim, from.unwrap_or(half), reached, points)?,
        None => None,
    };
    if let (Some(periods), Some(views)) = (request.lyapunov, analysis.as_mut()) {
        views.lyapunov = Some(operating_point_lyapunov(&gearbox, &sim, views.from_s, rtol, atol, max_steps, periods));
    }
    let meshes: Vec<MeshResult> = gearbox
        .meshes
        .iter()
        .enumerate()
        .zip(&sim.regime_entries)
        .map(|((k, mc), entries)| {
            let ends = [
                mc.gearing_deformation(t_start, &y0, m).0,
                mc.gearing_deformation(sim.final_time, &sim.final_state, m).0,
            ];
            let range = |from: f64| {
                let gd = &sim.gearing_deformation[k];
                let first_sample = sim.t.iter().zip(gd).find(|(t, _)| **t >= from).map(|(_, g)| *g);
                sim.extrema[k]
                    .iter()
                    .filter(|e| e.t >= from)
                    .map(|e| e.value)
                    .chain(first_sample)
                    .chain(ends[1..].iter().copied())
                    .chain((from <= t_start).then_some(ends[0]))
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)))
            };
            let (lo, hi) = range(t_start);
            let (lo2, hi2) = range(half);
            let window = sim.contact_window(k, half);
            let c = window.at_start;
            MeshResult {
                mesh: mc.name.clone(),
                backlash: mc.mesh.law().backlash(),
                gd_min: lo,
                gd_max: hi,
                gd_min_second_half: lo2,
                gd_max_second_half: hi2,
                entries_normal: entries[0],
                entries_interruption: entries[1],
                entries_inverse: entries[2],
                second_half: ContactCounts {
                    contact_at_start: if c.back {
                        "back"
                    } else if c.front {
                        "front"
                    } else {
                        "none"
                    },
                    front_contact_made: window.front_made,
                    front_contact_lost: window.front_lost,
                    back_contact_made: window.back_made,
                    back_contact_lost: window.back_lost,
                },
                regime: window.label(),
            }
        })
        .collect();
    for r in &meshes {
        say!(
            "mesh {}: GD in [{:.3}, {:.3}] µm, second half [{:.3}, {:.3}] µm — {}",
            r.mesh,
            r.gd_min * 1e6,
            r.gd_max * 1e6,
            r.gd_min_second_half * 1e6,
            r.gd_max_second_half * 1e6,
            r.regime
        );
    }
    let results = Results {
        condensed_size: m,
        static_residual: state.residual,
        steps: sim.steps,
        rejected_steps: sim.solver_stats.rejected,
        rhs_evaluations: sim.rhs_evaluations,
        switching_evaluations: sim.solver_stats.switching_evals,
        mesh_switches: sim.mesh_switches,
        bearing_switches: sim.bearing_switches,
        wall_seconds: wall,
        simulated_seconds_per_wall_second: (reached - t_start) / wall.max(1e-12),
        t_reached: sim.final_time,
        interrupted: sim.interrupted,
        completed: sim.error.is_none() && !sim.interrupted,
        error: sim.failure_report(&gearbox).or_else(|| sim.interrupted.then(|| interrupted_report(reached, t_end))),
        meshes,
        restart: restart_record,
        analysis,
    };
    let settings = Settings {
        speed_rpm: model.operating.speed_rpm,
        load_twist: model.operating.load_twist,
        t_start,
        t_end,
        rtol,
        atol,
        points_per_mesh_period: points,
        method: "DOP853 with event location",
        continued_from: restart.as_ref().map(|r| r.dir.display().to_string()),
    };
    summary.settings(&settings).results(&results).write(out)?;
    say!(
        "simulated {:.4} s in {wall:.2} s ({:.3} simulated s per s; {} steps, {} mesh and {} bearing switches); total {:.1} s",
        reached - t_start,
        results.simulated_seconds_per_wall_second,
        sim.steps,
        sim.mesh_switches,
        sim.bearing_switches,
        start.elapsed().as_secs_f64()
    );
    Ok(match sim.failure_report(&gearbox) {
        Some(report) => Outcome::Failed { report, reached },
        None if sim.interrupted => Outcome::Interrupted { reached },
        None => Outcome::Completed,
    })
}

/// `--lyapunov`: λ₁, the 0–1 test and the motion type of the run's operating point, from its
/// end state (not for a run that stopped early: its state is not the operating point's).
fn operating_point_lyapunov(
    gearbox: &Gearbox,
    sim: &Simulation,
    from: f64,
    rtol: f64,
    atol: f64,
    max_steps: Option<u64>,
    periods: u64,
) -> super::views::LyapunovView {
    use gearvib::sweep::point::{window_lyapunov, LyapunovSettings, PointSettings};
    let lyapunov = LyapunovSettings::for_periods(periods);
    let period = gearbox.meshes[0].mesh.period();
    let mut view = super::views::LyapunovView {
        periods,
        align_periods: lyapunov.align_periods,
        lyapunov_1: None,
        lyapunov_1_stderr: None,
        lyapunov_1_drift: None,
        lyapunov_1_per_mesh_period: None,
        chaos_01: None,
        motion: "unknown".into(),
        error: None,
    };
    if sim.error.is_some() || sim.interrupted {
        view.error = Some("the run did not reach its end: no exponent computed".into());
        say!("Lyapunov exponent: not computed (the run did not reach its end)");
        return view;
    }
    let settings = PointSettings { max_steps, ..PointSettings::defaults(rtol, atol) };
    let stage = super::progress::Stage::start("Lyapunov exponent");
    let l = window_lyapunov(gearbox, sim, from, &settings, &lyapunov);
    stage.finish();
    view.lyapunov_1 = l.lyapunov_1;
    view.lyapunov_1_stderr = l.lyapunov_1_stderr;
    view.lyapunov_1_drift = l.lyapunov_1_drift;
    view.lyapunov_1_per_mesh_period = l.lyapunov_1.map(|x| x * period);
    view.chaos_01 = l.chaos_01;
    view.motion = l.motion;
    view.error = l.error;
    match (view.lyapunov_1, &view.error) {
        (Some(x), _) => say!(
            "Lyapunov exponent over {periods} mesh periods of {}: λ₁ = {x:.4}{} 1/s (λ₁T = {:.4}); 0–1 test K = {}; motion: {}",
            gearbox.meshes[0].name,
            view.lyapunov_1_stderr.map_or(String::new(), |s| format!(
                " ± {:.4}{}",
                gearvib::sweep::point::UNCERTAINTY_SIGMAS * s,
                view.lyapunov_1_drift.map_or(String::new(), |d| format!(", drift {d:+.4} between the halves"))
            )),
            x * period,
            view.chaos_01.map_or("not computed (fewer than 100 Poincaré samples)".to_string(), |k| format!("{k:.3}")),
            view.motion
        ),
        (None, e) => say!("Lyapunov exponent: not computed ({})", e.as_deref().unwrap_or("no value")),
    }
    view
}

/// What summary.json says of a run stopped by Ctrl-C at `reached`: what it kept.
fn interrupted_report(reached: f64, t_end: f64) -> String {
    format!(
        "interrupted (Ctrl-C) at t = {reached:.6} s, before t_end = {t_end} s: the time courses, extrema and \
         {STATE_FILE} up to t_reached are kept (`gearvib simulate --continue` this folder goes on from there)"
    )
}

/// The checks of a continued state that need the condensed model: its size, and each mesh's
/// GD within a hundred times the static GD plus the backlash (beyond that the teeth would
/// pass through each other: not a state of this drive; --force accepts it).
fn check_restart_state(r: &Restart, gearbox: &Gearbox, x_static: &[f64], force: bool) -> Result<(), CliError> {
    let m = gearbox.size();
    let state_path = r.dir.join(STATE_FILE);
    if r.y.len() != 2 * m {
        return Err(CliError::Usage(format!(
            "--continue: {} holds {} values, this model's state has {} (2 × the condensed size): not the same model",
            state_path.display(),
            r.y.len(),
            2 * m
        )));
    }
    let mut static_y = vec![0.0; 2 * m];
    static_y[..m].copy_from_slice(x_static);
    for mc in &gearbox.meshes {
        let gd = mc.gearing_deformation(r.t, &r.y, m).0;
        let reference = mc.gearing_deformation(r.t, &static_y, m).0.abs() + mc.mesh.law().backlash();
        if gd.abs() > 100.0 * reference {
            let what = format!(
                "{} puts mesh {} at GD = {gd:.3e} m, beyond 100 × (static GD + backlash) = {:.3e} m: not a state of this drive",
                state_path.display(),
                mc.name,
                100.0 * reference
            );
            if !force {
                return Err(CliError::Usage(format!("--continue: {what}; add --force to start from it anyway")));
            }
            say!("warning: --continue: {what}; continuing (--force)");
        }
    }
    Ok(())
}

fn write_outputs(out: &Path, gearbox: &Gearbox, sim: &Simulation, dof_names: &[String]) -> Result<(), CliError> {
    let mut table = Table::new().with_column("t_s", sim.t.clone());
    for (k, mc) in gearbox.meshes.iter().enumerate() {
        table.push_column(format!("gd_{}_m", mc.name), sim.gearing_deformation[k].clone());
        table.push_column(format!("gd_rate_{}_m_per_s", mc.name), sim.gearing_deformation_rate[k].clone());
        table.push_column(format!("force_{}_n", mc.name), sim.mesh_force[k].clone());
    }
    for (b, f) in gearbox.bearings.iter().zip(&sim.bearing_force) {
        for (axis, values) in ["x", "y", "z"].iter().zip(f) {
            table.push_column(format!("bearing_{}_f{axis}_n", b.name), values.clone());
        }
    }
    for (name, values) in dof_names.iter().zip(&sim.probe_values) {
        table.push_column(name.clone(), values.clone());
    }
    table.write_csv(out.join("time_courses.csv"))?;
    table.write_npy(out.join("time_courses.npy"))?;
    let extrema = sim.extrema.iter().enumerate().flat_map(|(k, list)| list.iter().map(move |e| (k, e)));
    let (mut mesh, mut kind, mut t, mut value) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (k, e) in extrema {
        mesh.push(k as f64);
        kind.push(if e.kind == ExtremumKind::Maximum { 1.0 } else { -1.0 });
        t.push(e.t);
        value.push(e.value);
    }
    let table = Table::new()
        .with_column("mesh", mesh)
        .with_column("kind", kind)
        .with_column("t_s", t)
        .with_column("gd_m", value);
    table.write_csv(out.join("extrema.csv"))?;
    table.write_npy(out.join("extrema.npy"))?;
    gearvib_output::write_npy_vector(out.join("final_state.npy"), &sim.final_state)?;
    let t_ms: Vec<f64> = sim.t.iter().map(|t| 1e3 * t).collect();
    // A drive without meshes (a rotor model) has no gearing deformation to draw.
    let panels: Vec<Panel> = gearbox
        .meshes
        .iter()
        .zip(&sim.gearing_deformation)
        .map(|(mc, gd)| {
            let c = mc.mesh.law().backlash() * 1e6;
            Panel::new(format!("GD {} [µm]", mc.name))
                .with_series(Series::line(
                    format!("gearing deformation {}", mc.name),
                    t_ms.clone(),
                    gd.iter().map(|v| v * 1e6).collect(),
                    Color::Blue,
                ))
                .with_ref_line(RefLine::new(0.0, "GD = 0 (contact lost)", Color::Black))
                .with_ref_line(RefLine::new(-c, "GD = −c (back flanks, torsion alone)", Color::Red))
                .with_legend(Legend::Outside)
        })
        .collect();
    if !panels.is_empty() {
        Figure::panels("Time course of the gearing deformation (cf. the paper's Figs. 9 and 10)", "time [ms]", panels)
            .write_all(out, "gearing_deformation")?;
    }
    if !gearbox.bearings.is_empty() {
        let panels = gearbox
            .bearings
            .iter()
            .zip(&sim.bearing_force)
            .map(|(b, f)| {
                let mut panel = Panel::new(format!("{} [kN]", b.name)).with_legend(Legend::Outside);
                for (c, (axis, values)) in ["x", "y", "z"].iter().zip(f).enumerate() {
                    // The axial force of a radial bearing is zero: no empty line.
                    if values.iter().any(|v| *v != 0.0) {
                        let kn = values.iter().map(|v| v * 1e-3).collect();
                        panel = panel.with_series(Series::line(format!("F{axis}"), t_ms.clone(), kn, Color::cycle(c)));
                    }
                }
                panel
            })
            .collect();
        Figure::panels("Forces of the rolling bearings on their shafts", "time [ms]", panels)
            .write_all(out, "bearing_forces")?;
    }
    if !dof_names.is_empty() {
        let panels = dof_names
            .iter()
            .zip(&sim.probe_values)
            .map(|(name, values)| {
                let (scale, unit, suffix) =
                    [(1e6, "µm", "_m"), (1e3, "mrad", "_rad"), (1e3, "mm/s", "_m_per_s"), (1.0, "rad/s", "_rad_per_s")]
                        .into_iter()
                        .rev()
                        .find(|(_, _, s)| name.ends_with(s))
                        .unwrap_or((1.0, "", ""));
                let label = name.trim_start_matches("dof_").strip_suffix(suffix).unwrap_or(name);
                Panel::new(format!("{label} [{unit}]")).with_series(Series::line(
                    label.to_string(),
                    t_ms.clone(),
                    values.iter().map(|v| v * scale).collect(),
                    Color::Blue,
                ))
            })
            .collect();
        Figure::panels("Requested degrees of freedom", "time [ms]", panels).write_all(out, "dofs")?;
    }
    Ok(())
}

pub fn run(args: &SimulateArgs) -> Result<(), CliError> {
    args.memory.apply();
    let (model, source) = super::load_model_with_sets(&args.model, &args.sets, !args.no_plausibility)?;
    let request = Request {
        overrides: Overrides {
            rpm: args.rpm,
            load: args.load_twist,
            t_end: args.t_end,
            rtol: args.rtol,
            atol: args.atol,
        },
        points: args.points_per_period,
        dofs: &args.dofs,
        continue_from: args.continue_from.as_deref(),
        force: args.force,
        max_steps: args.max_steps,
        analysis: args.analysis.then_some(args.analysis_from),
        lyapunov: args.lyapunov.then_some(args.lyapunov_periods),
    };
    let plan = plan(&model, &request)?;
    let dir = super::output_dir(&args.out)?;
    let summary = super::summary::Summary::new("simulate", Some(&source), args);
    super::stop_on_ctrl_c();
    match run_model(&plan, summary, &request, dir.path(), args.cache.cache())? {
        Outcome::Completed => {
            super::publish(dir)?;
            Ok(())
        }
        Outcome::Interrupted { reached } => {
            // Partial, like a failed run: it does not replace an earlier completed one.
            let written = dir.commit_failed()?;
            say!("wrote {}", written.display());
            Err(CliError::Interrupted(format!(
                "simulate stopped at t = {reached:.6} s; what was computed is in {} (summary.json: completed \
                 false; --continue {} goes on from there)",
                written.display(),
                written.display()
            )))
        }
        Outcome::Failed { report, reached } => {
            let target = dir.target().to_path_buf();
            let written = dir.commit_failed()?;
            say!("wrote {}", written.display());
            let kept = if written == target {
                String::new()
            } else {
                format!(" ({} keeps the earlier, completed run)", target.display())
            };
            Err(CliError::Usage(format!(
                "the integration stopped early: {report}; what was computed up to t = {reached:.6} s is in {}{kept}",
                written.display()
            )))
        }
    }
}
