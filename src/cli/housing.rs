//! `gearvib housing …`: check, reduce and export housing FE matrices.

use super::summary::Summary;
use super::CliError;
use gearvib::housing::HousingSubsystem;
use gearvib::modal::cache::ModeCache;
use gearvib_output::Table;
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct HousingArgs {
    #[command(subcommand)]
    pub command: HousingCommand,
}

#[derive(Debug, clap::Subcommand)]
pub enum HousingCommand {
    /// Validate housing matrix files and print their sizes, nonzeros and symmetry.
    ///
    /// Reads the Matrix Market (coordinate or array, real, general or symmetric; Harwell–Boeing
    /// for the extensions .rsa/.rua/.hb) mass and stiffness files, optionally a damping file and a node table, and checks: square, equal
    /// sizes, declared symmetry honoured, symmetry of general storage within 1e-8, finite
    /// values, no duplicates, node table consistent with the matrices, mass matrix positive
    /// definite (by factorising it). Exits with 0 when valid, 1 with the file and line otherwise.
    Check(FilesArgs),
    /// The lowest modes of a housing (imported, or the built-in generated one).
    ///
    /// Sparse shift-invert block Lanczos; every mode's relative residual ‖Kv − λMv‖/‖Kv‖ is
    /// checked against 1e-8 and a Sturm count confirms no mode below the highest was skipped.
    /// Results are cached on disk keyed by the matrices (see --cache). Writes modes.csv and
    /// summary.json (frequencies, residuals, Sturm check) to --out.
    Modes(ModesArgs),
    /// Write the built-in generated housing as mass.mtx, stiffness.mtx and nodes.csv.
    ///
    /// The matrices are in Matrix Market coordinate real symmetric format (lower triangle,
    /// SI units; the stiffness includes the feet springs); nodes.csv lists node id, x, y, z and
    /// the 1-based matrix row of each DOF, so the files can be read back with `gearvib housing`
    /// or by other tools.
    Export(ExportArgs),
}

#[derive(Debug, clap::Args, serde::Serialize)]
pub struct FilesArgs {
    /// Mass matrix (Matrix Market).
    #[arg(long)]
    pub mass: PathBuf,
    /// Stiffness matrix (Matrix Market).
    #[arg(long)]
    pub stiffness: PathBuf,
    /// Damping matrix (Matrix Market), optional.
    #[arg(long)]
    pub damping: Option<PathBuf>,
    /// Node table (CSV: node,x,y,z,ux,uy,uz[,rx,ry,rz] with 1-based matrix rows).
    #[arg(long)]
    pub nodes: Option<PathBuf>,
}

#[derive(Debug, clap::Args, serde::Serialize)]
pub struct ModesArgs {
    /// Mass matrix (Matrix Market); without --mass and --stiffness the built-in generated
    /// housing is used.
    #[arg(long, requires = "stiffness")]
    pub mass: Option<PathBuf>,
    /// Stiffness matrix (Matrix Market).
    #[arg(long, requires = "mass")]
    pub stiffness: Option<PathBuf>,
    /// Damping matrix (Matrix Market), optional (not used by the undamped modes).
    #[arg(long)]
    pub damping: Option<PathBuf>,
    /// Node table (CSV), optional.
    #[arg(long)]
    pub nodes: Option<PathBuf>,
    /// Number of lowest modes (`--count` is the former name, still accepted).
    #[arg(long, alias = "count", value_name = "N", default_value_t = 100)]
    pub modes: usize,
    /// Folder for modes.csv and summary.json.
    #[arg(long, default_value = "gearvib-out/housing-modes")]
    pub out: PathBuf,
    #[command(flatten)]
    pub cache: CacheArgs,
    #[command(flatten)]
    pub memory: super::MemoryArgs,
}

