//! A sweep in a folder: every finished point on disk at once, the tables rebuilt from them,
//! and resuming where an interrupted sweep stopped.
//!
//! Layout (a contract: scripts depend on these names):
//! * `sweep.json` — what was asked (model hash, parameter, range, point settings); a resume
//!   must ask for the same.
//! * `points/row-NNNNNN.json` — one finished point (its table row, extrema, Poincaré samples
//!   and the chain's end state), written atomically when it finishes: Ctrl-C, `kill -9` or a
//!   crash loses only points still running.
//! * `sweep.csv` — one row per finished point in row order, rewritten atomically after each
//!   point; only deterministic columns, so an interrupted and resumed sweep gives the same
//!   bytes as an uninterrupted one. Wall times go to `timing.csv`.
//! * `extrema.npy`, `poincare.npy` — every extremum / stroboscopic sample of every point,
//!   assembled when the sweep ends.

use super::period::DriveReading;
use super::point::{MeshPoint, PointLyapunov, SettledBy};
use super::{ChainState, Direction, PlannedPoint, PointResult};
use crate::simulate::{Extremum, ExtremumKind, StroboscopicSample};
use gearvib_coupling::mesh::MeshRegime;
use gearvib_output::{write_atomic, write_json, OutputError, Table};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One point as stored: enough to rebuild every table row and to continue its chain.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct StoredPoint {
    pub row: usize,
    pub direction: String,
    pub step: usize,
    pub value: f64,
    pub ok: bool,
    pub error: Option<String>,
    pub meshes: Vec<StoredMesh>,
    /// The drive period's cluster reading ([`crate::sweep::period::drive_period`]): the period
    /// in drive periods, 0 for none (absent in older files).
    #[serde(default)]
    pub drive_period: usize,
    /// Its largest cluster diameter relative to the meshes' scales (`None`: no reading).
    #[serde(default)]
    pub drive_spread: Option<f64>,
    /// Periods of the first mesh in one drive period: which stroboscopic samples lie on the
    /// drive's section (0: none, or an older file).
    #[serde(default)]
    pub drive_mesh_periods: usize,
    /// Samples the drive reading had (0 in older files).
    #[serde(default)]
    pub drive_samples: usize,
    pub bearing_min_loaded: Vec<usize>,
    pub transient_periods: u64,
    pub settled: bool,
    /// `period`, `cluster`, `statistics` or `none` ([`crate::sweep::point::SettledBy`]);
    /// absent in files written before the stationarity test (then `period` or `none`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settled_by: Option<String>,
    pub steps: u64,
    pub rhs_evaluations: u64,
    pub rejected_steps: u64,
    pub wall_seconds: f64,
    /// Mesh periods elapsed and state at the end (absent after a failure).
    pub end_periods: Option<u64>,
    pub end_state: Option<Vec<f64>>,
    /// With `--lyapunov`: the aligned tangent vector at the end of the point's Lyapunov run,
    /// the next point's start, so that a resumed chain computes what an uninterrupted one does.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_tangent: Option<Vec<f64>>,
    /// With `--lyapunov`: the chaos indicators (absent otherwise, so that files without the
    /// flag are as before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lyapunov: Option<StoredLyapunov>,
}

/// [`crate::sweep::PointLyapunov`] as stored (the same fields; the errors and drift are
/// absent from files written before they were stored).
pub type StoredLyapunov = PointLyapunov;

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct StoredMesh {
    pub gd_max: f64,
    pub gd_min: f64,
    pub regime: String,
    /// 0 for aperiodic.
    pub period: usize,
    /// Cluster period, 0 for none (absent in older files).
    #[serde(default)]
    pub cluster_period: usize,
    /// Largest cluster diameter over the motion's scale (`None`: no samples, or an older file).
    #[serde(default)]
    pub cluster_spread: Option<f64>,
    /// [`crate::sweep::MeshPoint::window`] (`None`: not finite, or an older file), so that
    /// [`StoredPoint::result`] gives back the point as computed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<[f64; 5]>,
    /// [`crate::sweep::MeshPoint::subharmonics`], m (`None`: no reading, or an older file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub subharmonics: Option<super::period::Subharmonics>,
    pub f_mesh_hz: f64,
    /// `[t, value, +1 max / −1 min]` of every located extremum.
    pub extrema: Vec<[f64; 3]>,
    /// `[t, gd, gd_rate]` of every stroboscopic sample.
    pub poincare: Vec<[f64; 3]>,
}

