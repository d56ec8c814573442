//! `gearvib slurm sweep|map MODEL … --shards N --out DIR`: Slurm job scripts for a sharded
//! run (docs/cluster.md). Slurm distributes, gearvib computes its share (`--shard K/N`) and
//! merges (`gearvib merge`); nothing here schedules.
//!
//! The shards' command line is the one given here, re-spelled from clap's matches (every
//! option the user gave, as `--name=value`, so negative numbers and values with spaces stay
//! one word), with the model replaced by its copy in DIR/slurm, `--out` made absolute and
//! `--shard "$SLURM_ARRAY_TASK_ID/N" --resume` added: a task that is rerun continues its shard.

use super::map::MapArgs;
use super::sweep::SweepArgs;
use super::CliError;
use gearvib::sweep::map::Axis;
use gearvib::sweep::shard::{shell_quote, Shard};
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args, Serialize)]
pub struct SlurmArgs {
    #[command(subcommand)]
    pub run: SlurmRun,
}

#[derive(Debug, clap::Subcommand, Serialize)]
pub enum SlurmRun {
    /// A sweep, sharded by its chains (`gearvib sweep`'s arguments and options).
    Sweep(SlurmSweep),
    /// A map, sharded by its rows (`gearvib map`'s arguments and options).
    Map(SlurmMap),
}

#[derive(Debug, clap::Args, Serialize)]
pub struct SlurmSweep {
    #[command(flatten)]
    pub run: SweepArgs,
    #[command(flatten)]
    pub job: JobArgs,
}

#[derive(Debug, clap::Args, Serialize)]
pub struct SlurmMap {
    #[command(flatten)]
    pub run: MapArgs,
    #[command(flatten)]
    pub job: JobArgs,
}

