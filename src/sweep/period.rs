//! The period of a stroboscopic sequence: how many distinct Poincaré points an attractor has.

use crate::simulate::StroboscopicSample;

/// The smallest P ≤ `max_period` for which the samples repeat with period P over the whole
/// sequence — `|s_{k+P} − s_k|` within `tolerance·scale` in GD and `tolerance·scale·Ω` in
/// dGD/dt for every k —, or `None` (aperiodic, or a period above the limit). The sequence
/// must hold at least 2P samples for P to be tested, so that every Poincaré point is seen
/// twice.
///
/// `scale` (m) is the size of the motion (the GD range of the window plus the backlash): a
/// period-1 orbit has no spread in its samples to measure them by, so the spread cannot be
/// the yardstick. `omega` (rad/s) turns it into a rate.
pub fn stroboscopic_period(
    samples: &[StroboscopicSample],
    max_period: usize,
    tolerance: f64,
    scale: f64,
    omega: f64,
) -> Option<usize> {
    let (tol_gd, tol_rate) = (tolerance * scale, tolerance * scale * omega);
    (1..=max_period).take_while(|p| 2 * p <= samples.len()).find(|&p| {
        samples
            .iter()
            .zip(&samples[p..])
            .all(|(a, b)| (a.gd - b.gd).abs() <= tol_gd && (a.gd_rate - b.gd_rate).abs() <= tol_rate)
    })
}

/// Clusters must lie at least this many times their largest diameter apart (single-linkage
/// gap ≥ factor × diameter) to count as distinct Poincaré points. At 1 two clusters could
/// touch a third one's span and banded chaos next to a band merging (bands wider than their
/// gaps) would read as periodic; at 2 the clusters of a diagram read as separate dots, and a
/// noisy period-P orbit with a spread of ε·scale is resolved once its points are 3ε apart.
pub const CLUSTER_SEPARATION: f64 = 2.0;
/// Largest cluster diameter, relative to the motion's scale (GD range plus backlash), that
/// still counts as one Poincaré point. The reference gearbox's quasi-periodic forcing by its
/// rolling bearings (roller passing incommensurate with the mesh) leaves a spread of
/// 0.003–0.02 of the scale on G1's period-1/-4 points (docs/reference-gearbox.md), whereas its
/// chaotic clouds span 0.1 and more; 0.05 lies between, and a dot of 5 % of the axis is what a
/// reader of a bifurcation diagram still takes for one point.
pub const CLUSTER_MAX_SPREAD: f64 = 0.05;

/// The cluster reading of a stroboscopic sequence ([`cluster_period`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClusterReading {
    /// Number of clusters the samples visit in a fixed cyclic order, `None` if none fits.
    pub period: Option<usize>,
    /// Largest cluster diameter over the scale for the period found; without one, the
    /// diameter of the whole sample set over the scale (the cloud's size). NaN without samples.
    pub spread: f64,
}

/// The period a reader of a bifurcation diagram would see: the samples (GD over `scale`,
/// dGD/dt over `scale·omega`) are grouped by single linkage (the minimum spanning tree cut at
/// its `c − 1` longest edges gives `c` clusters), and `c` is accepted when the cluster labels
/// repeat with period `c` over the whole sequence (each cluster once per cycle, the sequence
/// at least two cycles long), the clusters are well separated (smallest gap ≥ `separation` ×
/// largest diameter, gap > 0) and no cluster is wider than `max_spread`. The largest accepted
/// `c ≤ max_period` wins: a resolved splitting (just past a doubling) beats the coarser
/// reading that lumps its two halves together. Unlike [`stroboscopic_period`] it tolerates a
/// small spread of each point — noise from an incommensurate excitation, a slow transient —
/// and reports it; it cannot tell a noisy orbit from narrow chaotic bands (the Lyapunov
/// exponent does).
pub fn cluster_period(
    samples: &[StroboscopicSample],
    max_period: usize,
    scale: f64,
    omega: f64,
    separation: f64,
    max_spread: f64,
) -> ClusterReading {
    if samples.is_empty() || !(scale > 0.0 && omega > 0.0) {
        return ClusterReading { period: None, spread: f64::NAN };
    }
    let points: Vec<[f64; 2]> = samples.iter().map(|s| [s.gd / scale, s.gd_rate / (scale * omega)]).collect();
    cluster_period_of(&points, max_period, separation, max_spread)
}

