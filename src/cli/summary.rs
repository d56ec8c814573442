//! `summary.json`: one layout for every command, written by [`Summary::write`].
//!
//! Every command that writes a folder ends with
//!
//! ```ignore
//! Summary::new("simulate", Some(&source), args) // command, model as run, the clap arguments
//!     .settings(&settings)                      // the effective settings (model values, defaults)
//!     .results(&results)
//!     .write(dir)?;                             // after every table of the folder is written
//! ```
//!
//! and gets this layout (docs/summary.schema.json; README "Results"):
//!
//! * `command`, `gearvib_version`;
//! * `model`: the model file's absolute path, `<built-in: NAME>` for a shipped model, or `null`
//!   for a command without one (`housing modes` on matrix files, `stiffness` without a model);
//!   `model_name`: the model's `name`;
//! * `model_hash`: BLAKE3 (hex) of the bytes of `model.toml`, so `b3sum model.toml` reproduces
//!   it; `model_copy`: `"model.toml"`, the model's text as run — the file with every `--set`
//!   applied (the assignments are also in `settings.sets`; options such as `--rpm` that override
//!   a model value are not written into the copy, their effective values are in `settings`);
//! * `settings`: the command's effective settings, plus `options` (every command-line option
//!   of the run, defaults filled in, by its long name with `_` for `-`) and `sets`;
//! * `results`: the command's own results;
//! * `units`: the unit of every numeric key of `settings` and `results` (`"1"`: a number
//!   without dimension; integers are counts or indices). Keys whose name ends in a unit
//!   (`gd_min_m`, `frequency_hz`, `speed_rpm`, `t_s`) get it from the name; the others from
//!   one dictionary ([`KEY_UNITS`]) shared by every command, so a key means the same unit
//!   everywhere;
//! * `files`: per CSV or NPY file of the folder its `columns` and their `units` (an NPY file
//!   with a CSV twin of as many columns has the twin's columns) and, for NPY, its `shape`.
//!
//! The writer reads the folder itself to list the files, so a command needs to say nothing
//! about them beyond writing them first. An NPY file without a CSV twin (a final state, a
//! matrix of `condense`) is listed with its shape; its meaning is in the command's docs.

use super::{CliError, ModelSource};
use serde::Serialize;
use serde_json::{Map, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The file name of the model's copy beside every summary.
pub const MODEL_COPY: &str = "model.toml";

/// A summary being assembled; see the module docs.
#[derive(Debug)]
pub struct Summary<'a> {
    command: &'static str,
    model: Option<&'a ModelSource>,
    options: Value,
    settings: Value,
    results: Value,
    error: Option<String>,
}

impl<'a> Summary<'a> {
    /// The summary of `command` on `model` (as run), with `options` the command's parsed
    /// arguments (its clap struct), recorded whole under `settings.options`.
    pub fn new(command: &'static str, model: Option<&'a ModelSource>, options: &impl Serialize) -> Self {
        let mut s = Self {
            command,
            model,
            options: Value::Null,
            settings: Value::Object(Map::new()),
            results: Value::Object(Map::new()),
            error: None,
        };
        s.options = s.value(options);
        s
    }

    /// The effective settings (an object; `options` and `sets` are added to it).
    pub fn settings(mut self, settings: &impl Serialize) -> Self {
        self.settings = self.value(settings);
        self
    }

    /// The command's results.
    pub fn results(mut self, results: &impl Serialize) -> Self {
        self.results = self.value(results);
        self
    }

    fn value(&mut self, x: &impl Serialize) -> Value {
        serde_json::to_value(x).unwrap_or_else(|e| {
            self.error.get_or_insert_with(|| e.to_string());
            Value::Null
        })
    }

