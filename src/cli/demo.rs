//! `gearvib demo`: the built-in models, analysed with no input files.

use super::campbell::{analyse, Sweep};
use super::CliError;
use gearvib::model::Model;
use std::path::PathBuf;

/// The paper's two-stage test gearbox (also shipped as examples/reference-gearbox.toml).
pub const GEARBOX_MODEL: &str = include_str!("../../examples/reference-gearbox.toml");
/// A textbook rotor for the Campbell diagram (examples/friswell-5.9.1.toml).
pub const ROTOR_MODEL: &str = include_str!("../../examples/friswell-5.9.1.toml");

#[derive(Debug, clap::Args)]
pub struct DemoArgs {
    /// Folder for the demo's results (created if needed).
    #[arg(long, default_value = "gearvib-demo")]
    pub out: PathBuf,
    /// Simulated time of the gearbox run, s.
    #[arg(long, default_value_t = 0.03)]
    pub t_end: f64,
    #[command(flatten)]
    pub cache: super::housing::CacheArgs,
}

pub fn run(args: &DemoArgs) -> Result<(), CliError> {
    let gearbox = Model::from_toml_str(GEARBOX_MODEL, "<built-in demo: examples/reference-gearbox.toml>")
        .map_err(CliError::Model)?;
    // Three operating points of the reference gearbox, one per mesh regime of G1 (what each
    // shows is checked in tests/cli.rs and named in docs/reference-gearbox.md). G2's free gear
    // rattles at all of them: interruption and inverse mesh.
    let points = [
        ("", 2300.0, 0.03, "the paper's load: G1 in constant mesh"),
        ("interruption", 2300.0, 0.002, "light load: G1 loses contact (mesh interruption)"),
        ("inverse-mesh", 3500.0, 0.001, "very light load: G1 strikes the back flanks (inverse mesh)"),
    ];
    for (k, (dir, rpm, load, what)) in points.iter().enumerate() {
        say!("gearvib demo {}/4: reference gearbox at {rpm} rpm, Δφ = {load} rad — {what}", k + 1);
        super::simulate::run_model(
            &gearbox,
            None,
            &super::simulate::Request {
                overrides: super::simulate::Overrides {
                    rpm: Some(*rpm),
                    load: Some(*load),
                    t_end: Some(args.t_end),
                    ..Default::default()
                },
                points: 40,
                dofs: &[],
                continue_from: None,
                max_steps: None,
                out: &args.out.join(dir),
            },
            args.cache.cache(),
        )?;
    }

    let rotor =
        Model::from_toml_str(ROTOR_MODEL, "<built-in demo: examples/friswell-5.9.1.toml>").map_err(CliError::Model)?;
    say!("gearvib demo 4/4: {}", rotor.description.as_deref().unwrap_or(&rotor.name));
    let count = rotor.analysis.modes;
    let modes = super::modes::compute(&rotor, count)?;
    super::modes::print(&modes);
    let rotor_dir = args.out.join("rotor");
    super::modes::write(&rotor_dir.join("modes"), &rotor, None, count, &modes, None)?;
    analyse(&rotor, None, None, &Sweep { start: 0.0, stop: 10_000.0, count: 101 }, 8, &rotor_dir)?;
    say!(
        "demo results are in {}/ (constant mesh: gearing_deformation.png, bearing_forces.png, time_courses.csv, \
         summary.json; the same in interruption/ and inverse-mesh/; rotor/campbell.png)",
        args.out.display()
    );
    Ok(())
}
