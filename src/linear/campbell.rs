//! The Campbell (interference) diagram of the coupled drive: damped modes versus the driving
//! speed, followed as branches by mode-shape correlation, against the excitation lines of the
//! drive (shaft orders, mesh frequencies, bearing cage and ball-pass frequencies, the model's
//! `[[excitation]]`s), with the points where a branch crosses a line.
//!
//! Branch tracking: at the first speed the lowest `count` damped modes start the branches. At
//! each next speed the roots are computed and the branches are matched to the lowest
//! `count + margin` of them by descending MAC of their shapes in x (greedy), so a branch keeps its
//! mode through a crossing with another one instead of swapping by rank. The MAC of each step is
//! reported; a low value marks a step too coarse to follow a mode (or a degenerate pair, whose
//! shapes at standstill are any combination).

use super::{match_by_mac, CoupledMode, LinearDrive, LinearError};
use crate::condensed::gearbox::Gearbox;
use crate::model::{ExcitationFrequency, Model};
use std::f64::consts::PI;

/// What an excitation line stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LineKind {
    ShaftOrder,
    Mesh,
    Cage,
    BallPassOuter,
    BallPassInner,
    Excitation,
}

/// An excitation frequency as a function of the driving speed: `f = hz_per_rpm·rpm + fixed_hz`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ExcitationLine {
    pub name: String,
    pub kind: LineKind,
    pub hz_per_rpm: f64,
    pub fixed_hz: f64,
}

impl ExcitationLine {
    pub fn frequency_hz(&self, rpm: f64) -> f64 {
        self.hz_per_rpm * rpm.abs() + self.fixed_hz
    }
}

/// One point of a branch.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BranchPoint {
    #[serde(flatten)]
    pub mode: CoupledMode,
    /// MAC with the branch's shape at the previous speed (1 at the first speed).
    pub mac: f64,
}

/// A crossing of a branch with an excitation line.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Interference {
    pub speed_rpm: f64,
    pub frequency_hz: f64,
    /// Branch index (0-based, by frequency at the first speed).
    pub branch: usize,
    pub kind: String,
    pub dominant: String,
    pub whirl: String,
    pub log_decrement: f64,
    pub excitation: String,
}

/// The diagram: `branches[b][i]` is branch b at `speeds_rpm[i]`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct DriveCampbell {
    pub speeds_rpm: Vec<f64>,
    pub branches: Vec<Vec<BranchPoint>>,
    pub lines: Vec<ExcitationLine>,
    pub interference: Vec<Interference>,
}

/// The drive's excitation lines at the operating point of `gearbox` (frequencies scale with
/// the driving speed; fixed `[[excitation]]` frequencies do not).
pub fn excitation_lines(model: &Model, gearbox: &Gearbox) -> Vec<ExcitationLine> {
    let rpm0 = gearbox.omega0.abs() * 60.0 / (2.0 * PI);
    let per_rpm = |hz: f64| hz / rpm0;
    let mut lines = Vec::new();
    for (s, r) in model.shafts.iter().zip(model.shaft_speed_ratios()) {
        if r != 0.0 {
            lines.push(ExcitationLine {
                name: format!("1x {}", s.name),
                kind: LineKind::ShaftOrder,
                hz_per_rpm: r.abs() / 60.0,
                fixed_hz: 0.0,
            });
        }
    }
    // The mesh's own tooth-passing frequency 1/T: for a free-rotating gear it is not an order
    // of the shaft the gear sits on.
    for mc in &gearbox.meshes {
        lines.push(ExcitationLine {
            name: format!("mesh {}", mc.name),
            kind: LineKind::Mesh,
            hz_per_rpm: per_rpm(1.0 / mc.mesh.period()),
            fixed_hz: 0.0,
        });
    }
    for b in &gearbox.bearings {
        let [bpfi, bpfo] = b.bearing.race_passing_frequencies();
        for (kind, label, w) in [
            (LineKind::Cage, "cage", b.bearing.cage_speed().abs()),
            (LineKind::BallPassOuter, "BPFO", bpfo),
            (LineKind::BallPassInner, "BPFI", bpfi),
        ] {
            if w > 0.0 {
                lines.push(ExcitationLine {
                    name: format!("{label} {}", b.name),
                    kind,
                    hz_per_rpm: per_rpm(w / (2.0 * PI)),
                    fixed_hz: 0.0,
                });
            }
        }
    }
    for (i, e) in model.excitations.iter().enumerate() {
        let name = e.name.clone().unwrap_or_else(|| format!("excitation[{i}]"));
        let (hz_per_rpm, fixed_hz) = match e.frequency {
            ExcitationFrequency::Order(o) => (o / 60.0, 0.0),
            ExcitationFrequency::Fixed(hz) => (0.0, hz),
        };
        lines.push(ExcitationLine { name, kind: LineKind::Excitation, hz_per_rpm, fixed_hz });
    }
    lines
}

/// Extra roots beyond the tracked count that a branch may move to at the next speed (a branch
/// that falls below another one, or a new mode that enters from above).
const MARGIN: usize = 8;

