//! `--shard K/N` of `sweep` and `map`: which chains a shard computes, where it writes them,
//! and its record (`gearvib::sweep::shard`; docs/cluster.md).

use super::{CliError, ModelSource};
use gearvib::sweep::shard::{self, Shard, ShardRecord, Unit};
use gearvib::sweep::store::Request;
use std::path::{Path, PathBuf};

/// `SLURM_CPUS_PER_TASK` (set inside a Slurm job with `--cpus-per-task`): the threads of a
/// shard when `--threads` is not given, so that a task uses the cores it was given and no more.
pub(super) fn slurm_cpus() -> Option<usize> {
    std::env::var("SLURM_CPUS_PER_TASK").ok()?.trim().parse().ok().filter(|&n: &usize| n > 0)
}

/// The folder a run writes: `out`, or `out/shards/K` for shard K.
pub(super) fn out_dir(out: &Path, shard: Option<Shard>) -> PathBuf {
    match shard {
        Some(s) => shard::dir(out, s.index),
        None => out.to_path_buf(),
    }
}

/// A shard's share of a run's chains.
pub(super) struct Share {
    shard: Shard,
    total_units: usize,
    pub units: Vec<Unit>,
}

/// The share of `shard` among `chains` (each chain's first table row and its number of
/// points), or `None` without `--shard`; refused where there are fewer chains than shards
/// (`what` names them, `more` says how to get more).
pub(super) fn share(
    shard: Option<Shard>,
    chains: &[(usize, usize)],
    what: &str,
    more: &str,
) -> Result<Option<Share>, CliError> {
    let Some(shard) = shard else { return Ok(None) };
    let block = shard.units(chains.len(), what, more).map_err(|e| CliError::Usage(e.to_string()))?;
    let units = block.map(|index| Unit { index, first_row: chains[index].0, rows: chains[index].1 }).collect();
    Ok(Some(Share { shard, total_units: chains.len(), units }))
}

impl Share {
    /// Writes `dir/shard.json` and the model's copy (`model.toml`, as the summary writes it at
    /// the end), before the shard's first point: a shard killed before it ends still says what
    /// it was and how to rerun it.
    pub(super) fn record(
        &self,
        kind: &str,
        request: &Request,
        source: &ModelSource,
        dir: &Path,
    ) -> Result<(), CliError> {
        gearvib_output::write_atomic(dir.join(super::summary::MODEL_COPY), source.text.as_bytes())?;
        let record = ShardRecord {
            kind: kind.to_string(),
            shard: self.shard.index,
            shards: self.shard.count,
            hash: request.hash.clone(),
            total_units: self.total_units,
            units: self.units.clone(),
            model: source.model.clone(),
            command: super::command_line(),
            cwd: std::env::current_dir().map(|d| d.display().to_string()).unwrap_or_default(),
        };
        record.write(dir).map_err(|e| CliError::Usage(e.to_string()))
    }

    /// The `shard` entry of the shard's `summary.json` settings.
    pub(super) fn summary(&self) -> (&'static str, serde_json::Value) {
        let chains: Vec<usize> = self.units.iter().map(|u| u.index).collect();
        ("shard", serde_json::json!({ "index": self.shard.index, "count": self.shard.count, "chains": chains }))
    }
}
