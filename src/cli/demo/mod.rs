//! `gearvib demo`: the paper's case study on the built-in reference gearbox, analysed with no
//! input files, written into one folder with `report.html` and `report.md`.
//!
//! The demo is a list of stages ([`stages`]), each producing its files, figures and findings
//! for the report; what each stage runs (operating points, ranges, grids) is in [`plan`].

mod findings;
pub mod plan;
mod report;

use super::campbell::{analyse, Sweep};
use super::summary::Summary;
use super::{CliError, ModelSource};
use gearvib::model::{Model, StiffnessModel};
use gearvib::sweep::store::StoredPoint;
use gearvib::sweep::Parameter;
use gearvib_output::{Color, Figure, Legend, MarkerShape, Panel, Series};
use plan::{Plan, Point, Stiffness, SweepPlan};
use report::{Report, Section};
use std::path::{Path, PathBuf};

/// The paper's two-stage test gearbox (also shipped as examples/reference-gearbox.toml).
pub const GEARBOX_MODEL: &str = include_str!("../../../examples/reference-gearbox.toml");
/// A textbook rotor for the Campbell diagram (examples/friswell-5.9.1.toml).
pub const ROTOR_MODEL: &str = include_str!("../../../examples/friswell-5.9.1.toml");
/// How summaries name the built-in gearbox.
const GEARBOX_LABEL: &str = "examples/reference-gearbox.toml";

#[derive(Debug, clap::Args, serde::Serialize)]
pub struct DemoArgs {
    /// Folder for the demo's results and report (created if needed).
    #[arg(long, default_value = "gearvib-out/demo")]
    pub out: PathBuf,
    /// Coarse grids and short runs (under a minute on two cores) instead of the full study
    /// (8–10 minutes on two free cores): the same figures, the report says it is a quick run.
    #[arg(long)]
    pub quick: bool,
    /// Simulated time of each operating point of the time courses, s [default: 0.03; 0.01 with
    /// --quick].
    #[arg(long)]
    pub t_end: Option<f64>,
    /// Simulated time of the damping study (the paper's Figs. 9–10: four G1 damping values at
    /// 2300 rpm, Δφ = 0.03 rad), s [default: 0.1; 0.01 with --quick]. The paper's own
    /// integration went unstable after 0.076 s.
    #[arg(long)]
    pub damping_t_end: Option<f64>,
    #[command(flatten)]
    pub cache: super::housing::CacheArgs,
    #[command(flatten)]
    pub memory: super::MemoryArgs,
}

/// What every stage reads: the plan, the models, the folder being written.
pub struct Context<'a> {
    pub plan: &'a Plan,
    pub gearbox: &'a Model,
    pub rotor: &'a Model,
    /// Where the models came from, for every `summary.json` and `model.toml` of the folder.
    pub gearbox_source: &'a ModelSource,
    pub rotor_source: &'a ModelSource,
    /// The demo's own options, recorded in every summary.
    pub args: &'a DemoArgs,
    /// The staging folder of the demo (published as a whole at the end).
    pub out: &'a Path,
    pub cache: &'a super::housing::CacheArgs,
}

impl Context<'_> {
    /// A summary of `command` on the built-in gearbox, with the demo's options.
    fn summary(&self, command: &'static str) -> Summary<'_> {
        Summary::new(command, Some(self.gearbox_source), self.args)
    }
}

/// One part of the case study: runs, writes its files into the demo folder and returns its
/// report section. To add one (a cascade, a regime map), implement this and list it in
/// [`stages`].
pub trait Stage {
    /// Shown on the console and as the report's heading.
    fn title(&self, plan: &Plan) -> String;
    fn run(&self, cx: &Context) -> Result<Section, CliError>;
}

/// The stages in the order they run and appear in the report.
pub fn stages(plan: &Plan) -> Vec<Box<dyn Stage + '_>> {
    let mut list: Vec<Box<dyn Stage>> = vec![Box::new(TimeCourses)];
    list.extend(plan.sweeps.iter().map(|s| Box::new(SweepStage(s)) as Box<dyn Stage>));
    list.push(Box::new(RegimeMap));
    list.push(Box::new(Cascade));
    list.push(Box::new(DampingTimeCourses));
    list.push(Box::new(RotorCampbell));
    list
}