/// [`cluster_period`] on points already made dimensionless, of any dimension: the drive
/// period ([`drive_period`]) clusters the states of all meshes at once.
pub fn cluster_period_of<P: AsRef<[f64]>>(
    pts: &[P],
    max_period: usize,
    separation: f64,
    max_spread: f64,
) -> ClusterReading {
    let n = pts.len();
    if n == 0 {
        return ClusterReading { period: None, spread: f64::NAN };
    }
    let dist = |i: usize, j: usize| {
        pts[i].as_ref().iter().zip(pts[j].as_ref()).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt()
    };
    // Prim's minimum spanning tree, O(n²): a few hundred to a few thousand samples.
    let mut edges: Vec<(f64, usize, usize)> = Vec::with_capacity(n.saturating_sub(1));
    let mut best: Vec<(f64, usize)> = (0..n).map(|j| (dist(0, j), 0)).collect();
    let mut in_tree = vec![false; n];
    in_tree[0] = true;
    for _ in 1..n {
        let Some(j) = (0..n).filter(|&j| !in_tree[j]).min_by(|&a, &b| best[a].0.total_cmp(&best[b].0)) else { break };
        in_tree[j] = true;
        edges.push((best[j].0, best[j].1, j));
        for k in (0..n).filter(|&k| !in_tree[k]) {
            let d = dist(j, k);
            if d < best[k].0 {
                best[k] = (d, j);
            }
        }
    }
    edges.sort_by(|a, b| b.0.total_cmp(&a.0));
    let diameter = |labels: &[usize], c: usize| {
        let mut d = vec![0.0f64; c];
        for i in 0..n {
            for j in i + 1..n {
                if labels[i] == labels[j] {
                    d[labels[i]] = d[labels[i]].max(dist(i, j));
                }
            }
        }
        d.into_iter().fold(0.0, f64::max)
    };
    let whole = diameter(&vec![0; n], 1);
    for c in (1..=max_period.min(n / 2)).rev() {
        let labels = components(n, &edges[c - 1..], c);
        let Some(labels) = labels else { continue };
        if !(0..n - c).all(|k| labels[k + c] == labels[k]) {
            continue;
        }
        let d = if c == 1 { whole } else { diameter(&labels, c) };
        let gap = if c == 1 { f64::INFINITY } else { edges[c - 2].0 };
        if gap > 0.0 && gap >= separation * d && d <= max_spread {
            return ClusterReading { period: Some(c), spread: d };
        }
    }
    ClusterReading { period: None, spread: whole }
}

/// One mesh's stroboscopic samples as [`drive_period`] reads them.
pub struct MeshSamples<'a> {
    /// Samples at the multiples t = kT of the mesh's own period T.
    pub samples: &'a [StroboscopicSample],
    /// Its period T, s.
    pub period: f64,
    /// The size of its motion (GD range plus backlash), m.
    pub scale: f64,
    /// Its periods in one drive period.
    pub per_drive_period: usize,
}

/// The drive period's cluster reading ([`drive_period`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveReading {
    /// Period in drive periods (1, 2, 4, …), `None` if none fits.
    pub period: Option<usize>,
    /// Largest cluster diameter (or the whole set's, without a period), relative to the
    /// meshes' scales; NaN with fewer than two samples.
    pub spread: f64,
    /// Drive-period samples in the window (the instants at which every mesh has a sample).
    pub samples: usize,
    /// Periods of the first mesh in one drive period (0: no reading).
    pub mesh_periods: usize,
}

impl DriveReading {
    /// No reading: no drive period, or no samples at it.
    pub const NONE: DriveReading = DriveReading { period: None, spread: f64::NAN, samples: 0, mesh_periods: 0 };
}

/// Periods of a mesh of period `period` (s) in one drive period of `drive_mesh_periods`
/// periods `first` (s) of the first mesh: what [`MeshSamples::per_drive_period`] holds.
pub fn periods_per_drive_period(drive_mesh_periods: usize, first: f64, period: f64) -> usize {
    (drive_mesh_periods as f64 * first / period).round() as usize
}