/// The file name of a regime in tables: `constant`, `interruption`, `inverse`.
pub fn regime_name(regime: MeshRegime) -> &'static str {
    match regime {
        MeshRegime::Normal => "constant",
        MeshRegime::Interruption => "interruption",
        MeshRegime::Inverse => "inverse",
    }
}

impl StoredPoint {
    pub fn new(p: &PlannedPoint, r: &PointResult) -> Self {
        StoredPoint {
            row: p.row,
            direction: p.direction.name().to_string(),
            step: p.step,
            value: p.value,
            ok: r.error.is_none(),
            error: r.error.clone(),
            meshes: r
                .meshes
                .iter()
                .map(|m| StoredMesh {
                    gd_max: m.gd_max,
                    gd_min: m.gd_min,
                    regime: regime_name(m.regime).to_string(),
                    period: m.period.unwrap_or(0),
                    cluster_period: m.cluster_period.unwrap_or(0),
                    cluster_spread: Some(m.cluster_spread).filter(|s| s.is_finite()),
                    window: Some(m.window).filter(|w| w.iter().all(|v| v.is_finite())),
                    subharmonics: Some(m.subharmonics).filter(|a| a.iter().all(|v| v.is_finite())),
                    f_mesh_hz: m.f_mesh_hz,
                    extrema: m
                        .extrema
                        .iter()
                        .map(|e| [e.t, e.value, if e.kind == ExtremumKind::Maximum { 1.0 } else { -1.0 }])
                        .collect(),
                    poincare: m.poincare.iter().map(|s| [s.t, s.gd, s.gd_rate]).collect(),
                })
                .collect(),
            drive_period: r.drive.period.unwrap_or(0),
            drive_spread: Some(r.drive.spread).filter(|s| s.is_finite()),
            drive_mesh_periods: r.drive.mesh_periods,
            drive_samples: r.drive.samples,
            bearing_min_loaded: r.bearing_min_loaded.clone(),
            transient_periods: r.transient_periods,
            settled: r.settled,
            settled_by: Some(r.settled_by.name().to_string()),
            steps: r.steps,
            rhs_evaluations: r.rhs_evaluations,
            rejected_steps: r.rejected_steps,
            wall_seconds: r.wall_seconds,
            end_periods: r.end.as_ref().map(|e| e.periods),
            end_state: r.end.as_ref().map(|e| e.state.clone()),
            end_tangent: r.end.as_ref().and_then(|e| e.tangent.clone()),
            lyapunov: r.lyapunov.clone(),
        }
    }

    /// The point as it was computed: the inverse of [`StoredPoint::new`] (what a resumed
    /// cascade replays). Values stored as "none" (a NaN spread, a window that was not finite)
    /// come back as NaN.
    pub fn result(&self) -> PointResult {
        let nonzero = |n: usize| Some(n).filter(|&n| n > 0);
        PointResult {
            error: self.error.clone(),
            meshes: self
                .meshes
                .iter()
                .map(|m| MeshPoint {
                    gd_max: m.gd_max,
                    gd_min: m.gd_min,
                    regime: regime_of(&m.regime),
                    period: nonzero(m.period),
                    cluster_period: nonzero(m.cluster_period),
                    cluster_spread: m.cluster_spread.unwrap_or(f64::NAN),
                    window: m.window.unwrap_or([f64::NAN; 5]),
                    subharmonics: m.subharmonics.unwrap_or([f64::NAN; 4]),
                    f_mesh_hz: m.f_mesh_hz,
                    extrema: m
                        .extrema
                        .iter()
                        .map(|&[t, value, kind]| Extremum {
                            t,
                            value,
                            kind: if kind > 0.0 { ExtremumKind::Maximum } else { ExtremumKind::Minimum },
                        })
                        .collect(),
                    poincare: m
                        .poincare
                        .iter()
                        .map(|&[t, gd, gd_rate]| StroboscopicSample { t, gd, gd_rate })
                        .collect(),
                })
                .collect(),
            drive: DriveReading {
                period: nonzero(self.drive_period),
                spread: self.drive_spread.unwrap_or(f64::NAN),
                samples: self.drive_samples,
                mesh_periods: self.drive_mesh_periods,
            },
            bearing_min_loaded: self.bearing_min_loaded.clone(),
            transient_periods: self.transient_periods,
            settled: self.settled,
            settled_by: SettledBy::from_name(&settled_by(self)),
            steps: self.steps,
            rhs_evaluations: self.rhs_evaluations,
            rejected_steps: self.rejected_steps,
            wall_seconds: self.wall_seconds,
            end: self.end(),
            lyapunov: self.lyapunov.clone(),
        }
    }

