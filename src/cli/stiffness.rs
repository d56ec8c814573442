//! `gearvib stiffness [MODEL]`: the mesh stiffness of each mesh over a few mesh periods, drawn
//! like the seed paper's Fig. 2 (thin lines: single tooth pairs, eq. 9; bold: their sum, eq. 11).

use super::CliError;
use gearvib::couplings::build_meshes;
use gearvib_coupling::mesh::{cai_pair_stiffness, CAI_MEAN_FACTOR};
use gearvib_output::{Color, Figure, Legend, Panel, Series, Table};
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, clap::Args, serde::Serialize)]
pub struct StiffnessArgs {
    /// The model file; every `[[mesh]]` is drawn with its own contact ratio and phase. Without a
    /// model, draws the relative Cai law for the contact ratios of --contact-ratio.
    pub model: Option<PathBuf>,
    /// Accept physically implausible models (contact ratio below 1, elements shorter than d/50,
    /// bearing seats off their shaft's axis, no operating speed): each refusal becomes a warning.
    /// For research models; see "Plausibility" in docs/model-reference.md.
    #[arg(long)]
    pub no_plausibility: bool,
    /// Contact ratios ε_γ to draw without a model (comma separated), like the paper's Fig. 2.
    #[arg(long, value_delimiter = ',', default_value = "1.2,1.5,1.8")]
    pub contact_ratio: Vec<f64>,
    /// Number of mesh periods to draw.
    #[arg(long, default_value_t = 3.0)]
    pub periods: f64,
    /// Folder for stiffness.png/.svg, stiffness.csv and summary.json.
    #[arg(long, default_value = "gearvib-out/stiffness")]
    pub out: PathBuf,
}

#[derive(Debug, Serialize)]
struct MeshSummary {
    mesh: String,
    law: String,
    contact_ratio: f64,
    single_pair_stiffness: f64,
    mean_stiffness: f64,
    mesh_period_s: f64,
    mesh_frequency_hz: f64,
}

/// One curve set: relative stiffness k/k_m of every pair and of the sum over `periods`.
fn cai_curves(eps: f64, phase: f64, periods: f64, points: usize) -> (Vec<f64>, Vec<Vec<f64>>, Vec<f64>) {
    let t: Vec<f64> = (0..points).map(|i| periods * i as f64 / (points - 1) as f64).collect();
    let first = -(eps.ceil() as i64) - 1;
    let last = periods.ceil() as i64 + 1;
    let mut pairs = Vec::new();
    let mut total = vec![0.0; points];
    for p in first..=last {
        let entry = p as f64 + phase / (2.0 * std::f64::consts::PI);
        let curve: Vec<f64> = t.iter().map(|&ti| cai_pair_stiffness(1.0, eps, 1.0, ti - entry)).collect();
        // Pairs with fewer than two points in the window would draw a stray dot.
        if curve.iter().filter(|&&v| v > 0.0).count() >= 2 {
            for (s, v) in total.iter_mut().zip(&curve) {
                *s += v;
            }
            // Gaps where the pair is out of mesh stay NaN so the thin line is not drawn there.
            pairs.push(curve.into_iter().map(|v| if v > 0.0 { v } else { f64::NAN }).collect());
        }
    }
    (t, pairs, total)
}