/// The job's resources; every other option is the command's.
#[derive(Debug, clap::Args, Serialize)]
pub struct JobArgs {
    /// Array tasks (shards), at most the run's chains (sweep directions split by --chains;
    /// map rows). See docs/cluster.md on sizing them.
    #[arg(long)]
    pub shards: usize,
    /// Slurm partition of every job (sbatch --partition) [default: the cluster's].
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit of every job (each shard's task, the merge, the report), as sbatch takes it
    /// (`30`, `2:00:00`, `1-12:00:00`) [default: the partition's].
    #[arg(long)]
    pub time: Option<String>,
    /// Cores of each shard's task: its threads (SLURM_CPUS_PER_TASK). A chain uses one core,
    /// so cores beyond the shard's chains stay idle.
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: usize,
    /// Memory of every job, as sbatch takes it (`2G`, `500M`) [default: the partition's].
    #[arg(long)]
    pub mem: Option<String>,
    /// Any other sbatch option for every job, e.g. `--sbatch=--account=vib` (repeatable).
    #[arg(long = "sbatch", value_name = "OPTION", allow_hyphen_values = true)]
    pub sbatch: Vec<String>,
    /// Submit the jobs (DIR/slurm/submit.sh) and print their ids.
    #[arg(long)]
    pub submit: bool,
}

/// Options of the job, not passed on to the shards (by clap id).
const JOB_IDS: [&str; 7] = ["shards", "partition", "time", "cpus_per_task", "mem", "sbatch", "submit"];

pub fn run(args: &SlurmArgs, matches: &clap::ArgMatches) -> Result<(), CliError> {
    let usage = |m: String| CliError::Usage(m);
    let (kind, point, model_path, out, job) = match &args.run {
        SlurmRun::Sweep(a) => ("sweep", &a.run.point, &a.run.model, &a.run.out, &a.job),
        SlurmRun::Map(a) => ("map", &a.run.point, &a.run.model, &a.run.out, &a.job),
    };
    if point.shard.is_some() {
        return Err(usage("`gearvib slurm` gives each task its --shard; do not give one".into()));
    }
    if job.shards == 0 {
        return Err(usage("--shards must be at least 1".into()));
    }
    if job.cpus_per_task == 0 {
        return Err(usage("--cpus-per-task must be at least 1".into()));
    }
    // The request as the shards will see it, checked now rather than in N queued tasks.
    let (model, _) = point.load_model(model_path)?;
    point.point_settings(&model)?;
    let (chains, what, more) = match &args.run {
        SlurmRun::Sweep(a) => {
            let range = a.run.range();
            range.check().map_err(|e| usage(e.to_string()))?;
            gearvib::sweep::Parameter::parse(&a.run.param, &model).map_err(|e| usage(e.to_string()))?;
            (range.plan().len(), "chains", "--chains K splits each direction into K chains, as on one machine")
        }
        SlurmRun::Map(a) => {
            let x = Axis::parse("--x", &a.run.x, &model).map_err(|e| usage(e.to_string()))?;
            let y = Axis::parse("--y", &a.run.y, &model).map_err(|e| usage(e.to_string()))?;
            if x.parameter == y.parameter {
                return Err(usage("--x and --y must be two different parameters".into()));
            }
            (y.points, "rows", "a map shards by rows: give --y more points or use fewer --shards")
        }
    };
    Shard { index: 1, count: job.shards }
        .units(chains, what, more)
        .map_err(|e| usage(e.to_string().replacen("--shard 1/", "--shards ", 1)))?;

    let dir = std::path::absolute(out).map_err(|e| usage(format!("{}: {e}", out.display())))?;
    let slurm = dir.join("slurm");
    // The shards run on a copy of the model, so that editing the file while they queue changes
    // nothing; a model that names housing files beside it is run where it is.
    let model_abs = std::path::absolute(model_path).map_err(|e| usage(format!("{}: {e}", model_path.display())))?;
    let imported =
        matches!(model.housing.as_ref().map(|h| &h.source), Some(gearvib::model::HousingSource::Imported(_)));
    let run_model = if imported { model_abs.clone() } else { slurm.join("model.toml") };
    let text = std::fs::read_to_string(model_path).map_err(|e| usage(format!("{}: {e}", model_path.display())))?;

    let sub = matches
        .subcommand_matches("slurm")
        .and_then(|m| m.subcommand_matches(kind))
        .ok_or_else(|| usage("internal: no matches of the slurm command".into()))?;
    let definition = super::command();
    let definition = definition
        .find_subcommand("slurm")
        .and_then(|c| c.find_subcommand(kind))
        .ok_or_else(|| usage("internal: no slurm subcommand".into()))?;
    let mut words = vec![kind.to_string(), run_model.display().to_string()];
    words.extend(passed_options(definition, sub)?);
    words.extend(["--shard".to_string(), format!("${{SLURM_ARRAY_TASK_ID}}/{}", job.shards), "--resume".into()]);
    words.extend(["--out".to_string(), dir.display().to_string()]);

    let binary = std::env::current_exe().map_err(|e| usage(format!("cannot find the gearvib binary: {e}")))?;
    let binary = binary.canonicalize().unwrap_or(binary);
    let version = format!("gearvib {}", env!("CARGO_PKG_VERSION"));
    let files = Scripts { kind, job, dir: &dir, slurm: &slurm, binary: &binary, version: &version }.render(&words);

    // An existing set of scripts is replaced only by the same (a rerun of this command).
    for (name, content) in &files {
        let path = slurm.join(name);
        if let Ok(old) = std::fs::read_to_string(&path) {
            if &old != content {
                return Err(usage(format!(
                    "{} holds job scripts of another request ({name} differs); choose another --out or remove {}",
                    dir.display(),
                    slurm.display()
                )));
            }
        }
    }
    gearvib_output::ensure_dir(slurm.join("logs"))?;
    if !imported {
        gearvib_output::write_atomic(slurm.join("model.toml"), text.as_bytes())?;
    }
    for (name, content) in &files {
        gearvib_output::write_atomic(slurm.join(name), content.as_bytes())?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(slurm.join(name), std::fs::Permissions::from_mode(0o755));
        }
    }
    let hash = std::fs::read(&binary).map(|b| blake3::hash(&b).to_hex().to_string()).unwrap_or_default();
    let info = format!(
        "{version}\nbinary {}\nbinary_blake3 {hash}\nmodel {}\nwritten_by {}\n",
        binary.display(),
        model_abs.display(),
        super::command_line().iter().map(|a| shell_quote(a)).collect::<Vec<_>>().join(" ")
    );
    gearvib_output::write_atomic(slurm.join("version.txt"), info.as_bytes())?;
    let submit = slurm.join("submit.sh");
    let q = |p: &Path| shell_quote(&p.display().to_string());
    say!(
        "wrote the jobs of a {kind} in {} shards ({chains} {what}) to {}{}",
        job.shards,
        slurm.display(),
        if imported { " (the model names housing files beside it: the shards read it where it is)" } else { "" }
    );
    say!(
        "submit with: bash {}\n  (sbatch --parsable {}; then sbatch --dependency=afterok:<array id> {}; \
         sbatch --dependency=afterany:<array id> {})",
        q(&submit),
        q(&slurm.join("array.sbatch")),
        q(&slurm.join("merge.sbatch")),
        q(&slurm.join("report.sbatch"))
    );
    if job.submit {
        let o = std::process::Command::new("bash")
            .arg(&submit)
            .output()
            .map_err(|e| usage(format!("cannot run bash {}: {e}", submit.display())))?;
        if !o.status.success() {
            return Err(usage(format!(
                "submitting failed ({}): {}{}",
                o.status,
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            )));
        }
        say!("{}", String::from_utf8_lossy(&o.stdout).trim_end());
    }
    Ok(())
}

