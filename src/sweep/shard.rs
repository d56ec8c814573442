//! Sharding a sweep or a map over several machines (a Slurm job array), and the checks that
//! merge the shards again.
//!
//! **The unit of a shard** is the chain: a sweep's chains (one per `--direction`, each split
//! into `--chains` pieces) or a map's rows. A chain is warm-started point by point, so it
//! runs on one machine; a shard is a contiguous block of chains
//! ([`Shard::units`]: shard K of N gets chains ⌊(K−1)·C/N⌋ … ⌊K·C/N⌋ − 1), and a chain's
//! results depend only on the request and its own start, so the shards together compute
//! exactly the single-machine run's points. Sharding never splits a chain by itself: a sweep
//! with fewer chains than shards is refused, naming `--chains` (which splits each direction
//! into more chains, each from its own static state, as it does on one machine).
//!
//! **Layout** (a contract, like the sweep's and the map's): shard K of a run with `--out DIR`
//! writes `DIR/shards/K/` exactly as the single-machine run writes its folder (its share of
//! the points, tables, plots, `summary.json`), plus `shard.json` ([`ShardRecord`], written
//! before its first point): which shard of how many, the request's hash, its chains and their
//! points, the command line that ran it (to name the rerun), and the model's path.
//! `gearvib merge DIR` reads every shard ([`collect`]) and writes `DIR` as the single run.

use super::store::{Request, StoredPoint};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The folder of the shards inside `--out`.
pub const SHARDS: &str = "shards";
/// Each shard's record.
pub const RECORD: &str = "shard.json";

/// Shard `index` (1-based, as Slurm's array task ids are numbered here) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

/// Why a shard request or a merge was refused.
#[derive(Debug, thiserror::Error)]
pub enum ShardError {
    #[error("{0}")]
    Request(String),
    #[error("{0}")]
    Merge(String),
    #[error("{}: {message}", path.display())]
    File { path: PathBuf, message: String },
}

impl std::str::FromStr for Shard {
    type Err = ShardError;

    /// `K/N` with 1 ≤ K ≤ N.
    fn from_str(text: &str) -> Result<Self, ShardError> {
        let bad = |why: &str| ShardError::Request(format!("--shard {text}: {why}"));
        let (k, n) = text.split_once('/').ok_or_else(|| bad("expected K/N, e.g. 3/8 (shard 3 of 8)"))?;
        let number = |s: &str| s.trim().parse::<usize>().map_err(|_| bad(&format!("`{s}` is not a whole number")));
        let (index, count) = (number(k)?, number(n)?);
        if count == 0 {
            return Err(bad("N must be at least 1"));
        }
        if index == 0 || index > count {
            return Err(bad(&format!("K must lie between 1 and N = {count} (shards are numbered from 1)")));
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// The chains of this shard among `total` (`what`: "chains" or "rows", for the refusal;
    /// `more`: how the user gets more of them): a contiguous block, every shard at least one.
    pub fn units(&self, total: usize, what: &str, more: &str) -> Result<std::ops::Range<usize>, ShardError> {
        if total < self.count {
            return Err(ShardError::Request(format!(
                "--shard {self}: the run has {total} {what} but {} shards; a {} is never split across \
                 shards, so at most {total} shards can work ({more})",
                self.count,
                what.trim_end_matches('s'),
            )));
        }
        Ok(block(self.index, self.count, total))
    }
}

/// Shard `k` of `n`'s block of `total` units.
fn block(k: usize, n: usize, total: usize) -> std::ops::Range<usize> {
    (k - 1) * total / n..k * total / n
}

/// The folder of shard `index` in `out`.
pub fn dir(out: &Path, index: usize) -> PathBuf {
    out.join(SHARDS).join(index.to_string())
}

/// One chain of a shard: its index among the run's chains (a map's row) and the table rows
/// of its points (a sweep's rows; along x, from 0, for a map row).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Unit {
    pub index: usize,
    pub first_row: usize,
    pub rows: usize,
}

/// `shard.json`: what a shard was asked to compute, written before its first point.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ShardRecord {
    /// "sweep" or "map".
    pub kind: String,
    pub shard: usize,
    pub shards: usize,
    /// The request's hash (model as run and every setting that decides the results).
    pub hash: String,
    /// Chains (rows) of the whole run.
    pub total_units: usize,
    pub units: Vec<Unit>,
    /// The model file as given (absolute), for the merged `summary.json`.
    pub model: String,
    /// The command line that ran the shard (program first), for the rerun command, and the
    /// folder it ran in (its paths may be relative to it).
    pub command: Vec<String>,
    pub cwd: String,
}