pub fn run(args: &DemoArgs) -> Result<(), CliError> {
    args.memory.apply();
    let mut plan = if args.quick { Plan::quick() } else { Plan::full() };
    // Every option is checked before the first part runs.
    for (name, v) in [("--t-end", args.t_end), ("--damping-t-end", args.damping_t_end)] {
        if let Some(v) = v {
            if !(v.is_finite() && v > 0.0) {
                return Err(CliError::Usage(format!(
                    "{name} must be a positive time in s, got {}",
                    gearvib::model::exact(v)
                )));
            }
        }
    }
    plan.t_end = args.t_end.unwrap_or(plan.t_end);
    plan.damping.t_end = args.damping_t_end.unwrap_or(plan.damping.t_end);
    let gearbox = Model::from_toml_str(GEARBOX_MODEL, "<built-in demo: examples/reference-gearbox.toml>")
        .map_err(CliError::Model)?;
    let rotor =
        Model::from_toml_str(ROTOR_MODEL, "<built-in demo: examples/friswell-5.9.1.toml>").map_err(CliError::Model)?;
    gearvib::resources::check_model(&gearbox)?;
    gearvib::resources::check_model(&rotor)?;
    let gearbox_source = ModelSource::builtin(GEARBOX_LABEL, &gearbox, GEARBOX_MODEL);
    let rotor_source = ModelSource::builtin("examples/friswell-5.9.1.toml", &rotor, ROTOR_MODEL);
    // The operating points are planned (and so checked) before any work.
    for p in plan.points {
        super::simulate::plan(&gearbox, &point_request(&plan, p))?;
    }
    // The whole demo is one folder: written beside the target and moved into place at the end.
    let dir = super::output_dir(&args.out)?;
    let out = dir.path();
    let cx = Context {
        plan: &plan,
        gearbox: &gearbox,
        rotor: &rotor,
        gearbox_source: &gearbox_source,
        rotor_source: &rotor_source,
        args,
        out,
        cache: &args.cache,
    };
    let list = stages(&plan);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    say!(
        "gearvib demo: {} in {} stages on {cores} cores{}",
        if plan.quick { "the QUICK case study (--quick: coarse grids, short runs)" } else { "the full case study" },
        list.len(),
        if plan.quick {
            ""
        } else {
            " (8–10 minutes on two free cores, longer on a busy machine; --quick for a one-minute overview)"
        }
    );
    let clock = std::time::Instant::now();
    let mut sections = Vec::new();
    for (k, stage) in list.iter().enumerate() {
        let title = stage.title(&plan);
        say!("gearvib demo {}/{}: {title}", k + 1, list.len());
        let start = std::time::Instant::now();
        let mut section = stage.run(&cx)?;
        section.seconds = start.elapsed().as_secs_f64();
        say!("  ({:.1} s; {:.0} s so far)", section.seconds, clock.elapsed().as_secs_f64());
        sections.push(section);
    }
    let report = Report {
        title: "gearvib demo: the seed paper's case study on the reference gearbox".to_string(),
        intro: intro(&plan, &gearbox, cores, clock.elapsed().as_secs_f64()),
        sections,
    };
    write_text(&out.join("report.md"), &report.markdown())?;
    write_text(&out.join("report.html"), &report.html(out))?;
    let written = super::publish(dir)?;
    let points: Vec<String> = plan
        .points
        .iter()
        .map(|p| format!("{} ({} rpm, Δφ = {} rad)", if p.folder.is_empty() { "." } else { p.folder }, p.rpm, p.load))
        .collect();
    say!(
        "demo results are in {}/: report.html (open it in a browser; figures embedded) and report.md; \
         time courses (gearing_deformation.png, spectrum.png, summary.json) in {}; bifurcation diagrams in {}; \
         damping/fig9-gd-g1.png and fig10-gd-g2.png; rotor/campbell.png",
        written.display(),
        points.join(", "),
        plan.sweeps.iter().map(|s| format!("{}/", s.folder)).collect::<Vec<_>>().join(", ")
    );
    Ok(())
}

fn write_text(path: &Path, text: &str) -> Result<(), CliError> {
    std::fs::write(path, text).map_err(|e| CliError::Usage(format!("cannot write {}: {e}", path.display())))
}

fn intro(plan: &Plan, model: &Model, cores: usize, seconds: f64) -> Vec<String> {
    let kind = if plan.quick {
        "**Quick run** (`gearvib demo --quick`): coarse parameter grids, short transients and runs. The figures \
         show where to look, not converged results: boundaries are known only to the coarse grid step, and \
         \"no period\" often means \"not settled yet\". Run `gearvib demo` for the full study."
    } else {
        "**Full run** (`gearvib demo`)."
    };
    vec![
        kind.to_string(),
        format!(
            "Model: `{}`, {} (the built-in examples/reference-gearbox.toml; docs/reference-gearbox.md lists \
             its data and which values are the paper's). gearvib {}; {:.0} s on {cores} cores. Every finding \
             below is computed from the tables in this folder (`sweep.csv`, `summary.json`), not written by hand.",
            model.name,
            model.description.as_deref().unwrap_or("no description"),
            env!("CARGO_PKG_VERSION"),
            seconds
        ),
        "GD is the gearing deformation of a mesh along its line of action: positive in normal mesh, negative \
         once the teeth separate (mesh interruption), below −c (the backlash) when the back flanks strike \
         (inverse mesh). G2's GD can go far below −c without its back flanks touching: G1's separating \
         force pushes the shafts apart and opens G2's gap beyond its 12 µm backlash (docs/reference-gearbox.md), \
         so for G2 the regimes (from the located contact switches), not the line GD = −c, say which flanks \
         touch."
            .to_string(),
    ]
}

/// The `simulate` request of one operating point, with the single-point views.
fn point_request(plan: &Plan, p: &Point) -> super::simulate::Request<'static> {
    super::simulate::Request {
        overrides: super::simulate::Overrides {
            rpm: Some(p.rpm),
            load: Some(p.load),
            t_end: Some(plan.t_end),
            ..Default::default()
        },
        points: 40,
        dofs: &[],
        continue_from: None,
        force: false,
        max_steps: None,
        analysis: Some(None),
        lyapunov: plan.lyapunov_periods,
    }
}

/// The folder's name in the report ("." for the demo folder itself).
fn folder_name(folder: &str) -> &str {
    if folder.is_empty() {
        "."
    } else {
        folder
    }
}

/// A path inside the demo folder with `/`.
fn rel(folder: &str, file: &str) -> String {
    if folder.is_empty() {
        file.to_string()
    } else {
        format!("{folder}/{file}")
    }
}

/// Time courses, spectra and phase portraits at the three operating points.
struct TimeCourses;

impl Stage for TimeCourses {
    fn title(&self, plan: &Plan) -> String {
        let at: Vec<String> = plan.points.iter().map(|p| format!("{} rpm at Δφ = {} rad", p.rpm, p.load)).collect();
        format!("Time courses, spectra and phase portraits at {}", at.join(", "))
    }