    /// The summary as JSON, with the `files` of `dir`.
    fn into_value(self, dir: &Path) -> Result<Value, CliError> {
        if let Some(e) = self.error {
            return Err(CliError::Usage(format!("summary.json of `{}`: {e}", self.command)));
        }
        let mut settings = match self.settings {
            Value::Object(m) => m,
            Value::Null => Map::new(),
            other => Map::from_iter([("value".to_string(), other)]),
        };
        settings.insert("options".into(), self.options);
        let sets = self.model.map_or_else(Vec::new, |m| m.sets.clone());
        settings.insert("sets".into(), sets.into());
        let settings = Value::Object(settings);
        let mut units = BTreeMap::new();
        collect_units(&settings, &mut units);
        collect_units(&self.results, &mut units);
        let mut out = Map::new();
        out.insert("command".into(), self.command.into());
        out.insert("gearvib_version".into(), env!("CARGO_PKG_VERSION").into());
        out.insert("model".into(), self.model.map(|m| m.model.clone()).into());
        out.insert("model_name".into(), self.model.map(|m| m.name.clone()).into());
        out.insert(
            "model_hash".into(),
            self.model.map(|m| blake3::hash(m.text.as_bytes()).to_hex().to_string()).into(),
        );
        out.insert("model_copy".into(), self.model.map(|_| MODEL_COPY).into());
        out.insert("settings".into(), settings);
        out.insert("results".into(), self.results);
        out.insert("units".into(), serde_json::to_value(units).unwrap_or_default());
        out.insert("files".into(), files(dir)?);
        Ok(Value::Object(out))
    }

    /// Writes `dir/model.toml` (with a model) and `dir/summary.json`; call it after every
    /// table of `dir` is written (it lists them).
    pub fn write(self, dir: &Path) -> Result<PathBuf, CliError> {
        if let Some(m) = self.model {
            gearvib_output::write_atomic(dir.join(MODEL_COPY), m.text.as_bytes())?;
        }
        let value = self.into_value(dir)?;
        Ok(gearvib_output::write_summary(dir, &value)?)
    }
}

/// Units by key name for keys whose name carries none: one dictionary for every command.
pub const KEY_UNITS: &[(&str, &str)] = &[
    ("rpm", "rpm"),
    ("t", "s"),
    ("t_start", "s"),
    ("t_end", "s"),
    ("t_reached", "s"),
    ("seconds", "s"),
    ("backlash", "m"),
    ("rtol", "1"),
    ("atol", "m, m/s (condensed coordinates and their rates)"),
    ("load", "rad (operating.load_twist)"),
    ("load_twist", "rad"),
    ("spin", "1 (multiple of the shaft speed)"),
    ("mesh_period", "s"),
    ("mean_stiffness", "N/m"),
    ("single_pair_stiffness", "N/m"),
    ("contact_ratio", "1"),
    ("stiffness_phase", "rad"),
    ("log_decrement", "1"),
    ("damping_ratio", "1"),
    ("mac", "1"),
    ("static_residual", "N"),
    ("residual_tolerance", "1"),
    ("residuals", "1"),
    ("max_residual", "1"),
    ("simulated_seconds_per_wall_second", "1"),
    ("wall_seconds", "s"),
    ("periods", "1 (mesh periods)"),
    ("damping_t_end", "s"),
    ("damping_ratios", "1 (b1 / b1_ref)"),
    ("damping_reference", "N s/m"),
    ("critical_speeds_rpm_1x", "rpm"),
    ("eigenvalue", "rad²/s² (ω²)"),
    ("from", "the swept parameter's unit (settings.sweep.parameter)"),
    ("to", "the swept parameter's unit (settings.sweep.parameter)"),
    ("param", "the swept parameter's unit (settings.sweep.parameter)"),
    ("period_tolerance", "1 (relative to the size of the motion)"),
    ("points_per_minute", "1/min"),
    ("lateral_share", "1 (energy share)"),
    ("axial_share", "1 (energy share)"),
    ("torsional_share", "1 (energy share)"),
    ("coupling_strain_share", "1 (energy share)"),
    ("kinetic_shares", "1 (energy share)"),
    ("strain_shares", "1 (energy share)"),
    ("mac_damped", "1"),
    ("relative_residual", "1"),
    ("t_over_mesh_period", "1 (mesh periods)"),
    ("transient_periods", "1 (excitation periods)"),
    ("whirl_code", "1 (+1 forward, -1 backward, 0 none)"),
    ("ux", "1 (normalised mode shape: translation)"),
    ("uy", "1 (normalised mode shape: translation)"),
    ("uz", "1 (normalised mode shape: translation)"),
    ("rx", "1 (normalised mode shape: rotation)"),
    ("ry", "1 (normalised mode shape: rotation)"),
    ("rz", "1 (normalised mode shape: rotation)"),
    ("x", "m"),
    ("y", "m"),
    ("z", "m"),
    // Counts and indices in tables (stored as floats there).
    ("mode", "1 (index)"),
    ("branch", "1 (index)"),
    ("mesh", "1 (index)"),
    ("node", "1 (id)"),
    ("row", "1 (index)"),
    ("col", "1 (index)"),
    ("period", "1 (excitation periods; 0 aperiodic)"),
    ("regime", "text"),
    ("chaos_01", "1 (0 regular, 1 chaotic)"),
    // A cascade's points and brackets are values of its parameter.
    ("tol", "the parameter's unit (settings.parameter)"),
    ("first_step", "the parameter's unit (settings.parameter)"),
    ("bracket_lo", "the parameter's unit (settings.parameter)"),
    ("bracket_hi", "the parameter's unit (settings.parameter)"),
    ("brackets", "the parameter's unit (settings.parameter)"),
    ("doubling_points", "the parameter's unit (settings.parameter)"),
    ("bisection_points", "the parameter's unit (settings.parameter)"),
    ("delta", "1"),
    ("feigenbaum_delta", "1"),
    ("paper_delta", "1"),
    ("points_per_gap", "1"),
    ("k", "1 (index)"),
    ("kind", "1 (+1 maximum, -1 minimum)"),
    ("ok", "1 (boolean)"),
    ("settled", "1 (boolean)"),
    ("settled_by", "text"),
    ("steps", "1"),
    ("rejected_steps", "1"),
    ("rhs_evaluations", "1"),
    // Text columns.
    ("subsystem", "text"),
    ("type", "text"),
    ("whirl", "text"),
    ("dominant", "text"),
    ("excitation", "text"),
    ("source", "text"),
    ("direction", "text"),
    ("error", "text"),
    ("lyapunov_1", "1/s"),
    ("lyapunov_1_stderr", "1/s"),
    ("lyapunov_1_drift", "1/s"),
    ("lyapunov_1_per_mesh_period", "1 (λ₁·T, T the first mesh's period)"),
    ("align_periods", "1 (mesh periods)"),
    ("chaos_01", "1 (0 regular, 1 chaotic)"),
    ("drive_period", "1 (drive periods: the common period of all meshes; 0 none)"),
    ("drive_spread", "1 (cluster diameter / (GD range + backlash), over all meshes)"),
];

