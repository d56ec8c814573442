//! The `gearvib` command line: argument parsing, progress and file output over the library.
//!
//! Architecture invariant: nothing in the library depends on this module; every command is a
//! thin composition of library calls plus the output adapters of `gearvib-output`.

/// `println!` that ends the program quietly when stdout is closed (`gearvib modes m.toml | head`)
/// instead of panicking on the broken pipe; in-process ([`run_from`]: the Python package) it
/// drops the line instead, since the process is not gearvib's to end.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe && !$crate::cli::in_process() {
                std::process::exit(0);
            }
        }
    }};
}

static IN_PROCESS: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// The command line of the running command (program first): a shard records it to name its
/// rerun.
static COMMAND_LINE: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());

fn set_command_line(args: Vec<String>) {
    *COMMAND_LINE.lock().unwrap_or_else(|e| e.into_inner()) = args;
}

pub(crate) fn command_line() -> Vec<String> {
    COMMAND_LINE.lock().unwrap_or_else(|e| e.into_inner()).clone()
}

/// Whether the commands run inside another program ([`run_from`]) rather than as the binary.
pub fn in_process() -> bool {
    IN_PROCESS.load(std::sync::atomic::Ordering::Relaxed)
}

mod campbell;
mod cascade;
mod check;
mod condense;
mod demo;
mod drive_campbell;
mod drive_modes;
mod error;
mod housing;
mod map;
mod merge;
mod modes;
mod progress;
mod response;
mod shard;
mod simulate;
mod slurm;
mod stiffness;
mod summary;
mod sweep;
mod views;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
pub use error::CliError;
/// How far the run in this process is (the Python package's progress bars poll it).
pub use progress::{latest as latest_progress, Snapshot as ProgressSnapshot};
use std::path::Path;

