//! `gearvib merge DIR`: the shards of a sweep or map (`--shard K/N --out DIR`) into the single
//! run's folder (docs/cluster.md).
//!
//! The checks are the library's (`gearvib::sweep::shard::collect`: every shard present, of one
//! request, every point exactly once) plus one model text for all. Only then is anything
//! written: the points (and a map's row folders) copied byte for byte, and the rest written
//! by the same code that ends a single run (`sweep::write_results`, `map::write_results`), from
//! the first shard's own command line parsed again, so the tables and plots are the single
//! run's bytes.

use super::{CliError, ModelSource};
use gearvib::model::Model;
use gearvib::sweep::map::{row_dir, Axis, MapStore};
use gearvib::sweep::shard::{self, Collected};
use gearvib::sweep::store::{Request, Store};
use gearvib::sweep::Parameter;
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args, Serialize)]
pub struct MergeArgs {
    /// The --out folder the shards were run with (it holds shards/1 … shards/N).
    pub dir: PathBuf,
    /// Only check that every shard is complete and of one run, naming each shard to rerun
    /// and how; write nothing. Exits with 1 if a shard is missing or incomplete (the Slurm
    /// report job runs this).
    #[arg(long)]
    pub check: bool,
}

pub fn run(args: &MergeArgs) -> Result<(), CliError> {
    let usage = |m: String| CliError::Usage(m);
    let collected = shard::collect(&args.dir).map_err(|e| usage(e.to_string()))?;
    let first = &collected.shards[0];
    let n = first.record.shards;
    // One model as run: the shards' copies hash alike (summary.json's model_hash).
    let copy = |dir: &Path| {
        let path = dir.join(super::summary::MODEL_COPY);
        std::fs::read_to_string(&path).map_err(|e| usage(format!("{}: {e}", path.display())))
    };
    let text = copy(&first.dir)?;
    let hash = blake3::hash(text.as_bytes()).to_hex().to_string();
    for s in &collected.shards[1..] {
        let other = blake3::hash(copy(&s.dir)?.as_bytes()).to_hex().to_string();
        if other != hash {
            return Err(usage(format!(
                "the shards disagree on the model: shard {}/{n}'s model.toml hashes to {hash}, shard {}/{n}'s to \
                 {other}; rerun every shard with the same model file (nothing was written)",
                first.record.shard, s.record.shard
            )));
        }
    }
    let failed: Vec<String> = collected
        .shards
        .iter()
        .filter(|s| !s.failed.is_empty())
        .map(|s| format!("shard {}/{n}: rows {:?}", s.record.shard, s.failed))
        .collect();
    let failed_note = if failed.is_empty() {
        String::new()
    } else {
        format!(
            "; points that failed to integrate (recorded as failed, as a single run records them; the reasons \
             are in the error column): {}",
            failed.join("; ")
        )
    };
    if args.check {
        say!(
            "{}: all {n} shards of the {} are complete, {} points{failed_note}; `gearvib merge {}` writes the result",
            args.dir.display(),
            collected.kind,
            collected.points,
            shard::shell_quote(&args.dir.display().to_string())
        );
        return Ok(());
    }
    // The first shard's own command line, parsed as it was: the same options for the folder's
    // tables, plots and summary as the run had.
    let matches = super::command()
        .try_get_matches_from(&first.record.command)
        .map_err(|e| usage(format!("the command line of shard {} does not parse: {e}", first.record.shard)))?;
    let cli = <super::Cli as clap::FromArgMatches>::from_arg_matches(&matches).map_err(|e| usage(e.to_string()))?;
    let record_model = first.record.model.clone();
    let load = |no_plausibility: bool, sets: &[String]| -> Result<(Model, ModelSource), CliError> {
        let options = gearvib::model::ValidateOptions { plausibility: !no_plausibility };
        let model = Model::from_toml_str_at_with(&text, Path::new(&record_model), options).map_err(CliError::Model)?;
        let source = ModelSource {
            model: record_model.clone(),
            name: model.name.clone(),
            text: text.clone(),
            sets: sets.to_vec(),
        };
        Ok((model, source))
    };
    let merged = Some(("merged", serde_json::json!({ "shards": n })));
    let wrote = match cli.command {
        super::Command::Sweep(mut a) if collected.kind == "sweep" => {
            let (model, source) = load(a.point.no_plausibility, &a.point.sets)?;
            let parameter = Parameter::parse(&a.param, &model).map_err(|e| usage(e.to_string()))?;
            a.out.clone_from(&args.dir);
            a.point.shard = None;
            let store = merge_sweep(&args.dir, &collected)?;
            let wall = store.points().iter().map(|p| p.wall_seconds).sum();
            let threads = a.point.threads()?;
            // `collect` refused a folder with a point missing: every planned point is here.
            let run = (threads, wall, 0, store.points().len());
            super::sweep::write_results(&a, &store, &model, &parameter, &source, run, merged)?.points
        }
        super::Command::Map(mut a) if collected.kind == "map" => {
            let (model, source) = load(a.point.no_plausibility, &a.point.sets)?;
            let x = Axis::parse("--x", &a.x, &model).map_err(|e| usage(e.to_string()))?;
            let y = Axis::parse("--y", &a.y, &model).map_err(|e| usage(e.to_string()))?;
            a.out.clone_from(&args.dir);
            a.point.shard = None;
            let store = merge_map(&args.dir, &collected, y.values())?;
            let wall = store.points().iter().map(|(_, _, p)| p.wall_seconds).sum();
            let threads = a.point.threads()?;
            let plane = (&model, &x, &y, &collected.request);
            let run = (threads, wall, 0, store.points().len());
            super::map::write_results(&a, &store, &args.dir, plane, &source, run, merged)?.points
        }
        _ => {
            return Err(usage(format!(
                "shard {}'s command line is not a {} (`{}`)",
                first.record.shard,
                collected.kind,
                first.record.command.join(" ")
            )))
        }
    };
    say!("merged {n} shards: {wrote} points of the {}{failed_note}; wrote {}", collected.kind, args.dir.display());
    Ok(())
}