/// The drive cycle a stroboscopic sample at `t` (s) of a mesh of period `period` (s) belongs
/// to, if it lies on the drive's section (t a multiple of `per_drive_period` mesh periods);
/// `None` otherwise, and always with `per_drive_period` 0.
pub fn drive_cycle(t: f64, period: f64, per_drive_period: usize) -> Option<i64> {
    let n = per_drive_period as i64;
    let j = (t / period).round() as i64;
    (n > 0 && j.rem_euclid(n) == 0).then(|| j.div_euclid(n))
}

/// The period of the whole drive on its true Poincaré section. With several meshes of
/// different tooth numbers the stroboscopic samples of one mesh are not a Poincaré map: the
/// other meshes' excitations are at another phase at every sample, so a periodic motion of the
/// drive shows up as a set of points that a cluster reading only resolves where it happens to
/// be compact. The gear excitation as a whole repeats after the drive period, the smallest
/// whole number of every mesh's period (one revolution of the driving shaft when its pinions
/// have 23 and 30 teeth). Sampling every mesh at the multiples of that period and clustering
/// the combined state (GD over its scale and dGD/dt over scale·Ω, per mesh) gives the period
/// in drive periods, still blurred by what is not periodic with the gears (roller passing of
/// rolling bearings), as [`cluster_period`] is.
pub fn drive_period(meshes: &[MeshSamples], max_period: usize, separation: f64, max_spread: f64) -> DriveReading {
    let none = DriveReading::NONE;
    if meshes.is_empty() || meshes.iter().any(|m| !(m.scale > 0.0 && m.period > 0.0) || m.per_drive_period == 0) {
        return none;
    }
    // Drive cycle index → the combined dimensionless state, filled mesh by mesh.
    let dim = 2 * meshes.len();
    let mut cycles: std::collections::BTreeMap<i64, (usize, Vec<f64>)> = std::collections::BTreeMap::new();
    for (k, m) in meshes.iter().enumerate() {
        let omega = 2.0 * std::f64::consts::PI / m.period;
        for s in m.samples {
            let Some(cycle) = drive_cycle(s.t, m.period, m.per_drive_period) else { continue };
            let entry = cycles.entry(cycle).or_insert_with(|| (0, vec![0.0; dim]));
            entry.0 += 1;
            entry.1[2 * k] = s.gd / m.scale;
            entry.1[2 * k + 1] = s.gd_rate / (m.scale * omega);
        }
    }
    // Only instants at which every mesh was sampled, in time order (a window's first or last
    // instant can miss a mesh whose samples start just after it).
    let points: Vec<Vec<f64>> = cycles.into_values().filter(|(c, _)| *c == meshes.len()).map(|(_, p)| p).collect();
    // One sample has no spread to speak of and no period to read (a period needs two cycles).
    if points.len() < 2 {
        return DriveReading { samples: points.len(), mesh_periods: meshes[0].per_drive_period, ..none };
    }
    let c = cluster_period_of(&points, max_period, separation, max_spread);
    DriveReading { period: c.period, spread: c.spread, samples: points.len(), mesh_periods: meshes[0].per_drive_period }
}

/// Orders m of the drive section's subharmonics ([`section_subharmonics`]): the components at
/// 1/2, 1/4, 1/8 and 1/16 of the drive frequency, which the first four period doublings of a
/// drive-periodic motion switch on one after the other.
pub const SUBHARMONIC_ORDERS: [usize; 4] = [2, 4, 8, 16];

/// GD's amplitudes at the [`SUBHARMONIC_ORDERS`], m.
pub type Subharmonics = [f64; 4];