/// Nonlinear vibration analysis of gear drives.
///
/// gearvib builds finite-element models of shafts (Timoshenko beams, discs, gears), lumped
/// bodies and housings from a TOML model file, reduces each subsystem to its lowest modes and
/// analyses the coupled gear drive. Every analysis command writes `summary.json`, CSV/NPY
/// tables and PNG/SVG plots to the folder given by `--out`. Units are SI throughout (speeds
/// in rpm where a name says so). The model format is described in docs/model-reference.md.
#[derive(Debug, Parser)]
#[command(name = "gearvib", version, about, long_about, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Validate a model file and print a summary of it.
    ///
    /// Lists the subsystems, their nodes, DOF and elements, every disc and gear with its mass
    /// and inertias, every bearing, spring, mesh and torsional coupling with its parameters, the
    /// excitations and the speed of every shaft at the operating point. Exits with 0 for a valid file; otherwise prints
    /// every problem found (file, line, column, key path, what was expected) and exits with 1.
    Check(check::CheckArgs),
    /// Coupled modes of the drive (or natural frequencies of single subsystems).
    ///
    /// By default analyses the condensed drive's linear operator — every subsystem in its
    /// retained modes, meshes at their mean stiffness, rolling bearings at their static tangent
    /// stiffness, the operator `simulate` starts from: undamped coupled frequencies, the damped
    /// ones at the operating speed with their modal damping ratios, and per mode its type
    /// (lateral, axial, torsional, housing), dominant subsystem and its kinetic and strain
    /// energy shares per subsystem. Writes modes.csv, mode_shapes.csv (the shafts' node
    /// deflections), modal_coordinates.npy, mode_shapes.png/.svg and summary.json to --out.
    /// --subsystem NAME solves the undamped, non-rotating eigenproblem K v = λ M v of one shaft
    /// or body on its own linear supports (or reduces the housing); --uncoupled does that for
    /// every subsystem.
    Modes(modes::ModesArgs),
    /// Campbell (interference) diagram of the drive, or of one rotor on linear bearings.
    ///
    /// By default: the damped modes of the coupled condensed drive at each speed of the sweep
    /// (damped frequency, logarithmic decrement, damping ratio, whirl of the dominant shaft,
    /// type and dominant subsystem), followed through crossings by mode-shape correlation
    /// (MAC), against the excitation lines (each shaft's 1x, each mesh's tooth-passing
    /// frequency, bearing cage and ball-pass frequencies, the model's excitations), with every
    /// crossing listed in interference.csv. --subsystem NAME (or --shaft) solves the damped,
    /// gyroscopic eigenproblem of that shaft alone and reports the critical speeds where
    /// forward whirl crosses the 1x line. Writes campbell.csv, campbell.npy, campbell.png,
    /// campbell.svg and summary.json.
    Campbell(campbell::CampbellArgs),
    /// Steady-state linear response of the drive versus speed.
    ///
    /// On the condensed drive's linear operator (meshes at k̄ and b, rolling bearings at their
    /// static K_B and B_B): at each speed solves (K − ω²I + iω(D + ω₀G)) X = F for every
    /// harmonic source on its own — each harmonic of each mesh's transmission error (entering
    /// the mesh force as k̄Δ + bΔ̇), the unbalances of each shaft (m·e·Ω² turning with the
    /// shaft) and every [[excitation]]. Writes response.csv (per speed and source: the
    /// frequency, amplitude and phase of every requested DOF, the dynamic force amplitude of
    /// every mesh and the x, y force amplitudes of every rolling bearing), Bode plots
    /// response.png/.svg, forces.png/.svg and summary.json.
    Response(response::ResponseArgs),
    /// Time courses of the gear drive from its static state.
    ///
    /// Builds the condensed model (modal bases of shafts and housing, meshes, bearings), finds
    /// the static state under the couplings' load (16) and integrates eq. (14) with DOP853,
    /// locating every contact switch (each mesh's GD = 0 and GD = −c, each rolling element's
    /// δ = 0) and stepping exactly onto the jumps of Cai's stiffness. Writes the gearing
    /// deformation and force of every mesh, the force of every rolling bearing and any
    /// requested DOF (time_courses.csv/.npy), plots like the paper's Figs. 9–10 and of the
    /// bearing forces, the final state (final_state.npy, to --continue from) and summary.json
    /// (settings, static residual, steps, switches, regimes, speed). A run that fails keeps
    /// what it computed and names the time and the couplings' state.
    Simulate(simulate::SimulateArgs),
    /// Export the condensed model of eq. (14) for use outside gearvib.
    ///
    /// Builds the condensed gear drive at the operating point (modal bases of every subsystem,
    /// meshes at mean stiffness, bearings at their tangent stiffness in the static state) and
    /// writes K, D, G (NPY and Matrix Market), the static load and state, each mesh's coupling row
    /// and each bearing's endpoint rows (NPY), with index.json describing every coupling law, so
    /// that the model can be rebuilt and integrated elsewhere.
    Condense(condense::CondenseArgs),
    /// Bifurcation diagrams: sweep a parameter and record the attractor at each value.
    ///
    /// Walks rpm, load, a mesh's damping ratio, backlash or transmission-error scale, or any
    /// numeric model key over a range, up, down or both (warm-started chains side by side on all
    /// cores). At each point: a transient (lengthened by a settling test while the Poincaré
    /// samples show no period), then a record window in which every local maximum and minimum
    /// of each mesh's GD is located (dGD/dt = 0), the stroboscopic samples at each mesh's period
    /// are taken, the mesh regime (constant / interruption / inverse) comes from the located
    /// contact switches and the period from the samples. Writes sweep.csv row by row as points
    /// finish (an interrupted sweep loses nothing finished; --resume continues it with the same
    /// table), extrema.npy, poincare.npy, bifurcation.png/.svg (like the paper's Figs. 4–8),
    /// on a drive with several meshes drive_section.png/.svg (every mesh once per drive period,
    /// the common period of the meshes: docs/sweeps.md, "Drive period") and summary.json.
    Sweep(sweep::SweepArgs),
    /// Regime maps: the attractor over a plane of two parameters.
    ///
    /// --x P1:A:B:N and --y P2:C:D:M take any parameter of `sweep --param`. Each row (one y
    /// value) is a warm-started sweep chain over x with the point engine of `sweep` (transient,
    /// settling test, record window, located extrema, regimes, period; --lyapunov for the
    /// chaos indicators); rows run side by side on all cores, and the results do not depend on
    /// the thread count. Writes map.csv (x, y and the per-point columns of sweep.csv) as points
    /// finish (--resume continues an interrupted map with the same table), one sweep folder per
    /// row, per mesh a map of the mesh regime (constant / interruption / inverse) and of the
    /// period (1, 2, 4, 8, other, aperiodic; with --lyapunov also the motion type), and
    /// summary.json.
    Map(map::MapArgs),
    /// Merge the shards of a sweep or map (`--shard K/N`) into the single run's folder.
    ///
    /// Reads DIR/shards/1 … N, checks that every shard ran the same model with the same
    /// settings (the request hash of each shard, and its model.toml), that every point is there
    /// exactly once, and names each missing or unfinished shard with the command that reruns it
    /// (nothing is written then). Otherwise writes into DIR what the single-machine run writes
    /// there: sweep.csv (or map.csv and rows/), the points, the samples, the plots and
    /// summary.json, byte for byte where the single run is deterministic (all but the wall
    /// times and the thread count). See docs/cluster.md.
    Merge(merge::MergeArgs),
    /// Write (and optionally submit) Slurm job scripts for a sharded sweep or map.
    ///
    /// `gearvib slurm sweep|map MODEL [its options] --shards N --out DIR` checks the request as
    /// the command would, then writes into DIR/slurm/: array.sbatch (a job array of N tasks,
    /// task K running `--shard K/N --resume` of the exact gearvib binary, its version checked),
    /// merge.sbatch (`gearvib merge DIR`, submitted with --dependency=afterok on the array),
    /// report.sbatch (--dependency=afterany: names the shards that failed and how to rerun them,
    /// and cancels the merge job that can then never run), submit.sh (submits the three), a copy
    /// of the model (model.toml) and version.txt. Prints the command that submits them;
    /// --submit runs it and prints the job ids. See docs/cluster.md.
    Slurm(slurm::SlurmArgs),
    /// Period-doubling cascades: where the followed attractor's period doubles.
    ///
    /// Follows the attractor from --from towards --to (downwards if --to is below) as a
    /// warm-started chain of sweep points, reads its period from the first mesh's stroboscopic
    /// samples (or, with --period drive, the whole drive's once per drive period), and bisects
    /// each doubling m → 2m (every evaluation warm-started from the bracket's period-m end, so
    /// it stays on the followed attractor) until the bracket is below --tol; the chain steps
    /// towards the next doubling by the predicted gap g/4.67. Prints and writes the doubling
    /// points p_k and the ratios δ_k = (p_k − p_{k−1})/(p_{k+1} − p_k) next to Feigenbaum's
    /// 4.669201609 and the paper's 4.66292: cascade.csv, summary.json, cascade.png/.svg, and
    /// every evaluation as it finishes in evaluations/ (--resume continues an interrupted
    /// cascade with the same results). With --refine floquet each bracket is then refined where
    /// a Floquet multiplier of the shooting orbit crosses −1 (drives exactly periodic with the
    /// first mesh only); with --refine subharmonic each doubling is placed where the new
    /// subharmonic's squared amplitude extrapolates to zero (drive periods). A range without a
    /// doubling is an error naming the periods seen. See docs/sweeps.md.
    Cascade(cascade::CascadeArgs),
    /// Draw the mesh stiffness of each mesh (the seed paper's Fig. 2).
    ///
    /// Cai's law for one tooth pair (eq. 9, thin lines) and the sum over the pairs in mesh
    /// (eq. 11, bold) with its mean 0.85·ε_γ·k_m, over a few mesh periods, relative to the
    /// single-pair maximum k_m. With a model: one panel per mesh with its own contact ratio and
    /// phase, and the absolute values in summary.json. Writes stiffness.png/.svg/.csv.
    Stiffness(stiffness::StiffnessArgs),
    /// Check, reduce and export flexible-housing FE matrices.
    ///
    /// `housing check` validates Matrix Market files, `housing modes` computes the lowest modes
    /// with residuals and a Sturm check, `housing export` writes the built-in generated housing.
    Housing(housing::HousingArgs),
    /// Run the paper's case study on the built-in models (no files needed), with a report.
    ///
    /// The paper's two-stage test gearbox (examples/reference-gearbox.toml): time courses,
    /// spectra, phase portraits and Lyapunov exponents at four operating points (one per regime
    /// of G1 versus load in the paper's Fig. 6); bifurcation diagrams of GD versus speed (wide,
    /// and zoomed on 2200–2600 rpm with the whole drive's once-per-revolution section), versus
    /// load, each up and down, and versus G1's damping ratio with constant and with Cai's
    /// time-varying stiffness (the paper's Figs. 4–8); a regime map of G1 over speed and load;
    /// the damping study of Figs. 9–10. Then the period-doubling cascade of a single-mesh spur
    /// pair (examples/ks-cascade.toml) with its Feigenbaum ratios, and a textbook two-disc rotor
    /// (Friswell et al. 2010, Example 5.9.1): modes and a Campbell diagram. Everything goes into
    /// one folder with report.html (figures embedded, reads offline) and report.md. The full
    /// study takes 8–10 minutes on two free cores, --quick under one.
    Demo(demo::DemoArgs),
}

