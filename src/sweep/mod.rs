//! Parameter sweeps of the gear drive: the data of the paper's bifurcation diagrams (seed
//! §3.2, Figs. 4–8; SPEC §9).
//!
//! A sweep walks a parameter ([`Parameter`]: speed, load, a mesh's damping ratio, backlash or
//! transmission-error scale, or any numeric model key) over a range, in one or both
//! directions. Each direction is a warm-started **chain**: a point starts from the previous
//! point's end state with the excitation phase continuous ([`ChainState`]), so up and down
//! sweeps can end on different attractors (hysteresis, jumps). At each point
//! ([`point::run_point`]) a transient is integrated, lengthened by a settling test while the
//! Poincaré samples show no period, then a record window in which every GD extremum is
//! located (dGD/dt = 0 on the dense output), the stroboscopic samples are taken at the
//! multiples of each mesh's period, the mesh regimes are read off the located contact
//! switches and the period off the samples ([`period::stroboscopic_period`]).
//!
//! Chains are independent and run side by side ([`run`]); a point's result depends only on
//! its chain's previous end state and its value (every point's gearbox is a fresh copy of the
//! base drive with the value applied), so results do not depend on the thread count, and a
//! chain can be resumed from any finished point's end state with the same results.
//! [`store`] keeps a sweep in a folder, point by point, and resumes it.

pub mod cascade;
pub mod map;
pub mod parameter;
pub mod period;
pub mod point;
pub mod shard;
pub mod store;

pub use parameter::{Parameter, ParameterError, PAPER_DAMPING_REFERENCE};
pub use point::{run_point, ChainState, LyapunovSettings, MeshPoint, PointLyapunov, PointResult, PointSettings};

use crate::condensed::gearbox::{Gearbox, GearboxError, GearboxOptions};
use crate::model::Model;
use std::sync::atomic::{AtomicBool, Ordering};

/// Which way a chain walks the range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// From `from` to `to`.
    Up,
    /// From `to` to `from`.
    Down,
}

impl Direction {
    pub fn name(self) -> &'static str {
        match self {
            Direction::Up => "up",
            Direction::Down => "down",
        }
    }
}

/// The range and the directions of a sweep.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Range {
    pub from: f64,
    pub to: f64,
    /// Points per direction (≥ 1), equally spaced including both ends.
    pub steps: usize,
    pub directions: Vec<Direction>,
    /// Each direction is split into this many contiguous chains (each starting from its own
    /// static state), so that one direction can use several cores; 1 keeps one warm-started
    /// chain per direction, the paper's way.
    pub chains_per_direction: usize,
}

/// One planned point: its row in the sweep's table, its direction and its value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedPoint {
    pub row: usize,
    pub direction: Direction,
    /// Position along its direction (0 = where the direction starts).
    pub step: usize,
    pub value: f64,
}

/// Why a sweep could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    #[error("{0}")]
    Range(String),
    #[error(transparent)]
    Gearbox(#[from] GearboxError),
    #[error("{0}")]
    Model(String),
}

impl Range {
    /// The value of step `i` of `steps` from `from` to `to` (both ends exact).
    pub fn value(&self, i: usize) -> f64 {
        if self.steps == 1 {
            return self.from;
        }
        if i + 1 == self.steps {
            return self.to;
        }
        self.from + (self.to - self.from) * i as f64 / (self.steps - 1) as f64
    }

    /// Refuses an empty or non-finite range, no steps, no directions, no chains.
    pub fn check(&self) -> Result<(), SweepError> {
        let bad = |m: String| Err(SweepError::Range(m));
        if !(self.from.is_finite() && self.to.is_finite()) {
            return bad(format!(
                "--from {} and --to {} must be finite",
                crate::model::exact(self.from),
                crate::model::exact(self.to)
            ));
        }
        if self.steps == 0 {
            return bad("--steps must be at least 1".into());
        }
        if self.steps > 1 && self.from >= self.to {
            return bad(format!(
                "--from {} must lie below --to {} (the range is empty otherwise; --direction down sweeps downwards)",
                crate::model::exact(self.from),
                crate::model::exact(self.to)
            ));
        }
        if self.directions.is_empty() {
            return bad("no direction to sweep".into());
        }
        if self.chains_per_direction == 0 || self.chains_per_direction > self.steps {
            return bad(format!(
                "--chains must lie between 1 and --steps ({}), got {}",
                self.steps, self.chains_per_direction
            ));
        }
        Ok(())
    }

