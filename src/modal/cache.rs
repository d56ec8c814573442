//! An on-disk cache of reduced modal bases (SPEC §4), so that repeated runs and sweeps over
//! one housing do not redo its sparse eigen-solution (seconds to minutes each).
//!
//! An entry is keyed by a BLAKE3 hash of everything the result depends on — the exact bits of
//! K and M (structure and values), the solver settings, and a format version — and carries a
//! BLAKE3 checksum of its own contents. A file whose key, sizes or checksum do not match (stale:
//! the matrices changed; corrupt: truncated or overwritten) is never used: the basis is
//! recomputed and the entry rewritten atomically.

use super::sparse::{lowest_modes_observed, LanczosProgress, SparseEigenError, SparseEigenOptions, SparseModes};
use faer::sparse::SparseColMatRef;
use faer::Mat;
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"GVMODES1";
/// Bump when the solver changes in a way that changes results.
const FORMAT_VERSION: u64 = 1;

/// What the cache did for one request.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CacheOutcome {
    /// A valid entry was used.
    Hit,
    /// No entry existed; computed and stored.
    Miss,
    /// An entry existed but was unusable (the reason says why); recomputed and replaced.
    Replaced(String),
    /// The cache is disabled or could not be written; computed only.
    Uncached(String),
}

impl std::fmt::Display for CacheOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CacheOutcome::Hit => write!(f, "from the cache"),
            CacheOutcome::Miss => write!(f, "computed, cached"),
            CacheOutcome::Replaced(r) => write!(f, "computed, cache entry replaced: {r}"),
            CacheOutcome::Uncached(r) => write!(f, "computed, not cached: {r}"),
        }
    }
}

/// A folder of cached bases.
#[derive(Debug, Clone)]
pub struct ModeCache {
    dir: PathBuf,
}

impl ModeCache {
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }

    /// The default folder: `$GEARVIB_CACHE`, else `$XDG_CACHE_HOME/gearvib`, else
    /// `~/.cache/gearvib`, else `.gearvib-cache` in the working directory.
    pub fn default_dir() -> PathBuf {
        if let Some(d) = std::env::var_os("GEARVIB_CACHE") {
            return PathBuf::from(d);
        }
        if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
            return PathBuf::from(d).join("gearvib");
        }
        if let Some(h) = std::env::var_os("HOME") {
            return PathBuf::from(h).join(".cache").join("gearvib");
        }
        PathBuf::from(".gearvib-cache")
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The path of the entry for these inputs.
    pub fn entry_path(&self, key: &blake3::Hash) -> PathBuf {
        self.dir.join(format!("{}.modes", key.to_hex()))
    }

    /// The lowest modes of `K v = λ M v`, from the cache when a valid entry exists.
    pub fn lowest_modes(
        &self,
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        options: &SparseEigenOptions,
        label: &str,
    ) -> Result<(SparseModes, CacheOutcome), SparseEigenError> {
        self.lowest_modes_observed(k, m, options, label, &mut |_| {})
    }

    /// [`ModeCache::lowest_modes`] with the solver's progress ([`lowest_modes_observed`]); a
    /// cache hit reports nothing.
    pub fn lowest_modes_observed(
        &self,
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        options: &SparseEigenOptions,
        label: &str,
        observer: &mut dyn FnMut(&LanczosProgress),
    ) -> Result<(SparseModes, CacheOutcome), SparseEigenError> {
        let key = cache_key(k, m, options);
        let path = self.entry_path(&key);
        self.remove_stale_temporaries();
        let previous = match std::fs::read(&path) {
            Ok(bytes) => match decode(&bytes, &key) {
                Ok(modes) => return Ok((modes, CacheOutcome::Hit)),
                Err(reason) => Some(reason),
            },
            Err(_) => None,
        };
        let modes = lowest_modes_observed(k, m, options, label, observer)?;
        let outcome = match store(&path, &key, &modes) {
            Err(e) => CacheOutcome::Uncached(format!("cannot write {}: {e}", path.display())),
            Ok(()) => match previous {
                Some(reason) => CacheOutcome::Replaced(reason),
                None => CacheOutcome::Miss,
            },
        };
        Ok((modes, outcome))
    }
}

impl ModeCache {
    /// Removes the temporary files of entries whose writer died before renaming them (a run
    /// killed while storing a basis); returns how many. Files of live processes are kept:
    /// several runs may share the cache.
    pub fn remove_stale_temporaries(&self) -> usize {
        let Ok(list) = std::fs::read_dir(&self.dir) else { return 0 };
        let mut removed = 0;
        for entry in list.flatten() {
            let name = entry.file_name();
            let Some(pid) = name.to_str().and_then(temp_owner) else { continue };
            if !gearvib_output::process_alive(pid) && std::fs::remove_file(entry.path()).is_ok() {
                removed += 1;
            }
        }
        removed
    }
}

