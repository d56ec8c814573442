//! `gearvib demo`: the built-in models, analysed with no input files.

use super::campbell::{analyse, Sweep};
use super::summary::Summary;
use super::{CliError, ModelSource};
use gearvib::model::Model;
use std::path::PathBuf;

/// The paper's two-stage test gearbox (also shipped as examples/reference-gearbox.toml).
pub const GEARBOX_MODEL: &str = include_str!("../../examples/reference-gearbox.toml");
/// A textbook rotor for the Campbell diagram (examples/friswell-5.9.1.toml).
pub const ROTOR_MODEL: &str = include_str!("../../examples/friswell-5.9.1.toml");

#[derive(Debug, clap::Args, serde::Serialize)]
pub struct DemoArgs {
    /// Folder for the demo's results (created if needed).
    #[arg(long, default_value = "gearvib-out/demo")]
    pub out: PathBuf,
    /// Simulated time of each of the three operating points, s.
    #[arg(long, default_value_t = 0.03)]
    pub t_end: f64,
    /// Simulated time of the damping study (the paper's Figs. 9–10: four G1 damping values at
    /// 2300 rpm, Δφ = 0.03 rad), s. The paper's own integration went unstable after 0.076 s.
    #[arg(long, default_value_t = 0.1)]
    pub damping_t_end: f64,
    #[command(flatten)]
    pub cache: super::housing::CacheArgs,
    #[command(flatten)]
    pub memory: super::MemoryArgs,
}

pub fn run(args: &DemoArgs) -> Result<(), CliError> {
    args.memory.apply();
    // Every option is checked before the first part runs.
    for (name, v) in [("--t-end", args.t_end), ("--damping-t-end", args.damping_t_end)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(CliError::Usage(format!(
                "{name} must be a positive time in s, got {}",
                gearvib::model::exact(v)
            )));
        }
    }
    let gearbox = Model::from_toml_str(GEARBOX_MODEL, "<built-in demo: examples/reference-gearbox.toml>")
        .map_err(CliError::Model)?;
    let rotor =
        Model::from_toml_str(ROTOR_MODEL, "<built-in demo: examples/friswell-5.9.1.toml>").map_err(CliError::Model)?;
    let gearbox_source = ModelSource::builtin("examples/reference-gearbox.toml", &gearbox, GEARBOX_MODEL);
    let rotor_source = ModelSource::builtin("examples/friswell-5.9.1.toml", &rotor, ROTOR_MODEL);
    gearvib::resources::check_model(&gearbox)?;
    gearvib::resources::check_model(&rotor)?;
    // Three operating points of the reference gearbox, one per mesh regime of G1 (what each
    // shows is checked in tests/cli.rs and named in docs/reference-gearbox.md). G2's free gear
    // rattles at all of them: interruption and inverse mesh.
    let points = [
        ("", 2300.0, 0.03, "the paper's load: G1 in constant mesh"),
        ("interruption", 2300.0, 0.002, "light load: G1 loses contact (mesh interruption)"),
        ("inverse-mesh", 3500.0, 0.001, "very light load: G1 strikes the back flanks (inverse mesh)"),
    ];
    let requests: Vec<super::simulate::Request> = points
        .iter()
        .map(|(_, rpm, load, _)| super::simulate::Request {
            overrides: super::simulate::Overrides {
                rpm: Some(*rpm),
                load: Some(*load),
                t_end: Some(args.t_end),
                ..Default::default()
            },
            points: 40,
            dofs: &[],
            continue_from: None,
            force: false,
            max_steps: None,
            analysis: None,
        })
        .collect();
    let plans = requests.iter().map(|r| super::simulate::plan(&gearbox, r)).collect::<Result<Vec<_>, CliError>>()?;
    // The whole demo is one folder: written beside the target and moved into place at the end.
    let dir = super::output_dir(&args.out)?;
    let out = dir.path();
    for (k, (((sub, rpm, load, what), request), plan)) in points.iter().zip(&requests).zip(&plans).enumerate() {
        say!("gearvib demo {}/5: reference gearbox at {rpm} rpm, Δφ = {load} rad — {what}", k + 1);
        let part = out.join(sub);
        if let super::simulate::Outcome::Failed { report, .. } = super::simulate::run_model(
            plan,
            Summary::new("simulate", Some(&gearbox_source), args),
            request,
            &part,
            args.cache.cache(),
        )? {
            return Err(CliError::Usage(format!("demo part {}: the integration stopped early: {report}", k + 1)));
        }
    }

    say!("gearvib demo 4/5: the paper's Figs. 9–10, G1 damping b₁/b₁ref = 0.5, 1, 1.5, 2 for {} s", args.damping_t_end);
    let summary = Summary::new("demo", Some(&gearbox_source), args);
    damping_study(&gearbox, summary, args.damping_t_end, &out.join("damping"), args.cache.cache())?;

    say!("gearvib demo 5/5: {}", rotor.description.as_deref().unwrap_or(&rotor.name));
    let count = rotor.analysis.modes;
    let modes = super::modes::compute(&rotor, count)?;
    super::modes::print(&modes);
    let rotor_dir = out.join("rotor");
    super::modes::write(
        &rotor_dir.join("modes"),
        &rotor,
        Summary::new("modes", Some(&rotor_source), args),
        count,
        &modes,
        None,
    )?;
    let summary = Summary::new("campbell", Some(&rotor_source), args);
    analyse(&rotor, summary, None, &Sweep { start: 0.0, stop: 10_000.0, count: 101 }, 8, &rotor_dir)?;

    let written = super::publish(dir)?;
    say!(
        "demo results are in {}/ (constant mesh: gearing_deformation.png, bearing_forces.png, time_courses.csv, \
         summary.json; the same in interruption/ and inverse-mesh/; damping/fig9-gd-g1.png and fig10-gd-g2.png; \
         rotor/campbell.png)",
        written.display()
    );
    Ok(())
}