    fn run(&self, cx: &Context) -> Result<Section, CliError> {
        let mut section = Section::new(self.title(cx.plan)).text(format!(
            "Each point is simulated from its static state for {} s (40 output samples per mesh period of G1); \
             regimes, GD ranges, spectra, phase portraits and Poincaré points are taken over the second half of \
             the run, after the start-up transient. The spectrum marks the mesh harmonics, Cai's stiffness jumps \
             and the bearing frequencies; the phase portrait plots dGD/dt against GD with the Poincaré points \
             (one per mesh period). {}",
            cx.plan.t_end,
            match cx.plan.lyapunov_periods {
                Some(n) => format!(
                    "From each run's end state the largest Lyapunov exponent λ₁ is averaged over {n} more mesh \
                     periods of G1 (after {} to align the tangent vector; variational equations with saltation at \
                     every located switch), with ± two standard errors from the spread of the growth within \
                     the window (or the drift between its halves where that is significant): λ₁T above 0.01 per \
                     mesh period T with its whole interval is chaotic, an interval across 0.01 undecided; a \
                     negative λ₁ says the motion is not chaotic, but not how fast it contracts: on this drive λ₁ \
                     of a non-chaotic motion creeps towards zero over hundreds of periods \
                     (docs/reference-gearbox.md).",
                    gearvib::sweep::LyapunovSettings::for_periods(n).align_periods
                ),
                None => "(--quick: no Lyapunov exponents.)".to_string(),
            }
        ));
        for (k, p) in cx.plan.points.iter().enumerate() {
            say!("  point {}/{}: {} rpm, Δφ = {} rad — {}", k + 1, cx.plan.points.len(), p.rpm, p.load, p.what);
            let request = point_request(cx.plan, p);
            let plan = super::simulate::plan(cx.gearbox, &request)?;
            let part = cx.out.join(p.folder);
            if let super::simulate::Outcome::Failed { report, .. } =
                super::simulate::run_model(&plan, cx.summary("simulate"), &request, &part, cx.cache.cache())?
            {
                return Err(CliError::Usage(format!(
                    "demo, {} rpm at Δφ = {}: the integration stopped early: {report}",
                    p.rpm, p.load
                )));
            }
            let at = format!("{} rpm, Δφ = {} rad ({}; folder `{}`)", p.rpm, p.load, p.what, folder_name(p.folder));
            section = section
                .figure(rel(p.folder, "gearing_deformation.png"), format!("GD of both meshes over time, {at}"))
                .figure(rel(p.folder, "spectrum.png"), format!("Amplitude spectrum of GD (second half), {at}"));
            for mesh in &cx.gearbox.meshes {
                section = section.half_figure(
                    rel(p.folder, &format!("phase_portrait_{}.png", mesh.name)),
                    format!("Phase portrait of {} with Poincaré points, {at}", mesh.name),
                );
            }
            for f in point_findings(&part.join("summary.json"), p)? {
                section.finding(f);
            }
        }
        Ok(section)
    }
}

/// What one operating point's summary.json says: regime and GD range of each mesh over the
/// second half, the spectrum's peak, the spread of the Poincaré points.
fn point_findings(path: &Path, p: &Point) -> Result<Vec<String>, CliError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| CliError::Usage(format!("cannot read {}: {e}", path.display())))?;
    let s: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| CliError::Usage(format!("{}: {e}", path.display())))?;
    let r = &s["results"];
    let number = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    let mut out = Vec::new();
    let empty = Vec::new();
    let analysis = r["analysis"]["meshes"].as_array().unwrap_or(&empty);
    for m in r["meshes"].as_array().unwrap_or(&empty) {
        let name = m["mesh"].as_str().unwrap_or("?");
        let mut sentence = format!(
            "{} rpm, Δφ = {} rad: {name} in {} (GD {:.2}…{:.2} µm over the second half, backlash {:.1} µm)",
            p.rpm,
            p.load,
            m["regime"].as_str().unwrap_or("?"),
            number(&m["gd_min_second_half_m"]) * 1e6,
            number(&m["gd_max_second_half_m"]) * 1e6,
            number(&m["backlash_m"]) * 1e6
        );
        if let Some(a) = analysis.iter().find(|a| a["mesh"] == name) {
            sentence.push_str(&format!(
                "; spectrum peak {:.1} Hz ({:.2}× its mesh frequency {:.1} Hz), {:.3} µm; {} Poincaré points \
                 spread over {:.3} µm",
                number(&a["peak_frequency_hz"]),
                number(&a["peak_frequency_hz"]) / number(&a["mesh_frequency_hz"]),
                number(&a["mesh_frequency_hz"]),
                number(&a["peak_amplitude_m"]) * 1e6,
                a["poincare_points"].as_u64().unwrap_or(0),
                number(&a["poincare_gd_spread_m"]) * 1e6
            ));
        }
        sentence.push('.');
        out.push(sentence);
    }
    let l = &r["analysis"]["lyapunov"];
    if !l.is_null() {
        out.push(match l["lyapunov_1"].as_f64() {
            Some(l1) => format!(
                "{} rpm, Δφ = {} rad: largest Lyapunov exponent λ₁ = {l1:.1}{} 1/s over {} mesh periods, λ₁T = {:.3} \
                 per mesh period of G1: {}.",
                p.rpm,
                p.load,
                l["lyapunov_1_stderr"]
                    .as_f64()
                    .map_or(String::new(), |s| format!(" ± {:.1}", gearvib::sweep::point::UNCERTAINTY_SIGMAS * s)),
                l["periods"],
                number(&l["lyapunov_1_per_mesh_period"]),
                match l["motion"].as_str().unwrap_or("unknown") {
                    "chaotic" => "chaotic".to_string(),
                    "periodic-long" => "not chaotic (λ₁ < 0: a periodic motion)".to_string(),
                    // On this drive λ₁ of a periodic motion creeps towards zero in long runs
                    // too (docs/reference-gearbox.md): not a claim of a torus.
                    "quasi-periodic" => "not chaotic (λ₁ ≈ 0: periodic or quasi-periodic)".to_string(),
                    "not-chaotic" => {
                        "not chaotic (λ₁ below the chaos threshold within its uncertainty, but not clearly contracting)"
                            .to_string()
                    }
                    "unknown" => "undecided (λ₁'s uncertainty reaches the chaos threshold, or the 0–1 test disagrees)"
                        .to_string(),
                    other => format!("motion type {other}"),
                }
            ),
            None => format!(
                "{} rpm, Δφ = {} rad: no Lyapunov exponent ({}).",
                p.rpm,
                p.load,
                l["error"].as_str().unwrap_or("its run failed")
            ),
        });
    }
    Ok(out)
}