/// Where the housing's reduced bases are cached.
#[derive(Debug, Clone, clap::Args, serde::Serialize)]
pub struct CacheArgs {
    /// Folder of the housing's reduced-basis cache [default: $GEARVIB_CACHE,
    /// $XDG_CACHE_HOME/gearvib or ~/.cache/gearvib].
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Do not read or write the housing cache.
    #[arg(long, conflicts_with = "cache")]
    pub no_cache: bool,
}

impl CacheArgs {
    pub fn cache(&self) -> Option<ModeCache> {
        if self.no_cache {
            None
        } else {
            Some(ModeCache::new(self.cache.clone().unwrap_or_else(ModeCache::default_dir)))
        }
    }
}

#[derive(Debug, clap::Args, serde::Serialize)]
pub struct ExportArgs {
    /// Folder for mass.mtx, stiffness.mtx, nodes.csv and summary.json (created if needed).
    #[arg(long, default_value = "gearvib-out/housing-export")]
    pub out: PathBuf,
}

pub fn run(args: &HousingArgs) -> Result<(), CliError> {
    match &args.command {
        HousingCommand::Check(a) => check(a),
        HousingCommand::Modes(a) => modes(a),
        HousingCommand::Export(a) => export(a),
    }
}

fn check(a: &FilesArgs) -> Result<(), CliError> {
    let mut files = vec![("mass", &a.mass), ("stiffness", &a.stiffness)];
    if let Some(d) = &a.damping {
        files.push(("damping", d));
    }
    for (role, path) in &files {
        let m = gearvib::housing::read_matrix(path).map_err(CliError::Mtx)?;
        say!(
            "{role:<9} {}: {}×{}, {} stored nonzeros, {} storage",
            path.display(),
            m.nrows,
            m.ncols,
            m.nnz(),
            match m.symmetry {
                gearvib_mtx::Symmetry::Symmetric => "symmetric (lower triangle)",
                gearvib_mtx::Symmetry::General => "general (symmetric within 1e-8)",
            }
        );
    }
    let housing = HousingSubsystem::import("housing", &a.mass, &a.stiffness, a.damping.as_deref(), a.nodes.as_deref())?;
    if let Some(n) = &a.nodes {
        say!("nodes     {}: {} nodes, consistent with the matrices", n.display(), housing.nodes.len());
    }
    say!("valid: {} DOF, mass matrix positive definite", housing.dof_count());
    Ok(())
}

#[derive(Debug, Serialize)]
struct ModesSettings {
    mass: Option<String>,
    stiffness: Option<String>,
    /// Where the housing comes from (its files, or the built-in generated one).
    housing: String,
    modes: usize,
    residual_tolerance: f64,
    cache: Option<String>,
}

#[derive(Debug, Serialize)]
pub struct HousingModesResult {
    pub dof: usize,
    pub frequencies_hz: Vec<f64>,
    pub highest_frequency_hz: f64,
    pub residuals: Vec<f64>,
    pub max_residual: f64,
    pub sturm_shift_hz: f64,
    pub sturm_count: usize,
    pub lanczos_vectors: usize,
    pub seconds: f64,
    pub cache: gearvib::modal::cache::CacheOutcome,
}

/// Reduce a housing and describe the result.
pub fn reduce(
    housing: &HousingSubsystem,
    count: usize,
    cache: Option<&ModeCache>,
) -> Result<HousingModesResult, CliError> {
    let stage = format!("reducing housing `{}` ({} DOF, {count} modes)", housing.name, housing.dof_count());
    let r = super::progress::timed(&stage, || {
        housing.reduce_observed(count, cache, &mut |p| super::progress::housing_observer(&housing.name, p))
    })?;
    let f = r.modes.frequencies_hz();
    Ok(HousingModesResult {
        dof: housing.dof_count(),
        highest_frequency_hz: f.last().copied().unwrap_or(0.0),
        max_residual: r.modes.residuals.iter().fold(0.0, |a: f64, &b| a.max(b)),
        residuals: r.modes.residuals.clone(),
        sturm_shift_hz: r.modes.sturm_shift.max(0.0).sqrt() / (2.0 * std::f64::consts::PI),
        sturm_count: r.modes.sturm_count,
        lanczos_vectors: r.modes.subspace_size,
        seconds: r.seconds,
        cache: r.cache,
        frequencies_hz: f,
    })
}

