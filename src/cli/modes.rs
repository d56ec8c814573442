//! `gearvib modes MODEL`: the coupled modes of the condensed drive (default), or the undamped
//! natural frequencies of single subsystems on their own supports (`--subsystem`, `--uncoupled`).

use super::summary::Summary;
use super::{load_model, CliError};
use gearvib::modal::{modal_analysis, ModeInfo};
use gearvib::model::Model;
use gearvib::subsystem::from_model::build_subsystems;
use gearvib_output::Table;
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args, serde::Serialize)]
pub struct ModesArgs {
    /// The model file (TOML, see docs/model-reference.md).
    pub model: PathBuf,
    /// Accept physically implausible models (contact ratio below 1, elements shorter than d/50,
    /// bearing seats off their shaft's axis, no operating speed): each refusal becomes a warning.
    /// For research models; see "Plausibility" in docs/model-reference.md.
    #[arg(long)]
    pub no_plausibility: bool,
    /// Number of modes to report [default: 30 of the coupled drive; with --subsystem or
    /// --uncoupled `analysis.modes` of the model per subsystem, 30]; `all` is not a value: use
    /// a large number to get every mode. (The drive is always condensed with `analysis.modes`
    /// modes per shaft and body and `housing.modes` of the housing.)
    /// (`--count` is the former name, still accepted.)
    #[arg(long, alias = "count", value_name = "N")]
    pub modes: Option<usize>,
    /// Analyse this one subsystem alone (a shaft, body or the housing, by name) on its own
    /// linear supports, without the couplings to the other subsystems (meshes, rolling
    /// bearings).
    #[arg(long, conflicts_with = "uncoupled")]
    pub subsystem: Option<String>,
    /// Analyse every subsystem alone on its own linear supports (and reduce the housing), one
    /// after the other, instead of the coupled drive.
    #[arg(long)]
    pub uncoupled: bool,
    /// Folder for the results (created if needed). The coupled drive: modes.csv (undamped and
    /// damped frequencies, damping ratios, type, dominant subsystem, energy shares per
    /// subsystem), mode_shapes.csv (every shaft's node deflections per mode),
    /// modal_coordinates.npy (the shapes in the condensed coordinates, m × count),
    /// mode_shapes.png/.svg and summary.json. One subsystem: modes.csv and summary.json.
    #[arg(long, default_value = "gearvib-out/modes")]
    pub out: PathBuf,
    #[command(flatten)]
    pub cache: super::housing::CacheArgs,
    #[command(flatten)]
    pub memory: super::MemoryArgs,
}

#[derive(Debug, Serialize)]
pub struct SubsystemModes {
    pub subsystem: String,
    pub dof: usize,
    pub rigid_body_modes: usize,
    pub frequencies_hz: Vec<f64>,
    pub highest_frequency_hz: f64,
    pub modes: Vec<ModeInfo>,
}

/// Modal analysis of every subsystem of `model` (`count` modes each).
pub fn compute(model: &Model, count: usize) -> Result<Vec<SubsystemModes>, CliError> {
    let mut out = Vec::new();
    for s in build_subsystems(model) {
        let basis = modal_analysis(&s, Some(count)).map_err(|e| match e.subsystem_values_at_fault() {
            Some(_) => CliError::Usage(super::with_suspects(model, &s.name, e.to_string())),
            None => CliError::Eigen(e),
        })?;
        out.push(SubsystemModes {
            subsystem: s.name.clone(),
            dof: s.dof_count(),
            rigid_body_modes: basis.rigid_body_count,
            frequencies_hz: basis.frequencies_hz(),
            highest_frequency_hz: basis.highest_frequency_hz(),
            modes: basis.modes,
        });
    }
    Ok(out)
}

pub fn print(results: &[SubsystemModes]) {
    for r in results {
        say!("subsystem `{}`: {} DOF, {} rigid-body modes", r.subsystem, r.dof, r.rigid_body_modes);
        say!("  {:>4} {:>14}  {:<11} {:>8} {:>8} {:>8}", "mode", "frequency_hz", "type", "lateral", "axial", "torsion");
        for (k, m) in r.modes.iter().enumerate() {
            let kind = serde_json::to_value(m.kind).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default();
            say!(
                "  {:>4} {:>14}  {:<11} {:>8.3} {:>8.3} {:>8.3}",
                k + 1,
                super::table_number(m.frequency_hz, 4),
                kind,
                m.lateral_share,
                m.axial_share,
                m.torsional_share
            );
        }
    }
}