/// One bifurcation diagram through `gearvib sweep`'s engine, into the demo folder.
struct SweepStage<'a>(&'a SweepPlan);

impl SweepStage<'_> {
    /// The model at the sweep's fixed operating point and stiffness law, read from the
    /// built-in text with those values written into it, so that the folder's `model.toml` is
    /// the model the sweep ran.
    fn model(&self) -> Result<(Model, ModelSource), CliError> {
        use gearvib::model::keypath::{parse_assignment, set_number};
        let s = self.0;
        let mut text = GEARBOX_MODEL.to_string();
        let sets = vec![format!("operating.speed_rpm={}", s.rpm), format!("operating.load_twist={}", s.load)];
        let bad = |e: &dyn std::fmt::Display| CliError::Usage(format!("demo, {}: {e}", s.title));
        for set in &sets {
            let (key, value) = parse_assignment(set).map_err(|e| bad(&e))?;
            text = set_number(&text, &key, value).map_err(|e| bad(&e))?;
        }
        if s.stiffness == Stiffness::Cai {
            // The first mesh (G1) is the first `stiffness_model` line of the built-in text.
            const CONSTANT: &str = "stiffness_model = \"constant\"";
            if !text.contains(CONSTANT) {
                return Err(bad(
                    &"the built-in gearbox has no `stiffness_model = \"constant\"` line to switch to Cai's law",
                ));
            }
            text = text.replacen(CONSTANT, "stiffness_model = \"cai\"", 1);
        }
        let model =
            Model::from_toml_str(&text, "<built-in demo: examples/reference-gearbox.toml>").map_err(CliError::Model)?;
        if s.stiffness == Stiffness::Cai && model.meshes.first().map(|m| m.stiffness_model) != Some(StiffnessModel::Cai)
        {
            return Err(bad(&"the built-in gearbox's first mesh did not switch to Cai's law"));
        }
        let source = ModelSource { sets, text, ..ModelSource::builtin(GEARBOX_LABEL, &model, "") };
        Ok((model, source))
    }

    fn args(&self, cx: &Context) -> super::sweep::SweepArgs {
        let s = self.0;
        super::sweep::SweepArgs {
            model: PathBuf::from("<built-in demo: examples/reference-gearbox.toml>"),
            param: s.param.to_string(),
            from: s.from,
            to: s.to,
            steps: cx.plan.steps(s),
            direction: if s.both { super::sweep::Directions::Both } else { super::sweep::Directions::Up },
            // An up-only sweep runs as two contiguous chains (the second from its own static state at
            // mid-range) so that it uses both cores of a small machine.
            chains: if s.both { 1 } else { 2 },
            point: point_args(cx, cx.plan.grid(s)),
            resume: false,
            out: cx.out.join(s.folder),
        }
    }
}

