//! `gearvib modes MODEL` for the coupled drive: the undamped and damped modes of the condensed
//! model's linear operator, their damping, type and dominant subsystem, and the shafts'
//! deflection shapes.

use super::modes::ModesArgs;
use super::summary::Summary;
use super::CliError;
use gearvib::condensed::gearbox::{Gearbox, GearboxOptions};
use gearvib::linear::{match_by_mac, BlockKind, CoupledMode, LinearDrive};
use gearvib::model::Model;
use gearvib_output::{write_npy_matrix, Color, Figure, Legend, Panel, Series, Table};
use serde::Serialize;
use std::path::Path;

/// Condense the drive at its operating point and form its linear operator.
pub fn build(model: &Model, cache: &super::housing::CacheArgs) -> Result<(Gearbox, LinearDrive), CliError> {
    let options = GearboxOptions { shaft_modes: None, housing_modes: None, cache: cache.cache() };
    let (gearbox, _) = super::progress::timed(super::progress::CONDENSING, || {
        Gearbox::from_model_observed(model, &options, &mut super::progress::housing_observer)
    })?;
    let drive = LinearDrive::new(model, &gearbox)?;
    Ok((gearbox, drive))
}

/// One reported mode: the undamped one with its damped counterpart at the operating speed.
#[derive(Debug, Serialize)]
struct ModeRow {
    mode: usize,
    undamped_frequency_hz: f64,
    damped: Option<CoupledMode>,
    /// MAC between the undamped shape and its damped counterpart.
    mac: f64,
    undamped: CoupledMode,
}

#[derive(Debug, Serialize)]
struct Results<'a> {
    condensed_size: usize,
    rigid_body_modes: usize,
    blocks: Vec<BlockSummary>,
    modes: &'a [ModeRow],
}

#[derive(Debug, Serialize)]
struct BlockSummary {
    name: String,
    kind: BlockKind,
    modes: usize,
    highest_frequency_hz: f64,
}

#[derive(Debug, Serialize)]
struct Settings {
    modes: usize,
    speed_rpm: f64,
}

/// Writes into `out` (the staging folder of `--out`) when given.
pub fn run(
    args: &ModesArgs,
    model: &Model,
    source: &super::ModelSource,
    count: usize,
    out: Option<&std::path::Path>,
) -> Result<(), CliError> {
    let (gearbox, drive) = build(model, &args.cache)?;
    let undamped = drive.undamped_modes();
    let count = count.min(undamped.len());
    // Damped modes at the operating speed, paired with the undamped ones by shape.
    let damped = drive.damped_modes(gearbox.omega0)?;
    let elastic: Vec<&CoupledMode> = undamped.iter().take(count).collect();
    let from: Vec<&[_]> = elastic.iter().map(|m| m.shape.as_slice()).collect();
    let to: Vec<&[_]> = damped.iter().map(|m| m.shape.as_slice()).collect();
    let pairs = match_by_mac(&from, &to);
    let rows: Vec<ModeRow> = undamped
        .into_iter()
        .take(count)
        .zip(pairs)
        .enumerate()
        .map(|(k, (u, p))| {
            let rigid = k < drive.rigid_body_count;
            let (damped, mac) = match p {
                Some((j, mac)) if !rigid => (Some(damped[j].clone()), mac),
                _ => (None, 0.0),
            };
            ModeRow { mode: k + 1, undamped_frequency_hz: u.frequency_hz, damped, mac, undamped: u }
        })
        .collect();

    let names: Vec<&str> = drive.blocks.iter().map(|b| b.name.as_str()).collect();
    say!(
        "coupled drive `{}`: {} condensed DOF ({}), {} rigid-body modes, at {} rpm",
        model.name,
        drive.size(),
        drive.blocks.iter().map(|b| format!("{} {}", b.name, b.count)).collect::<Vec<_>>().join(", "),
        drive.rigid_body_count,
        gearvib::model::short(model.operating.speed_rpm)
    );
    say!(
        "  {:>4} {:>12} {:>12} {:>9}  {:<10} {:<12} {:>6}  kinetic energy per subsystem ({}), couplings' strain",
        "mode",
        "undamped_hz",
        "damped_hz",
        "zeta",
        "type",
        "dominant",
        "whirl",
        names.join(" / ")
    );
    for r in &rows {
        let (fd, zeta, whirl) = r
            .damped
            .as_ref()
            .map_or((f64::NAN, f64::NAN, "-"), |d| (d.damped_frequency_hz, d.damping_ratio, d.class.whirl.as_str()));
        let shares: Vec<String> = r.undamped.class.kinetic_shares.iter().map(|e| format!("{e:.3}")).collect();
        say!(
            "  {:>4} {:>12} {:>12} {:>9.2e}  {:<10} {:<12} {:>6}  {}  {:.3}",
            r.mode,
            super::table_number(r.undamped_frequency_hz, 3),
            super::table_number(fd, 3),
            zeta,
            r.undamped.class.kind,
            r.undamped.class.dominant,
            whirl,
            shares.join(" / "),
            r.undamped.class.coupling_strain_share
        );
    }
    let low_mac: Vec<String> =
        rows.iter().filter(|r| r.damped.is_some() && r.mac < 0.9).map(|r| r.mode.to_string()).collect();
    if !low_mac.is_empty() {
        say!(
            "  (damped shapes of modes {} correlate with their undamped ones by MAC < 0.9: strongly damped or gyroscopically mixed)",
            low_mac.join(", ")
        );
    }

    if let Some(dir) = out {
        write(dir, model, &drive, &rows)?;
        let settings = Settings { modes: count, speed_rpm: model.operating.speed_rpm };
        let results = Results {
            condensed_size: drive.size(),
            rigid_body_modes: drive.rigid_body_count,
            blocks: drive
                .blocks
                .iter()
                .map(|b| BlockSummary {
                    name: b.name.clone(),
                    kind: b.kind,
                    modes: b.count,
                    highest_frequency_hz: b.eigenvalues.last().map_or(0.0, |l| l.max(0.0).sqrt())
                        / (2.0 * std::f64::consts::PI),
                })
                .collect(),
            modes: &rows,
        };
        Summary::new("modes", Some(source), args).settings(&settings).results(&results).write(dir)?;
    }
    Ok(())
}