pub fn run(args: &StiffnessArgs) -> Result<(), CliError> {
    if !(args.periods > 0.0 && args.periods <= 1000.0) {
        return Err(CliError::Usage(format!(
            "--periods must be in (0, 1000], got {}",
            gearvib::model::exact(args.periods)
        )));
    }
    let points = (400.0 * args.periods).ceil() as usize + 1;
    let mut panels = Vec::new();
    let mut table = Table::new();
    let mut summaries = Vec::new();
    let mut title = "Mesh stiffness (Cai's law, seed eq. 9 and 11)".to_string();
    let mut source = None;
    let cases: Vec<(String, f64, f64, Option<MeshSummary>)> = match &args.model {
        Some(path) => {
            let (model, loaded) = super::load_model(path, !args.no_plausibility)?;
            source = Some(loaded);
            title = format!("Mesh stiffness — {}", model.name);
            let meshes = build_meshes(&model).map_err(|e| CliError::Usage(e.to_string()))?;
            if meshes.is_empty() {
                return Err(CliError::Usage(format!("{} has no [[mesh]]", path.display())));
            }
            model
                .meshes
                .iter()
                .zip(&meshes)
                .map(|(m, built)| {
                    let s = built.mesh.stiffness();
                    let eps = built.mesh.geometry().total_contact_ratio();
                    let summary = MeshSummary {
                        mesh: m.name.clone(),
                        law: format!("{:?}", m.stiffness_model).to_lowercase(),
                        contact_ratio: eps,
                        single_pair_stiffness: s.single_pair_stiffness(),
                        mean_stiffness: s.mean_stiffness(),
                        mesh_period_s: built.mesh.period(),
                        mesh_frequency_hz: 1.0 / built.mesh.period(),
                    };
                    (m.name.clone(), eps, m.stiffness_phase, Some(summary))
                })
                .collect()
        }
        None => args.contact_ratio.iter().map(|&e| (format!("ε_γ = {e}"), e, 0.0, None)).collect(),
    };
    if let Some((_, eps, ..)) = cases.iter().find(|(_, eps, ..)| !(*eps > 0.0 && *eps < 10.0)) {
        return Err(CliError::Usage(format!("contact ratio must be in (0, 10), got {}", gearvib::model::exact(*eps))));
    }
    let dir = super::output_dir(&args.out)?;
    let out = dir.path();
    for (name, eps, phase, summary) in cases {
        let (t, pairs, total) = cai_curves(eps, phase, args.periods, points);
        let label = if name.starts_with("ε_γ") {
            format!("k/k_m, {name}")
        } else {
            format!("k/k_m, {name} (ε_γ = {eps:.3})")
        };
        let mut panel = Panel::new(label);
        for curve in &pairs {
            panel = panel.with_series(Series::line("", t.clone(), curve.clone(), Color::Grey).with_width(1.0));
        }
        let mean = CAI_MEAN_FACTOR * eps;
        panel = panel
            .with_series(Series::line("sum of pairs (eq. 11)", t.clone(), total.clone(), Color::Blue).with_width(3.0))
            .with_series(Series::dashed(
                format!("mean 0.85·ε_γ = {mean:.3}"),
                vec![0.0, args.periods],
                vec![mean, mean],
                Color::Red,
            ))
            .with_legend(Legend::Outside);
        panels.push(panel);
        if table.columns.is_empty() {
            table.push_column("t_over_mesh_period", t.clone());
        }
        table.push_column(format!("relative_stiffness_{}", name.replace([' ', '='], "")), total);
        if let Some(s) = summary {
            gearvib_say(&format!(
                "mesh {}: ε_γ = {:.4}, k_m = {:.4e} N/m, mean {:.4e} N/m ({}), mesh frequency {:.2} Hz",
                s.mesh, s.contact_ratio, s.single_pair_stiffness, s.mean_stiffness, s.law, s.mesh_frequency_hz
            ));
            summaries.push(s);
        }
    }
    let figure = Figure::panels(title, "time t / T [mesh periods]", panels);
    figure.write_all(out, "stiffness")?;
    table.write_csv(out.join("stiffness.csv"))?;
    #[derive(Serialize)]
    struct Results<'a> {
        meshes: &'a [MeshSummary],
    }
    super::summary::Summary::new("stiffness", source.as_ref(), args)
        .settings(&serde_json::json!({ "periods": args.periods }))
        .results(&Results { meshes: &summaries })
        .write(out)?;
    super::publish(dir)?;
    Ok(())
}

fn gearvib_say(line: &str) {
    say!("{line}");
}