/// Units by name beginning, for columns named after a mesh or subsystem (`period_G1`).
const PREFIX_UNITS: &[(&str, &str)] = &[
    ("kinetic_", "1 (energy share)"),
    ("strain_", "1 (energy share)"),
    ("relative_stiffness_", "1 (k / k_m)"),
    ("period_", "1 (excitation periods; 0 aperiodic)"),
    ("cluster_period_", "1 (excitation periods; 0 none)"),
    ("cluster_spread_", "1 (cluster diameter / (GD range + backlash))"),
    ("regime_", "text"),
    ("motion", "text"),
    ("loaded_min_", "1 (rolling elements in contact)"),
    ("lyapunov_", "1/s"),
];

/// Units by name ending, longest first: `gd_min_m` is in m, `gd_rate_G1_m_per_s` in m/s.
const SUFFIX_UNITS: &[(&str, &str)] = &[
    ("_m_per_s2", "m/s²"),
    ("_m_per_s", "m/s"),
    ("_rad_per_s", "rad/s"),
    ("_rad_s", "rad/s"),
    ("_n_per_m", "N/m"),
    ("_ns_per_m", "N s/m"),
    ("_nm", "N·m"),
    ("_kg", "kg"),
    ("_hz", "Hz"),
    ("_rpm", "rpm"),
    ("_rad", "rad"),
    ("_deg", "deg"),
    ("_n", "N"),
    ("_m", "m"),
    ("_s", "s"),
];