impl ShardRecord {
    pub fn write(&self, dir: &Path) -> Result<(), ShardError> {
        gearvib_output::write_json(dir.join(RECORD), self)
            .map_err(|e| ShardError::File { path: dir.join(RECORD), message: e.to_string() })
    }

    /// The command that reruns shard `index` (this record's command line with `--shard`
    /// set to it, and `--resume`), shell-quoted.
    pub fn rerun(&self, index: usize) -> String {
        let mut args = Vec::new();
        let mut resume = false;
        let mut it = self.command.iter();
        while let Some(a) = it.next() {
            if a == "--shard" {
                it.next();
                args.push("--shard".to_string());
                args.push(format!("{index}/{}", self.shards));
            } else if a.starts_with("--shard=") {
                args.push(format!("--shard={index}/{}", self.shards));
            } else {
                resume |= a == "--resume";
                args.push(a.clone());
            }
        }
        if !resume {
            args.push("--resume".into());
        }
        let command = args.iter().map(|a| shell_quote(a)).collect::<Vec<_>>().join(" ");
        if self.cwd.is_empty() {
            command
        } else {
            format!("cd {} && {command}", shell_quote(&self.cwd))
        }
    }
}

/// `text` as one word of a POSIX shell (quoted only where needed).
pub fn shell_quote(text: &str) -> String {
    let plain = !text.is_empty() && text.chars().all(|c| c.is_ascii_alphanumeric() || "-_./:=,+@%".contains(c));
    if plain {
        text.to_string()
    } else {
        format!("'{}'", text.replace('\'', r"'\''"))
    }
}

/// One shard as found in the folder.
#[derive(Debug)]
pub struct FoundShard {
    pub dir: PathBuf,
    pub record: ShardRecord,
    /// The point files of each unit (its folder's `points/`), by table row.
    pub points: Vec<(Unit, Vec<PathBuf>)>,
    /// Points that failed to integrate (in the table, as in a single run): their rows.
    pub failed: Vec<usize>,
}

/// Every shard of `out`, checked to be complete, of one request and one plan.
#[derive(Debug)]
pub struct Collected {
    pub kind: String,
    pub shards: Vec<FoundShard>,
    /// The run's request (`sweep.json` / `map.json` of the shards).
    pub request: Request,
    pub points: usize,
}

/// Where a unit's point files are: a sweep shard's `points/`, a map row's `rows/row-NNNN/points/`.
fn unit_points(kind: &str, shard: &Path, unit: &Unit) -> PathBuf {
    if kind == "map" {
        super::map::row_dir(shard, unit.index).join("points")
    } else {
        shard.join("points")
    }
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path, what: &str) -> Result<T, ShardError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| ShardError::File { path: path.into(), message: e.to_string() })?;
    serde_json::from_str(&text).map_err(|e| ShardError::File { path: path.into(), message: format!("not {what}: {e}") })
}