pub fn write(
    dir: &Path,
    model: &Model,
    summary: Summary<'_>,
    count: usize,
    results: &[SubsystemModes],
    housing: Option<&super::housing::HousingModesResult>,
) -> Result<(), CliError> {
    let mut table = Table::new();
    let mut subsystem = Vec::new();
    let mut index = Vec::new();
    let mut freq = Vec::new();
    let mut kind = Vec::new();
    let (mut lat, mut ax, mut tor) = (Vec::new(), Vec::new(), Vec::new());
    for r in results {
        for (k, m) in r.modes.iter().enumerate() {
            subsystem.push(r.subsystem.clone());
            index.push((k + 1) as f64);
            freq.push(m.frequency_hz);
            kind.push(serde_json::to_value(m.kind).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default());
            lat.push(m.lateral_share);
            ax.push(m.axial_share);
            tor.push(m.torsional_share);
        }
    }
    table.push_text_column("subsystem", subsystem);
    table.push_column("mode", index);
    table.push_column("frequency_hz", freq);
    table.push_text_column("type", kind);
    table.push_column("lateral_share", lat);
    table.push_column("axial_share", ax);
    table.push_column("torsional_share", tor);
    table.write_csv(dir.join("modes.csv"))?;
    #[derive(Serialize)]
    struct Settings {
        modes_per_subsystem: usize,
        housing_modes: Option<usize>,
    }
    #[derive(Serialize)]
    struct Results<'a> {
        subsystems: &'a [SubsystemModes],
        housing: Option<&'a super::housing::HousingModesResult>,
    }
    let settings = Settings { modes_per_subsystem: count, housing_modes: model.housing.as_ref().map(|h| h.modes) };
    if let Some(h) = housing {
        super::housing::write_modes(&dir.join("housing"), h)?;
    }
    summary.settings(&settings).results(&Results { subsystems: results, housing }).write(dir)?;
    Ok(())
}

pub fn run(args: &ModesArgs) -> Result<(), CliError> {
    args.memory.apply();
    let (model, source) = load_model(&args.model, !args.no_plausibility)?;
    let count = args.modes.unwrap_or(model.analysis.modes);
    if count == 0 || args.modes == Some(0) {
        return Err(CliError::Usage("--modes (or analysis.modes) must be at least 1".into()));
    }
    let only = args.subsystem.as_deref();
    if let Some(name) = only {
        let known = build_subsystems(&model).iter().any(|s| s.name == name)
            || model.housing.as_ref().is_some_and(|h| h.name == name);
        if !known {
            let mut names: Vec<String> = build_subsystems(&model).into_iter().map(|s| s.name).collect();
            names.extend(model.housing.as_ref().map(|h| h.name.clone()));
            return Err(CliError::Usage(format!(
                "no subsystem named `{name}` in the model; subsystems are: {}",
                names.join(", ")
            )));
        }
    }
    // The folder is checked and locked before any work (a bad subsystem name is refused first).
    let dir = super::output_dir(&args.out)?;
    if !args.uncoupled && args.subsystem.is_none() {
        super::drive_modes::run(args, &model, &source, args.modes.unwrap_or(30), Some(dir.path()))?;
        super::publish(dir)?;
        return Ok(());
    }
    let mut results = compute(&model, count)?;
    results.retain(|r| only.is_none_or(|n| n == r.subsystem));
    print(&results);
    let housing_wanted = only.is_none_or(|n| model.housing.as_ref().is_some_and(|h| h.name == n));
    let housing = match gearvib::housing::from_model::build_housing(&model)? {
        Some(h) if housing_wanted => {
            let cache = args.cache.cache();
            let count = model.housing.as_ref().map_or(100, |h| h.modes);
            let r = super::housing::reduce(&h, count, cache.as_ref())?;
            super::housing::print(&h.name, &r);
            Some(r)
        }
        _ => None,
    };
    let summary = Summary::new("modes", Some(&source), args);
    write(dir.path(), &model, summary, count, &results, housing.as_ref())?;
    super::publish(dir)?;
    Ok(())
}