/// Parse the arguments and run the command.
pub fn run() -> Result<(), CliError> {
    set_command_line(std::env::args_os().map(|a| a.to_string_lossy().into_owned()).collect());
    let matches = command().get_matches_from(negative_values_joined(std::env::args_os()));
    dispatch(Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.format(&mut command()).exit()), &matches)
}

/// The clap command of [`Cli`], with every option value allowed to be a negative number
/// (`--rpm -800` is a reverse speed, `--from -0.01` a negative load): clap reads a leading `-`
/// as a flag otherwise.
fn command() -> clap::Command {
    fn negative_values(cmd: clap::Command) -> clap::Command {
        cmd.mut_args(|a| if a.get_action().takes_values() { a.allow_negative_numbers(true) } else { a })
            .mut_subcommands(negative_values)
    }
    negative_values(Cli::command())
}

/// `--opt VALUE` as `--opt=VALUE` where VALUE starts with `-` and a digit or `.`: a negative
/// number clap would accept anyway, and also a range or list that begins with one
/// (`--rpm -100:0:3`), which clap would read as a flag. No gearvib flag looks like that.
fn negative_values_joined<I, T>(args: I) -> Vec<std::ffi::OsString>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let mut out: Vec<std::ffi::OsString> = Vec::new();
    for arg in args.into_iter().map(Into::into) {
        let negative = arg.to_str().is_some_and(|a| {
            let mut c = a.chars();
            c.next() == Some('-') && c.next().is_some_and(|d| d.is_ascii_digit() || d == '.')
        });
        let joins = negative
            && out
                .last()
                .and_then(|o| o.to_str())
                .is_some_and(|o| o.starts_with("--") && o.len() > 2 && !o.contains('='));
        match out.last_mut() {
            Some(option) if joins => {
                option.push("=");
                option.push(&arg);
            }
            _ => out.push(arg),
        }
    }
    out
}