    pub fn end(&self) -> Option<ChainState> {
        Some(ChainState {
            periods: self.end_periods?,
            state: self.end_state.clone()?,
            tangent: self.end_tangent.clone(),
        })
    }
}

/// The regime named by [`regime_name`] (an unknown name reads as constant mesh).
fn regime_of(name: &str) -> MeshRegime {
    match name {
        "interruption" => MeshRegime::Interruption,
        "inverse" => MeshRegime::Inverse,
        _ => MeshRegime::Normal,
    }
}

/// Why a sweep folder cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error("{}: {message}", path.display())]
    File { path: PathBuf, message: String },
    #[error(
        "{} holds a sweep of another model or other settings (its hash {found}, this request's {expected}); \
         resume with the same model and options, or choose another --out",
        dir.display()
    )]
    Mismatch { dir: PathBuf, found: String, expected: String },
    #[error(
        "{} already holds a sweep ({points} finished points); add --resume to continue it, or choose another --out",
        dir.display()
    )]
    Exists { dir: PathBuf, points: usize },
}

/// What identifies a sweep request: written to `sweep.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Request {
    /// BLAKE3 of the model as run and of the settings below.
    pub hash: String,
    pub model: String,
    /// Everything else that decides the results (parameter, range, point settings).
    pub settings: serde_json::Value,
    /// Table layout: mesh and bearing names.
    pub meshes: Vec<String>,
    pub bearings: Vec<String>,
    pub parameter: String,
    /// Whether `sweep.csv` has the `lyapunov_1`, `lyapunov_1_stderr`, `lyapunov_1_drift`, `chaos_01` and `motion`
    /// columns
    /// (`--lyapunov`; absent from `sweep.json` when off).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub lyapunov: bool,
}

impl Request {
    pub fn new(
        model_toml: &str,
        model: String,
        settings: serde_json::Value,
        meshes: Vec<String>,
        bearings: Vec<String>,
        parameter: String,
    ) -> Self {
        let mut h = blake3::Hasher::new();
        h.update(model_toml.as_bytes());
        h.update(settings.to_string().as_bytes());
        Request {
            hash: h.finalize().to_hex().to_string(),
            model,
            settings,
            meshes,
            bearings,
            parameter,
            lyapunov: false,
        }
    }

    /// The request recorded in `path` (`sweep.json`, `map.json`), which holds `what`.
    pub fn read(path: &Path, what: &str) -> Result<Self, StoreError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| StoreError::File { path: path.to_path_buf(), message: e.to_string() })?;
        serde_json::from_str(&text).map_err(|e| StoreError::File {
            path: path.to_path_buf(),
            message: format!("not the record of {what}: {e}"),
        })
    }

    /// With the chaos columns in `sweep.csv` (the settings, and so the hash, must hold the
    /// Lyapunov settings too).
    pub fn with_lyapunov(mut self, on: bool) -> Self {
        self.lyapunov = on;
        self
    }
}

/// A sweep folder.
pub struct Store {
    dir: PathBuf,
    request: Request,
    points: std::sync::Mutex<Vec<StoredPoint>>,
}

