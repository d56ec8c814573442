//! `gearvib response MODEL --rpm A:B:N`: the steady-state linear response of the drive versus
//! speed to every mesh's transmission error (per harmonic), the unbalances (per shaft) and the
//! `[[excitation]]`s.

use super::campbell::Sweep;
use super::summary::Summary;
use super::{load_model, CliError};
use gearvib::linear::response::{frequency_response, row_value, HarmonicResponse};
use gearvib_output::{Color, Figure, Legend, Panel, Series, Table};
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, clap::Args, serde::Serialize)]
pub struct ResponseArgs {
    /// The model file (TOML, see docs/model-reference.md).
    pub model: PathBuf,
    /// Speeds of the driving shaft as START:STOP:COUNT in rpm (> 0), e.g. 500:6000:111.
    #[arg(long, value_parser = super::campbell::parse_sweep)]
    pub rpm: Sweep,
    /// A DOF to report, as `<subsystem>:<node>:<component>` (component ux, uy, uz, rx, ry or
    /// rz; a housing seat by name or a housing node by id), e.g. `driving:7:uy`; repeatable.
    /// Its columns are `<DOF>_amp_m` (or `_amp_rad` for rotations) and `<DOF>_phase_rad`.
    /// Without --dof: ux and uy of every gear's node.
    #[arg(long = "dof", value_name = "SUBSYSTEM:NODE:COMPONENT")]
    pub dofs: Vec<String>,
    /// Folder for response.csv, response.png/.svg (Bode plots of the DOF), forces.png/.svg
    /// (mesh and bearing force amplitudes) and summary.json.
    #[arg(long, default_value = "gearvib-out/response")]
    pub out: PathBuf,
    #[command(flatten)]
    pub cache: super::housing::CacheArgs,
    /// Accept physically implausible models (contact ratio below 1, elements shorter than d/50,
    /// bearing seats off their shaft's axis): each refusal becomes a warning. For research
    /// models; see "Plausibility" in docs/model-reference.md.
    #[arg(long)]
    pub no_plausibility: bool,
    #[command(flatten)]
    pub memory: super::MemoryArgs,
}

#[derive(Debug, Serialize)]
struct Settings<'a> {
    rpm: &'a Sweep,
    dofs: &'a [String],
}

#[derive(Debug, Serialize)]
struct Results {
    sources: Vec<String>,
    rows: usize,
    /// The largest dynamic force of each mesh over the sweep and source, N.
    peak_mesh_force_n: Vec<(String, f64)>,
}

