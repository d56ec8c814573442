//! Regime maps: the attractor over a plane of two parameters (the maps of constant gear mesh
//! of the seed paper's reference [5]; issue 14, item 4).
//!
//! A map is a grid of `points` values of an x parameter by `points` values of a y parameter
//! ([`Axis`]). Each **row** fixes y and is one warm-started sweep chain over x, walked from
//! the first x value to the last exactly like a `sweep --direction up` chain: the same point
//! engine ([`super::run_point`]), settling test and columns. Rows are independent (each
//! starts from its own static state), so they run side by side and a row's results depend on
//! its y value and the request alone, not on the thread count or on the other rows: a row
//! can be run, resumed or sharded on its own.
//!
//! A point's gearbox is the base drive with y applied first and then x ([`PlaneGearbox`]):
//! a model key on y is set in the model text and the row condensed once (its points then
//! change x as an operating point, or set x as a key too and condense per point); an
//! operating-point y (speed, load, damping, backlash, transmission-error scale) is applied to
//! a copy of the drive condensed once for the whole map. So a row is the sweep over x of the
//! model with y set for the whole sweep.

use super::store::{with_point_columns, Request, Store, StoreError, StoredPoint};
use super::{keyed_model, Direction, Parameter, PlannedPoint, PointGearbox, SweepError};
use crate::condensed::gearbox::{Gearbox, GearboxOptions};
use crate::model::{exact, Model};
use gearvib_output::{write_atomic, write_json, Table};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// One axis of a map: a parameter and `points` equally spaced values from `from` to `to`
/// (both included).
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub parameter: Parameter,
    pub from: f64,
    pub to: f64,
    pub points: usize,
}

/// The serialisable description of an axis (its label as the user wrote it).
#[derive(Debug, Clone, serde::Serialize)]
pub struct AxisRecord {
    pub parameter: String,
    pub label: String,
    pub from: f64,
    pub to: f64,
    pub points: usize,
}

impl Axis {
    /// Parses `P:A:B:N` as given to the option `option` (`--x`, `--y`): the parameter `P` as
    /// `sweep --param` takes it (it may contain `:`, as `damping:G1` does, so the three numbers
    /// are split off the end), the range `A` to `B` and `N` points. Every refusal names the
    /// option.
    pub fn parse(option: &str, spec: &str, model: &Model) -> Result<Axis, SweepError> {
        let bad = |m: String| SweepError::Range(format!("{option} {spec}: {m}"));
        let mut parts = spec.rsplitn(4, ':');
        let (Some(n), Some(b), Some(a), Some(p)) = (parts.next(), parts.next(), parts.next(), parts.next()) else {
            return Err(bad("expected PARAMETER:FROM:TO:POINTS, e.g. rpm:1000:3000:21".into()));
        };
        let number = |what: &str, text: &str| {
            text.trim().parse::<f64>().map_err(|_| bad(format!("{what} `{text}` is not a number")))
        };
        let (from, to) = (number("FROM", a)?, number("TO", b)?);
        let points: usize = n.trim().parse().map_err(|_| bad(format!("POINTS `{n}` is not a whole number")))?;
        let parameter = Parameter::parse(p.trim(), model).map_err(|e| bad(e.to_string()))?;
        let axis = Axis { parameter, from, to, points };
        axis.check(model).map_err(|e| bad(e.to_string()))?;
        Ok(axis)
    }

    /// Refuses no points, a non-finite or empty range and values no gearbox takes.
    pub fn check(&self, model: &Model) -> Result<(), SweepError> {
        let bad = |m: String| Err(SweepError::Range(m));
        if self.points == 0 {
            return bad("a map axis needs at least 1 point (POINTS = 0 gives a map of no points)".into());
        }
        if !(self.from.is_finite() && self.to.is_finite()) {
            return bad(format!("FROM {} and TO {} must be finite", exact(self.from), exact(self.to)));
        }
        if self.points > 1 && self.from >= self.to {
            return bad(format!(
                "FROM {} must lie below TO {} (the range is empty otherwise)",
                exact(self.from),
                exact(self.to)
            ));
        }
        for v in [self.from, self.to] {
            self.parameter.check(v, model)?;
        }
        Ok(())
    }