impl Store {
    /// Opens `dir` for `request`: a new sweep (the folder must not hold one), or with `resume`
    /// the folder's finished points (its request must have the same hash).
    pub fn open(dir: &Path, request: Request, resume: bool) -> Result<Self, StoreError> {
        let points_dir = dir.join("points");
        let existing = read_points(&points_dir)?;
        let marker = dir.join("sweep.json");
        if marker.exists() {
            let found = Request::read(&marker, "a sweep")?;
            if !resume {
                return Err(StoreError::Exists { dir: dir.to_path_buf(), points: existing.len() });
            }
            if found.hash != request.hash {
                return Err(StoreError::Mismatch { dir: dir.to_path_buf(), found: found.hash, expected: request.hash });
            }
        } else if !existing.is_empty() {
            return Err(StoreError::Exists { dir: dir.to_path_buf(), points: existing.len() });
        }
        gearvib_output::ensure_dir(&points_dir)?;
        write_json(&marker, &request)?;
        Ok(Store { dir: dir.to_path_buf(), request, points: std::sync::Mutex::new(existing) })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn request(&self) -> &Request {
        &self.request
    }

    /// How many leading points of `chain` are finished, and the state to continue from.
    pub fn resume_point(&self, chain: &[PlannedPoint]) -> (usize, Option<ChainState>) {
        let points = self.points.lock().unwrap_or_else(|e| e.into_inner());
        let mut done = 0;
        let mut state = None;
        for p in chain {
            match points.iter().find(|s| s.row == p.row) {
                Some(s) => {
                    done += 1;
                    state = s.end();
                }
                None => break,
            }
        }
        (done, state)
    }

    /// Records a finished point: its file, then the table with it.
    pub fn record(&self, p: &PlannedPoint, r: &PointResult) -> Result<usize, StoreError> {
        let stored = StoredPoint::new(p, r);
        let path = self.point_path(p.row);
        write_json(&path, &stored)?;
        let mut points = self.points.lock().unwrap_or_else(|e| e.into_inner());
        points.retain(|s| s.row != p.row);
        points.push(stored);
        points.sort_by_key(|s| s.row);
        self.write_table(&points)?;
        Ok(points.len())
    }

    /// Removes the finished points of rows `row` and above (their files and table rows): what a
    /// resumed cascade does where its stored evaluations stop matching the ones it asks for.
    pub fn forget_from(&self, row: usize) -> Result<(), StoreError> {
        let mut points = self.points.lock().unwrap_or_else(|e| e.into_inner());
        for p in points.iter().filter(|p| p.row >= row) {
            let path = self.point_path(p.row);
            std::fs::remove_file(&path).map_err(|e| StoreError::File { path, message: e.to_string() })?;
        }
        points.retain(|p| p.row < row);
        self.write_table(&points)
    }

    fn point_path(&self, row: usize) -> PathBuf {
        self.dir.join("points").join(format!("row-{row:06}.json"))
    }

    /// Every finished point, in row order.
    pub fn points(&self) -> Vec<StoredPoint> {
        self.points.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Rewrites `sweep.csv` and `timing.csv` from every finished point (`gearvib merge`).
    pub fn write_tables(&self) -> Result<(), StoreError> {
        self.write_table(&self.points())
    }

    fn write_table(&self, points: &[StoredPoint]) -> Result<(), StoreError> {
        let table = sweep_table(&self.request, points);
        let csv =
            table.to_csv_string().map_err(|m| StoreError::File { path: self.dir.join("sweep.csv"), message: m })?;
        write_atomic(self.dir.join("sweep.csv"), csv.as_bytes())?;
        let timing = Table::new()
            .with_column("row", points.iter().map(|p| p.row as f64).collect())
            .with_column("wall_s", points.iter().map(|p| p.wall_seconds).collect());
        timing.write_csv(self.dir.join("timing.csv"))?;
        Ok(())
    }

    /// `extrema.npy` (row, mesh, kind +1/−1, value m, param, t s) and `poincare.npy` (row,
    /// mesh, k, gd m, gd_rate m/s, param, t s), and their CSV twins.
    pub fn write_samples(&self) -> Result<(), StoreError> {
        let points = self.points();
        let mut extrema: [Vec<f64>; 6] = Default::default();
        let mut poincare: [Vec<f64>; 7] = Default::default();
        for p in &points {
            for (k, m) in p.meshes.iter().enumerate() {
                for e in &m.extrema {
                    for (col, v) in extrema.iter_mut().zip([p.row as f64, k as f64, e[2], e[1], p.value, e[0]]) {
                        col.push(v);
                    }
                }
                for (i, s) in m.poincare.iter().enumerate() {
                    let row = [p.row as f64, k as f64, i as f64, s[1], s[2], p.value, s[0]];
                    for (col, v) in poincare.iter_mut().zip(row) {
                        col.push(v);
                    }
                }
            }
        }
        let [a, b, c, d, e, f] = extrema;
        let table = Table::new()
            .with_column("row", a)
            .with_column("mesh", b)
            .with_column("kind", c)
            .with_column("gd_m", d)
            .with_column("param", e)
            .with_column("t_s", f);
        table.write_npy(self.dir.join("extrema.npy"))?;
        table.write_csv(self.dir.join("extrema.csv"))?;
        let [a, b, c, d, e, f, g] = poincare;
        let table = Table::new()
            .with_column("row", a)
            .with_column("mesh", b)
            .with_column("k", c)
            .with_column("gd_m", d)
            .with_column("gd_rate_m_per_s", e)
            .with_column("param", f)
            .with_column("t_s", g);
        table.write_npy(self.dir.join("poincare.npy"))?;
        table.write_csv(self.dir.join("poincare.csv"))?;
        Ok(())
    }
}

/// `sweep.csv`: one row per finished point (see the module docs for the columns).
pub fn sweep_table(request: &Request, points: &[StoredPoint]) -> Table {
    let col = |f: &dyn Fn(&StoredPoint) -> f64| points.iter().map(f).collect::<Vec<f64>>();
    let t = Table::new()
        .with_column("row", col(&|p| p.row as f64))
        .with_text_column("direction", points.iter().map(|p| p.direction.clone()).collect())
        .with_column("param", col(&|p| p.value));
    with_point_columns(t, request, points)
}

/// `t` with the per-point columns of `sweep.csv` appended (from `ok` to `error`), one row per
/// point: the part of the table that a regime map's `map.csv` shares.
pub fn with_point_columns(mut t: Table, request: &Request, points: &[StoredPoint]) -> Table {
    let col = |f: &dyn Fn(&StoredPoint) -> f64| points.iter().map(f).collect::<Vec<f64>>();
    t.push_column("ok", col(&|p| p.ok as u8 as f64));
    for (k, name) in request.meshes.iter().enumerate() {
        let mesh = |p: &StoredPoint| p.meshes.get(k).cloned();
        t.push_column(format!("gd_max_{name}_m"), col(&|p| mesh(p).map_or(f64::NAN, |m| m.gd_max)));
        t.push_column(format!("gd_min_{name}_m"), col(&|p| mesh(p).map_or(f64::NAN, |m| m.gd_min)));
        t.push_text_column(
            format!("regime_{name}"),
            points.iter().map(|p| mesh(p).map_or(String::new(), |m| m.regime)).collect(),
        );
        t.push_column(format!("period_{name}"), col(&|p| mesh(p).map_or(f64::NAN, |m| m.period as f64)));
        t.push_column(format!("f_mesh_{name}_hz"), col(&|p| mesh(p).map_or(f64::NAN, |m| m.f_mesh_hz)));
        t.push_column(
            format!("cluster_period_{name}"),
            col(&|p| mesh(p).map_or(f64::NAN, |m| m.cluster_period as f64)),
        );
        t.push_column(
            format!("cluster_spread_{name}"),
            col(&|p| mesh(p).and_then(|m| m.cluster_spread).unwrap_or(f64::NAN)),
        );
    }
    t.push_column("drive_period", col(&|p| p.drive_period as f64));
    t.push_column("drive_spread", col(&|p| p.drive_spread.unwrap_or(f64::NAN)));
    for (k, name) in request.meshes.iter().enumerate() {
        for (i, order) in crate::sweep::period::SUBHARMONIC_ORDERS.iter().enumerate() {
            t.push_column(
                format!("subharmonic_{order}_{name}_m"),
                col(&|p| p.meshes.get(k).and_then(|m| m.subharmonics).map_or(f64::NAN, |a| a[i])),
            );
        }
    }
    for (b, name) in request.bearings.iter().enumerate() {
        t.push_column(
            format!("loaded_min_{name}"),
            col(&|p| p.bearing_min_loaded.get(b).map_or(f64::NAN, |&n| n as f64)),
        );
    }
    t.push_column("transient_periods", col(&|p| p.transient_periods as f64));
    t.push_column("settled", col(&|p| p.settled as u8 as f64));
    t.push_text_column("settled_by", points.iter().map(settled_by).collect());
    t.push_column("steps", col(&|p| p.steps as f64));
    t.push_column("rhs_evaluations", col(&|p| p.rhs_evaluations as f64));
    t.push_column("rejected_steps", col(&|p| p.rejected_steps as f64));
    if request.lyapunov {
        let l = |p: &StoredPoint| p.lyapunov.clone();
        t.push_column("lyapunov_1", col(&|p| l(p).and_then(|l| l.lyapunov_1).unwrap_or(f64::NAN)));
        t.push_column("lyapunov_1_stderr", col(&|p| l(p).and_then(|l| l.lyapunov_1_stderr).unwrap_or(f64::NAN)));
        t.push_column("lyapunov_1_drift", col(&|p| l(p).and_then(|l| l.lyapunov_1_drift).unwrap_or(f64::NAN)));
        t.push_column("chaos_01", col(&|p| l(p).and_then(|l| l.chaos_01).unwrap_or(f64::NAN)));
        t.push_text_column("motion", points.iter().map(|p| l(p).map_or(String::new(), |l| l.motion)).collect());
    }
    t.push_text_column(
        "error",
        points.iter().map(|p| p.error.clone().unwrap_or_default().replace([',', '\n', '"'], ";")).collect(),
    );
    t
}

/// How a stored point settled (files before the stationarity test: by the period or not).
pub fn settled_by(p: &StoredPoint) -> String {
    p.settled_by.clone().unwrap_or_else(|| if p.settled { "period" } else { "none" }.to_string())
}

fn read_points(dir: &Path) -> Result<Vec<StoredPoint>, StoreError> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Ok(Vec::new()) };
    let mut points = Vec::new();
    for e in entries.flatten() {
        let path = e.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if !(name.starts_with("row-") && name.ends_with(".json")) {
            continue;
        }
        let text = std::fs::read_to_string(&path)
            .map_err(|e| StoreError::File { path: path.clone(), message: e.to_string() })?;
        let p: StoredPoint = serde_json::from_str(&text).map_err(|e| StoreError::File {
            path: path.clone(),
            message: format!("not a finished sweep point: {e}"),
        })?;
        points.push(p);
    }
    points.sort_by_key(|p| p.row);
    Ok(points)
}