impl Stage for SweepStage<'_> {
    fn title(&self, _plan: &Plan) -> String {
        format!("{} (cf. the paper's {})", self.0.title, self.0.paper)
    }

    fn run(&self, cx: &Context) -> Result<Section, CliError> {
        let s = self.0;
        let (model, source) = self.model()?;
        let args = self.args(cx);
        let points = super::sweep::run_model(&args, &model, &source)?;
        let parameter = Parameter::parse(s.param, &model).map_err(|e| CliError::Usage(e.to_string()))?;
        // The sweep's own figures are titled by the parameter alone; here they say which of the
        // paper's figures they are (the two damping diagrams differ only in the stiffness law).
        let folder = cx.out.join(s.folder);
        let mut figure = super::sweep::bifurcation_figure(&points, &model, &parameter);
        figure.title = format!("{} ({})", s.title, s.paper);
        figure.write_all(&folder, "bifurcation")?;
        let mut figure = poincare_figure(&points, &model, &parameter);
        figure.title = format!("Poincaré: {} ({})", s.title, s.paper);
        figure.write_all(&folder, "poincare")?;
        let steps = args.steps;
        let grid_step = (s.to - s.from) / (steps.max(2) - 1) as f64;
        let g = cx.plan.grid(s);
        let fixed = match parameter {
            Parameter::Rpm => format!("at Δφ = {} rad", s.load),
            Parameter::Load => format!("at {} rpm", s.rpm),
            _ => format!("at {} rpm and Δφ = {} rad", s.rpm, s.load),
        };
        let stiffness = match s.stiffness {
            Stiffness::Model => "constant mesh stiffness (the model's)".to_string(),
            Stiffness::Cai => format!(
                "Cai's time-varying stiffness in {} (no phase shift to the transmission error)",
                model.meshes.first().map_or("the first mesh", |m| m.name.as_str())
            ),
        };
        // "speed of the driving shaft", "static load Δφ", "damping ratio b/b_ref of G1".
        let axis = parameter.axis_label(&model);
        let what = axis.rsplit_once(" [").map_or(axis.as_str(), |(name, _)| name).to_string();
        let ratio = if matches!(parameter, Parameter::Damping { .. }) {
            format!(" (b_ref = {} N s/m, the paper's b₁^ref)", plan::B1_REF)
        } else {
            String::new()
        };
        let mut section = Section::new(self.title(cx.plan))
            .text(format!(
                "Swept: the {what}{ratio} from {} to {} in {steps} points per direction (grid step {}), {}, {fixed}, {stiffness}. \
                 Per point {} excitation periods (mesh periods of G1) of transient{}, then {} recorded; periods up \
                 to {} are detected from the Poincaré samples. Each \
                 direction is one warm-started chain: every point starts from the previous one's end state. \
                 Files in `{}/` (`sweep.csv`, `extrema.npy`, `poincare.npy`, `summary.json`).",
                findings::with_unit(s.from, s.unit),
                findings::with_unit(s.to, s.unit),
                findings::with_unit(grid_step, s.unit),
                if s.both { "swept up and then down (two chains side by side: hysteresis shows as a difference)" } else { "swept up" },
                g.transient,
                if g.max_transient > g.transient {
                    format!(", lengthened up to {} while no period shows", g.max_transient)
                } else {
                    String::new()
                },
                g.record,
                g.max_period,
                s.folder
            ))
            .figure(
                rel(s.folder, "bifurcation.png"),
                format!(
                    "Bifurcation diagram of GD over {what}: every located maximum (light) and minimum (dark) of the \
                     record window per point, up (triangles up) and down (triangles down); beneath, the mesh \
                     regime and the period per mesh and direction ({})",
                    s.paper
                ),
            )
            .figure(
                rel(s.folder, "poincare.png"),
                format!(
                    "Poincaré samples of GD (one per mesh period of each mesh) over {what}: one point per period-1 \
                     orbit, n for period n, a cloud for aperiodic motion"
                ),
            );
        if let Some(reading) = findings::drive_findings(&points, s.unit) {
            // The whole drive's Poincaré section (sweep's drive_section.png): only where the
            // record holds enough drive periods for a cycle of several to show.
            section = section.figure(
                rel(s.folder, "drive_section.png"),
                format!(
                    "The whole drive's Poincaré section over {what}: every mesh's GD once per drive period (one \
                     revolution of the driving shaft), up and down; beneath, the drive period in revolutions \
                     (docs/sweeps.md, \"Drive period\")"
                ),
            );
            section.finding(reading);
        }
        let meshes: Vec<String> = model.meshes.iter().map(|m| m.name.clone()).collect();
        for f in findings::sweep_findings(&points, &meshes, s.unit, grid_step) {
            section.finding(f);
        }
        let cost: f64 = points.iter().map(|p| p.wall_seconds).sum();
        section.finding(format!(
            "{} points, {:.2} s wall-clock per point on average ({:.0} s summed over the points; on a busy \
             machine this is longer than the CPU time).",
            points.len(),
            cost / points.len().max(1) as f64,
            cost
        ));
        Ok(section)
    }
}

/// The Poincaré samples of every point versus the parameter, one panel per mesh (the
/// bifurcation diagram's stroboscopic counterpart).
fn poincare_figure(points: &[StoredPoint], model: &Model, parameter: &Parameter) -> Figure {
    let scale = parameter.axis_scale();
    let both = points.iter().any(|p| p.direction == "down") && points.iter().any(|p| p.direction == "up");
    let mut panels = Vec::new();
    for (k, mesh) in model.meshes.iter().enumerate() {
        let mut panel = Panel::new(format!("GD {} [µm]", mesh.name)).with_legend(Legend::Outside);
        for (direction, color, shape) in [
            ("up", Color::Black, if both { MarkerShape::TriangleUp } else { MarkerShape::Circle }),
            ("down", Color::Rgb(0xb2, 0x18, 0x2b), MarkerShape::TriangleDown),
        ] {
            let (mut x, mut y) = (Vec::new(), Vec::new());
            for p in points.iter().filter(|p| p.direction == direction && p.ok) {
                for s in p.meshes.get(k).map_or(&[][..], |m| &m.poincare[..]) {
                    x.push(p.value * scale);
                    y.push(s[1] * 1e6);
                }
            }
            if !x.is_empty() {
                let label = if both { format!("Poincaré ({direction})") } else { "Poincaré".to_string() };
                panel = panel.with_series(Series::markers(label, x, y, shape, 2.0, color));
            }
        }
        panels.push(super::sweep::with_contact_lines(panel, mesh.backlash));
    }
    Figure::panels(
        format!("Poincaré map of GD over {} (t = kT of each mesh)", parameter.label(model)),
        parameter.axis_label(model),
        panels,
    )
}

/// The point options of the demo's sweeps and map: the grid `g`, sweep defaults otherwise.
fn point_args(cx: &Context, g: plan::Grid) -> super::sweep::PointArgs {
    use gearvib::sweep::point;
    super::sweep::PointArgs {
        no_plausibility: false,
        transient: g.transient,
        record: g.record,
        max_transient: Some(g.max_transient),
        max_period: g.max_period,
        period_tolerance: point::DEFAULT_PERIOD_TOLERANCE,
        settle: point::Settle::default(),
        lyapunov: false,
        lyapunov_periods: point::DEFAULT_LYAPUNOV_PERIODS,
        threads: None,
        shard: None,
        damping_reference: Some(plan::B1_REF),
        rtol: None,
        atol: None,
        max_steps: None,
        sets: Vec::new(),
        cache: cx.cache.clone(),
        memory: super::MemoryArgs { max_memory: None },
    }
}

/// A regime map of the reference gearbox over speed and load (`gearvib map`'s engine).
struct RegimeMap;

impl Stage for RegimeMap {
    fn title(&self, _plan: &Plan) -> String {
        "Regime map of G1 over speed and load (the maps of constant gear mesh of the paper's ref. [5])".to_string()
    }