/// Every option the user gave to `definition` (the slurm form of sweep or map), as the shards
/// take it: `--name=value` per value, `--name` per flag; not the model, --out, --resume and
/// the job's own options.
fn passed_options(definition: &clap::Command, matches: &clap::ArgMatches) -> Result<Vec<String>, CliError> {
    let mut words = Vec::new();
    for arg in definition.get_arguments() {
        let id = arg.get_id().as_str();
        if JOB_IDS.contains(&id) || ["model", "out", "resume", "shard"].contains(&id) {
            continue;
        }
        if matches.value_source(id) != Some(clap::parser::ValueSource::CommandLine) {
            continue;
        }
        let Some(long) = arg.get_long() else { continue };
        if arg.get_action().takes_values() {
            for v in matches.get_raw(id).into_iter().flatten() {
                let v = v.to_str().ok_or_else(|| CliError::Usage(format!("--{long}: not UTF-8")))?;
                words.push(format!("--{long}={v}"));
            }
        } else if matches.get_flag(id) {
            words.push(format!("--{long}"));
        }
    }
    Ok(words)
}

/// The job scripts of a run.
struct Scripts<'a> {
    kind: &'a str,
    job: &'a JobArgs,
    dir: &'a Path,
    slurm: &'a Path,
    binary: &'a PathBuf,
    version: &'a str,
}