/// The unit of a key or column named `name` holding `integer` values, if known.
pub fn unit_of(name: &str, integer: bool) -> Option<&'static str> {
    let lower = name.to_ascii_lowercase();
    if let Some((_, u)) = KEY_UNITS.iter().find(|(k, _)| *k == lower) {
        return Some(u);
    }
    if let Some((_, u)) = SUFFIX_UNITS.iter().find(|(s, _)| lower.ends_with(s) && lower.len() > s.len()) {
        return Some(u);
    }
    if let Some((_, u)) = PREFIX_UNITS.iter().find(|(p, _)| lower.starts_with(p)) {
        return Some(u);
    }
    integer.then_some("1")
}

/// The unit of column `column` of `file`: [`unit_of`], but in a housing's node table
/// (`nodes.csv`, gearvib_mtx) the DOF columns hold matrix rows, not shape components.
fn column_unit(file: &str, column: &str) -> Option<&'static str> {
    let dof = ["ux", "uy", "uz", "rx", "ry", "rz"].contains(&column);
    if file == "nodes.csv" && dof {
        Some("1 (1-based matrix row of the DOF)")
    } else if file == "map.csv" && column == "x" {
        Some("the x parameter's unit (settings.map.x)")
    } else if file == "map.csv" && column == "y" {
        Some("the y parameter's unit (settings.map.y)")
    } else {
        unit_of(column, false)
    }
}

/// Whether `v` is a number or a (nested) array of numbers, and whether all of them are integers.
fn numeric(v: &Value) -> Option<bool> {
    match v {
        Value::Number(n) => Some(!n.is_f64()),
        Value::Array(a) if !a.is_empty() => {
            let mut all_integer = true;
            for x in a {
                match x {
                    Value::Null => {}
                    x => all_integer &= numeric(x)?,
                }
            }
            Some(all_integer)
        }
        _ => None,
    }
}

fn collect_units(v: &Value, units: &mut BTreeMap<String, &'static str>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                if let Some(integer) = numeric(x) {
                    if let Some(u) = unit_of(k, integer) {
                        units.insert(k.clone(), u);
                    }
                } else {
                    // A named list of numbers (`peak_mesh_force_n`: [mesh, N] pairs) still
                    // has the unit of its name.
                    if let Some(u) = unit_of(k, false).filter(|_| x.is_array()) {
                        units.insert(k.clone(), u);
                    }
                    collect_units(x, units);
                }
            }
        }
        Value::Array(a) => a.iter().for_each(|x| collect_units(x, units)),
        _ => {}
    }
}

/// The `files` entry: every CSV and NPY file directly in `dir`, with its columns and units.
fn files(dir: &Path) -> Result<Value, CliError> {
    let io = |e: std::io::Error| CliError::Usage(format!("{}: {e}", dir.display()));
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map_err(io)?
        .filter_map(|e| e.ok())
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| !n.starts_with('.') && (n.ends_with(".csv") || n.ends_with(".npy")))
        .collect();
    names.sort();
    let mut out = Map::new();
    for name in &names {
        let path = dir.join(name);
        let mut entry = Map::new();
        let columns: Option<Vec<String>> = if let Some(stem) = name.strip_suffix(".npy") {
            let shape = npy_shape(&path).map_err(io)?;
            let twin = dir.join(format!("{stem}.csv"));
            let twin_header = if twin.is_file() { Some(csv_header(&twin).map_err(io)?) } else { None };
            let columns = match twin_header {
                Some(h) if shape.len() == 2 && shape[1] == h.len() as u64 => Some(h),
                Some(h) if shape.len() == 1 && h.len() == 1 => Some(h),
                Some(h) if shape.len() == 2 => {
                    Some(numeric_columns(&twin, &h).map_err(io)?).filter(|c| c.len() as u64 == shape[1])
                }
                _ => None,
            };
            entry.insert("shape".into(), shape.into());
            columns
        } else {
            Some(csv_header(&path).map_err(io)?)
        };
        if let Some(columns) = columns {
            let units: Vec<Option<&str>> = columns.iter().map(|c| column_unit(name, c)).collect();
            entry.insert("columns".into(), columns.into());
            entry.insert("units".into(), serde_json::to_value(units).unwrap_or_default());
        } else if let Some(layout) = name.ends_with(".npy").then(|| npy_layout(name)).flatten() {
            entry.insert("layout".into(), layout.into());
        }
        out.insert(name.clone(), Value::Object(entry));
    }
    Ok(Value::Object(out))
}