/// The writer's pid in the name of a temporary entry: `<key>.modes.<pid>.<n>.tmp`, or
/// `<key>.tmp<pid>` of earlier versions.
fn temp_owner(name: &str) -> Option<u32> {
    if let Some(rest) = name.strip_suffix(".tmp") {
        let (front, _n) = rest.rsplit_once('.')?;
        let (key, pid) = front.rsplit_once('.')?;
        return key.ends_with(".modes").then(|| pid.parse().ok()).flatten();
    }
    let (key, pid) = name.rsplit_once(".tmp")?;
    (key.len() == 64 && key.bytes().all(|b| b.is_ascii_hexdigit())).then(|| pid.parse().ok()).flatten()
}

/// BLAKE3 of the format version, the solver settings and the exact bits of both matrices.
pub fn cache_key(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    o: &SparseEigenOptions,
) -> blake3::Hash {
    let mut h = blake3::Hasher::new();
    h.update(MAGIC);
    h.update(&FORMAT_VERSION.to_le_bytes());
    for v in [o.count as u64, o.block_size as u64, o.max_subspace as u64, o.retries as u64] {
        h.update(&v.to_le_bytes());
    }
    h.update(&o.residual_tolerance.to_le_bytes());
    h.update(&o.shift.map_or(f64::NAN, |s| s).to_bits().to_le_bytes());
    for a in [k, m] {
        h.update(&(a.nrows() as u64).to_le_bytes());
        for &p in a.symbolic().col_ptr() {
            h.update(&(p as u64).to_le_bytes());
        }
        for &r in a.symbolic().row_idx() {
            h.update(&(r as u64).to_le_bytes());
        }
        for v in a.val() {
            h.update(&v.to_le_bytes());
        }
    }
    h.finalize()
}

fn encode(key: &blake3::Hash, modes: &SparseModes) -> Vec<u8> {
    let (n, m) = (modes.vectors.nrows(), modes.vectors.ncols());
    let mut out = Vec::with_capacity(8 + 32 + 8 * (6 + 2 * m + n * m) + 32);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(key.as_bytes());
    for v in [n as u64, m as u64, modes.sturm_count as u64, modes.subspace_size as u64] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&modes.sturm_shift.to_le_bytes());
    for v in modes.eigenvalues.iter().chain(&modes.residuals) {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for j in 0..m {
        for i in 0..n {
            out.extend_from_slice(&modes.vectors[(i, j)].to_le_bytes());
        }
    }
    let checksum = blake3::hash(&out);
    out.extend_from_slice(checksum.as_bytes());
    out
}

/// Decode an entry, or say why it cannot be used.
fn decode(bytes: &[u8], key: &blake3::Hash) -> Result<SparseModes, String> {
    if bytes.len() < 8 + 32 + 40 + 32 || &bytes[..8] != MAGIC {
        return Err("not a gearvib mode-cache file (bad header)".into());
    }
    let (body, checksum) = bytes.split_at(bytes.len() - 32);
    if blake3::hash(body).as_bytes() != checksum {
        return Err("checksum mismatch (corrupt or truncated entry)".into());
    }
    if &body[8..40] != key.as_bytes() {
        return Err("key mismatch (stale entry)".into());
    }
    let mut at = 40;
    let u64_at = |at: &mut usize| {
        let v = u64::from_le_bytes(body[*at..*at + 8].try_into().expect("8 bytes"));
        *at += 8;
        v
    };
    let (n, m) = (u64_at(&mut at) as usize, u64_at(&mut at) as usize);
    let (sturm_count, subspace_size) = (u64_at(&mut at) as usize, u64_at(&mut at) as usize);
    let expected = 40 + 40 + 8 * (2 * m) + 8 * n.checked_mul(m).ok_or("size overflow")?;
    if body.len() != expected {
        return Err(format!("size mismatch: {} bytes for n = {n}, m = {m}", body.len()));
    }
    let f64_at = |at: &mut usize| {
        let v = f64::from_le_bytes(body[*at..*at + 8].try_into().expect("8 bytes"));
        *at += 8;
        v
    };
    let sturm_shift = f64_at(&mut at);
    let eigenvalues: Vec<f64> = (0..m).map(|_| f64_at(&mut at)).collect();
    let residuals: Vec<f64> = (0..m).map(|_| f64_at(&mut at)).collect();
    let mut vectors = Mat::<f64>::zeros(n, m);
    for j in 0..m {
        for i in 0..n {
            vectors[(i, j)] = f64_at(&mut at);
        }
    }
    Ok(SparseModes { eigenvalues, vectors, residuals, sturm_shift, sturm_count, subspace_size })
}