    /// The value of point `i` (both ends exact; the sweep's spacing).
    pub fn value(&self, i: usize) -> f64 {
        self.range().value(i)
    }

    pub fn values(&self) -> Vec<f64> {
        (0..self.points).map(|i| self.value(i)).collect()
    }

    fn range(&self) -> super::Range {
        super::Range {
            from: self.from,
            to: self.to,
            steps: self.points,
            directions: vec![Direction::Up],
            chains_per_direction: 1,
        }
    }

    pub fn record(&self, model: &Model) -> AxisRecord {
        AxisRecord {
            parameter: self.parameter.label(model),
            label: self.parameter.axis_label(model),
            from: self.from,
            to: self.to,
            points: self.points,
        }
    }
}

/// The chain of row `row` at `y`: its points over x, numbered 0.. along the row as a sweep
/// numbers its rows, so that a row's own table is the sweep's.
pub fn row_chain(x: &Axis) -> Vec<PlannedPoint> {
    x.range().plan().swap_remove(0)
}

/// How a row builds its points' gearboxes.
enum Row {
    /// y is in the row's model (a key) or its base drive (an operating point); x varies as
    /// in a sweep of that.
    Sweep(PointGearbox),
    /// x is a key (condensed per point), then the operating-point y applied.
    KeyThenY { x: PointGearbox, y: Parameter, value: f64, damping_reference: f64 },
}

/// The gearbox of every point of a map: the drive with row `r`'s y value applied, then x.
/// A row's set-up (a condensation for a key on y) is made once, by the first of its points
/// that needs it, on the thread that runs the row.
pub struct PlaneGearbox {
    model: Model,
    x: Parameter,
    y: Parameter,
    y_values: Vec<f64>,
    options: GearboxOptions,
    /// b_ref of a `damping:<mesh>` on x and on y, N s/m.
    damping_reference: (f64, f64),
    /// The drive condensed once, for an operating-point y.
    base: Option<Gearbox>,
    rows: Vec<OnceLock<Result<Row, String>>>,
}

impl PlaneGearbox {
    /// Sets up the map of `x` by `y` over `model`; refuses the same parameter on both axes and
    /// a key path the model does not have before any point runs.
    pub fn new(
        model: &Model,
        x: &Axis,
        y: &Axis,
        options: GearboxOptions,
        damping_reference: (f64, f64),
    ) -> Result<Self, SweepError> {
        Self::new_observed(model, x, y, options, damping_reference, &mut |_, _| {})
    }

    /// [`PlaneGearbox::new`], telling `housing_progress` how far the reduction of a housing in
    /// the one condensation of an operating-point y axis has got
    /// ([`Gearbox::from_model_observed`]).
    pub fn new_observed(
        model: &Model,
        x: &Axis,
        y: &Axis,
        options: GearboxOptions,
        damping_reference: (f64, f64),
        housing_progress: &mut dyn FnMut(&str, &crate::modal::sparse::LanczosProgress),
    ) -> Result<Self, SweepError> {
        if x.parameter == y.parameter {
            return Err(SweepError::Range(format!(
                "--x and --y are both `{}`: a map needs two different parameters",
                x.parameter.label(model)
            )));
        }
        if model.meshes.is_empty() {
            return Err(SweepError::Model("a map needs a model with at least one gear mesh".into()));
        }
        for axis in [x, y] {
            if let Parameter::Key(path) = &axis.parameter {
                keyed_model(model, path, None)?;
            }
        }
        let base = match y.parameter {
            Parameter::Key(_) => None,
            _ => Some(Gearbox::from_model_observed(model, &options, housing_progress)?.0),
        };
        Ok(PlaneGearbox {
            model: model.clone(),
            x: x.parameter.clone(),
            y: y.parameter.clone(),
            y_values: y.values(),
            options,
            damping_reference,
            base,
            rows: (0..y.points).map(|_| OnceLock::new()).collect(),
        })
    }

