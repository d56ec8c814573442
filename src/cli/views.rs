//! `simulate --analysis`: the single-point views of one operating point over the run's
//! steady part — the amplitude spectrum of every mesh's GD with the drive's excitation
//! frequencies marked, the phase portrait (GD, dGD/dt) with the Poincaré points, and the
//! Poincaré map itself.

use super::CliError;
use gearvib::condensed::gearbox::Gearbox;
use gearvib::linear::campbell::{excitation_lines, LineKind as Excitation};
use gearvib::model::{Model, StiffnessModel};
use gearvib::simulate::Simulation;
use gearvib::spectrum::amplitude_spectrum;
use gearvib_output::{Color, Figure, Legend, LineKind, MarkerShape, Panel, Series, Table, VLine};
use serde::Serialize;
use std::path::Path;

/// Mesh harmonics k = 1..=HARMONICS of the first mesh bound the spectrum's plotted band (the
/// file holds every bin up to the Nyquist frequency).
const HARMONICS: usize = 10;

#[derive(Debug, Serialize)]
pub struct AnalysisResult {
    /// The analysed window [from, to], s.
    pub from_s: f64,
    pub to_s: f64,
    /// The spectrum's window: the last whole number of the first mesh's periods in
    /// [from, to], so that its harmonics fall on bins.
    pub spectrum_from_s: f64,
    pub spectrum_periods: usize,
    pub spectrum_samples: usize,
    pub resolution_hz: f64,
    /// "hann": amplitude-corrected (×2), exact on a bin, at most −15.1 % half-way between bins.
    pub window: &'static str,
    pub meshes: Vec<MeshAnalysis>,
    /// `--lyapunov`: the chaos indicators of the operating point.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lyapunov: Option<LyapunovView>,
}

/// λ₁ and the 0–1 test of one operating point (`simulate --analysis --lyapunov`).
#[derive(Debug, Serialize)]
pub struct LyapunovView {
    /// Mesh periods of the first mesh averaged over, after `align_periods` of alignment.
    pub periods: u64,
    pub align_periods: u64,
    /// Largest Lyapunov exponent, 1/s (null if its run failed: see `error`).
    pub lyapunov_1: Option<f64>,
    /// Standard error of λ₁, 1/s (from the spread of the growth over sub-windows of the
    /// average; null where λ₁ is).
    pub lyapunov_1_stderr: Option<f64>,
    /// λ₁ over the window's second half minus over its first, 1/s: beyond 4σ, an estimate
    /// still converging.
    pub lyapunov_1_drift: Option<f64>,
    /// λ₁·T with T the first mesh's period (chaotic above 0.01: docs/sweeps.md).
    pub lyapunov_1_per_mesh_period: Option<f64>,
    /// K of the 0–1 test on the first mesh's Poincaré GD samples of the window (null with
    /// fewer than 100).
    pub chaos_01: Option<f64>,
    /// periodic-N, noisy-periodic-N, banded-N, periodic-long, quasi-periodic, not-chaotic,
    /// chaotic, unknown.
    pub motion: String,
    pub error: Option<String>,
}

#[derive(Debug, Serialize)]
pub struct MeshAnalysis {
    pub mesh: String,
    /// 1/T of this mesh, Hz.
    pub mesh_frequency_hz: f64,
    /// The largest bin of the spectrum (mean removed), Hz and m.
    pub peak_frequency_hz: f64,
    pub peak_amplitude_m: f64,
    /// The mean of GD over the spectrum's window, m.
    pub gd_mean_m: f64,
    /// Poincaré points (t = kT of this mesh) in the window, and their spread in GD, m
    /// (max − min; 0 for a period-1 orbit).
    pub poincare_points: usize,
    pub poincare_gd_spread_m: f64,
}

/// File-name form of a mesh name (letters, digits, `-` and `_` kept).
fn file_name(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect()
}