    fn run(&self, cx: &Context) -> Result<Section, CliError> {
        let m = cx.plan.map;
        let axis = |p: &str, a: f64, b: f64, n: usize| format!("{p}:{a}:{b}:{n}");
        let args = super::map::MapArgs {
            model: PathBuf::from("<built-in demo: examples/reference-gearbox.toml>"),
            x: axis("rpm", m.rpm.0, m.rpm.1, m.rpm.2),
            y: axis("load_twist", m.load.0, m.load.1, m.load.2),
            point: point_args(cx, cx.plan.grid),
            resume: false,
            out: cx.out.join("map"),
        };
        super::map::run_model(&args, cx.gearbox, cx.gearbox_source)?;
        let csv = std::fs::read_to_string(cx.out.join("map/map.csv"))
            .map_err(|e| CliError::Usage(format!("demo map: cannot read map.csv: {e}")))?;
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name);
        let mut section = Section::new(self.title(cx.plan)).text(format!(
            "{}×{} points: speed {}–{} rpm (x) and load Δφ = {}–{} rad (y); each row (one load) a warm-started chain \
             over speed, the rows side by side. Cells coloured by G1's mesh regime and by its detected period. Files \
             in `map/` (`map.csv`, one sweep folder per row).",
            m.rpm.2, m.load.2, m.rpm.0, m.rpm.1, m.load.0, m.load.1
        ));
        section = section
            .figure("map/regime_G1.png", "Mesh regime of G1 over speed and load")
            .figure("map/motion_G1.png", "Detected period of G1 over speed and load");
        if let (Some(y), Some(r)) = (col("y"), col("regime_G1")) {
            let mut by_regime: Vec<(String, usize, f64, f64)> = Vec::new();
            for line in lines {
                let f: Vec<&str> = line.split(',').collect();
                let (Some(yv), Some(reg)) = (f.get(y).and_then(|v| v.parse::<f64>().ok()), f.get(r)) else { continue };
                match by_regime.iter_mut().find(|e| e.0 == *reg) {
                    Some(e) => {
                        e.1 += 1;
                        e.2 = e.2.min(yv);
                        e.3 = e.3.max(yv);
                    }
                    None => by_regime.push((reg.to_string(), 1, yv, yv)),
                }
            }
            for (reg, n, lo, hi) in by_regime {
                let (lo, hi) = (super::sweep::readable(lo), super::sweep::readable(hi));
                section.finding(format!("G1 in {reg} mesh regime at {n} points, at loads from {lo} to {hi} rad."));
            }
        }
        Ok(section)
    }
}

/// The built-in Kahraman–Singh pair with a period-doubling cascade (examples/ks-cascade.toml).
pub const CASCADE_MODEL: &str = include_str!("../../../examples/ks-cascade.toml");

/// A period-doubling cascade with its δ_k (`gearvib cascade`), on the single-mesh pair where
/// one is detectable.
struct Cascade;

impl Stage for Cascade {
    fn title(&self, _plan: &Plan) -> String {
        "Period-doubling cascade and its Feigenbaum ratios (a single-mesh spur pair)".to_string()
    }

    fn run(&self, cx: &Context) -> Result<Section, CliError> {
        let c = cx.plan.cascade;
        let label = "examples/ks-cascade.toml";
        let model = Model::from_toml_str(CASCADE_MODEL, "<built-in demo: examples/ks-cascade.toml>")
            .map_err(CliError::Model)?;
        let source = ModelSource::builtin(label, &model, CASCADE_MODEL);
        let out = cx.out.join("cascade");
        // The command's own defaults (tolerance, transient, period test), as on the command line.
        #[derive(clap::Parser)]
        struct Line {
            #[command(flatten)]
            args: super::cascade::CascadeArgs,
        }
        let (from, to, dir) = (c.from.to_string(), c.to.to_string(), out.display().to_string());
        let line = ["cascade", label, "--param", "rpm", "--from", &from, "--to", &to, "--out", &dir];
        let mut args = <Line as clap::Parser>::try_parse_from(line)
            .map_err(|e| CliError::Usage(format!("demo cascade: {e}")))?
            .args;
        args.cache = cx.cache.clone();
        super::cascade::run_model(&args, &model, &source)?;
        let summary = read_json(&out.join("summary.json"))?;
        let r = &summary["results"];
        let list = |v: &serde_json::Value| -> Vec<String> {
            v.as_array()
                .map_or_else(Vec::new, |a| a.iter().filter_map(|x| x.as_f64()).map(|x| format!("{x:.3}")).collect())
        };
        let mut section = Section::new(self.title(cx.plan))
            .text(format!(
                "On the reference gearbox the strict period test sees no period (the rolling bearings' roller passing, \
                 incommensurate with the meshes, blurs every Poincaré point), and the cluster period that `gearvib \
                 cascade` follows there finds no doubling at 0.03 rad over 2200–2620 rpm: period 2 at about 2490–2500 \
                 and 2531–2564 rpm, period 1 near 2520 rpm (downwards), no period elsewhere (docs/reference-gearbox.md). \
                 The cascade is therefore shown on a Kahraman–Singh spur pair (one mesh, ζ = 0.05, built in as {label}): \
                 the attractor followed from {} to {} rpm, each period doubling bisected. Files in `cascade/`.",
                c.from, c.to
            ))
            .figure("cascade/cascade.png", "Stroboscopic GD samples versus speed, the doubling points dashed");
        if out.join("cascade-zoom.png").exists() {
            section = section.figure("cascade/cascade-zoom.png", "The cascade's interval, upper branch");
        }
        section.finding(format!("Doubling points p_k: {} rpm.", list(&r["doubling_points"]).join(", ")));
        section.finding(format!(
            "δ_k = (p_k − p_(k−1))/(p_(k+1) − p_k): {} (Feigenbaum's δ = 4.669201609, the paper's 4.66292); the first \
             doublings of this pair follow the onset of back-flank contact, a non-smooth event, so δ_k is far from δ \
             there (docs/sweeps.md).",
            list(&r["delta"]).join(", ")
        ));
        Ok(section)
    }
}