    fn row(&self, r: usize) -> Result<Row, String> {
        let y = self.y_values[r];
        let (dx, dy) = self.damping_reference;
        match (&self.y, &self.base) {
            (Parameter::Key(path), _) => {
                let model = keyed_model(&self.model, path, Some(y)).map_err(|e| e.to_string())?;
                PointGearbox::new(&model, &self.x, self.options.clone(), dx).map(Row::Sweep).map_err(|e| e.to_string())
            }
            (_, Some(base)) if !self.x.recondenses() => {
                let mut g = base.clone();
                self.y.apply(&mut g, y, dy).map_err(|e| e.to_string())?;
                Ok(Row::Sweep(PointGearbox::Operating {
                    base: Box::new(g),
                    parameter: self.x.clone(),
                    damping_reference: dx,
                }))
            }
            _ => {
                let Parameter::Key(path) = &self.x else { unreachable!("x recondenses only as a key") };
                let x = PointGearbox::Recondense {
                    model: Box::new(self.model.clone()),
                    path: path.clone(),
                    options: self.options.clone(),
                };
                Ok(Row::KeyThenY { x, y: self.y.clone(), value: y, damping_reference: dy })
            }
        }
    }

    /// The gearbox of row `r` at x = `value`.
    pub fn at(&self, r: usize, value: f64) -> Result<Gearbox, String> {
        match self.rows[r].get_or_init(|| self.row(r)) {
            Err(e) => Err(e.clone()),
            Ok(Row::Sweep(g)) => g.at(value),
            Ok(Row::KeyThenY { x, y, value: yv, damping_reference }) => {
                let mut g = x.at(value)?;
                y.apply(&mut g, *yv, *damping_reference).map_err(|e| e.to_string())?;
                Ok(g)
            }
        }
    }
}

/// A map in a folder (a contract, like the sweep's layout):
/// * `map.json` — what was asked (model hash, both axes, point settings); a resume must ask
///   for the same.
/// * `rows/row-NNNN/` — row `NNNN` (its y value is the axis' value `NNNN`) as a sweep folder
///   of its own ([`Store`]): `sweep.json` with the row's request (the map's, its row index and
///   y), `points/row-NNNNNN.json` per finished point (numbered along x), `sweep.csv`, which is
///   the `sweep` table of that chain. A row depends on nothing but the request and its y, so a
///   row folder can be computed anywhere and copied in (sharding by rows).
/// * `map.csv` — one line per finished point, row by row, each row along x; rewritten
///   atomically after every point; only deterministic columns, so a resumed map gives the same
///   bytes.
pub struct MapStore {
    dir: PathBuf,
    /// The rows this folder computes: all of them, or a shard's (`--shard`).
    rows: std::collections::BTreeMap<usize, Store>,
    y_values: Vec<f64>,
    table: std::sync::Mutex<()>,
}

/// Why a map folder cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum MapStoreError {
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error(
        "{} holds a map of another model or other settings (its hash {found}, this request's {expected}); \
         resume with the same model and options, or choose another --out",
        dir.display()
    )]
    Mismatch { dir: PathBuf, found: String, expected: String },
    #[error("{} already holds a map; add --resume to continue it, or choose another --out", dir.display())]
    Exists { dir: PathBuf },
}

/// The folder of row `r` inside a map folder.
pub fn row_dir(dir: &Path, r: usize) -> PathBuf {
    dir.join("rows").join(format!("row-{r:04}"))
}

impl MapStore {
    /// Opens `dir` for the map `request` with one request per row (`rows[r]` for y value
    /// `y_values[r]`): a new map (the folder must hold none), or with `resume` the finished
    /// points of every row (the map's request must have the same hash).
    pub fn open(
        dir: &Path,
        request: &Request,
        rows: Vec<Request>,
        y_values: Vec<f64>,
        resume: bool,
    ) -> Result<Self, MapStoreError> {
        Self::open_rows(dir, request, rows.into_iter().enumerate().collect(), y_values, resume)
    }

