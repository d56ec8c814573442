//! Findings of a bifurcation diagram, read from its sweep table: where each mesh keeps or
//! loses contact, which periods appear where, and where the up and down sweeps differ.
//!
//! Every sentence names parameter values of the points that ran; a boundary between two
//! runs of points is known to one grid step, which the sentences say.

use crate::cli::sweep::readable;
use gearvib::sweep::store::StoredPoint;

/// How a mesh's regime reads in a sentence.
fn regime_words(regime: &str) -> &str {
    match regime {
        "constant" => "constant mesh",
        "interruption" => "mesh interruption",
        "inverse" => "inverse mesh",
        other => other,
    }
}

/// How a detected period reads (0: none found within the record window).
fn period_words(period: usize) -> String {
    match period {
        0 => "no period (aperiodic or not settled)".into(),
        1 => "period 1".into(),
        n => format!("period {n}"),
    }
}

/// A value with its unit ("2300 rpm", "0.03 rad", "1.2" for a ratio).
pub fn with_unit(value: f64, unit: &str) -> String {
    if unit.is_empty() {
        readable(value)
    } else {
        format!("{} {unit}", readable(value))
    }
}

/// Consecutive runs of equal labels along ascending values: `(label, first, last, count)`.
pub fn runs<T: PartialEq + Clone>(samples: &[(f64, T)]) -> Vec<(T, f64, f64, usize)> {
    let mut out: Vec<(T, f64, f64, usize)> = Vec::new();
    for (x, label) in samples {
        match out.last_mut() {
            Some(last) if last.0 == *label => {
                last.2 = *x;
                last.3 += 1;
            }
            _ => out.push((label.clone(), *x, *x, 1)),
        }
    }
    out
}

/// "a–b unit" for a run, "at a unit" for a single point.
fn span(first: f64, last: f64, unit: &str) -> String {
    if first == last {
        format!("at {}", with_unit(first, unit))
    } else {
        format!("{}–{}", readable(first), with_unit(last, unit))
    }
}

/// The points of one direction, ascending in the parameter.
fn chain<'a>(points: &'a [StoredPoint], direction: &str) -> Vec<&'a StoredPoint> {
    let mut c: Vec<&StoredPoint> = points.iter().filter(|p| p.direction == direction).collect();
    c.sort_by(|a, b| a.value.total_cmp(&b.value));
    c
}

/// Fewest drive-period samples per point for the drive section to be read in the report: a
/// cycle of P drive periods needs 2·P of them, so 8 shows cycles of up to 4 revolutions.
pub const DRIVE_SECTION_SAMPLES: usize = 8;

/// The drive period along each direction (docs/sweeps.md, "Drive period"), where every point
/// recorded at least [`DRIVE_SECTION_SAMPLES`] drive periods; `None` otherwise (a one-mesh
/// drive, or records too short for it).
pub fn drive_findings(points: &[StoredPoint], unit: &str) -> Option<String> {
    let ok: Vec<&StoredPoint> = points.iter().filter(|p| p.ok).collect();
    let per = ok.first()?.drive_mesh_periods;
    if ok.len() < 2 || ok.iter().any(|p| p.drive_mesh_periods == 0 || p.drive_samples < DRIVE_SECTION_SAMPLES) {
        return None;
    }
    let samples = ok.iter().map(|p| p.drive_samples).min().unwrap_or(0);
    let mut parts = Vec::new();
    for direction in ["up", "down"] {
        let c: Vec<(f64, usize)> =
            chain(points, direction).iter().filter(|p| p.ok).map(|p| (p.value, p.drive_period)).collect();
        if c.is_empty() {
            continue;
        }
        let found: Vec<String> = runs(&c)
            .iter()
            .filter(|r| r.0 > 0)
            .map(|r| {
                let what = if r.0 == 1 {
                    "period 1 (once per revolution)".to_string()
                } else {
                    format!("a {}-revolution cycle", r.0)
                };
                format!("{what} {}", span(r.1, r.2, unit))
            })
            .collect();
        parts.push(if found.is_empty() {
            format!("no drive period at any point ({direction})")
        } else {
            format!("{} ({direction}; no period at the other points)", found.join(", "))
        });
    }
    Some(format!(
        "The whole drive once per revolution of the driving shaft (the drive period, {per} mesh periods of G1, \
         {samples} or more revolutions recorded per point): {}. A drive period is the period of the whole drive \
         with every mesh; the rollers' passing, not commensurate with it, blurs the points.",
        parts.join("; ")
    ))
}

