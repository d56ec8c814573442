//! Resource limits decided before the work: estimates of the memory a request needs, checked
//! against a budget before anything large is allocated.
//!
//! The budget is process-wide: by default the available physical memory (`MemAvailable` of
//! `/proc/meminfo` on Linux, [`FALLBACK_BUDGET`] elsewhere), or what [`set_limit`] set (the
//! CLI's `--max-memory`). Every estimate counts only the large buffers (dense matrices, Krylov
//! bases, sparse factors, time courses), so it is a lower bound of what the process takes.

use crate::model::{BearingModel, HousingSource, Model};
use std::sync::Mutex;

/// The budget where the available memory cannot be read (not Linux): 8 GiB.
pub const FALLBACK_BUDGET: u64 = 8 << 30;

/// A request that would exceed the memory budget, refused before it allocates.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{what} would need about {} of memory, but {}{}", size(*.needed), .limit, .hint)]
pub struct ResourceError {
    /// What was asked for, e.g. "the dense matrices of shaft `rotor` (6006 DOF)".
    pub what: String,
    /// Estimated bytes.
    pub needed: u64,
    /// The budget and where it comes from, in words.
    pub limit: String,
    /// How to override the budget (empty where the caller has no way).
    pub hint: String,
}

#[derive(Debug, Clone, Copy)]
struct Setting {
    limit: Option<u64>,
    hint: Option<&'static str>,
}

static SETTING: Mutex<Setting> = Mutex::new(Setting { limit: None, hint: None });

/// Sets the budget for this process, in bytes (`None`: the available memory again), and how a
/// user overrides it (named in every refusal, e.g. `"--max-memory SIZE"`).
pub fn set_limit(limit: Option<u64>, hint: Option<&'static str>) {
    let mut s = SETTING.lock().unwrap_or_else(|e| e.into_inner());
    *s = Setting { limit, hint };
}

/// The budget in bytes and where it comes from, in words.
pub fn budget() -> (u64, String) {
    let s = *SETTING.lock().unwrap_or_else(|e| e.into_inner());
    match s.limit {
        Some(b) => (b, format!("the limit is {}", size(b))),
        None => match available_memory() {
            Some(b) => (b, format!("only {} are available (MemAvailable)", size(b))),
            None => (FALLBACK_BUDGET, format!("the default limit is {}", size(FALLBACK_BUDGET))),
        },
    }
}

/// Refuses `needed` bytes for `what` if they exceed the budget.
pub fn require(what: impl Into<String>, needed: u64) -> Result<(), ResourceError> {
    let (limit, words) = budget();
    if needed <= limit {
        return Ok(());
    }
    let hint = SETTING.lock().unwrap_or_else(|e| e.into_inner()).hint;
    Err(ResourceError {
        what: what.into(),
        needed,
        limit: words,
        hint: hint.map_or(String::new(), |h| format!("; {h} overrides the limit")),
    })
}

/// `MemAvailable` of `/proc/meminfo`, bytes (Linux only).
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kb.checked_mul(1024)
}

/// Parses a size: bytes (`1048576`), or a number with a binary suffix K, M, G, T (optionally
/// followed by `B` or `iB`: `512M`, `8G`, `1.5GiB`).
pub fn parse_size(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let upper = t.to_ascii_uppercase();
    let digits_end =
        upper.find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'E' || c == '+')).unwrap_or(upper.len());
    // An exponent "E" followed by a unit letter is not an exponent: "1E" is not valid anyway.
    let (number, unit) = upper.split_at(digits_end);
    let factor: f64 = match unit.trim() {
        "" | "B" => 1.0,
        "K" | "KB" | "KIB" => 1024.0,
        "M" | "MB" | "MIB" => 1024.0 * 1024.0,
        "G" | "GB" | "GIB" => 1024.0 * 1024.0 * 1024.0,
        "T" | "TB" | "TIB" => 1024.0f64.powi(4),
        u => return Err(format!("`{text}`: unknown unit `{u}` (use bytes or K, M, G, T)")),
    };
    let value: f64 = number.parse().map_err(|_| format!("`{text}` is not a size (e.g. 8G, 512M, 1048576)"))?;
    let bytes = value * factor;
    if !(1.0..1.8e19).contains(&bytes) {
        return Err(format!("`{text}`: a size must be at least 1 byte and below 16 EiB"));
    }
    Ok(bytes as u64)
}