/// Reads and checks every shard of `out`: all N present, every one of the same request (its
/// hash) and of the same plan, every planned point present exactly once and nothing else.
/// Each refusal names the shards and how to rerun them (`slurm`: the array script, if any).
pub fn collect(out: &Path) -> Result<Collected, ShardError> {
    let merge = |m: String| ShardError::Merge(m);
    let shards_dir = out.join(SHARDS);
    let entries = std::fs::read_dir(&shards_dir).map_err(|_| {
        merge(format!(
            "{} has no {SHARDS}/ folder: nothing to merge (run the shards first: `gearvib sweep|map … --shard K/N --out {}`)",
            out.display(),
            out.display()
        ))
    })?;
    let mut found = Vec::new();
    let mut started_only = Vec::new();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if name.starts_with('.') {
            continue;
        }
        let Ok(index) = name.parse::<usize>() else {
            return Err(merge(format!(
                "{} holds `{name}`, which is not a shard folder (shards are numbered 1, 2, …)",
                shards_dir.display()
            )));
        };
        let record_path = e.path().join(RECORD);
        if !record_path.exists() {
            started_only.push(index);
            continue;
        }
        let record: ShardRecord = read_json(&record_path, "a shard record")?;
        if record.shard != index {
            return Err(merge(format!(
                "{} is the record of shard {}, not of {index}: was a shard folder renamed?",
                record_path.display(),
                record.shard
            )));
        }
        found.push((index, e.path(), record));
    }
    found.sort_by_key(|f| f.0);
    let Some(first) = found.first().map(|f| f.2.clone()) else {
        return Err(merge(format!("{} holds no shard that started (no {RECORD} in any)", shards_dir.display())));
    };
    let (n, kind, hash, total_units) = (first.shards, first.kind.clone(), first.hash.clone(), first.total_units);
    // One request: the same model as run and the same settings in every shard.
    let odd: Vec<String> = found
        .iter()
        .filter(|(_, _, r)| r.hash != hash || r.kind != kind || r.shards != n || r.total_units != total_units)
        .map(|(i, _, r)| format!("shard {i}: {} of {} shards, hash {}", r.kind, r.shards, r.hash))
        .collect();
    if !odd.is_empty() {
        return Err(merge(format!(
            "the shards in {} are not of one run: shard {} is a {kind} of {n} shards with request hash {hash} \
             (model as run and settings), but {}; every shard must run the same model with the same options \
             — rerun the odd ones with the same command, or remove their folders",
            shards_dir.display(),
            found[0].0,
            odd.join("; ")
        )));
    }
    if let Some((i, _, _)) = found.iter().find(|(i, _, _)| *i > n) {
        return Err(merge(format!("shard folder {i} lies beyond the run's {n} shards")));
    }
    let rerun = |index: usize| {
        let mut how = format!("rerun it with: {}", first.rerun(index));
        let script = out.join("slurm").join("array.sbatch");
        if script.exists() {
            how +=
                &format!("\n    or under Slurm: sbatch --array={index} {}", shell_quote(&script.display().to_string()));
        }
        how
    };
    let mut problems = Vec::new();
    for k in 1..=n {
        if !found.iter().any(|f| f.0 == k) {
            let state = if started_only.contains(&k) { "started but wrote no point" } else { "has not run" };
            problems
                .push((k, format!("shard {k}/{n} {state} (no {}): {}", dir(out, k).join(RECORD).display(), rerun(k))));
        }
    }
    let mut shards = Vec::new();
    let mut request: Option<Request> = None;
    let mut points = 0;
    for (index, path, record) in found {
        let planned = block(index, n, total_units);
        if record.units.iter().map(|u| u.index).ne(planned.clone()) {
            return Err(merge(format!(
                "shard {index}/{n} computed chains {:?}, but shard {index} of {n} has chains {planned:?}: \
                 a shard of another gearvib version? rerun it with: {}",
                record.units.iter().map(|u| u.index).collect::<Vec<_>>(),
                first.rerun(index)
            )));
        }
        let marker = path.join(if kind == "map" { "map.json" } else { "sweep.json" });
        let r = Request::read(&marker, &format!("a {kind}"))
            .map_err(|e| ShardError::File { path: marker.clone(), message: e.to_string() })?;
        if r.hash != record.hash {
            return Err(merge(format!(
                "{} holds hash {}, its {RECORD} {}: the folder was written by two different runs; \
                 remove {} and {}",
                marker.display(),
                r.hash,
                record.hash,
                path.display(),
                rerun(index)
            )));
        }
        request.get_or_insert(r);
        let mut units = Vec::new();
        let mut missing = 0;
        let mut missing_rows = Vec::new();
        let mut failed = Vec::new();
        for unit in &record.units {
            let folder = unit_points(&kind, &path, unit);
            let mut files = Vec::new();
            for row in unit.first_row..unit.first_row + unit.rows {
                let file = folder.join(format!("row-{row:06}.json"));
                if file.is_file() {
                    let p: StoredPoint = read_json(&file, "a finished point")?;
                    if p.row != row {
                        return Err(merge(format!("{} holds row {}, not row {row}", file.display(), p.row)));
                    }
                    if !p.ok {
                        failed.push(row);
                    }
                    files.push(file);
                } else {
                    missing += 1;
                    if missing_rows.len() < 8 {
                        missing_rows.push(if kind == "map" {
                            format!("{}:{row}", unit.index)
                        } else {
                            row.to_string()
                        });
                    }
                }
            }
            points += files.len();
            units.push((unit.clone(), files));
        }
        // Nothing but the planned points (a point of another shard copied in would be twice in
        // the result); a sweep shard's chains share one points/ folder.
        let mut planned: std::collections::BTreeMap<PathBuf, Vec<std::ops::Range<usize>>> = Default::default();
        for unit in &record.units {
            planned
                .entry(unit_points(&kind, &path, unit))
                .or_default()
                .push(unit.first_row..unit.first_row + unit.rows);
        }
        for (folder, ranges) in &planned {
            for e in std::fs::read_dir(folder).into_iter().flatten().flatten() {
                let name = e.file_name().to_string_lossy().to_string();
                let Some(row) = name.strip_prefix("row-").and_then(|s| s.strip_suffix(".json")) else { continue };
                if !row.parse::<usize>().is_ok_and(|r| ranges.iter().any(|p| p.contains(&r))) {
                    return Err(merge(format!(
                        "{} is not a point of shard {index}/{n} (its points there are rows {ranges:?}): \
                         the point would be in the result twice or belongs to another run; remove it",
                        e.path().display()
                    )));
                }
            }
        }
        if kind == "map" {
            // Row folders of other shards' rows.
            let rows = path.join("rows");
            for e in std::fs::read_dir(&rows).into_iter().flatten().flatten() {
                let name = e.file_name().to_string_lossy().to_string();
                let r = name.strip_prefix("row-").and_then(|s| s.parse::<usize>().ok());
                if !r.is_some_and(|r| record.units.iter().any(|u| u.index == r)) {
                    return Err(merge(format!(
                        "{} is not a row of shard {index}/{n} (its rows are {planned:?}); remove it",
                        e.path().display()
                    )));
                }
            }
        }
        if missing > 0 {
            let total: usize = record.units.iter().map(|u| u.rows).sum();
            let label = if kind == "map" { "row:col" } else { "rows" };
            problems.push((
                index,
                format!(
                    "shard {index}/{n} is incomplete: {missing} of its {total} points missing ({label} {}{}): {}",
                    missing_rows.join(", "),
                    if missing > missing_rows.len() { ", …" } else { "" },
                    rerun(index)
                ),
            ));
        }
        shards.push(FoundShard { dir: path, record, points: units, failed });
    }
    if !problems.is_empty() {
        problems.sort();
        let problems: Vec<String> = problems.into_iter().map(|p| p.1).collect();
        return Err(merge(format!(
            "{} cannot be merged yet; nothing was written:\n  {}",
            out.display(),
            problems.join("\n  ")
        )));
    }
    let request = request.ok_or_else(|| merge("no shard holds a request".into()))?;
    Ok(Collected { kind, shards, request, points })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_refuse_what_is_out_of_range() {
        assert_eq!("3/8".parse::<Shard>().unwrap(), Shard { index: 3, count: 8 });
        for bad in ["0/4", "5/4", "1/0", "3", "a/4", "-1/4"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert!("0/4".parse::<Shard>().unwrap_err().to_string().contains("between 1 and N = 4"));
    }

    /// The blocks tile the chains: every chain in exactly one shard, in order, none empty.
    #[test]
    fn blocks_partition_the_chains() {
        for total in 1..30 {
            for n in 1..=total {
                let mut next = 0;
                for k in 1..=n {
                    let b = Shard { index: k, count: n }.units(total, "chains", "").unwrap();
                    assert_eq!(b.start, next);
                    assert!(!b.is_empty());
                    next = b.end;
                }
                assert_eq!(next, total);
            }
        }
        let e = Shard { index: 1, count: 3 }.units(2, "chains", "use --chains").unwrap_err().to_string();
        assert!(e.contains("2 chains but 3 shards") && e.contains("--chains"), "{e}");
    }

    #[test]
    fn the_rerun_command_names_the_shard_and_resumes() {
        let record = ShardRecord {
            kind: "map".into(),
            shard: 1,
            shards: 4,
            hash: String::new(),
            total_units: 4,
            units: Vec::new(),
            model: String::new(),
            command: ["gearvib", "map", "/a b/m.toml", "--shard", "1/4", "--out", "o"].map(String::from).to_vec(),
            cwd: "/w".into(),
        };
        assert_eq!(record.rerun(3), "cd /w && gearvib map '/a b/m.toml' --shard 3/4 --out o --resume");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
    }
}
