//! `gearvib campbell MODEL` for the coupled drive: the interference diagram of the condensed
//! model's linear operator (damped modes followed by mode shape, the drive's excitation lines,
//! their crossings).

use super::campbell::{CampbellArgs, Sweep};
use super::summary::Summary;
use super::CliError;
use gearvib::linear::campbell::{campbell, excitation_lines, DriveCampbell, ExcitationLine, LineKind};
use gearvib::model::Model;
use gearvib_output::{Color, Figure, Legend, MarkerShape, Series, Table};
use serde::Serialize;
use std::path::Path;

#[derive(Debug, Serialize)]
struct Settings<'a> {
    rpm: &'a Sweep,
    modes: usize,
    max_frequency_hz: f64,
    spin: f64,
}

#[derive(Debug, Serialize)]
struct Results<'a> {
    blocks: Vec<&'a str>,
    lines: &'a [ExcitationLine],
    interference: &'a [gearvib::linear::campbell::Interference],
    /// Per branch and speed: frequency, log decrement, damping ratio, whirl, type, dominant.
    branches: Vec<Vec<BranchSummary>>,
}

#[derive(Debug, Serialize)]
struct BranchSummary {
    frequency_hz: f64,
    log_decrement: f64,
    damping_ratio: f64,
    whirl: &'static str,
    kind: String,
    dominant: String,
    mac: f64,
}

/// Writes into `out` (the staging folder of the command's output directory).
pub fn run(
    args: &CampbellArgs,
    model: &Model,
    source: &super::ModelSource,
    out: &std::path::Path,
) -> Result<(), CliError> {
    let speeds = args.rpm.values();
    let (gearbox, drive) = super::drive_modes::build(model, &args.cache)?;
    let lines = excitation_lines(model, &gearbox);
    let top = speeds.iter().fold(0.0f64, |a, s| a.max(s.abs()));
    let meshes: Vec<&ExcitationLine> = lines.iter().filter(|l| l.kind == LineKind::Mesh).collect();
    let reference = if meshes.is_empty() {
        lines.iter().filter(|l| l.kind == LineKind::ShaftOrder).map(|l| l.frequency_hz(top)).fold(0.0, f64::max)
    } else {
        meshes.iter().map(|l| l.frequency_hz(top)).fold(0.0, f64::max)
    };
    let fmax = match args.max_frequency {
        Some(f) if f.is_finite() && f > 0.0 => f,
        Some(f) => {
            return Err(CliError::Usage(format!("--max-frequency must be positive, got {}", gearvib::model::exact(f))))
        }
        None if reference > 0.0 => 1.25 * reference,
        None => 1000.0,
    };
    let first = speeds.first().copied().unwrap_or(0.0);
    let count = match args.modes {
        Some(n) => n,
        None => drive
            .damped_modes(drive.spin * first * 2.0 * std::f64::consts::PI / 60.0)?
            .iter()
            .filter(|m| m.damped_frequency_hz <= fmax)
            .count(),
    };
    say!(
        "Campbell diagram of the coupled drive `{}` ({} condensed DOF): {} branches below {:.0} Hz, {} speeds from {} to {} rpm",
        model.name,
        drive.size(),
        count,
        fmax,
        speeds.len(),
        args.rpm.start,
        args.rpm.stop
    );
    let diagram = campbell(&drive, &speeds, count, lines)?;
    let min_mac = diagram.branches.iter().flat_map(|b| b.iter().skip(1)).map(|p| p.mac).fold(1.0, f64::min);
    say!("  lowest MAC between neighbouring speeds along a branch: {min_mac:.3}");
    if min_mac < 0.5 {
        say!("  (a branch may have been lost: refine the speed step)");
    }
    let meshes_only: Vec<_> = diagram
        .interference
        .iter()
        .filter(|i| diagram.lines.iter().any(|l| l.name == i.excitation && l.kind != LineKind::Cage))
        .collect();
    say!(
        "  {} interference points ({} with shaft orders, meshes, ball-pass frequencies and excitations):",
        diagram.interference.len(),
        meshes_only.len()
    );
    for i in meshes_only.iter().take(40) {
        say!(
            "    {:>8.0} rpm {:>9.2} Hz  branch {:>3} {:<10} {:<10} {:<8} δ = {:.4}  × {}",
            i.speed_rpm,
            i.frequency_hz,
            i.branch + 1,
            i.kind,
            i.dominant,
            i.whirl,
            i.log_decrement,
            i.excitation
        );
    }
    if meshes_only.len() > 40 {
        say!("    … {} more in interference.csv", meshes_only.len() - 40);
    }
    write_tables(out, &diagram)?;
    plot(out, model, &diagram, fmax)?;
    let results = Results {
        blocks: drive.blocks.iter().map(|b| b.name.as_str()).collect(),
        lines: &diagram.lines,
        interference: &diagram.interference,
        branches: diagram
            .branches
            .iter()
            .map(|b| {
                b.iter()
                    .map(|p| BranchSummary {
                        frequency_hz: p.mode.damped_frequency_hz,
                        log_decrement: p.mode.log_decrement,
                        damping_ratio: p.mode.damping_ratio,
                        whirl: p.mode.class.whirl.as_str(),
                        kind: p.mode.class.kind.clone(),
                        dominant: p.mode.class.dominant.clone(),
                        mac: p.mac,
                    })
                    .collect()
            })
            .collect(),
    };
    let settings = Settings { rpm: &args.rpm, modes: count, max_frequency_hz: fmax, spin: model.operating.spin };
    Summary::new("campbell", Some(source), args).settings(&settings).results(&results).write(out)?;
    Ok(())
}

