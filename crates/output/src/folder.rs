//! Output folders that are consistent as a whole.
//!
//! Every file of this crate is written atomically, but a run writes dozens of files; a rerun
//! into an existing folder that fails or is killed half-way would leave new time courses
//! beside an old summary, and two runs into one folder would interleave. [`OutputDir`] makes
//! the folder the unit instead:
//!
//! * **Lock.** `.<name>.gearvib-lock` beside the folder is held (an advisory `flock` on Unix,
//!   released by the kernel when the process dies, so a lock left by a killed run is taken over
//!   at once) for the whole run; a second run into the same folder is refused with the pid of
//!   the first.
//! * **Staging.** A run writes into a fresh `.<name>.gearvib-tmp-<pid>-<n>` beside the target;
//!   [`OutputDir::commit`] moves it into place at the end (an atomic exchange of the two
//!   folders on Linux, two renames elsewhere), so the previous result stays intact until then
//!   and no file of an earlier run survives a rerun.
//! * **Manifest.** A committed folder holds `.gearvib-run.json`: which entries the run wrote and
//!   whether it completed. Entries a user added to the folder (not in the manifest, e.g. a
//!   `--cache` folder inside it) are carried over into the new one. A non-empty folder without
//!   a manifest that is not an older gearvib result (`summary.json` with `gearvib_version`) is
//!   refused: a rerun replaces the folder, and `--out ~` must not replace a home directory.
//! * **Failed runs.** [`OutputDir::commit_failed`] publishes a failed run's partial results
//!   into the target only when it holds no completed result; otherwise into `<name>.failed`
//!   beside it, leaving the completed result in place.
//! * **Clean-up.** Staging folders and exchanged old folders of killed runs are removed (or
//!   restored, if a run was killed between the two renames of the fallback) the next time the
//!   folder is locked; temporary files of killed atomic writes are removed from folders that
//!   are written in place ([`InPlaceDir`], the sweep's).

use std::ffi::OsString;
use std::fs::{self, File};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::OutputError;

/// The manifest of a committed folder.
pub const MANIFEST: &str = ".gearvib-run.json";
/// Marks a folder written in place ([`InPlaceDir`]): never replaced by an [`OutputDir`].
const IN_PLACE_MARKER: &str = ".gearvib-in-place";
/// Marks a staging folder (removed from the folder once it is in place).
const STAGING_MARKER: &str = ".gearvib-staging";
/// Names of the entries carried over from the previous folder into a staging folder, written
/// before the first is moved, so that a run killed while moving them gives them back.
const CARRIED: &str = ".gearvib-carried";

#[derive(serde::Serialize, serde::Deserialize, Debug, Clone, PartialEq)]
struct Manifest {
    gearvib_output: u32,
    /// The run finished without error.
    complete: bool,
    /// The top-level entries the run wrote.
    files: Vec<String>,
}

/// What the target folder held when it was locked.
#[derive(Debug, Clone, PartialEq)]
enum Previous {
    /// No folder, or an empty one.
    Nothing,
    /// A folder written by gearvib with a manifest.
    Run(Manifest),
    /// A folder of an older gearvib (summary.json with gearvib_version, no manifest): every
    /// entry counts as output of that run.
    Legacy,
}

/// A lock on an output folder, held while the value lives.
#[derive(Debug)]
pub struct DirLock {
    path: PathBuf,
    _file: File,
}

impl DirLock {
    /// Locks `target` (which need not exist) through `.<name>.gearvib-lock` in its parent.
    pub fn acquire(target: &Path) -> Result<DirLock, OutputError> {
        let (parent, name) = split(target)?;
        let path = parent.join(format!(".{}.gearvib-lock", name.to_string_lossy()));
        acquire_lock(target, &path)
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        // Removed while still held; a run that opened the old file meanwhile notices that the
        // path no longer names it and retries (see `acquire_lock`).
        let _ = fs::remove_file(&self.path);
    }
}