/// Refuses a folder that already holds another run (a merge of the same request may be
/// redone: it writes the same files).
fn refuse_other_run(dir: &Path, marker: &str, other: &str, request: &Request, what: &str) -> Result<(), CliError> {
    let usage = |m: String| Err(CliError::Usage(m));
    if dir.join(other).exists() {
        return usage(format!("{} holds a result of another kind ({other}); nothing was written", dir.display()));
    }
    let path = dir.join(marker);
    if path.exists() {
        let found = Request::read(&path, what).map_err(|e| CliError::Usage(e.to_string()))?;
        if found.hash != request.hash {
            return usage(format!(
                "{} already holds a {what} of another model or other settings (hash {}, the shards' {}); \
                 nothing was written",
                dir.display(),
                found.hash,
                request.hash
            ));
        }
    } else if std::fs::read_dir(dir.join(if what == "map" { "rows" } else { "points" }))
        .is_ok_and(|mut d| d.any(|e| e.is_ok_and(|e| e.file_name().to_string_lossy().starts_with("row-"))))
    {
        return usage(format!("{} already holds {what} points without {marker}; nothing was written", dir.display()));
    }
    Ok(())
}

/// Copies `from` to `to` (atomically), byte for byte.
fn copy_file(from: &Path, to: &Path) -> Result<(), CliError> {
    let bytes = std::fs::read(from).map_err(|e| CliError::Usage(format!("{}: {e}", from.display())))?;
    gearvib_output::write_atomic(to, &bytes)?;
    Ok(())
}

/// The regular, visible files of `dir` (no temporaries of a killed run).
fn files_in(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()) && !e.file_name().to_string_lossy().starts_with('.'))
        .map(|e| e.path())
        .collect();
    files.sort();
    files
}

/// The sweep folder `dir` with every shard's points.
fn merge_sweep(dir: &Path, c: &Collected) -> Result<Store, CliError> {
    let usage = |m: String| CliError::Usage(m);
    refuse_other_run(dir, "sweep.json", "map.json", &c.request, "sweep")?;
    let _folder = gearvib_output::InPlaceDir::open(dir, &["points"])?;
    // The folder's record first (a sweep folder's points need it), then the points, then the
    // folder opened again with them.
    Store::open(dir, c.request.clone(), true).map_err(|e| usage(e.to_string()))?;
    for s in &c.shards {
        for (_, files) in &s.points {
            for f in files {
                copy_file(f, &dir.join("points").join(f.file_name().unwrap_or_default()))?;
            }
        }
    }
    let store = Store::open(dir, c.request.clone(), true).map_err(|e| usage(e.to_string()))?;
    store.write_tables().map_err(|e| usage(e.to_string()))?;
    Ok(store)
}

/// The map folder `dir` with every shard's row folders.
fn merge_map(dir: &Path, c: &Collected, y_values: Vec<f64>) -> Result<MapStore, CliError> {
    let usage = |m: String| CliError::Usage(m);
    refuse_other_run(dir, "map.json", "sweep.json", &c.request, "map")?;
    let rows = y_values.len();
    let subfolders: Vec<String> = (0..rows)
        .flat_map(|r| {
            let d = row_dir(Path::new(""), r);
            [d.display().to_string(), d.join("points").display().to_string()]
        })
        .collect();
    let subfolders: Vec<&str> = subfolders.iter().map(String::as_str).collect();
    let _folder = gearvib_output::InPlaceDir::open(dir, &subfolders)?;
    gearvib_output::write_json(dir.join("map.json"), &c.request)?;
    let mut requests = Vec::new();
    for s in &c.shards {
        for (unit, _) in &s.points {
            let (from, to) = (row_dir(&s.dir, unit.index), row_dir(dir, unit.index));
            gearvib_output::ensure_dir(to.join("points"))?;
            for sub in ["", "points"] {
                for f in files_in(&from.join(sub)) {
                    copy_file(&f, &to.join(sub).join(f.file_name().unwrap_or_default()))?;
                }
            }
            let request = Request::read(&to.join("sweep.json"), "a map row").map_err(|e| usage(e.to_string()))?;
            requests.push((unit.index, request));
        }
    }
    requests.sort_by_key(|r| r.0);
    MapStore::open_rows(dir, &c.request, requests, y_values, true).map_err(|e| usage(e.to_string()))
}