impl Scripts<'_> {
    /// `(file name, content)` of array.sbatch, merge.sbatch, report.sbatch and submit.sh;
    /// `words` the shard's command line after the program (`$` words left to the shell).
    fn render(&self, words: &[String]) -> Vec<(&'static str, String)> {
        let q = |p: &Path| shell_quote(&p.display().to_string());
        let (dir, slurm, n) = (q(self.dir), q(self.slurm), self.job.shards);
        let logs = self.slurm.join("logs");
        let header = |name: &str, log: &str, cpus: usize| {
            let mut h = format!(
                "#!/bin/bash\n# The {name} job of a sharded gearvib {} (written by `gearvib slurm`; docs/cluster.md).\n\
                 #SBATCH --job-name=gearvib-{}-{name}\n#SBATCH --cpus-per-task={cpus}\n#SBATCH --output={}\n",
                self.kind,
                self.kind,
                logs.join(log).display()
            );
            for (option, value) in
                [("partition", &self.job.partition), ("time", &self.job.time), ("mem", &self.job.mem)]
            {
                if let Some(v) = value {
                    h += &format!("#SBATCH --{option}={v}\n");
                }
            }
            for extra in &self.job.sbatch {
                h += &format!("#SBATCH {extra}\n");
            }
            h + &format!(
                "set -euo pipefail\ngearvib={}\nversion=\"$(\"$gearvib\" --version 2>&1)\" || \
                 {{ echo \"cannot run $gearvib: $version\" >&2; exit 2; }}\n\
                 if [ \"$version\" != {} ]; then\n  echo \"$gearvib is $version, but these jobs were written for {} \
                 (see {}/version.txt)\" >&2\n  exit 2\nfi\n",
                q(self.binary),
                shell_quote(self.version),
                self.version,
                self.slurm.display()
            )
        };
        let shard_words: Vec<String> = words
            .iter()
            .map(|w| if w.starts_with("${SLURM_ARRAY_TASK_ID}") { format!("\"{w}\"") } else { shell_quote(w) })
            .collect();
        let array = header("shards", "shard-%a.out", self.job.cpus_per_task).replacen(
            "#SBATCH --cpus-per-task",
            &format!("#SBATCH --array=1-{n}\n#SBATCH --cpus-per-task"),
            1,
        ) + &format!(
            "echo \"shard ${{SLURM_ARRAY_TASK_ID}}/{n} of {} on $(hostname)\"\nexec \"$gearvib\" {}\n",
            self.dir.display(),
            shard_words.join(" ")
        );
        let merge = header("merge", "merge.out", 1) + &format!("exec \"$gearvib\" merge {dir}\n");
        let report = header("report", "report.out", 1).replace("set -euo pipefail", "set -uo pipefail")
            + &format!(
                "report={slurm}/report.txt\n\
                 if \"$gearvib\" merge --check {dir} >\"$report\" 2>&1; then\n  cat \"$report\"\n  exit 0\nfi\n\
                 cat \"$report\"\n\
                 echo \"FAILED shards of {}: see above (logs in {}/shard-K.out)\"\n\
                 if [ -n \"${{GEARVIB_MERGE_JOB:-}}\" ]; then\n  \
                 echo \"the merge job $GEARVIB_MERGE_JOB waits for every shard to succeed (afterok) and can no longer \
                 start: cancelling it\"\n  scancel \"$GEARVIB_MERGE_JOB\" || true\nfi\n\
                 echo \"after the shards are rerun: sbatch {slurm}/merge.sbatch (or $gearvib merge {dir})\"\nexit 1\n",
                self.dir.display(),
                logs.display()
            );
        let submit = format!(
            "#!/bin/bash\n# Submits the shards of {} (written by `gearvib slurm`; docs/cluster.md): the array,\n\
             # then the merge job (afterok: every shard succeeded) and the report job (afterany).\n\
             # Options given to this script go to the array's sbatch (e.g. --hold, --qos=…).\n\
             set -euo pipefail\ndir={slurm}\n\
             array=$(sbatch --parsable \"$@\" \"$dir/array.sbatch\")\narray=${{array%%;*}}\n\
             merge=$(sbatch --parsable --dependency=afterok:\"$array\" \"$dir/merge.sbatch\")\nmerge=${{merge%%;*}}\n\
             report=$(sbatch --parsable --dependency=afterany:\"$array\" --export=ALL,GEARVIB_MERGE_JOB=\"$merge\" \
             \"$dir/report.sbatch\")\nreport=${{report%%;*}}\n\
             printf '%s\\n' \"$array\" \"$merge\" \"$report\" >\"$dir/job-ids.txt\"\n\
             echo \"array job $array (shards 1-{n}), merge job $merge (afterok:$array), report job $report \
             (afterany:$array)\"\n",
            self.dir.display()
        );
        vec![("array.sbatch", array), ("merge.sbatch", merge), ("report.sbatch", report), ("submit.sh", submit)]
    }
}