#[cfg(unix)]
fn acquire_lock(target: &Path, path: &Path) -> Result<DirLock, OutputError> {
    use std::os::fd::AsRawFd;
    use std::os::unix::fs::MetadataExt;
    for _ in 0..100 {
        let mut file = fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(|e| dir_error(path.parent().unwrap_or(Path::new(".")), e))?;
        // SAFETY: flock on a file descriptor this function owns; no memory is involved.
        if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
            let e = std::io::Error::last_os_error();
            if e.kind() == std::io::ErrorKind::WouldBlock {
                let mut text = String::new();
                let _ = file.read_to_string(&mut text);
                return Err(OutputError::Locked {
                    path: target.to_path_buf(),
                    pid: text.trim().parse().ok(),
                    lock: path.to_path_buf(),
                });
            }
            return Err(OutputError::io(path, e));
        }
        // The holder before us may have removed the file after we opened it: then we hold a
        // lock on a file nobody else will ever see. Make sure the path still names ours.
        let same = match (fs::metadata(path), file.metadata()) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        };
        if !same {
            continue;
        }
        file.set_len(0).map_err(|e| OutputError::io(path, e))?;
        write!(file, "{}", std::process::id()).map_err(|e| OutputError::io(path, e))?;
        return Ok(DirLock { path: path.to_path_buf(), _file: file });
    }
    Err(OutputError::data(path, "the lock file keeps being replaced; is another run starting and stopping?"))
}

#[cfg(not(unix))]
fn acquire_lock(target: &Path, path: &Path) -> Result<DirLock, OutputError> {
    // No advisory locks: the file itself is the lock. A run that was killed leaves it behind;
    // the message says which file to remove.
    match fs::OpenOptions::new().write(true).create_new(true).open(path) {
        Ok(mut file) => {
            write!(file, "{}", std::process::id()).map_err(|e| OutputError::io(path, e))?;
            Ok(DirLock { path: path.to_path_buf(), _file: file })
        }
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            let pid = fs::read_to_string(path).ok().and_then(|t| t.trim().parse().ok());
            Err(OutputError::Locked { path: target.to_path_buf(), pid, lock: path.to_path_buf() })
        }
        Err(e) => Err(dir_error(path.parent().unwrap_or(Path::new(".")), e)),
    }
}

/// An error about a folder: "not a directory" and "not writable" by name.
fn dir_error(dir: &Path, e: std::io::Error) -> OutputError {
    use std::io::ErrorKind as K;
    match e.kind() {
        K::PermissionDenied | K::ReadOnlyFilesystem => OutputError::NotWritable { path: dir.to_path_buf(), source: e },
        K::NotADirectory => OutputError::NotADirectory { path: dir.to_path_buf() },
        _ => OutputError::io(dir, e),
    }
}

/// The parent folder and file name of a target folder (`.` and symbolic links resolved).
fn split(target: &Path) -> Result<(PathBuf, OsString), OutputError> {
    let resolved;
    let target = if target.file_name().is_none() || fs::symlink_metadata(target).is_ok_and(|m| m.is_symlink()) {
        resolved = target.canonicalize().map_err(|e| dir_error(target, e))?;
        resolved.as_path()
    } else {
        target
    };
    let name = target
        .file_name()
        .ok_or_else(|| OutputError::data(target, "cannot be an output folder (it has no name)"))?
        .to_os_string();
    let parent = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((parent, name))
}

/// The target as the user named it, unless it needs resolving (`.`, a symbolic link).
fn as_named(target: &Path, parent: &Path, name: &OsString) -> PathBuf {
    if target.file_name() == Some(name.as_os_str()) && !fs::symlink_metadata(target).is_ok_and(|m| m.is_symlink()) {
        target.to_path_buf()
    } else {
        parent.join(name)
    }
}

/// Checks a target folder before any work: it is a directory (or absent, and its parent can
/// hold it) and writable, and the folder beside it can take the lock and the staging folder.
/// Creates the parent folders.
fn check_target(target: &Path) -> Result<(PathBuf, OsString), OutputError> {
    if let Ok(m) = fs::metadata(target) {
        if !m.is_dir() {
            return Err(OutputError::NotADirectory { path: target.to_path_buf() });
        }
    }
    let (parent, name) = split(target)?;
    match fs::metadata(&parent) {
        Ok(m) if !m.is_dir() => return Err(OutputError::NotADirectory { path: parent }),
        Ok(_) => {}
        Err(_) => fs::create_dir_all(&parent).map_err(|e| dir_error(&parent, e))?,
    }
    probe_writable(&parent)?;
    if target.is_dir() {
        probe_writable(target)?;
    }
    Ok((parent, name))
}