    /// The chains: each direction's points in the order it walks them, split into
    /// `chains_per_direction` contiguous pieces. Rows number the points direction by
    /// direction (up first), each in walking order.
    pub fn plan(&self) -> Vec<Vec<PlannedPoint>> {
        let mut chains = Vec::new();
        let mut row = 0;
        for &direction in &self.directions {
            let points: Vec<PlannedPoint> = (0..self.steps)
                .map(|step| {
                    let i = if direction == Direction::Up { step } else { self.steps - 1 - step };
                    let p = PlannedPoint { row, direction, step, value: self.value(i) };
                    row += 1;
                    p
                })
                .collect();
            let k = self.chains_per_direction;
            for c in 0..k {
                let (a, b) = (c * self.steps / k, (c + 1) * self.steps / k);
                chains.push(points[a..b].to_vec());
            }
        }
        chains
    }
}

/// Builds the gearbox of each point: the base drive with a value applied, or the model with
/// a key set and condensed again.
pub enum PointGearbox {
    /// Operating-point parameters of one condensed drive.
    Operating { base: Box<Gearbox>, parameter: Parameter, damping_reference: f64 },
    /// A model key: the model text with the key set is validated and condensed per point.
    Recondense { model: Box<Model>, path: String, options: GearboxOptions },
}

impl PointGearbox {
    /// Sets up the sweep of `parameter` over `model` (condensing it once for operating-point
    /// parameters).
    pub fn new(
        model: &Model,
        parameter: &Parameter,
        options: GearboxOptions,
        damping_reference: f64,
    ) -> Result<Self, SweepError> {
        Self::new_observed(model, parameter, options, damping_reference, &mut |_, _| {})
    }

    /// [`PointGearbox::new`], telling `housing_progress` how far the reduction of a housing
    /// in the one condensation of an operating-point sweep has got
    /// ([`Gearbox::from_model_observed`]).
    pub fn new_observed(
        model: &Model,
        parameter: &Parameter,
        options: GearboxOptions,
        damping_reference: f64,
        housing_progress: &mut dyn FnMut(&str, &crate::modal::sparse::LanczosProgress),
    ) -> Result<Self, SweepError> {
        if model.meshes.is_empty() {
            return Err(SweepError::Model("a sweep needs a model with at least one gear mesh".into()));
        }
        Ok(match parameter {
            Parameter::Key(path) => {
                // Fail now, not at the first point, if the path or the model is wrong.
                keyed_model(model, path, None)?;
                PointGearbox::Recondense { model: Box::new(model.clone()), path: path.clone(), options }
            }
            _ => {
                let (base, _) = Gearbox::from_model_observed(model, &options, housing_progress)?;
                PointGearbox::Operating { base: Box::new(base), parameter: parameter.clone(), damping_reference }
            }
        })
    }

    /// The gearbox at `value`.
    pub fn at(&self, value: f64) -> Result<Gearbox, String> {
        match self {
            PointGearbox::Operating { base, parameter, damping_reference } => {
                let mut g = (**base).clone();
                parameter.apply(&mut g, value, *damping_reference).map_err(|e| e.to_string())?;
                Ok(g)
            }
            PointGearbox::Recondense { model, path, options } => {
                let m = keyed_model(model, path, Some(value)).map_err(|e| e.to_string())?;
                Gearbox::from_model(&m, options).map(|(g, _)| g).map_err(|e| e.to_string())
            }
        }
    }
}

/// The model with the numeric key `path` set to `value` (`None`: only check the path).
pub(crate) fn keyed_model(model: &Model, path: &str, value: Option<f64>) -> Result<Model, SweepError> {
    let text = model.to_toml_string();
    let current = crate::model::keypath::numeric_keys(&text).map_err(|e| SweepError::Model(e.to_string()))?;
    if !current.iter().any(|k| k == path) {
        return Err(SweepError::Model(format!(
            "the model has no numeric key `{path}`; its numeric keys are: {}",
            current.join(", ")
        )));
    }
    let Some(value) = value else { return Ok(model.clone()) };
    let text = crate::model::keypath::set_number(&text, path, value).map_err(|e| SweepError::Model(e.to_string()))?;
    let shown = crate::model::exact(value);
    let mut keyed = Model::from_toml_str_with(&text, &format!("<model with {path} = {shown}>"), model.options)
        .map_err(|e| SweepError::Model(format!("{path} = {shown}: {e}")))?;
    // The text holds an imported housing's file names as written, relative to the model file,
    // which this text no longer has; the loaded model resolved them already, and no numeric key
    // changes them.
    use crate::model::HousingSource::Imported;
    if let (Some(h), Some(original)) = (keyed.housing.as_mut(), model.housing.as_ref()) {
        if let (Imported(files), Imported(resolved)) = (&mut h.source, &original.source) {
            files.clone_from(resolved);
        }
    }
    Ok(keyed)
}