pub fn run(args: &ResponseArgs) -> Result<(), CliError> {
    args.memory.apply();
    let (model, source) = load_model(&args.model, !args.no_plausibility)?;
    if args.rpm.start <= 0.0 || args.rpm.stop <= 0.0 {
        return Err(CliError::Usage("--rpm: the response needs speeds above 0 rpm".into()));
    }
    let dir = super::output_dir(&args.out)?;
    let out = dir.path().to_path_buf();
    let (gearbox, _) = super::drive_modes::build(&model, &args.cache)?;
    let dofs: Vec<String> = if args.dofs.is_empty() {
        model
            .shafts
            .iter()
            .flat_map(|s| s.gears.iter().flat_map(move |g| ["ux", "uy"].map(|c| format!("{}:{}:{c}", s.name, g.node))))
            .collect()
    } else {
        args.dofs.clone()
    };
    if let Some(twice) = dofs.iter().enumerate().find_map(|(i, d)| dofs[..i].contains(d).then_some(d)) {
        return Err(CliError::Usage(format!("--dof {twice} is given twice")));
    }
    if dofs.iter().any(|d| d.ends_with(":vel")) {
        return Err(CliError::Usage("--dof: the response reports displacements (no :vel)".into()));
    }
    let subsystems = gearvib::subsystem::from_model::build_subsystems(&model);
    let mut rows = Vec::new();
    for spec in &dofs {
        let (_, probe) = super::simulate::dof_probe(&model, &subsystems, &gearbox, spec)?;
        rows.push(probe.row);
    }
    let speeds = args.rpm.values();
    let responses = frequency_response(&gearbox, &speeds)?;
    let sources: Vec<String> =
        responses.first().map(|r| r.iter().map(|h| h.source.clone()).collect()).unwrap_or_default();
    say!(
        "frequency response of `{}` ({} condensed DOF): {} speeds from {} to {} rpm, sources: {}",
        model.name,
        gearbox.size(),
        speeds.len(),
        args.rpm.start,
        args.rpm.stop,
        if sources.is_empty() {
            "none (no transmission error, unbalance or excitation)".to_string()
        } else {
            sources.join(", ")
        }
    );

    // The table: one row per speed and source.
    let mut table = Table::new();
    let flat: Vec<(f64, &HarmonicResponse)> =
        speeds.iter().zip(&responses).flat_map(|(rpm, hs)| hs.iter().map(move |h| (*rpm, h))).collect();
    table.push_column("rpm", flat.iter().map(|(r, _)| *r).collect());
    table.push_text_column("source", flat.iter().map(|(_, h)| h.source.clone()).collect());
    table.push_column("frequency_hz", flat.iter().map(|(_, h)| h.frequency_hz).collect());
    let unit =
        |spec: &str| if spec.ends_with(":rx") || spec.ends_with(":ry") || spec.ends_with(":rz") { "rad" } else { "m" };
    for (spec, row) in dofs.iter().zip(&rows) {
        let values: Vec<_> = flat.iter().map(|(_, h)| row_value(row, &h.x)).collect();
        table.push_column(format!("{spec}_amp_{}", unit(spec)), values.iter().map(|v| v.norm()).collect());
        table.push_column(format!("{spec}_phase_rad"), values.iter().map(|v| v.im.atan2(v.re)).collect());
    }
    for (k, mc) in gearbox.meshes.iter().enumerate() {
        table.push_column(
            format!("{}_force_amp_N", mc.name),
            flat.iter().map(|(_, h)| h.mesh_forces[k].norm()).collect(),
        );
    }
    for (k, b) in gearbox.bearings.iter().enumerate() {
        for (c, axis) in ["x", "y"].iter().enumerate() {
            table.push_column(
                format!("{}_f{axis}_amp_N", b.name),
                flat.iter().map(|(_, h)| h.bearing_forces[k][c].norm()).collect(),
            );
        }
    }
    table.write_csv(out.join("response.csv"))?;

    // Bode plots: per DOF an amplitude and a phase panel, one curve per source.
    let per_source = |f: &dyn Fn(&HarmonicResponse) -> f64, s: usize| -> Vec<f64> {
        responses.iter().map(|hs| hs.get(s).map_or(f64::NAN, f)).collect()
    };
    if !sources.is_empty() {
        let mut panels = Vec::new();
        for (d, (spec, row)) in dofs.iter().zip(&rows).enumerate() {
            let mut amp = Panel::new(format!("{spec} [{}]", unit(spec))).with_legend(if d == 0 {
                Legend::Outside
            } else {
                Legend::Hidden
            });
            let mut phase = Panel::new("phase [rad]".to_string()).with_legend(Legend::Hidden).with_y_range(-3.3, 3.3);
            for (s, name) in sources.iter().enumerate() {
                let a = per_source(&|h| row_value(row, &h.x).norm(), s);
                let p = per_source(
                    &|h| {
                        let v = row_value(row, &h.x);
                        v.im.atan2(v.re)
                    },
                    s,
                );
                amp = amp.with_series(Series::line(name.clone(), speeds.clone(), a, Color::cycle(s)));
                phase = phase.with_series(Series::line(name.clone(), speeds.clone(), p, Color::cycle(s)));
            }
            panels.push(amp);
            panels.push(phase);
        }
        let n = panels.len() as u32;
        Figure::panels(format!("Frequency response — {}", model.name), "speed of the driving shaft [rpm]", panels)
            .with_size(1400, 260 * n + 120)
            .write_all(&out, "response")?;
        let mut panels = Vec::new();
        for (k, mc) in gearbox.meshes.iter().enumerate() {
            let mut p = Panel::new(format!("{} [N]", mc.name)).with_legend(if k == 0 {
                Legend::Outside
            } else {
                Legend::Hidden
            });
            for (s, name) in sources.iter().enumerate() {
                p = p.with_series(Series::line(
                    name.clone(),
                    speeds.clone(),
                    per_source(&|h| h.mesh_forces[k].norm(), s),
                    Color::cycle(s),
                ));
            }
            panels.push(p);
        }
        for (k, b) in gearbox.bearings.iter().enumerate() {
            let mut p = Panel::new(format!("{} |F_y| [N]", b.name)).with_legend(Legend::Hidden);
            for (s, name) in sources.iter().enumerate() {
                p = p.with_series(Series::line(
                    name.clone(),
                    speeds.clone(),
                    per_source(&|h| h.bearing_forces[k][1].norm(), s),
                    Color::cycle(s),
                ));
            }
            panels.push(p);
        }
        if !panels.is_empty() {
            let n = panels.len() as u32;
            Figure::panels(
                format!("Dynamic mesh and bearing forces — {}", model.name),
                "speed of the driving shaft [rpm]",
                panels,
            )
            .with_size(1400, 200 * n + 120)
            .write_all(&out, "forces")?;
        }
    }
    let peak_mesh_force_n = gearbox
        .meshes
        .iter()
        .enumerate()
        .map(|(k, mc)| (mc.name.clone(), flat.iter().map(|(_, h)| h.mesh_forces[k].norm()).fold(0.0, f64::max)))
        .collect::<Vec<_>>();
    for (name, f) in &peak_mesh_force_n {
        say!("  peak dynamic force of mesh {name}: {f:.4e} N");
    }
    let results = Results { sources, rows: flat.len(), peak_mesh_force_n };
    Summary::new("response", Some(&source), args)
        .settings(&Settings { rpm: &args.rpm, dofs: &dofs })
        .results(&results)
        .write(&out)?;
    super::publish(dir)?;
    Ok(())
}