fn store(path: &Path, key: &blake3::Hash, modes: &SparseModes) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    // Atomic: a concurrent reader sees the old entry or the new one, never half of one.
    // The counter keeps two threads of one process (a sweep's points) apart.
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!("{name}.{}.{n}.tmp", std::process::id()));
    let result = std::fs::write(&tmp, encode(key, modes)).and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::{SparseColMat, Triplet};

    /// A spring chain: small, with distinct eigenvalues.
    fn chain(n: usize, stiffness: f64) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
        let mut tk = Vec::new();
        let mut tm = Vec::new();
        for i in 0..n {
            tk.push(Triplet::new(i, i, 2.0 * stiffness));
            tm.push(Triplet::new(i, i, 1.0 + 0.01 * i as f64));
            if i + 1 < n {
                tk.push(Triplet::new(i, i + 1, -stiffness));
                tk.push(Triplet::new(i + 1, i, -stiffness));
            }
        }
        (
            SparseColMat::try_new_from_triplets(n, n, &tk).unwrap(),
            SparseColMat::try_new_from_triplets(n, n, &tm).unwrap(),
        )
    }

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("gearvib-cache-test-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn second_request_hits_and_returns_identical_bits() {
        let (k, m) = chain(200, 1e4);
        let cache = ModeCache::new(scratch("hit"));
        let o = SparseEigenOptions::new(10);
        let (a, first) = cache.lowest_modes(k.as_ref(), m.as_ref(), &o, "chain").unwrap();
        let (b, second) = cache.lowest_modes(k.as_ref(), m.as_ref(), &o, "chain").unwrap();
        assert_eq!(first, CacheOutcome::Miss);
        assert_eq!(second, CacheOutcome::Hit);
        assert_eq!(a.eigenvalues, b.eigenvalues);
        assert_eq!(a.vectors, b.vectors);
    }

    /// A killed run's temporary entry (its pid is dead) is removed by the next request; a live
    /// process's is kept.
    #[test]
    fn temporary_files_of_dead_writers_are_removed() {
        let (k, m) = chain(40, 1e4);
        let cache = ModeCache::new(scratch("stale"));
        std::fs::create_dir_all(cache.dir()).unwrap();
        let key = "ab".repeat(32);
        // A pid above the kernel's maximum (2^22) is never alive.
        let dead = cache.dir().join(format!("{key}.modes.4999999.0.tmp"));
        let old_style = cache.dir().join(format!("{key}.tmp4999998"));
        let live = cache.dir().join(format!("{key}.modes.{}.99.tmp", std::process::id()));
        let unrelated = cache.dir().join("notes.tmp");
        for f in [&dead, &old_style, &live, &unrelated] {
            std::fs::write(f, b"partial").unwrap();
        }
        let o = SparseEigenOptions::new(4);
        cache.lowest_modes(k.as_ref(), m.as_ref(), &o, "chain").unwrap();
        assert!(!dead.exists() && !old_style.exists());
        assert!(live.exists() && unrelated.exists());
        assert_eq!(temp_owner(&format!("{key}.modes.12.3.tmp")), Some(12));
        assert_eq!(temp_owner(&format!("{key}.modes")), None);
    }

    #[test]
    fn changed_matrix_or_settings_use_another_key() {
        let (k, m) = chain(50, 1e4);
        let (k2, _) = chain(50, 1.0000001e4);
        let o = SparseEigenOptions::new(5);
        let mut o2 = o.clone();
        o2.count = 6;
        let key = cache_key(k.as_ref(), m.as_ref(), &o);
        assert_ne!(key, cache_key(k2.as_ref(), m.as_ref(), &o));
        assert_ne!(key, cache_key(k.as_ref(), m.as_ref(), &o2));
    }

    #[test]
    fn corrupt_and_stale_entries_are_detected_and_replaced() {
        let (k, m) = chain(120, 1e4);
        let cache = ModeCache::new(scratch("corrupt"));
        let o = SparseEigenOptions::new(8);
        let (good, _) = cache.lowest_modes(k.as_ref(), m.as_ref(), &o, "chain").unwrap();
        let path = cache.entry_path(&cache_key(k.as_ref(), m.as_ref(), &o));
        // Flip one bit inside the vectors.
        let mut bytes = std::fs::read(&path).unwrap();
        let mid = bytes.len() / 2;
        bytes[mid] ^= 0x10;
        std::fs::write(&path, &bytes).unwrap();
        let (again, outcome) = cache.lowest_modes(k.as_ref(), m.as_ref(), &o, "chain").unwrap();
        assert!(matches!(outcome, CacheOutcome::Replaced(ref r) if r.contains("checksum")), "{outcome:?}");
        assert_eq!(again.eigenvalues, good.eigenvalues);
        // Truncated entry.
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() / 3]).unwrap();
        let (_, outcome) = cache.lowest_modes(k.as_ref(), m.as_ref(), &o, "chain").unwrap();
        assert!(matches!(outcome, CacheOutcome::Replaced(_)), "{outcome:?}");
        // An entry written for other inputs under this name (stale) is refused by its key.
        let other = decode(&std::fs::read(&path).unwrap(), &blake3::hash(b"other inputs"));
        assert!(other.unwrap_err().contains("key mismatch"));
        // And the replaced entry is valid again.
        let (_, outcome) = cache.lowest_modes(k.as_ref(), m.as_ref(), &o, "chain").unwrap();
        assert_eq!(outcome, CacheOutcome::Hit);
    }
}