/// Creates and removes a file in `dir`: the only reliable test of writability (permission
/// bits do not stop root, and read-only mounts do not show in them).
fn probe_writable(dir: &Path) -> Result<(), OutputError> {
    let probe = dir.join(format!(".gearvib-probe-{}-{}", std::process::id(), unique()));
    match fs::OpenOptions::new().write(true).create_new(true).open(&probe) {
        Ok(_) => {
            let _ = fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(dir_error(dir, e)),
    }
}

fn unique() -> u64 {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    COUNTER.fetch_add(1, Ordering::Relaxed)
}

fn read_manifest(dir: &Path) -> Option<Manifest> {
    serde_json::from_str(&fs::read_to_string(dir.join(MANIFEST)).ok()?).ok()
}

fn entries(dir: &Path) -> Vec<OsString> {
    let Ok(list) = fs::read_dir(dir) else { return Vec::new() };
    let mut names: Vec<OsString> = list.flatten().map(|e| e.file_name()).collect();
    names.sort();
    names
}

fn is_marker(name: &OsString) -> bool {
    [MANIFEST, STAGING_MARKER, CARRIED].iter().any(|m| name == m)
}

fn previous(target: &Path) -> Result<Previous, OutputError> {
    if !target.is_dir() {
        return Ok(Previous::Nothing);
    }
    if target.join(IN_PLACE_MARKER).exists() {
        return Err(OutputError::InPlaceFolder { path: target.to_path_buf() });
    }
    if let Some(m) = read_manifest(target) {
        return Ok(Previous::Run(m));
    }
    let names: Vec<OsString> = entries(target).into_iter().filter(|n| !is_marker(n)).collect();
    if names.is_empty() {
        return Ok(Previous::Nothing);
    }
    let legacy = fs::read_to_string(target.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|v| v.get("gearvib_version").is_some());
    if legacy {
        Ok(Previous::Legacy)
    } else {
        Err(OutputError::NotOutputFolder { path: target.to_path_buf() })
    }
}

/// The pid in a name `<prefix><pid>[-<n>]`.
fn pid_after(name: &str, prefix: &str) -> Option<u32> {
    name.strip_prefix(prefix)?.split('-').next()?.parse().ok()
}

/// Removes (or restores) what killed runs left beside `target`: the old folder of an
/// interrupted fallback swap is put back if the target is missing, staging folders give back
/// the entries they had carried over and are removed. Called with the lock held, so nothing
/// but this process writes there; its own folders are left alone.
fn clean_beside(parent: &Path, name: &OsString, target: &Path) {
    let me = std::process::id();
    let base = format!(".{}.gearvib-", name.to_string_lossy());
    let (old_prefix, tmp_prefix) = (format!("{base}old-"), format!("{base}tmp-"));
    let mut olds = Vec::new();
    let mut tmps = Vec::new();
    for entry in entries(parent) {
        let entry = entry.to_string_lossy().into_owned();
        if pid_after(&entry, &old_prefix).is_some_and(|p| p != me) {
            olds.push(parent.join(&entry));
        } else if pid_after(&entry, &tmp_prefix).is_some_and(|p| p != me) {
            tmps.push(parent.join(&entry));
        }
    }
    for old in olds {
        if !target.exists() && fs::rename(&old, target).is_ok() {
            continue;
        }
        let _ = fs::remove_dir_all(&old);
    }
    for tmp in tmps {
        if let Ok(text) = fs::read_to_string(tmp.join(CARRIED)) {
            if target.is_dir() {
                for carried in text.lines().filter(|l| !l.is_empty()) {
                    if !target.join(carried).exists() {
                        let _ = fs::rename(tmp.join(carried), target.join(carried));
                    }
                }
            }
        }
        let _ = fs::remove_dir_all(&tmp);
    }
    // Markers of a staging folder whose run was killed just after moving it into place.
    for marker in [STAGING_MARKER, CARRIED] {
        let _ = fs::remove_file(target.join(marker));
    }
}

/// An output folder being written: the lock on the target and a fresh staging folder.
#[derive(Debug)]
pub struct OutputDir {
    target: PathBuf,
    parent: PathBuf,
    name: OsString,
    staging: PathBuf,
    previous: Previous,
    done: bool,
    _lock: DirLock,
}

impl OutputDir {
    /// Checks `target` (a folder or nothing; writable), locks it, cleans up what killed runs
    /// left beside it and creates a fresh staging folder to write the run into.
    ///
    /// Call it before the computation: a bad `--out`, a folder in use and a folder that is not
    /// gearvib's are reported before any work.
    pub fn prepare(target: impl AsRef<Path>) -> Result<OutputDir, OutputError> {
        let target = target.as_ref();
        let (parent, name) = check_target(target)?;
        let target = as_named(target, &parent, &name);
        let lock = acquire_lock(&target, &parent.join(format!(".{}.gearvib-lock", name.to_string_lossy())))?;
        clean_beside(&parent, &name, &target);
        let previous = previous(&target)?;
        let staging =
            parent.join(format!(".{}.gearvib-tmp-{}-{}", name.to_string_lossy(), std::process::id(), unique()));
        let _ = fs::remove_dir_all(&staging);
        fs::create_dir(&staging).map_err(|e| dir_error(&parent, e))?;
        fs::write(staging.join(STAGING_MARKER), std::process::id().to_string())
            .map_err(|e| OutputError::io(&staging, e))?;
        Ok(OutputDir { target, parent, name, staging, previous, done: false, _lock: lock })
    }

    /// Where the run writes its files (the staging folder).
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Where the files will be once committed.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Moves the finished run into place, replacing the previous result as a whole; returns
    /// the folder.
    pub fn commit(mut self) -> Result<PathBuf, OutputError> {
        self.publish(true)
    }

    /// Publishes the partial results of a failed run: into the target if it holds no completed
    /// result, else into `<name>.failed` beside it (replacing an earlier failed run there), so
    /// that a failed rerun never replaces a completed one. Returns the folder written.
    pub fn commit_failed(mut self) -> Result<PathBuf, OutputError> {
        self.publish(false)
    }

    fn publish(&mut self, complete: bool) -> Result<PathBuf, OutputError> {
        let holds_complete = match &self.previous {
            Previous::Nothing => false,
            Previous::Run(m) => m.complete,
            Previous::Legacy => true,
        };
        let into_target = complete || !holds_complete;
        let destination = if into_target {
            self.target.clone()
        } else {
            let mut failed = self.name.clone();
            failed.push(".failed");
            self.parent.join(failed)
        };
        let written: Vec<OsString> = entries(&self.staging).into_iter().filter(|n| !is_marker(n)).collect();
        let manifest = Manifest {
            gearvib_output: 1,
            complete,
            files: written.iter().map(|n| n.to_string_lossy().into_owned()).collect(),
        };
        let json = serde_json::to_vec_pretty(&manifest)
            .map_err(|e| OutputError::Json { path: self.staging.join(MANIFEST), source: e })?;
        crate::write_atomic(self.staging.join(MANIFEST), &json)?;
        if into_target {
            self.carry_over(&written)?;
        } else if destination.exists() && read_manifest(&destination).is_none() {
            return Err(OutputError::NotOutputFolder { path: destination });
        }
        swap_into_place(&self.staging, &destination, &self.parent, &self.name)?;
        self.done = true;
        for marker in [STAGING_MARKER, CARRIED] {
            let _ = fs::remove_file(destination.join(marker));
        }
        sync_dir(&self.parent);
        Ok(destination)
    }

    /// Moves the entries a user added to the previous folder into the staging folder.
    fn carry_over(&self, written: &[OsString]) -> Result<(), OutputError> {
        let keep: Vec<OsString> = match &self.previous {
            // Created while this run held the lock (e.g. a cache folder inside the target).
            Previous::Nothing => entries(&self.target),
            Previous::Run(m) => {
                entries(&self.target).into_iter().filter(|n| !m.files.iter().any(|f| n == f.as_str())).collect()
            }
            Previous::Legacy => Vec::new(),
        };
        let keep: Vec<OsString> = keep.into_iter().filter(|n| !is_marker(n) && !written.contains(n)).collect();
        if keep.is_empty() {
            return Ok(());
        }
        let list: String = keep.iter().map(|n| format!("{}\n", n.to_string_lossy())).collect();
        crate::write_atomic(self.staging.join(CARRIED), list.as_bytes())?;
        for n in &keep {
            fs::rename(self.target.join(n), self.staging.join(n))
                .map_err(|e| OutputError::io(&self.target.join(n), e))?;
        }
        Ok(())
    }
}

impl Drop for OutputDir {
    /// A run that ends without committing (an error) leaves the target as it was.
    fn drop(&mut self) {
        if !self.done {
            if let Ok(text) = fs::read_to_string(self.staging.join(CARRIED)) {
                for n in text.lines().filter(|l| !l.is_empty()) {
                    let _ = fs::rename(self.staging.join(n), self.target.join(n));
                }
            }
            let _ = fs::remove_dir_all(&self.staging);
        }
    }
}

/// Replaces `destination` with `staging`: an atomic exchange where the system has one, else
/// two renames (a run killed between them is repaired by [`clean_beside`]).
fn swap_into_place(staging: &Path, destination: &Path, parent: &Path, name: &OsString) -> Result<(), OutputError> {
    if !destination.exists() {
        return fs::rename(staging, destination).map_err(|e| OutputError::io(destination, e));
    }
    if exchange(staging, destination) {
        // The old folder now sits at the staging path.
        let _ = fs::remove_dir_all(staging);
        return Ok(());
    }
    let old = parent.join(format!(".{}.gearvib-old-{}-{}", name.to_string_lossy(), std::process::id(), unique()));
    fs::rename(destination, &old).map_err(|e| OutputError::io(destination, e))?;
    if let Err(e) = fs::rename(staging, destination) {
        let _ = fs::rename(&old, destination);
        return Err(OutputError::io(destination, e));
    }
    let _ = fs::remove_dir_all(&old);
    Ok(())
}

#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> bool {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let (Ok(ca), Ok(cb)) = (CString::new(a.as_os_str().as_bytes()), CString::new(b.as_os_str().as_bytes())) else {
        return false;
    };
    // SAFETY: two valid NUL-terminated paths; renameat2 only reads them.
    unsafe {
        libc::syscall(
            libc::SYS_renameat2,
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        ) == 0
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> bool {
    false
}

fn sync_dir(dir: &Path) {
    #[cfg(unix)]
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}

/// A folder written in place (a sweep, which must keep every finished point where it is at
/// once): the same checks and lock as [`OutputDir`], and the temporary files of atomic writes
/// that killed runs left in it removed.
#[derive(Debug)]
pub struct InPlaceDir {
    path: PathBuf,
    _lock: DirLock,
}

impl InPlaceDir {
    /// Checks and locks `target`, creates it, and removes stale temporary files from it and
    /// from the sub-folders named in `subfolders`.
    pub fn open(target: impl AsRef<Path>, subfolders: &[&str]) -> Result<InPlaceDir, OutputError> {
        let target = target.as_ref();
        let (parent, name) = check_target(target)?;
        let path = as_named(target, &parent, &name);
        let lock = acquire_lock(&path, &parent.join(format!(".{}.gearvib-lock", name.to_string_lossy())))?;
        crate::ensure_dir(&path)?;
        crate::write_atomic(path.join(IN_PLACE_MARKER), b"written in place (a sweep); not replaced by other runs\n")?;
        for dir in std::iter::once(path.clone()).chain(subfolders.iter().map(|s| path.join(s))) {
            remove_stale_temporaries(&dir);
        }
        Ok(InPlaceDir { path, _lock: lock })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Removes the temporary files (`.<name>.<pid>.<n>.tmp[.ext]`) of atomic writes by other
/// processes from `dir`; call it only with the folder's lock held.
pub fn remove_stale_temporaries(dir: &Path) -> usize {
    let me = std::process::id();
    let mut removed = 0;
    for name in entries(dir) {
        let name = name.to_string_lossy();
        if crate::atomic::temp_owner(&name).is_some_and(|pid| pid != me) && fs::remove_file(dir.join(&*name)).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// Whether process `pid` is alive (Unix: `kill(pid, 0)`; elsewhere unknown, reported alive).
pub fn process_alive(pid: u32) -> bool {
    #[cfg(unix)]
    {
        let Ok(pid) = libc::pid_t::try_from(pid) else { return false };
        // SAFETY: signal 0 only checks for the process; nothing is sent.
        let r = unsafe { libc::kill(pid, 0) };
        r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        true
    }
}