fn write(dir: &Path, model: &Model, drive: &LinearDrive, rows: &[ModeRow]) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|e| CliError::Usage(format!("{}: {e}", dir.display())))?;
    let mut t = Table::new();
    let col = |f: &dyn Fn(&ModeRow) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    let dcol =
        |f: fn(&CoupledMode) -> f64| rows.iter().map(|r| r.damped.as_ref().map_or(f64::NAN, f)).collect::<Vec<f64>>();
    t.push_column("mode", col(&|r| r.mode as f64));
    t.push_column("frequency_hz", col(&|r| r.undamped_frequency_hz));
    t.push_column("damped_frequency_hz", dcol(|d| d.damped_frequency_hz));
    t.push_column("damping_ratio", dcol(|d| d.damping_ratio));
    t.push_column("log_decrement", dcol(|d| d.log_decrement));
    t.push_column("mac_damped", col(&|r| r.mac));
    t.push_text_column("type", rows.iter().map(|r| r.undamped.class.kind.clone()).collect());
    t.push_text_column("dominant", rows.iter().map(|r| r.undamped.class.dominant.clone()).collect());
    t.push_text_column(
        "whirl",
        rows.iter().map(|r| r.damped.as_ref().map_or("none", |d| d.class.whirl.as_str()).to_string()).collect(),
    );
    t.push_column("lateral_share", col(&|r| r.undamped.class.lateral_share));
    t.push_column("axial_share", col(&|r| r.undamped.class.axial_share));
    t.push_column("torsional_share", col(&|r| r.undamped.class.torsional_share));
    for (bi, b) in drive.blocks.iter().enumerate() {
        t.push_column(format!("kinetic_{}", b.name), col(&|r| r.undamped.class.kinetic_shares[bi]));
    }
    for (bi, b) in drive.blocks.iter().enumerate() {
        t.push_column(format!("strain_{}", b.name), col(&|r| r.undamped.class.strain_shares[bi]));
    }
    t.push_column("strain_couplings", col(&|r| r.undamped.class.coupling_strain_share));
    t.write_csv(dir.join("modes.csv"))?;

    // The undamped shapes in x (real), m × count, row-major.
    let m = drive.size();
    let data: Vec<f64> = (0..m).flat_map(|i| rows.iter().map(move |r| r.undamped.shape[i].re)).collect();
    write_npy_matrix(dir.join("modal_coordinates.npy"), m, rows.len(), &data)?;

    // Node deflections of every shaft and body per mode (long format).
    let (mut mode, mut sub, mut node, mut z) = (vec![], vec![], vec![], vec![]);
    let mut dof: [Vec<f64>; 6] = Default::default();
    for r in rows {
        for (bi, b) in drive.blocks.iter().enumerate() {
            for (k, (zk, d)) in drive.node_deflections(bi, &r.undamped.shape).into_iter().enumerate() {
                mode.push(r.mode as f64);
                sub.push(b.name.clone());
                node.push(k as f64);
                z.push(zk);
                for c in 0..6 {
                    dof[c].push(d[c].re);
                }
            }
        }
    }
    let mut shapes = Table::new().with_column("mode", mode).with_text_column("subsystem", sub);
    shapes.push_column("node", node);
    shapes.push_column("z_m", z);
    for (c, name) in gearvib::subsystem::NODE_DOF_NAMES.iter().enumerate() {
        shapes.push_column(*name, std::mem::take(&mut dof[c]));
    }
    shapes.write_csv(dir.join("mode_shapes.csv"))?;
    plot_shapes(dir, model, drive, rows)?;
    Ok(())
}

