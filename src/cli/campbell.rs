//! `gearvib campbell MODEL --rpm A:B:N`: damped modes of the coupled drive versus speed, as an
//! interference diagram (default), or of one rotor on its own linear supports (`--subsystem`).

use super::summary::Summary;
use super::{load_model, CliError};
use gearvib::modal::{campbell_diagram, CampbellDiagram, Whirl};
use gearvib::model::Model;
use gearvib::subsystem::from_model::build_subsystems;
use gearvib_output::{Color, Figure, Legend, MarkerShape, Series, Table};
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args, serde::Serialize)]
pub struct CampbellArgs {
    /// The model file (TOML, see docs/model-reference.md).
    pub model: PathBuf,
    /// Accept physically implausible models (contact ratio below 1, elements shorter than d/50,
    /// bearing seats off their shaft's axis, no operating speed): each refusal becomes a warning.
    /// For research models; see "Plausibility" in docs/model-reference.md.
    #[arg(long)]
    pub no_plausibility: bool,
    /// Speed sweep of the driving shaft as START:STOP:COUNT in rpm, e.g. 0:6000:61.
    #[arg(long, value_parser = parse_sweep, default_value = "0:6000:61")]
    pub rpm: Sweep,
    /// Analyse this shaft alone on its own linear supports (its rolling bearings, meshes and
    /// the other subsystems left out), as before the coupled analysis; `--shaft` is the same.
    #[arg(long, visible_alias = "shaft")]
    pub subsystem: Option<String>,
    /// Number of damped modes to follow [default: 8 for one shaft; for the drive, every mode
    /// below --max-frequency at the first speed].
    #[arg(long)]
    pub modes: Option<usize>,
    /// The drive: follow the modes below this frequency, Hz [default: 1.25 times the highest
    /// mesh frequency at the top speed, or 1.25 times the highest shaft order without meshes].
    #[arg(long, conflicts_with = "subsystem")]
    pub max_frequency: Option<f64>,
    /// Folder for campbell.csv, campbell.npy, campbell.png/.svg and summary.json; for the drive
    /// also interference.csv (every crossing of a branch with an excitation line).
    #[arg(long, default_value = "gearvib-out/campbell")]
    pub out: PathBuf,
    #[command(flatten)]
    pub cache: super::housing::CacheArgs,
    #[command(flatten)]
    pub memory: super::MemoryArgs,
}

/// An evenly spaced speed sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sweep {
    #[serde(rename = "start_rpm")]
    pub start: f64,
    #[serde(rename = "stop_rpm")]
    pub stop: f64,
    pub count: usize,
}

impl Sweep {
    pub fn values(&self) -> Vec<f64> {
        if self.count == 1 {
            return vec![self.start];
        }
        (0..self.count).map(|i| self.start + (self.stop - self.start) * i as f64 / (self.count - 1) as f64).collect()
    }
}

pub(crate) fn parse_sweep(s: &str) -> Result<Sweep, String> {
    let parts: Vec<&str> = s.split(':').collect();
    let [a, b, n] = parts.as_slice() else {
        return Err(format!("expected START:STOP:COUNT (e.g. 0:6000:61), got `{s}`"));
    };
    let num = |t: &str, what: &str| t.trim().parse::<f64>().map_err(|_| format!("{what} `{t}` is not a number"));
    let (start, stop) = (num(a, "START")?, num(b, "STOP")?);
    let count: usize = n.trim().parse().map_err(|_| format!("COUNT `{n}` is not a positive integer"))?;
    if !start.is_finite() || !stop.is_finite() || start < 0.0 || stop < 0.0 {
        return Err("speeds must be finite and non-negative (rpm)".into());
    }
    if count == 0 || count > 100_000 {
        return Err(format!("COUNT must be between 1 and 100000, got {count}"));
    }
    Ok(Sweep { start, stop, count })
}

#[derive(Debug, Serialize)]
struct Results<'a> {
    shaft: &'a str,
    critical_speeds_rpm_1x: Vec<f64>,
    diagram: &'a CampbellDiagram,
}

#[derive(Debug, Serialize)]
struct Settings<'a> {
    rpm: &'a Sweep,
    shaft: &'a str,
    modes: usize,
    spin: f64,
}

/// Compute, print and write the Campbell diagram of one shaft.
pub fn analyse(
    model: &Model,
    summary: Summary<'_>,
    shaft: Option<&str>,
    sweep: &Sweep,
    modes: usize,
    out: &Path,
) -> Result<CampbellDiagram, CliError> {
    let index = match shaft {
        Some(name) => model.shafts.iter().position(|s| s.name == name).ok_or_else(|| {
            let names: Vec<&str> = model.shafts.iter().map(|s| s.name.as_str()).collect();
            CliError::Usage(format!("no shaft named `{name}` in the model; shafts are: {}", names.join(", ")))
        })?,
        None => model.operating.driving_shaft.ok_or_else(|| CliError::Usage("the model has no shaft".into()))?,
    };
    let subsystems = build_subsystems(model);
    let sub = &subsystems[index];
    let speeds = sweep.values();
    let diagram = campbell_diagram(sub, &speeds, model.operating.spin, modes)?;
    let ratio = sub.speed_ratio;
    let critical = diagram.critical_speeds_rpm(1.0, ratio);

    say!(
        "Campbell diagram of shaft `{}`: {} speeds from {} to {} rpm",
        sub.name,
        speeds.len(),
        sweep.start,
        sweep.stop
    );
    for (i, rpm) in speeds.iter().enumerate() {
        if speeds.len() > 12 && i % (speeds.len() / 6).max(1) != 0 && i + 1 != speeds.len() {
            continue;
        }
        let row: Vec<String> =
            diagram.modes[i].iter().map(|m| format!("{:.2}{}", m.frequency_hz, whirl_mark(m.whirl))).collect();
        say!("  {:>8.0} rpm: {} Hz", rpm, row.join("  "));
    }
    say!("  (F forward, B backward whirl)");
    if critical.is_empty() {
        say!("no forward-whirl critical speed (1x) in the sweep");
    } else {
        let c: Vec<String> = critical.iter().map(|c| format!("{c:.0}")).collect();
        say!("critical speeds (forward whirl = 1x): {} rpm", c.join(", "));
    }

    write_table(out, &diagram)?;
    plot(out, model, index, ratio, &diagram)?;
    let shaft_name = sub.name.as_str();
    summary
        .settings(&Settings { rpm: sweep, shaft: shaft_name, modes, spin: model.operating.spin })
        .results(&Results { shaft: shaft_name, critical_speeds_rpm_1x: critical, diagram: &diagram })
        .write(out)?;
    Ok(diagram)
}