fn read_json(path: &Path) -> Result<serde_json::Value, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::Usage(format!("demo: cannot read {}: {e}", path.display())))?;
    serde_json::from_str(&text).map_err(|e| CliError::Usage(format!("demo: {}: {e}", path.display())))
}

/// The paper's Figs. 9–10.
struct DampingTimeCourses;

impl Stage for DampingTimeCourses {
    fn title(&self, plan: &Plan) -> String {
        let r: Vec<String> = plan.damping.ratios.iter().map(|r| r.to_string()).collect();
        format!("Time courses of GD for G1 damping b₁/b₁ref = {} (cf. the paper's Figs. 9–10)", r.join(", "))
    }

    fn run(&self, cx: &Context) -> Result<Section, CliError> {
        let d = &cx.plan.damping;
        let findings = damping_study(cx.gearbox, cx.summary("demo"), d, &cx.out.join("damping"), cx.cache.cache())?;
        let mut section = Section::new(self.title(cx.plan))
            .text(format!(
                "{} rpm, Δφ = {} rad, b₁ref = {} N s/m, {} s from the static state (the paper's own integration went \
                 unstable after 0.076 s). Files in `damping/`.",
                d.rpm,
                d.load,
                plan::B1_REF,
                d.t_end
            ))
            .figure("damping/fig9-gd-g1.png", "GD of G1 for the four damping values (cf. the paper's Fig. 9)")
            .figure("damping/fig10-gd-g2.png", "GD of G2 for the four damping values of G1 (cf. the paper's Fig. 10)");
        for f in findings {
            section.finding(f);
        }
        Ok(section)
    }
}

/// The textbook rotor's Campbell diagram.
struct RotorCampbell;

impl Stage for RotorCampbell {
    fn title(&self, _plan: &Plan) -> String {
        "Campbell diagram of a textbook rotor (Friswell et al. 2010, Example 5.9.1)".to_string()
    }

    fn run(&self, cx: &Context) -> Result<Section, CliError> {
        let rotor = cx.rotor;
        let count = rotor.analysis.modes;
        let modes = super::modes::compute(rotor, count)?;
        super::modes::print(&modes);
        let rotor_dir = cx.out.join("rotor");
        let summary = Summary::new("modes", Some(cx.rotor_source), cx.args);
        super::modes::write(&rotor_dir.join("modes"), rotor, summary, count, &modes, None)?;
        let (start, stop, n) = cx.plan.rotor_rpm;
        let summary = Summary::new("campbell", Some(cx.rotor_source), cx.args);
        let diagram = analyse(rotor, summary, None, &Sweep { start, stop, count: n }, 8, &rotor_dir)?;
        let mut section = Section::new(self.title(cx.plan))
            .text(format!(
                "{}: damped natural frequencies versus speed from {start} to {stop} rpm ({n} speeds), forward and \
                 backward whirl, with the 1× line. A check of the rotor dynamics against a published example \
                 rather than part of the paper's study. Files in `rotor/`.",
                rotor.description.as_deref().unwrap_or(&rotor.name)
            ))
            .figure("rotor/campbell.png", "Campbell diagram: damped natural frequencies versus speed");
        let critical: Vec<String> = diagram.critical_speeds_rpm(1.0, 1.0).iter().map(|s| format!("{s:.0}")).collect();
        section.finding(if critical.is_empty() {
            format!("No forward-whirl branch crosses the 1× line between {start} and {stop} rpm.")
        } else {
            format!("Forward-whirl critical speeds (1× line): {} rpm.", critical.join(", "))
        });
        Ok(section)
    }
}