fn whirl_code(w: gearvib::modal::Whirl) -> f64 {
    match w {
        gearvib::modal::Whirl::Forward => 1.0,
        gearvib::modal::Whirl::Backward => -1.0,
        gearvib::modal::Whirl::None => 0.0,
    }
}

fn write_tables(out: &Path, d: &DriveCampbell) -> Result<(), CliError> {
    let (mut rpm, mut branch, mut f, mut fu, mut dec, mut zeta, mut code, mut mac) =
        (vec![], vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
    let (mut whirl, mut kind, mut dom) = (vec![], vec![], vec![]);
    for (i, s) in d.speeds_rpm.iter().enumerate() {
        for (b, points) in d.branches.iter().enumerate() {
            let p = &points[i];
            rpm.push(*s);
            branch.push((b + 1) as f64);
            f.push(p.mode.damped_frequency_hz);
            fu.push(p.mode.frequency_hz);
            dec.push(p.mode.log_decrement);
            zeta.push(p.mode.damping_ratio);
            code.push(whirl_code(p.mode.class.whirl));
            mac.push(p.mac);
            whirl.push(p.mode.class.whirl.as_str().to_string());
            kind.push(p.mode.class.kind.clone());
            dom.push(p.mode.class.dominant.clone());
        }
    }
    let table = Table::new()
        .with_column("speed_rpm", rpm)
        .with_column("branch", branch)
        .with_column("frequency_hz", f)
        .with_column("undamped_frequency_hz", fu)
        .with_column("log_decrement", dec)
        .with_column("damping_ratio", zeta)
        .with_column("whirl_code", code)
        .with_column("mac", mac)
        .with_text_column("whirl", whirl)
        .with_text_column("type", kind)
        .with_text_column("dominant", dom);
    table.write_csv(out.join("campbell.csv"))?;
    // NPY: the numeric columns (speed_rpm, branch, frequency_hz, undamped_frequency_hz,
    // log_decrement, damping_ratio, whirl_code, mac).
    table.write_npy(out.join("campbell.npy"))?;
    let x = &d.interference;
    Table::new()
        .with_column("speed_rpm", x.iter().map(|i| i.speed_rpm).collect())
        .with_column("frequency_hz", x.iter().map(|i| i.frequency_hz).collect())
        .with_column("branch", x.iter().map(|i| (i.branch + 1) as f64).collect())
        .with_column("log_decrement", x.iter().map(|i| i.log_decrement).collect())
        .with_text_column("type", x.iter().map(|i| i.kind.clone()).collect())
        .with_text_column("dominant", x.iter().map(|i| i.dominant.clone()).collect())
        .with_text_column("whirl", x.iter().map(|i| i.whirl.clone()).collect())
        .with_text_column("excitation", x.iter().map(|i| i.excitation.clone()).collect())
        .write_csv(out.join("interference.csv"))?;
    Ok(())
}

fn kind_color(kind: &str) -> Color {
    match kind {
        "lateral" => Color::Blue,
        "torsional" => Color::Red,
        "axial" => Color::Green,
        "housing" => Color::Grey,
        _ => Color::Black,
    }
}

fn plot(out: &Path, model: &Model, d: &DriveCampbell, fmax: f64) -> Result<(), CliError> {
    let mut fig = Figure::new(
        format!("Interference diagram — {} (coupled drive)", model.name),
        "speed of the driving shaft [rpm]",
        "damped natural frequency [Hz]",
    );
    let (lo, hi) = (d.speeds_rpm.first().copied().unwrap_or(0.0), d.speeds_rpm.last().copied().unwrap_or(0.0));
    // Excitation lines first (under the branches): shaft orders black, meshes in colour,
    // bearing frequencies light grey, [[excitation]]s olive.
    let (mut mesh_k, mut shaft_k) = (0, 0);
    for l in &d.lines {
        let (color, label) = match l.kind {
            LineKind::ShaftOrder => {
                shaft_k += 1;
                ([Color::Black, Color::Brown, Color::Grey][(shaft_k - 1) % 3], l.name.clone())
            }
            LineKind::Mesh => {
                mesh_k += 1;
                (
                    [Color::Orange, Color::Purple, Color::Cyan, Color::Brown, Color::Pink][(mesh_k - 1) % 5],
                    l.name.clone(),
                )
            }
            LineKind::Excitation => (Color::Olive, l.name.clone()),
            _ => (Color::LightGrey, String::new()),
        };
        fig.add_series(Series::dashed(label, vec![lo, hi], vec![l.frequency_hz(lo), l.frequency_hz(hi)], color));
    }
    fig.add_series(Series::dashed("bearing cage, BPFO, BPFI", vec![lo, lo], vec![0.0, 0.0], Color::LightGrey));
    // Branches as lines, coloured by the type of mode at each speed's majority; markers show
    // the whirl per point.
    let mut labelled = std::collections::HashSet::new();
    for b in &d.branches {
        let mut counts = std::collections::HashMap::new();
        for p in b {
            *counts.entry(p.mode.class.kind.as_str()).or_insert(0) += 1;
        }
        let kind = counts.into_iter().max_by_key(|(_, c)| *c).map_or("", |(k, _)| k);
        let label = if labelled.insert(kind.to_string()) { format!("{kind} mode") } else { String::new() };
        let x = d.speeds_rpm.clone();
        let y: Vec<f64> = b.iter().map(|p| p.mode.damped_frequency_hz).collect();
        fig.add_series(Series::line(label, x, y, kind_color(kind)).with_width(1.5));
    }
    for (whirl, shape, label) in [
        (gearvib::modal::Whirl::Forward, MarkerShape::TriangleUp, "forward whirl"),
        (gearvib::modal::Whirl::Backward, MarkerShape::TriangleDown, "backward whirl"),
    ] {
        let (mut x, mut y) = (vec![], vec![]);
        for b in &d.branches {
            for (i, p) in b.iter().enumerate() {
                if p.mode.class.whirl == whirl {
                    x.push(d.speeds_rpm[i]);
                    y.push(p.mode.damped_frequency_hz);
                }
            }
        }
        if !x.is_empty() {
            fig.add_series(Series::markers(label, x, y, shape, 3.0, Color::Grey));
        }
    }
    let mesh_names: Vec<&str> = d
        .lines
        .iter()
        .filter(|l| l.kind != LineKind::Cage && l.kind != LineKind::BallPassInner && l.kind != LineKind::BallPassOuter)
        .map(|l| l.name.as_str())
        .collect();
    let (x, y): (Vec<f64>, Vec<f64>) = d
        .interference
        .iter()
        .filter(|i| mesh_names.contains(&i.excitation.as_str()) && i.frequency_hz <= fmax)
        .map(|i| (i.speed_rpm, i.frequency_hz))
        .unzip();
    if !x.is_empty() {
        fig.add_series(Series::markers("interference (orders, meshes)", x, y, MarkerShape::Circle, 4.0, Color::Black));
    }
    let fig = fig
        .with_x_range(lo, hi.max(lo + 1.0))
        .with_y_range(0.0, fmax)
        .with_legend(Legend::Outside)
        .with_size(1500, 900);
    fig.write_all(out, "campbell")?;
    Ok(())
}