/// Run the command of `args` (the program name first, as in `std::env::args`), with a parse
/// error or a `--help` request returned as an error instead of ending the process: the entry
/// of the Python package (python/), which runs the commands in-process.
pub fn run_from<I, T>(args: I) -> Result<(), CliError>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    IN_PROCESS.store(true, std::sync::atomic::Ordering::Relaxed);
    progress::clear_latest();
    // Each run starts from the global settings of a fresh process, as the binary's do: a sweep
    // turns faer's parallelism off for good, and the reductions of a parallel factorisation
    // round differently from sequential ones (modes and campbell would differ in the last bits).
    static INITIAL_PARALLELISM: std::sync::OnceLock<faer::Par> = std::sync::OnceLock::new();
    faer::set_global_parallelism(*INITIAL_PARALLELISM.get_or_init(faer::get_global_parallelism));
    let usage = |e: clap::Error| CliError::Usage(e.format(&mut command()).to_string().trim_end().to_string());
    let args: Vec<std::ffi::OsString> = args.into_iter().map(Into::into).collect();
    set_command_line(args.iter().map(|a| a.to_string_lossy().into_owned()).collect());
    let matches = command().try_get_matches_from(negative_values_joined(args)).map_err(usage)?;
    dispatch(Cli::from_arg_matches(&matches).map_err(usage)?, &matches)
}