/// Follows the lowest `count` damped modes of `drive` over `speeds_rpm` (driving shaft, rpm)
/// and lists where they cross `lines`.
pub fn campbell(
    drive: &LinearDrive,
    speeds_rpm: &[f64],
    count: usize,
    lines: Vec<ExcitationLine>,
) -> Result<DriveCampbell, LinearError> {
    let mut branches: Vec<Vec<BranchPoint>> = Vec::new();
    for (i, &rpm) in speeds_rpm.iter().enumerate() {
        let omega0 = drive.spin * rpm * 2.0 * PI / 60.0;
        let mut modes = drive.damped_modes(omega0)?;
        if i == 0 {
            modes.truncate(count);
            branches = modes.into_iter().map(|mode| vec![BranchPoint { mode, mac: 1.0 }]).collect();
            continue;
        }
        modes.truncate(branches.len() + MARGIN);
        let from: Vec<&[_]> =
            branches.iter().map(|b| b.last().expect("one point per branch").mode.shape.as_slice()).collect();
        let to: Vec<&[_]> = modes.iter().map(|m| m.shape.as_slice()).collect();
        let matched = match_by_mac(&from, &to);
        let mut taken: Vec<Option<CoupledMode>> = modes.into_iter().map(Some).collect();
        for (b, m) in branches.iter_mut().zip(matched) {
            // Fewer roots than branches happens only when modes become overdamped (real roots);
            // the branch then ends at the previous speed's point, repeated with MAC 0.
            match m.and_then(|(j, mac)| taken[j].take().map(|mode| BranchPoint { mode, mac })) {
                Some(p) => b.push(p),
                None => {
                    let last = b.last().expect("one point per branch").clone();
                    b.push(BranchPoint { mac: 0.0, ..last });
                }
            }
        }
    }
    let interference = crossings(speeds_rpm, &branches, &lines);
    Ok(DriveCampbell { speeds_rpm: speeds_rpm.to_vec(), branches, lines, interference })
}

/// Where each branch crosses each line, by linear interpolation between neighbouring speeds.
pub fn crossings(speeds: &[f64], branches: &[Vec<BranchPoint>], lines: &[ExcitationLine]) -> Vec<Interference> {
    let mut out = Vec::new();
    for (bi, branch) in branches.iter().enumerate() {
        for line in lines {
            for w in 1..speeds.len().min(branch.len()) {
                let (s0, s1) = (speeds[w - 1], speeds[w]);
                let (a, b) = (&branch[w - 1].mode, &branch[w].mode);
                let g0 = a.damped_frequency_hz - line.frequency_hz(s0);
                let g1 = b.damped_frequency_hz - line.frequency_hz(s1);
                // A sign change, or a touch at the interval's end (a touch at its start was
                // the previous interval's end, except at the first speed).
                let crosses = g0 * g1 < 0.0 || (g1 == 0.0 && g0 != 0.0) || (g0 == 0.0 && w == 1);
                if !crosses {
                    continue;
                }
                let t = if g0 == g1 { 0.0 } else { g0 / (g0 - g1) };
                let rpm = s0 + (s1 - s0) * t;
                let near = if t < 0.5 { a } else { b };
                out.push(Interference {
                    speed_rpm: rpm,
                    frequency_hz: line.frequency_hz(rpm),
                    branch: bi,
                    kind: near.class.kind.clone(),
                    dominant: near.class.dominant.clone(),
                    whirl: near.class.whirl.as_str().to_string(),
                    log_decrement: a.log_decrement + t * (b.log_decrement - a.log_decrement),
                    excitation: line.name.clone(),
                });
            }
        }
    }
    out.sort_by(|a, b| a.speed_rpm.total_cmp(&b.speed_rpm).then(a.frequency_hz.total_cmp(&b.frequency_hz)));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linear::ModeClass;
    use crate::modal::Whirl;
    use faer::c64;

    fn point(f: f64) -> BranchPoint {
        let class = ModeClass {
            kind: "lateral".into(),
            dominant: "s".into(),
            kinetic_shares: vec![1.0],
            strain_shares: vec![1.0],
            coupling_strain_share: 0.0,
            lateral_share: 1.0,
            axial_share: 0.0,
            torsional_share: 0.0,
            whirl: Whirl::Forward,
            whirl_shaft: None,
        };
        let mode = CoupledMode {
            frequency_hz: f,
            damped_frequency_hz: f,
            damping_ratio: 0.0,
            log_decrement: 0.1,
            class,
            shape: vec![c64::new(1.0, 0.0)],
        };
        BranchPoint { mode, mac: 1.0 }
    }

    #[test]
    fn a_crossing_is_interpolated_on_the_line() {
        // A branch falling 100 → 80 Hz between 0 and 1000 rpm against the line 0.1 Hz/rpm: the
        // crossing of 100 − 0.02 s and 0.1 s lies at s = 100/0.12 rpm, exactly linear.
        let line = ExcitationLine { name: "l".into(), kind: LineKind::Mesh, hz_per_rpm: 0.1, fixed_hz: 0.0 };
        let x = crossings(&[0.0, 1000.0], &[vec![point(100.0), point(80.0)]], &[line]);
        assert_eq!(x.len(), 1);
        let s = 100.0 / 0.12;
        assert!((x[0].speed_rpm - s).abs() < 1e-9 && (x[0].frequency_hz - 0.1 * s).abs() < 1e-9, "{x:?}");
        // A branch that stays above the line does not cross it.
        let line = ExcitationLine { name: "l".into(), kind: LineKind::Mesh, hz_per_rpm: 0.01, fixed_hz: 0.0 };
        assert!(crossings(&[0.0, 1000.0], &[vec![point(100.0), point(80.0)]], &[line]).is_empty());
    }
}