/// Bytes in short form: `512 B`, `1.5 MiB`, `23.0 GiB`, `2.9e3 TiB`.
pub fn size(bytes: u64) -> String {
    let b = bytes as f64;
    const UNITS: [&str; 4] = ["KiB", "MiB", "GiB", "TiB"];
    if b < 1024.0 {
        return format!("{bytes} B");
    }
    let mut v = b;
    for (i, u) in UNITS.iter().enumerate() {
        v /= 1024.0;
        if v < 1024.0 || i == UNITS.len() - 1 {
            return if v < 10_000.0 { format!("{v:.1} {u}") } else { format!("{v:.1e} {u}") };
        }
    }
    unreachable!("the loop returns at its last unit")
}

/// f64 bytes to u64, saturating (estimates of absurd requests overflow u64).
fn bytes(x: f64) -> u64 {
    if x.is_finite() && x < u64::MAX as f64 {
        x.max(0.0).ceil() as u64
    } else {
        u64::MAX
    }
}

/// Memory of a dense subsystem of `n` DOF: M, B, G and K (4 n² f64).
pub fn dense_subsystem_bytes(n: usize) -> u64 {
    bytes(4.0 * (n as f64).powi(2) * 8.0)
}

/// Workspace of the dense shift-inverted eigenproblem of `n` DOF beyond the matrices: the
/// factor, the transformed matrix, its eigenvectors and the tridiagonal reduction (≈ 5 n² f64).
pub fn dense_eigen_bytes(n: usize) -> u64 {
    bytes(5.0 * (n as f64).powi(2) * 8.0)
}

/// Memory of block Lanczos for `count` modes of a sparse problem of `n` DOF (modal::sparse):
/// the Krylov basis Q, MQ and A⁻¹MQ (3·n·s), the projections (2·s²) and the Ritz problem
/// (2·s²) for a subspace of s = min(max(6·count, count + 200), n) + 4 vectors, and the modes
/// (n·count).
pub fn lanczos_bytes(n: usize, count: usize) -> u64 {
    let (nf, k) = (n as f64, count.min(n) as f64);
    let s = (6.0 * k).max(k + 200.0).min(nf) + 4.0;
    bytes((3.0 * nf * s + 4.0 * s * s + nf * k) * 8.0)
}

/// Memory of the sparse assembly and factorisation of a hexahedral wall mesh of `n` DOF:
/// element triplets of K and M (576 each per element, about n/3 elements, 24 bytes a triplet),
/// both matrices (81 entries a row, value and index) and a supernodal Cholesky factor of about
/// 30·n·log₂ n entries (nested dissection of a shell mesh).
pub fn sparse_housing_bytes(n: usize) -> u64 {
    let nf = n as f64;
    let triplets = 2.0 * 576.0 * (nf / 3.0) * 24.0;
    let matrices = 2.0 * 81.0 * nf * 16.0;
    let factor = 30.0 * nf * nf.max(2.0).log2() * 8.0;
    bytes(triplets + matrices + factor)
}

/// DOF of a generated housing box, from its grid (crates/solid): per axis
/// `2·layers + round((L − 2t)/h) + 1` grid lines, all grid nodes but the cavity's, 3 DOF each
/// (bores change it by a few percent).
pub fn generated_housing_dof(outer: [f64; 3], wall: f64, element_size: f64, layers: usize) -> f64 {
    let lines: Vec<f64> =
        outer.iter().map(|&l| 2.0 * layers as f64 + ((l - 2.0 * wall) / element_size).round().max(1.0) + 1.0).collect();
    let cavity: f64 = lines.iter().map(|&n| (n - 2.0 * layers as f64 - 2.0).max(0.0)).product();
    3.0 * (lines.iter().product::<f64>() - cavity)
}