fn dispatch(cli: Cli, matches: &clap::ArgMatches) -> Result<(), CliError> {
    // Commands without --max-memory still name it: those that allocate by request have it.
    gearvib::resources::set_limit(None, Some("--max-memory SIZE"));
    match cli.command {
        Command::Check(a) => check::run(&a),
        Command::Modes(a) => modes::run(&a),
        Command::Campbell(a) => campbell::run(&a),
        Command::Housing(a) => housing::run(&a),
        Command::Stiffness(a) => stiffness::run(&a),
        Command::Condense(a) => condense::run(&a),
        Command::Simulate(a) => simulate::run(&a),
        Command::Response(a) => response::run(&a),
        Command::Sweep(a) => sweep::run(&a),
        Command::Map(a) => map::run(&a),
        Command::Merge(a) => merge::run(&a),
        Command::Slurm(a) => slurm::run(&a, matches),
        Command::Cascade(a) => cascade::run(&a),
        Command::Demo(a) => demo::run(&a),
    }
}

/// Lets Ctrl-C stop the running command cleanly, as in the Python package: the binary's first
/// SIGINT asks the run to stop ([`gearvib::interrupt`]), the second ends the process. Only for
/// commands that look at the request (simulate, sweep, map), which then write what they have
/// and end with [`stopped_by_interrupt`]; in-process the host (Python) handles its signals.
pub(crate) fn stop_on_ctrl_c() {
    if !in_process() {
        gearvib::interrupt::stop_on_sigint();
    }
}

/// `Err(CliError::Interrupted)` when an interrupt stopped `command` (its folder `out` holds
/// what was finished), else `Ok`.
pub(crate) fn stopped_by_interrupt(command: &str, out: &Path) -> Result<(), CliError> {
    if gearvib::interrupt::requested() {
        return Err(CliError::Interrupted(format!(
            "{command} stopped early; what was finished is in {} (summary.json: completed false; --resume or --continue goes on)",
            out.display()
        )));
    }
    Ok(())
}

/// Checks and locks an output folder before any work; the run writes into its staging folder
/// (`dir.path()`) and [`publish`] moves that into place (gearvib_output::OutputDir).
pub(crate) fn output_dir(out: &Path) -> Result<gearvib_output::OutputDir, CliError> {
    Ok(gearvib_output::OutputDir::prepare(out)?)
}

/// Moves a finished run into its folder and says so.
pub(crate) fn publish(dir: gearvib_output::OutputDir) -> Result<std::path::PathBuf, CliError> {
    let written = dir.commit()?;
    say!("wrote {}", written.display());
    Ok(written)
}

/// The memory budget of a command that allocates by request (`--max-memory`).
#[derive(Debug, Clone, clap::Args, serde::Serialize)]
pub struct MemoryArgs {
    /// Memory this run may use, e.g. `8G`, `512M` or bytes [default: the available physical
    /// memory, MemAvailable of /proc/meminfo; 8G where it cannot be read]. What a request
    /// needs is estimated before the work starts; a request that would exceed this is refused.
    #[arg(long, value_name = "SIZE", value_parser = parse_memory)]
    pub max_memory: Option<u64>,
}

fn parse_memory(text: &str) -> Result<u64, String> {
    gearvib::resources::parse_size(text)
}

impl MemoryArgs {
    /// Makes this the process's budget (gearvib::resources), named in every refusal.
    pub fn apply(&self) {
        gearvib::resources::set_limit(self.max_memory, Some("--max-memory SIZE"));
    }
}

/// Load and validate a model file (`plausibility`: refuse implausible models, the default) and
/// print its warnings to stderr; with the model's text as run, for its summary.json.
pub(crate) fn load_model(path: &Path, plausibility: bool) -> Result<(gearvib::model::Model, ModelSource), CliError> {
    load_model_with_sets(path, &[], plausibility)
}

/// Prints the model's plausibility warnings to stderr, each as a located report.
pub(crate) fn print_warnings(model: &gearvib::model::Model) {
    for w in &model.warnings {
        eprintln!("{w}\n");
    }
}

/// `message` (a failure of subsystem `name`: non-finite matrices, a failed eigen iteration)
/// with the model's values that likely caused it, when any lies outside the ranges of steel
/// machines.
pub(crate) fn with_suspects(model: &gearvib::model::Model, name: &str, message: String) -> String {
    let suspects = gearvib::model::plausibility::suspects(model, name);
    if suspects.is_empty() {
        message
    } else {
        format!("{message}; implausible values of `{name}`: {}", suspects.join("; "))
    }
}