/// The paper's Figs. 9 and 10: time courses of GD in G1 and G2 for four damping coefficients
/// of G1 (b₁ = 0.5, 1, 1.5, 2 × b₁ref = 1.63·10³ N s/m), at 2300 rpm and Δφ = 0.03 rad.
fn damping_study(
    model: &Model,
    summary: Summary<'_>,
    t_end: f64,
    out: &std::path::Path,
    cache: Option<gearvib::modal::cache::ModeCache>,
) -> Result<(), CliError> {
    use gearvib::condensed::gearbox::{Gearbox, GearboxOptions};
    use gearvib::simulate::{simulate, SimulationOptions};
    use gearvib_output::{Color, Figure, Panel, Series, Table};
    const B1_REF: f64 = 1.63e3;
    let ratios = [0.5, 1.0, 1.5, 2.0];
    let mut table = Table::new();
    // Per mesh, one panel per damping value (stacked as in the paper's figures).
    let mut panels: [Vec<Panel>; 2] = [Vec::new(), Vec::new()];
    for (k, ratio) in ratios.iter().enumerate() {
        let mut m = model.clone();
        m.operating.speed_rpm = 2300.0;
        m.operating.load_twist = 0.03;
        m.meshes[0].damping = ratio * B1_REF;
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
        say!(
            "  b₁/b₁ref = {ratio}: GD G1 in [{:.2}, {:.2}] µm, {} mesh switches, {} steps",
            sim.gearing_deformation[0].iter().fold(f64::INFINITY, |a, &b| a.min(b)) * 1e6,
            sim.gearing_deformation[0].iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b)) * 1e6,
            sim.mesh_switches,
            sim.steps
        );
    }
    table.write_csv(out.join("damping_time_courses.csv"))?;
    table.write_npy(out.join("damping_time_courses.npy"))?;
    let settings = serde_json::json!({
        "study": "the paper's Figs. 9-10: G1 damping b1 = ratio x b1_ref",
        "speed_rpm": 2300.0,
        "load_twist": 0.03,
        "t_end": t_end,
        "b1_ref_ns_per_m": B1_REF,
        "damping_ratios": ratios,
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
    Ok(())
}