/// Writes spectrum.csv/.npy/.png/.svg, poincare.csv/.npy and phase_portrait_<mesh>.png/.svg
/// into `out` for the window from `from` to the run's end `to`. `model` is the model at the
/// operating point run (for the excitation frequencies), `points` the output points per period
/// of the first mesh (the time courses' grid step is T₁/points).
pub fn write_views(
    out: &Path,
    model: &Model,
    gearbox: &Gearbox,
    sim: &Simulation,
    from: f64,
    to: f64,
    points: usize,
) -> Result<Option<AnalysisResult>, CliError> {
    let Some(first) = gearbox.meshes.first() else {
        say!("warning: --analysis: the model has no gear mesh, so there is no GD to analyse");
        return Ok(None);
    };
    let period = first.mesh.period();
    let dt = period / points as f64;
    if points < 4 {
        say!(
            "warning: --analysis with --points-per-period {points}: the spectrum reaches only {points}/(2T) = {:.4} \
             Hz, against the mesh frequency 1/T = {:.4} Hz of `{}` (what lies above aliases into it); use 20 or more",
            0.5 / dt,
            1.0 / period,
            first.name
        );
    }
    // The grid samples in the window; they lie at multiples of dt (SimulationOptions'
    // output grid), which is checked rather than assumed.
    let start = sim.t.partition_point(|&t| t < from - 1e-9 * dt);
    let count = sim.t.len() - start;
    let periods = count / points;
    if periods == 0 {
        say!(
            "warning: --analysis: the window from t = {from:.6} s to {to:.6} s holds {count} output samples, less \
             than one period of mesh `{}` ({points} samples of {} s): no views written",
            first.name,
            gearvib::model::short(period)
        );
        return Ok(None);
    }
    let n = periods * points;
    let s0 = sim.t.len() - n;
    let off_grid = sim.t[s0..].windows(2).map(|w| ((w[1] - w[0]) - dt).abs()).fold(0.0, f64::max);
    if off_grid > 1e-6 * dt {
        say!(
            "warning: --analysis: the output samples are not on a uniform grid (a step off by {off_grid:.3e} s of \
             {dt:.3e} s): no views written"
        );
        return Ok(None);
    }
    let spectra: Vec<_> = sim.gearing_deformation.iter().map(|gd| amplitude_spectrum(&gd[s0..], dt)).collect();
    let frequency = spectra[0].frequency.clone();
    let mut table = Table::new().with_column("frequency_hz", frequency.clone());
    for (mc, s) in gearbox.meshes.iter().zip(&spectra) {
        table.push_column(format!("amplitude_{}_m", mc.name), s.amplitude.clone());
    }
    table.write_csv(out.join("spectrum.csv"))?;
    table.write_npy(out.join("spectrum.npy"))?;

    // Poincaré points: the stroboscopic samples at each mesh's own period in the window.
    let strobes: Vec<Vec<_>> =
        sim.stroboscopic.iter().map(|list| list.iter().filter(|s| s.t >= from).copied().collect()).collect();
    let (mut mesh, mut t, mut gd, mut rate) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (k, list) in strobes.iter().enumerate() {
        for s in list {
            mesh.push(k as f64);
            t.push(s.t);
            gd.push(s.gd);
            rate.push(s.gd_rate);
        }
    }
    let table = Table::new()
        .with_column("mesh", mesh)
        .with_column("t_s", t)
        .with_column("gd_m", gd)
        .with_column("gd_rate_m_per_s", rate);
    table.write_csv(out.join("poincare.csv"))?;
    table.write_npy(out.join("poincare.npy"))?;

    // The excitation lines of the Campbell diagram at this speed.
    let rpm = model.operating.speed_rpm;
    let lines = excitation_lines(model, gearbox);
    let nyquist = 0.5 / dt;
    let band = nyquist.min((HARMONICS as f64 + 0.5) / period);
    let cai = |name: &str| model.meshes.iter().any(|m| m.name == name && m.stiffness_model == StiffnessModel::Cai);
    let mesh_colors = [Color::Grey, Color::Brown, Color::Olive, Color::Cyan];
    let mut panels = Vec::new();
    let mut results = Vec::new();
    for (k, (mc, s)) in gearbox.meshes.iter().zip(&spectra).enumerate() {
        let (peak, _) =
            s.amplitude
                .iter()
                .enumerate()
                .skip(1)
                .fold((0, f64::NEG_INFINITY), |best, (i, &a)| if a > best.1 { (i, a) } else { best });
        let list = &strobes[k];
        let spread = list.iter().map(|p| p.gd).fold(f64::NEG_INFINITY, f64::max)
            - list.iter().map(|p| p.gd).fold(f64::INFINITY, f64::min);
        results.push(MeshAnalysis {
            mesh: mc.name.clone(),
            mesh_frequency_hz: 1.0 / mc.mesh.period(),
            peak_frequency_hz: s.frequency.get(peak).copied().unwrap_or(f64::NAN),
            peak_amplitude_m: s.amplitude.get(peak).copied().unwrap_or(f64::NAN),
            gd_mean_m: s.mean,
            poincare_points: list.len(),
            poincare_gd_spread_m: if list.is_empty() { f64::NAN } else { spread },
        });
        // Bins below the band; the DC bin (0 after the mean is removed) is left out of a log axis.
        let shown = s.frequency.partition_point(|&f| f <= band);
        let mut panel = Panel::new(format!("|GD {}| [m]", mc.name))
            .with_series(Series::line(
                format!("GD {} (Hann, mean removed)", mc.name),
                s.frequency[1..shown].to_vec(),
                s.amplitude[1..shown].to_vec(),
                Color::Blue,
            ))
            .with_log_y()
            .with_legend(Legend::Outside);
        // Nine decades below the peak: the integrator's noise floor (rtol) lies far below
        // anything physical, and an automatic range would spend most of the axis on it.
        let top = s.amplitude.get(peak).copied().unwrap_or(0.0);
        if top.is_finite() && top > 0.0 {
            panel = panel.with_y_range(top * 1e-9, top * 3.0);
        }
        // Category legend entries (no data): what the marker lines stand for.
        let mut legend = |label: String, color: Color, line: LineKind| {
            let style = gearvib_output::Style { color, line, width: 1.5, marker: None };
            panel.series.push(Series::new(label, Vec::new(), Vec::new(), style));
        };
        for (j, m) in gearbox.meshes.iter().enumerate() {
            let jumps = if cai(&m.name) { " (= Cai's jumps)" } else { "" };
            legend(format!("k/T {}{jumps}", m.name), mesh_colors[j % 4], LineKind::Dashed);
        }
        let bearing = lines
            .iter()
            .any(|l| matches!(l.kind, Excitation::Cage | Excitation::BallPassOuter | Excitation::BallPassInner));
        if bearing {
            legend("bearing cage, BPFO, BPFI".into(), Color::Orange, LineKind::Dotted);
        }
        if lines.iter().any(|l| l.kind == Excitation::Excitation) {
            legend("[[excitation]]".into(), Color::Purple, LineKind::Dotted);
        }
        // Harmonics first (their labels win), then the bearings' and the model's lines.
        for (j, m) in gearbox.meshes.iter().enumerate() {
            let f = 1.0 / m.mesh.period();
            let suffix = if j == 0 { String::new() } else { format!(" {}", m.name) };
            for h in 1..=((band * m.mesh.period()).floor() as usize) {
                panel = panel.with_v_line(VLine::new(h as f64 * f, format!("{h}×{suffix}"), mesh_colors[j % 4]));
            }
        }
        for l in &lines {
            let color = match l.kind {
                Excitation::Cage | Excitation::BallPassOuter | Excitation::BallPassInner => Color::Orange,
                Excitation::Excitation => Color::Purple,
                Excitation::ShaftOrder | Excitation::Mesh => continue,
            };
            let f = l.frequency_hz(rpm);
            if f > 0.0 && f <= band {
                panel = panel.with_v_line(VLine::new(f, l.name.clone(), color).with_line(LineKind::Dotted));
            }
        }
        panels.push(panel);
    }
    Figure::panels(
        format!(
            "Spectrum of GD, t = {:.4}…{:.4} s ({periods} periods, Δf = {:.3} Hz)",
            sim.t[s0], to, spectra[0].resolution
        ),
        "frequency [Hz]",
        panels,
    )
    .with_x_range(0.0, band)
    .write_all(out, "spectrum")?;

    // Phase portraits, one per mesh (each its own GD range).
    let first_window = start;
    for (k, mc) in gearbox.meshes.iter().enumerate() {
        let c = mc.mesh.law().backlash();
        let gd: Vec<f64> = sim.gearing_deformation[k][first_window..].iter().map(|v| v * 1e6).collect();
        let rate: Vec<f64> = sim.gearing_deformation_rate[k][first_window..].iter().map(|v| v * 1e3).collect();
        let list = &strobes[k];
        let panel = Panel::new("dGD/dt [mm/s]")
            .with_series(Series::line("trajectory", gd, rate, Color::Blue).with_width(1.2))
            .with_series(Series::markers(
                format!("Poincaré points t = kT {} ({})", mc.name, list.len()),
                list.iter().map(|p| p.gd * 1e6).collect(),
                list.iter().map(|p| p.gd_rate * 1e3).collect(),
                MarkerShape::Circle,
                5.0,
                Color::Red,
            ))
            .with_v_line(VLine::new(0.0, "GD = 0 (contact lost)", Color::Black))
            .with_v_line(VLine::new(-c * 1e6, "GD = −c (back flanks, torsion alone)", Color::Red))
            .with_legend(Legend::Outside);
        Figure::panels(
            format!("Phase portrait of mesh {}, t = {from:.4}…{to:.4} s", mc.name),
            format!("GD {} [µm]", mc.name),
            vec![panel],
        )
        .with_size(1200, 900)
        .write_all(out, &format!("phase_portrait_{}", file_name(&mc.name)))?;
    }
    Ok(Some(AnalysisResult {
        from_s: from,
        to_s: to,
        spectrum_from_s: sim.t[s0],
        spectrum_periods: periods,
        spectrum_samples: n,
        resolution_hz: spectra[0].resolution,
        window: "hann",
        meshes: results,
        lyapunov: None,
    }))
}