/// `x` with `decimals` decimals for a table column, in exponent form from 1e9 on (a model off
/// by orders of magnitude would otherwise print frequencies in hundreds of digits).
pub(crate) fn table_number(x: f64, decimals: usize) -> String {
    if x.is_finite() && x.abs() >= 1e9 {
        format!("{x:.decimals$e}")
    } else {
        format!("{x:.decimals$}")
    }
}

/// A gearbox error as a sentence, with the likely causes of a failed modal analysis.
pub(crate) fn gearbox_error(model: &gearvib::model::Model, e: gearvib::condensed::gearbox::GearboxError) -> CliError {
    use gearvib::condensed::gearbox::GearboxError;
    match &e {
        GearboxError::Eigen(eigen) => match eigen.subsystem_values_at_fault() {
            Some(name) => CliError::Usage(with_suspects(model, name, e.to_string())),
            None => CliError::Usage(e.to_string()),
        },
        _ => CliError::Usage(e.to_string()),
    }
}

/// Refuses a model that a time simulation would run at no speed (`operating.speed_rpm` = 0,
/// also its default): the mesh periods are undefined and the static state lands on the back
/// flanks. With plausibility checks off, this is a warning.
pub(crate) fn require_speed(model: &gearvib::model::Model, option: &str) -> Result<(), CliError> {
    if model.operating.speed_rpm != 0.0 {
        return Ok(());
    }
    let given = model.source.operating.as_ref().and_then(|o| o.speed_rpm.as_ref()).is_some();
    let how = if given { "is 0 in the model" } else { "is not given in the model (its default is 0)" };
    let message = format!(
        "operating.speed_rpm {how}: a gear drive at standstill has no mesh period and its static state \
         lands on the back flanks"
    );
    if model.options.plausibility {
        Err(CliError::Usage(format!("{message}; give operating.speed_rpm > 0 in the model or {option}")))
    } else {
        eprintln!("warning: {message} (accepted: plausibility checks are off)\n");
        Ok(())
    }
}

/// Load a model file with `--set PATH=VALUE` assignments applied to its text, then validate it
/// as that file (so errors still name the file and key). Also returns that text and where it
/// came from ([`ModelSource`]): what `summary.json` and `model.toml` record.
pub(crate) fn load_model_with_sets(
    path: &Path,
    sets: &[String],
    plausibility: bool,
) -> Result<(gearvib::model::Model, ModelSource), CliError> {
    use gearvib::model::keypath::{parse_assignment, set_number};
    let options = gearvib::model::ValidateOptions { plausibility };
    let mut text =
        std::fs::read_to_string(path).map_err(|e| match gearvib::model::Model::from_path_with(path, options) {
            // The model crate's own report of an unreadable file (located, as every model error).
            Err(errors) => CliError::Model(errors),
            Ok(_) => CliError::Usage(format!("{}: cannot read model file: {e}", path.display())),
        })?;
    for s in sets {
        let bad = |e: &dyn std::fmt::Display| CliError::Usage(format!("--set {s}: {e}"));
        let (key, value) = parse_assignment(s).map_err(|e| bad(&e))?;
        text = set_number(&text, &key, value).map_err(|e| bad(&e))?;
    }
    let model = gearvib::model::Model::from_toml_str_at_with(&text, path, options).map_err(CliError::Model)?;
    print_warnings(&model);
    // The model's size is checked against the memory budget before anything of it is built.
    gearvib::resources::check_model(&model)?;
    let source = ModelSource {
        model: std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()).display().to_string(),
        name: model.name.clone(),
        text,
        sets: sets.to_vec(),
    };
    Ok((model, source))
}

/// Where a model came from and its text as run: the file's absolute path (or a built-in
/// model's name), the text with every `--set` applied, and those assignments. The summary
/// writer records the first and the text's BLAKE3 hash, and copies the text to `model.toml`.
#[derive(Debug, Clone)]
pub(crate) struct ModelSource {
    pub model: String,
    /// The model's `name`.
    pub name: String,
    pub text: String,
    pub sets: Vec<String>,
}

impl ModelSource {
    /// A model shipped inside gearvib (`gearvib demo`).
    pub fn builtin(label: &str, model: &gearvib::model::Model, text: &str) -> Self {
        Self {
            model: format!("<built-in: {label}>"),
            name: model.name.clone(),
            text: text.to_string(),
            sets: Vec::new(),
        }
    }
}