fn whirl_mark(w: Whirl) -> &'static str {
    match w {
        Whirl::Forward => "F",
        Whirl::Backward => "B",
        Whirl::None => "",
    }
}

fn write_table(out: &Path, d: &CampbellDiagram) -> Result<(), CliError> {
    let (mut rpm, mut rank, mut f, mut dec, mut whirl, mut code) = (vec![], vec![], vec![], vec![], vec![], vec![]);
    for (i, modes) in d.modes.iter().enumerate() {
        for (k, m) in modes.iter().enumerate() {
            rpm.push(d.speeds_rpm[i]);
            rank.push((k + 1) as f64);
            f.push(m.frequency_hz);
            dec.push(m.log_decrement);
            whirl.push(m.whirl.as_str().to_string());
            code.push(match m.whirl {
                Whirl::Forward => 1.0,
                Whirl::Backward => -1.0,
                Whirl::None => 0.0,
            });
        }
    }
    let table = Table::new()
        .with_column("speed_rpm", rpm)
        .with_column("mode", rank)
        .with_column("frequency_hz", f)
        .with_column("log_decrement", dec)
        .with_column("whirl_code", code)
        .with_text_column("whirl", whirl);
    table.write_csv(out.join("campbell.csv"))?;
    // NPY holds the numeric columns only: speed_rpm, mode, frequency_hz, log_decrement,
    // whirl_code (+1 forward, −1 backward, 0 none).
    table.write_npy(out.join("campbell.npy"))?;
    Ok(())
}

fn plot(out: &Path, model: &Model, shaft: usize, ratio: f64, d: &CampbellDiagram) -> Result<(), CliError> {
    let mut fig = Figure::new(
        format!("Campbell diagram — {} / shaft {}", model.name, model.shafts[shaft].name),
        "speed of the driving shaft [rpm]",
        "damped natural frequency [Hz]",
    );
    let mut f_max: f64 = 0.0;
    for (whirl, shape, color, label) in [
        (Whirl::Forward, MarkerShape::TriangleUp, Color::Blue, "forward whirl"),
        (Whirl::Backward, MarkerShape::TriangleDown, Color::Red, "backward whirl"),
        (Whirl::None, MarkerShape::Circle, Color::Grey, "no whirl (planar, axial, torsional)"),
    ] {
        let (mut x, mut y) = (vec![], vec![]);
        for (i, modes) in d.modes.iter().enumerate() {
            for m in modes.iter().filter(|m| m.whirl == whirl) {
                x.push(d.speeds_rpm[i]);
                y.push(m.frequency_hz);
                f_max = f_max.max(m.frequency_hz);
            }
        }
        if !x.is_empty() {
            fig.add_series(Series::markers(label, x, y, shape, 5.0, color));
        }
    }
    let (lo, hi) = (d.speeds_rpm.first().copied().unwrap_or(0.0), d.speeds_rpm.last().copied().unwrap_or(0.0));
    let line = |order: f64| vec![order * lo * ratio.abs() / 60.0, order * hi * ratio.abs() / 60.0];
    fig.add_series(Series::dashed("1x", vec![lo, hi], line(1.0), Color::Black));
    // A gear's tooth-passing frequency z·|ω_gear|: for a fixed gear an order of its shaft, for a
    // free-rotating one of its own speed (set by its mesh partners), not of the shaft's.
    let gear_ratios = model.gear_speed_ratios();
    for (k, g) in model.shafts[shaft].gears.iter().enumerate() {
        let per_driving = g.teeth as f64 * gear_ratios[shaft][k].abs();
        fig.add_series(Series::dashed(
            format!("mesh {} ({} teeth)", g.name, g.teeth),
            vec![lo, hi],
            vec![per_driving * lo / 60.0, per_driving * hi / 60.0],
            Color::cycle(k + 2),
        ));
    }
    let fig =
        fig.with_x_range(lo, hi.max(lo + 1.0)).with_y_range(0.0, (1.1 * f_max).max(1.0)).with_legend(Legend::Auto);
    fig.write_all(out, "campbell")?;
    Ok(())
}

pub fn run(args: &CampbellArgs) -> Result<(), CliError> {
    args.memory.apply();
    let (model, source) = load_model(&args.model, !args.no_plausibility)?;
    if args.modes == Some(0) {
        return Err(CliError::Usage("--modes must be at least 1".into()));
    }
    let dir = super::output_dir(&args.out)?;
    match &args.subsystem {
        Some(name) => {
            let summary = Summary::new("campbell", Some(&source), args);
            analyse(&model, summary, Some(name), &args.rpm, args.modes.unwrap_or(8), dir.path())?;
        }
        None => super::drive_campbell::run(args, &model, &source, dir.path())?,
    }
    super::publish(dir)?;
    Ok(())
}