/// GD's subharmonic amplitudes on the drive section, m: of one mesh's samples once per drive
/// period `s_k` (k the drive cycle), `|mean_k (s_k − s̄) e^{−2πik/m}|` for m = 2 (half the
/// peak-to-peak of the alternation of a period-2 motion) and twice that for m = 4, 8 (the
/// amplitude of the component at 1/m of the drive frequency for m ≥ 4), over the last multiple
/// of 16 samples (so that the orders are orthogonal); NaN with fewer than 16.
///
/// Why: a period doubling switches on the component at half the previous period's frequency,
/// whose amplitude grows as √(p − p*) past the doubling, while what is not periodic with the
/// drive (the roller passing of rolling bearings) averages out of it over the window instead
/// of blurring it — the cluster readings need the splitting to exceed that blur, this needs
/// only that the blur is not itself at 1/m of the drive frequency. A period-P motion has no
/// component at orders that do not divide P; a motion whose period is a multiple of 16 (or
/// aperiodic) has all three.
pub fn section_subharmonics(mesh: &MeshSamples) -> Subharmonics {
    let nan = [f64::NAN; 4];
    if mesh.period.is_nan() || mesh.period <= 0.0 || mesh.per_drive_period == 0 {
        return nan;
    }
    let on: Vec<(i64, f64)> = mesh
        .samples
        .iter()
        .filter_map(|s| drive_cycle(s.t, mesh.period, mesh.per_drive_period).map(|c| (c, s.gd)))
        .collect();
    let n = on.len() / 16 * 16;
    if n == 0 {
        return nan;
    }
    let used = &on[on.len() - n..];
    let mean = used.iter().map(|s| s.1).sum::<f64>() / n as f64;
    SUBHARMONIC_ORDERS.map(|m| {
        let (mut re, mut im) = (0.0, 0.0);
        for &(k, gd) in used {
            let phase = -2.0 * std::f64::consts::PI * (k.rem_euclid(m as i64)) as f64 / m as f64;
            re += (gd - mean) * phase.cos();
            im += (gd - mean) * phase.sin();
        }
        let c = re.hypot(im) / n as f64;
        if m == 2 {
            c
        } else {
            2.0 * c
        }
    })
}