/// The paper's Figs. 9 and 10: time courses of GD in G1 and G2 for several damping
/// coefficients of G1 (b₁ = ratio × b₁ref); returns one finding per damping value.
fn damping_study(
    model: &Model,
    summary: Summary<'_>,
    study: &plan::DampingStudy,
    out: &std::path::Path,
    cache: Option<gearvib::modal::cache::ModeCache>,
) -> Result<Vec<String>, CliError> {
    use gearvib::condensed::gearbox::{Gearbox, GearboxOptions};
    use gearvib::simulate::{simulate, SimulationOptions};
    use gearvib_output::Table;
    let t_end = study.t_end;
    let mut table = Table::new();
    let mut findings = Vec::new();
    // Per mesh, one panel per damping value (stacked as in the paper's figures).
    let mut panels: [Vec<Panel>; 2] = [Vec::new(), Vec::new()];
    for (k, ratio) in study.ratios.iter().enumerate() {
        let mut m = model.clone();
        m.operating.speed_rpm = study.rpm;
        m.operating.load_twist = study.load;
        m.meshes[0].damping = ratio * plan::B1_REF;
        let options = GearboxOptions { shaft_modes: None, housing_modes: None, cache: cache.clone() };
        let (gearbox, state) = Gearbox::from_model(&m, &options).map_err(|e| CliError::Usage(e.to_string()))?;
        let mut y0 = vec![0.0; 2 * gearbox.size()];
        y0[..gearbox.size()].copy_from_slice(&state.x);
        let sim =
            simulate(&gearbox, &y0, &SimulationOptions { t_end, points_per_mesh_period: 40, ..Default::default() });
        if let Some(report) = sim.failure_report(&gearbox) {
            return Err(CliError::Usage(format!("damping study, b₁/b₁ref = {ratio}: {report}")));
        }
        if k == 0 {
            table.push_column("t_s", sim.t.clone());
        }
        let t_ms: Vec<f64> = sim.t.iter().map(|t| 1e3 * t).collect();
        let (t0, t1) = (0.0, 1e3 * t_end);
        for (mesh, gd) in sim.gearing_deformation.iter().enumerate().take(2) {
            let mc = &gearbox.meshes[mesh];
            table.push_column(format!("gd_{}_b{ratio}_m", mc.name), gd.clone());
            let um: Vec<f64> = gd.iter().map(|v| v * 1e6).collect();
            let c = mc.mesh.law().backlash() * 1e6;
            let low = um.iter().fold(f64::INFINITY, |a, &b| a.min(b));
            let mut panel = Panel::new(format!("b₁/b₁ref = {ratio}")).with_series(Series::line(
                "",
                t_ms.clone(),
                um,
                Color::cycle(k),
            ));
            // The flank lines where the motion comes near them (else they only squash the curve).
            if low < 0.5 * c {
                panel = panel.with_series(Series::dashed("", vec![t0, t1], vec![0.0, 0.0], Color::Black));
            }
            if low < -0.5 * c {
                panel = panel.with_series(Series::dashed("", vec![t0, t1], vec![-c, -c], Color::Grey));
            }
            panels[mesh].push(panel);
        }
        let range = |gd: &[f64]| {
            (
                gd.iter().fold(f64::INFINITY, |a, &b| a.min(b)) * 1e6,
                gd.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b)) * 1e6,
            )
        };
        let (lo, hi) = range(&sim.gearing_deformation[0]);
        say!(
            "  b₁/b₁ref = {ratio}: GD G1 in [{lo:.2}, {hi:.2}] µm, {} mesh switches, {} steps",
            sim.mesh_switches,
            sim.steps
        );
        findings.push(format!(
            "b₁/b₁ref = {ratio}: GD of {} in {lo:.2}…{hi:.2} µm over the whole run ({}), {} located contact switches \
             of all meshes.",
            gearbox.meshes[0].name,
            if lo < 0.0 { "loses contact" } else { "stays in contact" },
            sim.mesh_switches
        ));
    }
    table.write_csv(out.join("damping_time_courses.csv"))?;
    table.write_npy(out.join("damping_time_courses.npy"))?;
    let settings = serde_json::json!({
        "study": "the paper's Figs. 9-10: G1 damping b1 = ratio x b1_ref",
        "speed_rpm": study.rpm,
        "load_twist": study.load,
        "t_end": t_end,
        "b1_ref_ns_per_m": plan::B1_REF,
        "damping_ratios": study.ratios,
    });
    summary.settings(&settings).write(out)?;
    for ((mesh, stem, fig), list) in
        [(0, "fig9-gd-g1", "Fig. 9"), (1, "fig10-gd-g2", "Fig. 10")].into_iter().zip(panels)
    {
        let name = &model.meshes[mesh].name;
        Figure::panels(
            format!("GD of {name} [µm] for four damping values of G1 (cf. the paper's {fig})"),
            "time [ms]",
            list,
        )
        .write_all(out, stem)?;
    }
    Ok(findings)
}

#[cfg(test)]
mod tests {
    use super::{point_findings, Point};

    /// The operating point's λ₁ becomes a sentence that names the motion in words.
    #[test]
    fn point_findings_read_the_lyapunov_exponent() {
        let dir = std::env::temp_dir().join(format!("gearvib-demo-findings-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = Point { folder: "", rpm: 2300.0, load: 0.03, what: "" };
        let write = |lyapunov: &str| {
            let text =
                format!(r#"{{"results": {{"meshes": [], "analysis": {{"meshes": [], "lyapunov": {lyapunov}}}}}}}"#);
            std::fs::write(dir.join("summary.json"), text).unwrap();
            point_findings(&dir.join("summary.json"), &p).unwrap()
        };
        let chaotic = write(
            r#"{"periods": 100, "lyapunov_1": 64.1, "lyapunov_1_per_mesh_period": 0.076, "chaos_01": null, "motion": "chaotic", "error": null}"#,
        );
        assert_eq!(chaotic.len(), 1, "{chaotic:?}");
        assert!(chaotic[0].contains("λ₁ = 64.1 1/s over 100 mesh periods, λ₁T = 0.076"), "{chaotic:?}");
        assert!(chaotic[0].ends_with("chaotic."), "{chaotic:?}");
        let periodic = write(
            r#"{"periods": 100, "lyapunov_1": -14.2, "lyapunov_1_per_mesh_period": -0.016, "chaos_01": null, "motion": "periodic-long", "error": null}"#,
        );
        assert!(periodic[0].contains("not chaotic (λ₁ < 0: a periodic motion)"), "{periodic:?}");
        let undecided = write(
            r#"{"periods": 100, "lyapunov_1": 15.0, "lyapunov_1_stderr": 6.0, "lyapunov_1_per_mesh_period": 0.017, "chaos_01": null, "motion": "unknown", "error": null}"#,
        );
        assert!(undecided[0].contains("λ₁ = 15.0 ± 12.0 1/s"), "{undecided:?}");
        assert!(undecided[0].contains("undecided"), "{undecided:?}");
        let failed = write(
            r#"{"periods": 100, "lyapunov_1": null, "lyapunov_1_per_mesh_period": null, "chaos_01": null, "motion": "unknown", "error": "step size underflow"}"#,
        );
        assert!(failed[0].contains("no Lyapunov exponent (step size underflow)"), "{failed:?}");
        // Without --lyapunov there is no such sentence.
        std::fs::write(dir.join("summary.json"), r#"{"results": {"meshes": [], "analysis": {"meshes": []}}}"#).unwrap();
        assert!(point_findings(&dir.join("summary.json"), &p).unwrap().is_empty());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