/// The findings of one sweep: per mesh its GD range, where it loses contact and its regimes
/// and periods along the up sweep, and where up and down differ.
pub fn sweep_findings(points: &[StoredPoint], meshes: &[String], unit: &str, grid_step: f64) -> Vec<String> {
    let mut out = Vec::new();
    let failed: Vec<&StoredPoint> = points.iter().filter(|p| !p.ok).collect();
    if !failed.is_empty() {
        let at: Vec<String> =
            failed.iter().map(|p| format!("{} ({})", with_unit(p.value, unit), p.direction)).collect();
        out.push(format!("{} point(s) failed and are left out: {}.", failed.len(), at.join(", ")));
    }
    let up = chain(points, "up");
    let down = chain(points, "down");
    let step = with_unit(grid_step, unit);
    for (k, mesh) in meshes.iter().enumerate() {
        let ok = |c: &[&StoredPoint]| -> Vec<(f64, String, usize, f64, f64)> {
            c.iter()
                .filter(|p| p.ok)
                .filter_map(|p| p.meshes.get(k).map(|m| (p.value, m.regime.clone(), m.period, m.gd_min, m.gd_max)))
                .collect()
        };
        let (u, d) = (ok(&up), ok(&down));
        let all: Vec<&(f64, String, usize, f64, f64)> = u.iter().chain(&d).collect();
        if all.is_empty() {
            continue;
        }
        let lo = all.iter().map(|s| s.3).fold(f64::INFINITY, f64::min);
        let hi = all.iter().map(|s| s.4).fold(f64::NEG_INFINITY, f64::max);
        // The main chain: up where it ran, else down.
        let (main, name) = if u.is_empty() { (&d, "down") } else { (&u, "up") };
        let regimes = runs(&main.iter().map(|s| (s.0, s.1.clone())).collect::<Vec<_>>());
        // Interruption and inverse mesh both lose contact: their neighbouring runs are one span.
        let contact = runs(&main.iter().map(|s| (s.0, s.1 == "constant")).collect::<Vec<_>>());
        let losing: Vec<String> = contact.iter().filter(|r| !r.0).map(|r| span(r.1, r.2, unit)).collect();
        if losing.is_empty() {
            out.push(format!(
                "{mesh} stays in constant mesh over the whole range ({name} sweep); GD between {lo:.2} and {hi:.2} µm.",
                lo = lo * 1e6,
                hi = hi * 1e6
            ));
        } else {
            out.push(format!(
                "{mesh} loses contact ({name} sweep) {}; GD between {:.2} and {:.2} µm (boundaries to within the grid \
                 step {step}).",
                losing.join(", "),
                lo * 1e6,
                hi * 1e6
            ));
        }
        let regime_text: Vec<String> =
            regimes.iter().map(|r| format!("{} {}", regime_words(&r.0), span(r.1, r.2, unit))).collect();
        out.push(format!("{mesh} regimes ({name}): {}.", regime_text.join("; ")));
        let periods = runs(&main.iter().map(|s| (s.0, s.2)).collect::<Vec<_>>());
        let period_text: Vec<String> =
            periods.iter().map(|r| format!("{} {}", period_words(r.0), span(r.1, r.2, unit))).collect();
        out.push(format!("{mesh} periods ({name}, in excitation periods): {}.", period_text.join("; ")));
        // Where the strict period finds nothing, what the cluster period reads (blurred
        // Poincaré points: the reference gearbox's rollers, docs/sweeps.md "Cluster period").
        let main_points = if u.is_empty() { &down } else { &up };
        let clusters: Vec<(f64, usize)> = main_points
            .iter()
            .filter(|p| p.ok)
            .filter_map(|p| p.meshes.get(k).filter(|m| m.period == 0).map(|m| (p.value, m.cluster_period)))
            .collect();
        if clusters.iter().any(|c| c.1 > 0) {
            let text: Vec<String> = runs(&clusters)
                .iter()
                .map(|r| match r.0 {
                    0 => format!("none {}", span(r.1, r.2, unit)),
                    c => format!("≈{c} {}", span(r.1, r.2, unit)),
                })
                .collect();
            out.push(format!(
                "{mesh} cluster periods where no strict period is found ({name}; Poincaré points blurred, \
                 docs/sweeps.md): {}.",
                text.join("; ")
            ));
        }
        // Period doubling: a step from period n to 2n between neighbouring points.
        let doublings: Vec<String> = main
            .windows(2)
            .filter(|w| w[0].2 > 0 && w[1].2 == 2 * w[0].2)
            .map(|w| format!("{}→{} between {} and {}", w[0].2, w[1].2, readable(w[0].0), with_unit(w[1].0, unit)))
            .collect();
        if !doublings.is_empty() {
            out.push(format!("{mesh} period doubles ({name}): {}.", doublings.join(", ")));
        }
        if !u.is_empty() && !d.is_empty() {
            let differ: Vec<String> = u
                .iter()
                .filter_map(|a| {
                    let b = d.iter().find(|b| (b.0 - a.0).abs() <= 1e-9 * a.0.abs().max(1e-300))?;
                    (a.1 != b.1 || a.2 != b.2).then(|| {
                        let what = if a.1 != b.1 {
                            format!("{} up, {} down", regime_words(&a.1), regime_words(&b.1))
                        } else {
                            format!("{} up, {} down", period_words(a.2), period_words(b.2))
                        };
                        format!("{} ({what})", with_unit(a.0, unit))
                    })
                })
                .collect();
            if differ.is_empty() {
                out.push(format!(
                    "{mesh}: up and down sweeps agree in regime and period at every point: no hysteresis at this grid."
                ));
            } else {
                out.push(format!(
                    "{mesh}: up and down sweeps differ at {} of {} points (hysteresis or coexisting attractors): {}.",
                    differ.len(),
                    u.len(),
                    differ.join(", ")
                ));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use gearvib::sweep::store::StoredMesh;

    fn point(direction: &str, value: f64, regime: &str, period: usize) -> StoredPoint {
        StoredPoint {
            row: 0,
            direction: direction.into(),
            step: 0,
            value,
            ok: true,
            error: None,
            meshes: vec![StoredMesh {
                gd_max: 8e-6,
                gd_min: if regime == "constant" { 1e-6 } else { -2e-6 },
                regime: regime.into(),
                period,
                cluster_period: period,
                cluster_spread: Some(0.0),
                window: None,
                subharmonics: None,
                f_mesh_hz: 1.0,
                extrema: vec![],
                poincare: vec![],
            }],
            drive_period: period,
            drive_spread: Some(0.0),
            drive_mesh_periods: 1,
            drive_samples: 0,
            bearing_min_loaded: vec![],
            transient_periods: 0,
            settled: true,
            settled_by: None,
            steps: 0,
            rhs_evaluations: 0,
            rejected_steps: 0,
            wall_seconds: 0.0,
            end_periods: None,
            end_state: None,
            end_tangent: None,
            lyapunov: None,
        }
    }

    #[test]
    fn cluster_periods_are_read_only_where_the_strict_period_is_missing() {
        let blurred = |value: f64, cluster: usize| {
            let mut p = point("up", value, "interruption", 0);
            p.meshes[0].cluster_period = cluster;
            p
        };
        let points = [blurred(2400.0, 0), blurred(2500.0, 2), blurred(2550.0, 2), point("up", 2600.0, "constant", 1)];
        let f = sweep_findings(&points, &["G1".into()], "rpm", 50.0);
        let line = f.iter().find(|l| l.contains("cluster periods")).expect("a cluster-period finding");
        assert!(line.contains("none at 2400 rpm") && line.contains("≈2 2500–2550 rpm"), "{line}");
        assert!(!line.contains("2600"), "a point with a strict period is read by the strict test: {line}");
        // Nothing to add where no cluster period is found.
        let f = sweep_findings(&[blurred(2400.0, 0)], &["G1".into()], "rpm", 50.0);
        assert!(!f.iter().any(|l| l.contains("cluster periods")), "{f:?}");
    }

    #[test]
    fn the_drive_section_is_read_only_from_records_of_enough_revolutions() {
        let at = |direction: &str, value: f64, drive: usize, samples: usize| {
            let mut p = point(direction, value, "interruption", 0);
            p.drive_period = drive;
            p.drive_mesh_periods = 23;
            p.drive_samples = samples;
            p
        };
        let up = [(2250.0, 0), (2275.0, 4), (2300.0, 4), (2350.0, 0), (2500.0, 2), (2525.0, 2)];
        let mut points: Vec<StoredPoint> = up.iter().map(|&(v, d)| at("up", v, d, 16)).collect();
        points.extend(up.iter().map(|&(v, _)| at("down", v, 0, 16)));
        let line = drive_findings(&points, "rpm").expect("a drive-section finding");
        assert!(line.contains("23 mesh periods of G1") && line.contains("16 or more revolutions"), "{line}");
        assert!(line.contains("a 4-revolution cycle 2275–2300 rpm, a 2-revolution cycle 2500–2525 rpm (up;"), "{line}");
        assert!(line.contains("no drive period at any point (down)"), "{line}");
        // Records of under 8 revolutions, or a drive without a drive period: no reading.
        points[3].drive_samples = DRIVE_SECTION_SAMPLES - 1;
        assert_eq!(drive_findings(&points, "rpm"), None);
        points[3].drive_samples = 16;
        points[0].drive_mesh_periods = 0;
        assert_eq!(drive_findings(&points, "rpm"), None);
    }

    #[test]
    fn runs_group_neighbours_only() {
        let r = runs(&[(1.0, 'a'), (2.0, 'a'), (3.0, 'b'), (4.0, 'a')]);
        assert_eq!(r, vec![('a', 1.0, 2.0, 2), ('b', 3.0, 3.0, 1), ('a', 4.0, 4.0, 1)]);
    }

    /// A made-up sweep whose answer is known: G1 loses contact at 20 and 30 (up), the down
    /// sweep keeps constant mesh at 20 (hysteresis at one point), the period doubles 1→2 between
    /// 10 and 20.
    #[test]
    fn findings_name_the_ranges_of_the_table() {
        let mut points = vec![
            point("up", 10.0, "constant", 1),
            point("up", 20.0, "interruption", 2),
            point("up", 30.0, "inverse", 2),
            point("up", 40.0, "constant", 1),
        ];
        points.extend([
            point("down", 40.0, "constant", 1),
            point("down", 30.0, "inverse", 2),
            point("down", 20.0, "constant", 2),
            point("down", 10.0, "constant", 1),
        ]);
        let f = sweep_findings(&points, &["G1".into()], "rpm", 10.0);
        let text = f.join("\n");
        assert!(text.contains("G1 loses contact (up sweep) 20–30 rpm; GD between -2.00 and 8.00 µm"), "{text}");
        assert!(
            text.contains("constant mesh at 10 rpm; mesh interruption at 20 rpm; inverse mesh at 30 rpm"),
            "{text}"
        );
        assert!(text.contains("1→2 between 10 and 20 rpm"), "{text}");
        assert!(text.contains("differ at 1 of 4 points"), "{text}");
        assert!(text.contains("20 rpm (mesh interruption up, constant mesh down)"), "{text}");
        // Without a down sweep no hysteresis sentence; all constant: "stays in constant mesh".
        let f = sweep_findings(&points[..1], &["G1".into()], "", 0.1);
        assert!(f[0].starts_with("G1 stays in constant mesh"), "{f:?}");
        assert!(!f.join(" ").contains("hysteresis"));
    }
}