/// The shafts' deflection shapes of the lowest (up to eight) elastic modes, one panel each:
/// ux and uy of every shaft along z, and its torsion as the tangential displacement rz·r at
/// its largest gear's pitch radius, normalised to the largest of them.
fn plot_shapes(dir: &Path, model: &Model, drive: &LinearDrive, rows: &[ModeRow]) -> Result<(), CliError> {
    let shown: Vec<&ModeRow> = rows.iter().filter(|r| r.undamped_frequency_hz > 0.0).take(8).collect();
    if shown.is_empty() {
        return Ok(());
    }
    let radius = |name: &str| {
        model
            .shafts
            .iter()
            .find(|s| s.name == name)
            .and_then(|s| s.gears.iter().map(|g| 0.5 * g.pitch_diameter()).reduce(f64::max))
            .unwrap_or(0.05)
    };
    let mut panels = Vec::new();
    for r in shown {
        let mut series = Vec::new();
        // (label, z, value, colour, dashed)
        type Curve = (String, Vec<f64>, Vec<f64>, Color, bool);
        let mut curves: Vec<Curve> = Vec::new();
        for (bi, b) in drive.blocks.iter().enumerate() {
            if b.kind != BlockKind::Shaft {
                continue;
            }
            let d = drive.node_deflections(bi, &r.undamped.shape);
            let zs: Vec<f64> = d.iter().map(|(z, _)| *z).collect();
            let rr = radius(&b.name);
            let color = Color::cycle(3 * bi);
            curves.push((format!("{} ux", b.name), zs.clone(), d.iter().map(|(_, u)| u[0].re).collect(), color, false));
            curves.push((
                format!("{} uy", b.name),
                zs.clone(),
                d.iter().map(|(_, u)| u[1].re).collect(),
                Color::cycle(3 * bi + 1),
                false,
            ));
            curves.push((
                format!("{} rz·r", b.name),
                zs,
                d.iter().map(|(_, u)| u[5].re * rr).collect(),
                Color::cycle(3 * bi + 2),
                true,
            ));
        }
        let scale = curves.iter().flat_map(|c| c.2.iter()).fold(0.0f64, |a, v| a.max(v.abs()));
        let scale = if scale > 0.0 { 1.0 / scale } else { 1.0 };
        for (label, x, y, color, dashed) in curves {
            let y: Vec<f64> = y.iter().map(|v| v * scale).collect();
            let s = if dashed { Series::dashed(label, x, y, color) } else { Series::line(label, x, y, color) };
            series.push(s);
        }
        // The y label is short (it runs along a panel's height): mode, frequency and type; the
        // dominant subsystem is in modes.csv.
        let mut panel = Panel::new(format!("{}: {:.0} Hz {}", r.mode, r.undamped_frequency_hz, r.undamped.class.kind))
            .with_y_range(-1.1, 1.1)
            .with_legend(if panels.is_empty() { Legend::Outside } else { Legend::Hidden });
        for s in series {
            panel = panel.with_series(s);
        }
        panels.push(panel);
    }
    let n = panels.len() as u32;
    let fig = Figure::panels(
        format!("Coupled mode shapes — {} (shafts; normalised)", model.name),
        "axial position z [m]",
        panels,
    )
    .with_size(1200, 260 * n + 120);
    fig.write_all(dir, "mode_shapes")?;
    Ok(())
}