/// Direction of a stored point.
pub fn direction_of(p: &StoredPoint) -> Direction {
    if p.direction == "down" {
        Direction::Down
    } else {
        Direction::Up
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::point::{MeshPoint, PointLyapunov, SettledBy};

    /// A point with every field set, NaN where a result can be NaN.
    fn point() -> PointResult {
        let mesh = |regime, period| MeshPoint {
            gd_max: 4e-6,
            gd_min: -2.5e-6,
            regime,
            period,
            cluster_period: Some(2),
            cluster_spread: f64::NAN,
            window: [-2.5e-6, 4e-6, 1e-6, 3e-7, 6.6e-6],
            subharmonics: [1e-6, 2e-7, 3e-9, 4e-12],
            f_mesh_hz: 1234.5,
            extrema: vec![
                Extremum { t: 0.1, value: 4e-6, kind: ExtremumKind::Maximum },
                Extremum { t: 0.2, value: -2.5e-6, kind: ExtremumKind::Minimum },
            ],
            poincare: vec![StroboscopicSample { t: 0.3, gd: 1.0 / 3.0 * 1e-6, gd_rate: -0.1 }],
        };
        PointResult {
            error: None,
            meshes: vec![mesh(MeshRegime::Inverse, None), mesh(MeshRegime::Interruption, Some(4))],
            drive: DriveReading { period: Some(2), spread: 0.01, samples: 16, mesh_periods: 23 },
            bearing_min_loaded: vec![3, 5],
            transient_periods: 300,
            settled: true,
            settled_by: SettledBy::Statistics,
            steps: 10,
            rhs_evaluations: 120,
            rejected_steps: 2,
            wall_seconds: 0.5,
            end: Some(ChainState { periods: 428, state: vec![0.1, -1e-300, 7.0], tangent: Some(vec![1.0, 0.0, 0.0]) }),
            lyapunov: Some(PointLyapunov {
                lyapunov_1: Some(-2.0),
                lyapunov_1_stderr: Some(0.1),
                lyapunov_1_drift: None,
                chaos_01: Some(0.05),
                motion: "periodic-2".into(),
                error: None,
            }),
        }
    }

    #[test]
    fn a_stored_point_gives_back_the_point_as_computed() {
        let planned = PlannedPoint { row: 7, direction: Direction::Up, step: 7, value: 2300.5 };
        let r = point();
        let stored = StoredPoint::new(&planned, &r);
        // Through the file format, as a resumed cascade reads it.
        let read: StoredPoint = serde_json::from_str(&serde_json::to_string(&stored).unwrap()).unwrap();
        let back = read.result();
        assert!(back.meshes.iter().all(|m| m.cluster_spread.is_nan()));
        let mut expected = r.clone();
        for m in &mut expected.meshes {
            m.cluster_spread = 0.0;
        }
        let mut got = back.clone();
        for m in &mut got.meshes {
            m.cluster_spread = 0.0;
        }
        assert_eq!(got, expected);
        assert_eq!(StoredPoint::new(&planned, &back), stored);
    }
}