/// What the rows and columns of an NPY vector or matrix without named columns hold (`layout`
/// in the `files` entry), so that a folder explains itself without the `--help` text; m is the
/// number of condensed coordinates.
fn npy_layout(name: &str) -> Option<&'static str> {
    Some(match name {
        "modal_coordinates.npy" => {
            "m × count: row i is condensed coordinate i, column j is mode j in the order of modes.csv (mass-normalised shapes)"
        }
        "final_state.npy" => {
            "2m: the condensed coordinates x, then their rates ẋ, at the end time (what --continue starts from)"
        }
        "static_state.npy" => "m: the condensed coordinates x of the static state (eq. 16)",
        "static_load.npy" => "m: Vᵀ f_E, the couplings' static torques in the condensed coordinates",
        "stiffness.npy" => "m × m: the condensed stiffness K = Λ + Vᵀ(K_B + K_G)V (index.json)",
        "damping.npy" => "m × m: the condensed damping D = B + Vᵀ(B_B + B_G)V, without gyroscopics (index.json)",
        "gyroscopic.npy" => "m × m: the gyroscopic matrix G per unit ω₀ (eq. 15; index.json)",
        n if n.starts_with("mesh_") && n.ends_with("_back_row.npy") => {
            "m: the back flanks' coupling row (their approach is this row times x; index.json)"
        }
        n if n.starts_with("mesh_") && n.ends_with("_row.npy") => {
            "m: the mesh's coupling row c (the approach d_z = c·x; index.json)"
        }
        n if n.starts_with("excitation_") && n.ends_with("_row.npy") => {
            "m: the excitation's force row in the condensed coordinates (index.json)"
        }
        _ => return None,
    })
}

/// The numeric columns of a CSV table: the header's names whose field in the first data row
/// parses as a number (an NPY twin leaves the text columns out, e.g. campbell's `whirl`).
fn numeric_columns(path: &Path, header: &[String]) -> std::io::Result<Vec<String>> {
    use std::io::BufRead;
    let reader = std::io::BufReader::new(std::fs::File::open(path)?);
    let first = reader.lines().map_while(Result::ok).filter(|l| !l.starts_with('#')).nth(1).unwrap_or_default();
    Ok(header
        .iter()
        .zip(first.split(','))
        .filter(|(_, f)| f.trim().parse::<f64>().is_ok())
        .map(|(h, _)| h.clone())
        .collect())
}

/// The column names of a CSV file's header line (RFC 4180 quotes undone).
fn csv_header(path: &Path) -> std::io::Result<Vec<String>> {
    use std::io::BufRead;
    let mut line = String::new();
    let mut reader = std::io::BufReader::new(std::fs::File::open(path)?);
    // Comment lines before the header (the node table of `housing export`).
    while reader.read_line(&mut line)? > 0 && line.starts_with('#') {
        line.clear();
    }
    let line = line.trim_end_matches(['\n', '\r']);
    let mut fields = Vec::new();
    let (mut field, mut quoted, mut chars) = (String::new(), false, line.chars().peekable());
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => fields.push(std::mem::take(&mut field)),
            c => field.push(c),
        }
    }
    if !line.is_empty() {
        fields.push(field);
    }
    Ok(fields)
}

/// The shape of an NPY file, from its header (`'shape': (r, c)`).
fn npy_shape(path: &Path) -> std::io::Result<Vec<u64>> {
    use std::io::Read;
    let mut head = Vec::new();
    std::fs::File::open(path)?.take(4096).read_to_end(&mut head)?;
    let text = String::from_utf8_lossy(&head);
    let bad = || std::io::Error::new(std::io::ErrorKind::InvalidData, format!("{}: no NPY shape", path.display()));
    let at = text.find("'shape'").ok_or_else(bad)?;
    let rest = &text[at + 7..];
    let open = rest.find('(').ok_or_else(bad)?;
    let close = rest.find(')').ok_or_else(bad)?;
    rest[open + 1..close]
        .split(',')
        .map(str::trim)
        .filter(|d| !d.is_empty())
        .map(|d| d.parse().map_err(|_| bad()))
        .collect()
}