/// Runs `chains` on up to `threads` threads. `resume(chain)` gives the chain's finished
/// prefix (how many points are done) and the state to continue from; `sink` receives every
/// point as it finishes (from the worker threads); `cancel` (or [`crate::interrupt`]) stops the
/// sweep between points.
pub fn run(
    gearboxes: &PointGearbox,
    chains: &[Vec<PlannedPoint>],
    settings: &PointSettings,
    threads: usize,
    resume: &(dyn Fn(usize) -> (usize, Option<ChainState>) + Sync),
    sink: &(dyn Fn(&PlannedPoint, &PointResult) + Sync),
    cancel: &AtomicBool,
) {
    run_chains(&|_, value| gearboxes.at(value), chains, settings, threads, resume, &|_, p, r| sink(p, r), cancel);
}

/// The point on `drive` (the point's gearbox, or why it could not be built), started from
/// `start` (its static state at rest when `None` or of another size): what every chain —
/// of a sweep, a map row, a cascade — does per point.
pub fn point_on(drive: Result<Gearbox, String>, start: Option<ChainState>, settings: &PointSettings) -> PointResult {
    match drive {
        Ok(g) => {
            let start = match start {
                Some(s) if s.state.len() == 2 * g.size() => Ok(s),
                _ => g.static_state().map(|s| ChainState::at(0, at_rest(&s.x))),
            };
            match start {
                Ok(start) => run_point(&g, &start, settings),
                Err(e) => PointResult::failed(e.to_string()),
            }
        }
        Err(e) => PointResult::failed(e),
    }
}

/// [`run`] with a gearbox per chain: `gearbox(chain, value)` builds the point's drive (a
/// regime map's rows each fix another parameter), and `sink` is told the chain of every point.
pub fn run_chains(
    gearbox: &(dyn Fn(usize, f64) -> Result<Gearbox, String> + Sync),
    chains: &[Vec<PlannedPoint>],
    settings: &PointSettings,
    threads: usize,
    resume: &(dyn Fn(usize) -> (usize, Option<ChainState>) + Sync),
    sink: &(dyn Fn(usize, &PlannedPoint, &PointResult) + Sync),
    cancel: &AtomicBool,
) {
    let run_chain = |c: usize| {
        let (done, mut state) = resume(c);
        for p in &chains[c][done..] {
            if cancel.load(Ordering::Relaxed) || crate::interrupt::requested() {
                return;
            }
            let result = point_on(gearbox(c, p.value), state.take(), settings);
            // An interrupt may have cut this point's run short: it is not a finished point.
            if crate::interrupt::requested() {
                return;
            }
            state = result.end.clone();
            sink(c, p, &result);
        }
    };
    let threads = threads.clamp(1, chains.len().max(1));
    // faer's own parallelism stays off inside: chains are the unit of work, and a result
    // must not depend on how many threads a factorisation used.
    faer::set_global_parallelism(faer::Par::Seq);
    if threads == 1 {
        (0..chains.len()).for_each(run_chain);
        return;
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let c = next.fetch_add(1, Ordering::Relaxed);
                if c >= chains.len() {
                    return;
                }
                run_chain(c);
            });
        }
    });
}

/// `[x; 0]`: a static displacement at rest.
pub fn at_rest(x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; 2 * x.len()];
    y[..x.len()].copy_from_slice(x);
    y
}

#[cfg(test)]
mod tests {
    use super::keyed_model;
    use crate::model::{HousingSource, Model};
    use std::path::Path;

    /// A key sweep re-validates the model from its text, which has lost the file's directory:
    /// an imported housing's relative file names must still point next to the model file.
    #[test]
    fn a_keyed_model_keeps_the_imported_housing_files_of_the_original() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(root.join("examples/kahraman-singh.toml")).unwrap()
            + "\n[housing]\nimported = { mass = \"m.mtx\", stiffness = \"k.mtx\", nodes = \"nodes.csv\" }\n";
        let model = Model::from_toml_str_at(&text, Path::new("/data/drive/model.toml")).unwrap();
        let keyed = keyed_model(&model, "mesh.G.backlash", Some(3e-5)).unwrap();
        assert_eq!(keyed.meshes[0].backlash, 3e-5);
        let Some(HousingSource::Imported(files)) = keyed.housing.as_ref().map(|h| &h.source) else {
            panic!("no imported housing")
        };
        assert_eq!(files.mass, Path::new("/data/drive/m.mtx"));
        assert_eq!(files.stiffness, Path::new("/data/drive/k.mtx"));
        assert_eq!(files.nodes, Path::new("/data/drive/nodes.csv"));
    }
}