/// Labels `0..c` of the components of the forest `edges` over `n` vertices, numbered in
/// order of first appearance, or `None` if it does not have exactly `c` components.
fn components(n: usize, edges: &[(f64, usize, usize)], c: usize) -> Option<Vec<usize>> {
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for &(_, a, b) in edges {
        let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
        parent[ra] = rb;
    }
    let mut id = vec![usize::MAX; n];
    let mut labels = vec![0; n];
    let mut next = 0;
    for i in 0..n {
        let r = root(&mut parent, i);
        if id[r] == usize::MAX {
            id[r] = next;
            next += 1;
        }
        labels[i] = id[r];
    }
    (next == c).then_some(labels)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mesh of period 1 s sampled every period, 3 periods per drive period, GD `gd(k)` at
    /// the drive cycles k and junk between them.
    fn section_of(gd: impl Fn(i64) -> f64, cycles: i64) -> Vec<StroboscopicSample> {
        (0..3 * cycles)
            .map(|j| StroboscopicSample { t: j as f64, gd: if j % 3 == 0 { gd(j / 3) } else { 9.0 }, gd_rate: 0.0 })
            .collect()
    }

    fn subharmonics_of(samples: &[StroboscopicSample]) -> Subharmonics {
        section_subharmonics(&MeshSamples { samples, period: 1.0, scale: 1.0, per_drive_period: 3 })
    }

    #[test]
    fn subharmonics_read_the_alternations_of_each_period_and_average_out_what_is_not_periodic() {
        use std::f64::consts::PI;
        let close = |a: f64, b: f64, tol: f64| assert!((a - b).abs() <= tol, "{a} against {b}");
        // Period 1 plus an incommensurate "roller" line of amplitude 0.3 at f = √2 − 1 cycles per
        // drive period, 0.086 from the nearest order (1/2): no subharmonic beyond the line's leak
        // over 64 cycles, at most 0.3/(64·|sin(π(f ∓ 1/m))|) ≤ 0.01 here. A line at 1/m itself
        // would read as that subharmonic: the reading cannot tell them apart.
        let roller = |k: i64| 0.3 * (2.0 * PI * (2f64.sqrt() - 1.0) * k as f64).sin();
        let a = subharmonics_of(&section_of(|k| 5.0 + roller(k), 64));
        assert!(a.iter().all(|&v| v < 0.02), "{a:?}");
        // Period 2 with a splitting of ±0.2 (below the roller's blur): A2 = 0.2, the others 0.
        let a = subharmonics_of(&section_of(|k| 5.0 + 0.2 * (-1f64).powi(k as i32) + roller(k), 64));
        close(a[0], 0.2, 0.02);
        assert!(a[1..].iter().all(|&v| v < 0.02), "{a:?}");
        // Period 4: a component at 1/4 of amplitude 0.5 on top, phase arbitrary.
        let four = |k: i64| 0.2 * (-1f64).powi(k as i32) + 0.5 * (PI * k as f64 / 2.0 + 0.7).cos();
        let a = subharmonics_of(&section_of(|k| four(k) + roller(k), 64));
        close(a[0], 0.2, 0.02);
        close(a[1], 0.5, 0.02);
        assert!(a[2] < 0.02 && a[3] < 0.02, "{a:?}");
        // Period 8 and 16: the 1/8 and 1/16 components too, exact over 16 cycles.
        let sixteen = |k: i64| four(k) + 0.1 * (PI * k as f64 / 4.0).sin() + 0.03 * (PI * k as f64 / 8.0).cos();
        let a = subharmonics_of(&section_of(sixteen, 16));
        close(a[2], 0.1, 1e-12);
        close(a[3], 0.03, 1e-12);
        // The last multiple of 16 cycles is used (the first 5 of 37 are left out); under 16
        // there is no reading.
        assert!(subharmonics_of(&section_of(|k| k as f64, 15)).iter().all(|v| v.is_nan()));
        let a = subharmonics_of(&section_of(|k| if k < 5 { 9.0 } else { 0.2 * (-1f64).powi(k as i32) }, 37));
        close(a[0], 0.2, 1e-12);
    }

    fn samples(values: impl Iterator<Item = f64>) -> Vec<StroboscopicSample> {
        values.enumerate().map(|(k, v)| StroboscopicSample { t: k as f64, gd: v, gd_rate: -v }).collect()
    }

    #[test]
    fn periods_of_the_logistic_map_cascade() {
        // x → r x (1 − x): period 1, 2, 4, 8 for r = 2.8, 3.2, 3.5, 3.55, chaos at 3.9. After
        // 10⁴ iterations the cycles are converged to round-off, far inside 1e-9.
        for (r, expected) in [(2.8, Some(1)), (3.2, Some(2)), (3.5, Some(4)), (3.55, Some(8)), (3.9, None)] {
            let mut x = 0.3;
            for _ in 0..10_000 {
                x = r * x * (1.0 - x);
            }
            let s = samples((0..64).map(|_| {
                x = r * x * (1.0 - x);
                x
            }));
            assert_eq!(stroboscopic_period(&s, 32, 1e-9, 1.0, 1.0), expected, "r = {r}");
        }
    }

    #[test]
    fn a_period_needs_two_full_cycles_and_respects_the_limit() {
        let three = samples((0..5).map(|k| (k % 3) as f64));
        assert_eq!(stroboscopic_period(&three, 32, 1e-9, 1.0, 1.0), None, "5 samples cannot show period 3 twice");
        let three = samples((0..6).map(|k| (k % 3) as f64));
        assert_eq!(stroboscopic_period(&three, 32, 1e-9, 1.0, 1.0), Some(3));
        assert_eq!(stroboscopic_period(&three, 2, 1e-9, 1.0, 1.0), None);
        // The tolerance is relative to the scale, and the rate is compared too.
        let mut near = samples((0..8).map(|k| 1.0 + 1e-7 * (k % 2) as f64));
        assert_eq!(stroboscopic_period(&near, 32, 1e-6, 1.0, 1.0), Some(1));
        assert_eq!(stroboscopic_period(&near, 32, 1e-8, 1.0, 1.0), Some(2));
        near[3].gd_rate += 1.0;
        assert_eq!(stroboscopic_period(&near, 32, 1e-6, 1.0, 1.0), None);
    }

    /// The logistic map's attractor plus uniform noise of amplitude `noise`, 128 samples.
    fn noisy_logistic(r: f64, noise: f64) -> Vec<StroboscopicSample> {
        let mut x = 0.3;
        for _ in 0..10_000 {
            x = r * x * (1.0 - x);
        }
        // A small deterministic pseudo-random sequence (no dependency): an LCG in [−1, 1).
        let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
        let mut uniform = move || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        samples((0..128).map(|_| {
            x = r * x * (1.0 - x);
            x + noise * uniform()
        }))
    }

    #[test]
    fn clusters_of_the_noisy_logistic_map() {
        let read = |s: &[StroboscopicSample]| cluster_period(s, 32, 1.0, 1.0, CLUSTER_SEPARATION, CLUSTER_MAX_SPREAD);
        // Period 1, 2, 4 with noise 1e-3 (the rate is −x here, so a cluster is at most
        // √2 · 2e-3 = 2.8e-3 across): the strict test sees nothing, the clusters the period.
        // The period-4 cycle at r = 3.5 (0.3828, 0.8269, 0.5009, 0.8750) has its closest points
        // 0.048 apart in x (√2 × 0.048 = 0.068 in the plane), far above 2 × 2.8e-3.
        for (r, p) in [(2.8, 1), (3.2, 2), (3.5, 4)] {
            let s = noisy_logistic(r, 1e-3);
            assert_eq!(stroboscopic_period(&s, 32, 1e-4, 1.0, 1.0), None, "r = {r}: the noise hides the strict period");
            let c = read(&s);
            assert_eq!(c.period, Some(p), "r = {r}");
            assert!(c.spread > 0.0 && c.spread <= 2.0 * 2f64.sqrt() * 1e-3, "r = {r}: spread {}", c.spread);
        }
        // Without noise the cluster period is the strict one, with no spread.
        let exact = noisy_logistic(3.5, 0.0);
        assert_eq!(read(&exact), ClusterReading { period: Some(4), spread: 0.0 });
        // Chaos (r = 3.9: one cloud over most of [0, 1]) has no cluster period; its spread is
        // the cloud's size.
        let c = read(&noisy_logistic(3.9, 0.0));
        assert_eq!(c.period, None);
        assert!(c.spread > 0.5, "spread {}", c.spread);
        // Noise larger than the gaps: period 4 at r = 3.5 with noise 0.05 merges the points
        // 0.8269 and 0.8750 (and the rest is then too wide for the limit); period 2 at r = 3.2 (points 0.513 and 0.800)
        // with noise 0.2 merges everything into one cloud wider than the limit.
        assert_eq!(read(&noisy_logistic(3.5, 0.05)).period, None);
        assert_eq!(read(&noisy_logistic(3.2, 0.2)).period, None);
        // The separation is what decides: period 2 (0.5130, 0.7995) with noise 0.03 has
        // clusters at most √2 · 0.06 = 0.085 across and at least √2 · (0.2865 − 0.06) = 0.32
        // apart: accepted at factor 2, refused at factor 5 (and the whole set, √2 · 0.35 =
        // 0.49 across, is too wide for one cluster at a limit of 0.2).
        let s = noisy_logistic(3.2, 0.03);
        assert_eq!(cluster_period(&s, 32, 1.0, 1.0, 2.0, 0.2).period, Some(2));
        assert_eq!(cluster_period(&s, 32, 1.0, 1.0, 5.0, 0.2).period, None);
    }

    #[test]
    fn a_cluster_period_needs_two_cycles_and_a_fixed_order() {
        let read = |s: &[StroboscopicSample], max| cluster_period(s, max, 1.0, 1.0, CLUSTER_SEPARATION, 0.05);
        let three = samples((0..5).map(|k| (k % 3) as f64 * 0.3));
        assert_eq!(read(&three, 32).period, None, "5 samples cannot show period 3 twice");
        let three = samples((0..6).map(|k| (k % 3) as f64 * 0.3));
        assert_eq!(read(&three, 32).period, Some(3));
        assert_eq!(read(&three, 2).period, None);
        // Two well-separated clusters visited in no fixed order are no period.
        let order = [0, 1, 1, 0, 1, 0, 0, 1, 0, 1, 1, 1, 0, 0, 1, 0];
        assert_eq!(read(&samples(order.iter().map(|&k| k as f64 * 0.3)), 32).period, None);
        let empty = read(&[], 32);
        assert!(empty.period.is_none() && empty.spread.is_nan());
    }

    /// Two meshes with periods 1 and 23/30 (the reference gearbox's 23- and 30-tooth pinions on
    /// one shaft): one drive period is 23 periods of the first mesh and 30 of the second.
    /// `motion(t)` gives both meshes' GD; `noise` is added per sample (deterministic).
    fn two_meshes(motion: impl Fn(f64) -> [f64; 2], cycles: usize, noise: f64) -> [Vec<StroboscopicSample>; 2] {
        let periods = [1.0, 23.0 / 30.0];
        let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut uniform = move || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        let mut out = [Vec::new(), Vec::new()];
        for (k, per) in [23, 30].into_iter().enumerate() {
            for j in 0..cycles * per {
                let t = j as f64 * periods[k];
                let gd = motion(t)[k] + noise * uniform();
                out[k].push(StroboscopicSample { t, gd, gd_rate: 0.0 });
            }
        }
        out
    }

    fn read_drive(s: &[Vec<StroboscopicSample>; 2]) -> DriveReading {
        let meshes = [
            MeshSamples { samples: &s[0], period: 1.0, scale: 1.0, per_drive_period: 23 },
            MeshSamples { samples: &s[1], period: 23.0 / 30.0, scale: 1.0, per_drive_period: 30 },
        ];
        drive_period(&meshes, 32, CLUSTER_SEPARATION, CLUSTER_MAX_SPREAD)
    }

    #[test]
    fn the_drive_period_reads_the_whole_drive_once_per_common_period() {
        use std::f64::consts::PI;
        // A motion with period 2 drive periods (46 of the first mesh): each mesh responds at its
        // own mesh frequency, plus a subharmonic of half the drive frequency. One mesh's
        // samples are 46 distinct points (above the limit of 32), the drive's samples 2.
        let motion = |t: f64| {
            let sub = 0.2 * (PI * t / 23.0).cos();
            [0.3 * (2.0 * PI * t).sin() + sub, 0.3 * (2.0 * PI * t * 30.0 / 23.0).cos() - sub]
        };
        let s = two_meshes(motion, 12, 1e-3);
        let d = read_drive(&s);
        assert_eq!(d.samples, 12);
        assert_eq!(d.period, Some(2));
        assert!(d.spread > 0.0 && d.spread <= 2.0 * 2f64.sqrt() * 1e-3, "spread {}", d.spread);
        assert_eq!(cluster_period(&s[0], 32, 1.0, 1.0, CLUSTER_SEPARATION, CLUSTER_MAX_SPREAD).period, None);
        // Period 1 and period 4 drive periods.
        let one = |t: f64| [(2.0 * PI * t).sin(), (2.0 * PI * t * 30.0 / 23.0).sin()];
        assert_eq!(read_drive(&two_meshes(one, 8, 1e-3)).period, Some(1));
        let four = |t: f64| {
            let sub = 0.1 * (PI * t / 46.0 + 0.7).cos() + 0.2 * (PI * t / 23.0 + 0.5).cos();
            [(2.0 * PI * t).sin() + sub, sub]
        };
        assert_eq!(read_drive(&two_meshes(four, 16, 1e-3)).period, Some(4));
        // A period of 4 needs two cycles of it: eight drive periods, not seven.
        assert_eq!(read_drive(&two_meshes(four, 8, 1e-3)).period, Some(4));
        assert_eq!(read_drive(&two_meshes(four, 7, 1e-3)).period, None);
        // A motion at an incommensurate frequency has no drive period.
        let drift = |t: f64| [(2.0 * PI * t * 0.1234567).sin(), 0.0];
        let d = read_drive(&two_meshes(drift, 40, 0.0));
        assert_eq!(d.period, None);
        assert!(d.spread > 0.5, "the cloud's size: {}", d.spread);
    }

    #[test]
    fn drive_samples_are_the_instants_every_mesh_was_sampled_at() {
        // The second mesh's samples start a third of a drive period later: its first drive
        // instant (t = 0) is missing, so the first cycle is dropped, not read half-empty.
        let one = |t: f64| [(2.0 * std::f64::consts::PI * t).sin(), 0.5];
        let mut s = two_meshes(one, 6, 0.0);
        s[1].retain(|x| x.t > 7.0);
        let d = read_drive(&s);
        assert_eq!(d.samples, 5);
        assert_eq!(d.period, Some(1));
        // One instant in common: no spread and no period; none, or a mesh without a drive
        // count: no reading.
        s[1].retain(|x| x.t > 100.0);
        let one = read_drive(&s);
        assert!(one.samples == 1 && one.period.is_none() && one.spread.is_nan(), "{one:?}");
        s[1].retain(|x| x.t > 1e9);
        assert_eq!(read_drive(&s).samples, 0);
        let meshes = [MeshSamples { samples: &s[0], period: 1.0, scale: 1.0, per_drive_period: 0 }];
        assert!(drive_period(&meshes, 32, CLUSTER_SEPARATION, CLUSTER_MAX_SPREAD).spread.is_nan());
    }
}