pub fn print(name: &str, r: &HousingModesResult) {
    say!("housing `{name}`: {} DOF, {} modes in {:.2} s ({})", r.dof, r.frequencies_hz.len(), r.seconds, r.cache);
    say!("  {:>4} {:>14} {:>12}", "mode", "frequency_hz", "residual");
    for (i, (f, res)) in r.frequencies_hz.iter().zip(&r.residuals).enumerate() {
        say!("  {:>4} {:>14.4} {:>12.2e}", i + 1, f, res);
    }
    say!(
        "  highest retained frequency {:.1} Hz; max residual {:.2e}; Sturm check: {} eigenvalues below {:.1} Hz",
        r.highest_frequency_hz,
        r.max_residual,
        r.sturm_count,
        r.sturm_shift_hz
    );
}

fn modes(a: &ModesArgs) -> Result<(), CliError> {
    a.memory.apply();
    if a.modes == 0 {
        return Err(CliError::Usage("--modes must be at least 1".into()));
    }
    let out = super::output_dir(&a.out)?;
    let housing = match (&a.mass, &a.stiffness) {
        (Some(m), Some(k)) => HousingSubsystem::import("housing", m, k, a.damping.as_deref(), a.nodes.as_deref())?,
        _ => HousingSubsystem::generated_default()?,
    };
    if a.modes > housing.dof_count() {
        return Err(CliError::Usage(format!(
            "--modes {} asks for more modes than the housing `{}` has DOF ({})",
            a.modes,
            housing.name,
            housing.dof_count()
        )));
    }
    let cache = a.cache.cache();
    let result = reduce(&housing, a.modes, cache.as_ref())?;
    print(&housing.name, &result);
    let dir = out.path();
    write_modes(dir, &result)?;
    let settings = ModesSettings {
        mass: a.mass.as_ref().map(|p| p.display().to_string()),
        stiffness: a.stiffness.as_ref().map(|p| p.display().to_string()),
        housing: housing.source.clone(),
        modes: a.modes,
        residual_tolerance: 1e-8,
        cache: cache.as_ref().map(|c| c.dir().display().to_string()),
    };
    Summary::new("housing modes", None, a).settings(&settings).results(&result).write(dir)?;
    super::publish(out)?;
    Ok(())
}

pub fn write_modes(dir: &Path, r: &HousingModesResult) -> Result<(), CliError> {
    let n = r.frequencies_hz.len();
    Table::new()
        .with_column("mode", (1..=n).map(|i| i as f64).collect())
        .with_column("frequency_hz", r.frequencies_hz.clone())
        .with_column("relative_residual", r.residuals.clone())
        .write_csv(dir.join("modes.csv"))?;
    Ok(())
}

fn export(a: &ExportArgs) -> Result<(), CliError> {
    let out = super::output_dir(&a.out)?;
    let housing = HousingSubsystem::generated_default()?;
    let files = housing.export(out.path())?;
    #[derive(Serialize)]
    struct Results<'a> {
        housing: &'a str,
        dof: usize,
        nodes: usize,
        seats: Vec<&'a str>,
    }
    let results = Results {
        housing: &housing.source,
        dof: housing.dof_count(),
        nodes: housing.nodes.len(),
        seats: housing.seats.iter().map(|s| s.name.as_str()).collect(),
    };
    Summary::new("housing export", None, a).results(&results).write(out.path())?;
    say!(
        "generated housing: {} DOF, {} nodes, seats {}",
        housing.dof_count(),
        housing.nodes.len(),
        housing.seats.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(", ")
    );
    let dir = out.commit()?;
    for f in files {
        say!("wrote {}", dir.join(f.file_name().unwrap_or_default()).display());
    }
    Ok(())
}
