//! Atomic file writing shared by every writer of this crate.
//!
//! Long gearvib runs (run-up simulations, bifurcation sweeps) are regularly
//! interrupted. A reader of the output directory must never see a truncated
//! `summary.json` or a half-written PNG under its final name, so every file is
//! first written to a temporary sibling (same directory, hence same file system),
//! flushed and synced, and only then renamed over the final name. `rename` within
//! one file system is atomic on POSIX and replaces an existing file on Windows.

use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::OutputError;

/// Creates `dir` and all its parents if they do not exist yet.
pub fn ensure_dir(dir: impl AsRef<Path>) -> Result<(), OutputError> {
    let dir = dir.as_ref();
    if dir.as_os_str().is_empty() {
        return Ok(());
    }
    fs::create_dir_all(dir).map_err(|e| OutputError::io(dir, e))
}

/// Writes `bytes` to `path` atomically (temporary sibling + rename).
///
/// The parent directory is created if needed.
pub fn write_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> Result<(), OutputError> {
    let path = path.as_ref();
    write_atomic_with(path, |tmp| {
        let mut f = File::create(tmp).map_err(|e| OutputError::io(path, e))?;
        f.write_all(bytes).map_err(|e| OutputError::io(path, e))?;
        Ok(())
    })
}

/// Atomic writing for producers that insist on writing a file themselves
/// (e.g. the PNG encoder, which takes a path).
///
/// `produce` receives the temporary path; it must create and fill that file. The
/// temporary name keeps the final extension (`.name.png.<pid>.<n>.tmp.png`) because
/// some encoders pick the format from it. When `produce` fails, the temporary file
/// is removed and the final file (if any) is left untouched.
pub fn write_atomic_with<F>(path: impl AsRef<Path>, produce: F) -> Result<(), OutputError>
where
    F: FnOnce(&Path) -> Result<(), OutputError>,
{
    let path = path.as_ref();
    let file_name = path.file_name().ok_or_else(|| OutputError::data(path, "the path has no file name"))?;
    if let Some(parent) = path.parent() {
        ensure_dir(parent)?;
    }
    let tmp = temp_sibling(path, &file_name.to_string_lossy());
    let result = produce(&tmp).and_then(|()| {
        // The producer may have used buffered I/O; make the data durable before
        // the rename publishes it.
        File::options().write(true).open(&tmp).and_then(|f| f.sync_all()).map_err(|e| OutputError::io(path, e))?;
        fs::rename(&tmp, path).map_err(|e| OutputError::io(path, e))
    });
    match result {
        Ok(()) => {
            sync_parent(path);
            Ok(())
        }
        Err(e) => {
            let _ = fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// A temporary name next to `path` that is unique within this process and,
/// through the pid, among concurrent processes.
fn temp_sibling(path: &Path, file_name: &str) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let ext = path.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    let name = format!(".{file_name}.{}.{n}.tmp{ext}", std::process::id());
    path.with_file_name(name)
}

/// The pid of the process that made the temporary file `name` of [`write_atomic_with`]
/// (`.<file>.<pid>.<n>.tmp[.<ext>]`), or `None` for any other name.
pub(crate) fn temp_owner(name: &str) -> Option<u32> {
    if !name.starts_with('.') {
        return None;
    }
    // The last `.tmp` that ends the name or is followed by the extension only.
    let mut at = name.len();
    while let Some(i) = name[..at].rfind(".tmp") {
        let rest = &name[i + 4..];
        if rest.is_empty() || (rest.starts_with('.') && !rest[1..].contains('.')) {
            let mut parts = name[..i].rsplitn(3, '.');
            let n = parts.next()?;
            let pid = parts.next()?;
            parts.next()?;
            if n.bytes().all(|b| b.is_ascii_digit()) && !n.is_empty() {
                return pid.parse().ok();
            }
            return None;
        }
        at = i;
    }
    None
}

/// Best effort: persist the directory entry of the rename (POSIX only; there is
/// no portable way to open a directory on Windows and it is not needed there).
fn sync_parent(path: &Path) {
    #[cfg(unix)]
    if let Some(parent) = path.parent() {
        let parent = if parent.as_os_str().is_empty() { Path::new(".") } else { parent };
        if let Ok(d) = File::open(parent) {
            let _ = d.sync_all();
        }
    }
    #[cfg(not(unix))]
    let _ = path;
}

#[cfg(test)]
mod tests {
    use super::temp_owner;

    #[test]
    fn temporary_names_give_their_owner() {
        assert_eq!(temp_owner(".sweep.csv.4242.7.tmp.csv"), Some(4242));
        assert_eq!(temp_owner(".summary.json.17.0.tmp.json"), Some(17));
        assert_eq!(temp_owner(".README.17.0.tmp"), Some(17));
        assert_eq!(temp_owner(".a.tmp.b.9.3.tmp.png"), Some(9));
        for other in ["sweep.csv", ".gearvib-run.json", ".x.tmp", ".x.12.tmp", "row-000001.json", ".x.1.2.tmp.a.b"] {
            assert_eq!(temp_owner(other), None, "{other}");
        }
    }
}