    /// [`MapStore::open`] for some rows only (`rows`: index and request), a shard's share.
    pub fn open_rows(
        dir: &Path,
        request: &Request,
        rows: Vec<(usize, Request)>,
        y_values: Vec<f64>,
        resume: bool,
    ) -> Result<Self, MapStoreError> {
        let marker = dir.join("map.json");
        if marker.exists() {
            let found = Request::read(&marker, "a map")?;
            if !resume {
                return Err(MapStoreError::Exists { dir: dir.to_path_buf() });
            }
            if found.hash != request.hash {
                return Err(MapStoreError::Mismatch {
                    dir: dir.to_path_buf(),
                    found: found.hash,
                    expected: request.hash.clone(),
                });
            }
        } else if dir.join("rows").exists() || dir.join("map.csv").exists() {
            return Err(MapStoreError::Exists { dir: dir.to_path_buf() });
        }
        gearvib_output::ensure_dir(dir).map_err(StoreError::from)?;
        write_json(&marker, request).map_err(StoreError::from)?;
        // Every row folder of a new map is new; on a resume each row's own record must match
        // too (a copied-in row of another request is refused, not mixed in).
        let rows = rows
            .into_iter()
            .map(|(r, q)| Ok((r, Store::open(&row_dir(dir, r), q, true)?)))
            .collect::<Result<_, StoreError>>()?;
        Ok(MapStore { dir: dir.to_path_buf(), rows, y_values, table: std::sync::Mutex::new(()) })
    }

    /// Row `r`'s folder (`None` for a row of another shard).
    pub fn row(&self, r: usize) -> Option<&Store> {
        self.rows.get(&r)
    }

    /// Every finished point, row by row (each in x order), with its row index and y value.
    pub fn points(&self) -> Vec<(usize, f64, StoredPoint)> {
        let mut all = Vec::new();
        for (&r, store) in &self.rows {
            all.extend(store.points().into_iter().map(|p| (r, self.y_values[r], p)));
        }
        all
    }

    /// Records a finished point of row `r`, then rewrites `map.csv`; returns the finished
    /// points of the whole map.
    pub fn record(&self, r: usize, p: &PlannedPoint, result: &super::PointResult) -> Result<usize, StoreError> {
        let Some(row) = self.rows.get(&r) else {
            return Err(StoreError::File { path: row_dir(&self.dir, r), message: "not a row of this folder".into() });
        };
        row.record(p, result)?;
        self.write_table()
    }

    /// Rewrites `map.csv` from every finished point; returns how many there are.
    pub fn write_table(&self) -> Result<usize, StoreError> {
        let _serial = self.table.lock().unwrap_or_else(|e| e.into_inner());
        let points = self.points();
        let Some(first) = self.rows.values().next() else { return Ok(0) };
        let table = map_table(first.request(), &points);
        let path = self.dir.join("map.csv");
        let csv = table.to_csv_string().map_err(|m| StoreError::File { path: path.clone(), message: m })?;
        write_atomic(&path, csv.as_bytes())?;
        Ok(points.len())
    }
}

/// `map.csv`: `row`, `col` (indices along y and x), `x`, `y`, then the per-point columns of
/// `sweep.csv` ([`with_point_columns`]); `request` gives the layout (every row's is the same).
pub fn map_table(request: &Request, points: &[(usize, f64, StoredPoint)]) -> Table {
    let t = Table::new()
        .with_column("row", points.iter().map(|(r, _, _)| *r as f64).collect())
        .with_column("col", points.iter().map(|(_, _, p)| p.step as f64).collect())
        .with_column("x", points.iter().map(|(_, _, p)| p.value).collect())
        .with_column("y", points.iter().map(|(_, y, _)| *y).collect());
    let stored: Vec<StoredPoint> = points.iter().map(|(_, _, p)| p.clone()).collect();
    with_point_columns(t, request, &stored)
}