/// Checks what a model needs before any of it is built: the dense matrices of every shaft and
/// body (all kept at once) and the eigen workspace of the largest, and for a generated housing
/// its sparse matrices, factor and the Lanczos basis for `[housing] modes` (an imported
/// housing's size is known only from its files: [`crate::housing::HousingSubsystem::reduce`]
/// checks it there).
pub fn check_model(model: &Model) -> Result<(), ResourceError> {
    let sizes: Vec<(String, usize)> = model
        .shafts
        .iter()
        .map(|s| (format!("shaft `{}`", s.name), s.dof_count()))
        .chain(model.bodies.iter().map(|b| (format!("body `{}`", b.name), 6)))
        .collect();
    let largest = sizes.iter().max_by_key(|s| s.1);
    let dense: u64 = sizes
        .iter()
        .map(|s| dense_subsystem_bytes(s.1))
        .fold(0u64, u64::saturating_add)
        .saturating_add(largest.map_or(0, |s| dense_eigen_bytes(s.1)));
    if let Some((name, n)) = largest {
        require(format!("the dense subsystem matrices and eigen workspace ({name} has {n} DOF, the largest)"), dense)?;
    }
    // Rolling bearings: per element a few values of state (validation bounds the count).
    let elements: u64 = model
        .bearings
        .iter()
        .map(|b| match &b.model {
            BearingModel::Rolling(r) => r.elements as u64,
            BearingModel::Linear(_) => 0,
        })
        .sum();
    require(format!("{elements} rolling elements"), elements.saturating_mul(256))?;
    if let Some(h) = &model.housing {
        if let HousingSource::Generated(g) = &h.source {
            let layers = gearvib_solid::HousingParams::default().elements_through_wall;
            let n = generated_housing_dof([g.width, g.height, g.length], g.wall_thickness, g.element_size, layers);
            let n_us = if n < 1e15 { n as usize } else { usize::MAX / 16 };
            let need = sparse_housing_bytes(n_us).saturating_add(lanczos_bytes(n_us, h.modes));
            require(
                format!(
                    "the generated housing `{}` (about {:.3e} DOF for element_size = {} m, {} modes)",
                    h.name, n, g.element_size, h.modes
                ),
                need,
            )?;
        }
    }
    Ok(())
}

/// Memory of a simulation's recorded time courses: `samples` rows of `columns` f64, held by
/// the recorder and copied once into the output table.
pub fn time_course_bytes(samples: f64, columns: usize) -> u64 {
    bytes(2.0 * samples * columns as f64 * 8.0)
}

/// A `Vec` with room for `n` values, or an error naming `what` (never an allocation abort).
pub fn try_vec<T>(what: &str, n: usize) -> Result<Vec<T>, ResourceError> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| {
        let (_, limit) = budget();
        ResourceError {
            what: format!("{what} (allocation failed)"),
            needed: bytes(n as f64 * std::mem::size_of::<T>() as f64),
            limit,
            hint: String::new(),
        }
    })?;
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_binary_units() {
        assert_eq!(parse_size("1048576"), Ok(1 << 20));
        assert_eq!(parse_size("512M"), Ok(512 << 20));
        assert_eq!(parse_size("8G"), Ok(8 << 30));
        assert_eq!(parse_size("8gib"), Ok(8 << 30));
        assert_eq!(parse_size("1.5K"), Ok(1536));
        assert_eq!(parse_size("2T"), Ok(2 << 40));
        assert!(parse_size("8X").is_err());
        assert!(parse_size("-1G").is_err());
        assert!(parse_size("0").is_err());
        assert!(parse_size("G").is_err());
    }

    #[test]
    fn sizes_print_short() {
        assert_eq!(size(512), "512 B");
        assert_eq!(size(1536), "1.5 KiB");
        assert_eq!(size(23 << 30), "23.0 GiB");
        assert_eq!(size(u64::MAX), "1.7e7 TiB");
    }

    #[test]
    fn the_example_housing_grid_matches_its_documented_size() {
        // docs/model-reference.md: 0.5 × 0.4 × 0.3 m, 20 mm walls, element_size 0.0185 m gives
        // 14 832 DOF with the reference gearbox's bores; the bores change the grid by a few
        // percent (O-grid blocks), so the estimate must lie within 10 %.
        let n = generated_housing_dof([0.4, 0.3, 0.5], 0.02, 0.0185, 1);
        assert!((n - 14_832.0).abs() < 0.1 * 14_832.0, "{n}");
    }

    #[test]
    fn dense_estimates_scale_with_the_square() {
        // 5 000 elements: 30 006 DOF, 4 matrices of 7.2 GB: the 29 GB of the issue.
        assert_eq!(dense_subsystem_bytes(30_006), 4 * 30_006 * 30_006 * 8);
        assert!(lanczos_bytes(14_832, 3000) > 5 << 30);
        // `gearvib housing modes --count 100` on the 14 856-DOF default housing peaks at 392 MiB
        // resident for the whole run (assembly, factor and Lanczos, measured); the Lanczos part
        // alone must lie below that, and above its bare basis of 6·count vectors.
        let lanczos = lanczos_bytes(14_856, 100);
        assert!(lanczos < 392 << 20 && lanczos > 14_856 * 600 * 8, "{lanczos}");
    }
}
