"""Results of a gearvib command: the files it wrote, read into NumPy arrays.

Every command writes ``summary.json`` and tables (NPY with a CSV twin of the same columns, or
CSV alone when a column holds text). A result reads all of them once, so it holds the very
numbers of the files: an NPY array bit for bit, a CSV number as Python parses its shortest
round-trip form (the same double).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any, Dict, List, Optional

import numpy as np


class Table:
    """A table of named columns (each a 1-D NumPy array), in the file's column order."""

    def __init__(self, name: str, columns: Dict[str, np.ndarray]):
        self.name = name
        self.columns = columns

    def __getitem__(self, column: str) -> np.ndarray:
        try:
            return self.columns[column]
        except KeyError:
            raise KeyError(f"table {self.name!r} has no column {column!r} (it has {', '.join(self.columns)})") from None

    def __contains__(self, column: str) -> bool:
        return column in self.columns

    def __len__(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def keys(self) -> List[str]:
        return list(self.columns)

    def to_numpy(self) -> np.ndarray:
        """The numeric columns side by side, rows × columns (as in the NPY file)."""
        return np.column_stack([c for c in self.columns.values() if c.dtype.kind == "f"])

    def to_pandas(self):
        """A ``pandas.DataFrame`` of the columns (pandas is an optional dependency)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("to_pandas() needs pandas: pip install pandas") from e
        return pd.DataFrame(self.columns)

    def __repr__(self) -> str:
        return f"<Table {self.name}: {len(self)} rows × {len(self.columns)} columns ({', '.join(self.columns)})>"


def _csv_header(path: Path) -> List[str]:
    with path.open(newline="") as f:
        return next(csv.reader(f), [])


def _read_csv(path: Path) -> Dict[str, np.ndarray]:
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    columns: Dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        values = [r[j] if j < len(r) else "" for r in body]
        try:
            columns[name] = np.array([float(v) if v != "" else np.nan for v in values], dtype=np.float64)
        except ValueError:
            columns[name] = np.array(values, dtype=object)
    return columns


def read_tables(directory: Path, summary: Optional[Dict[str, Any]] = None) -> tuple[Dict[str, Table], Dict[str, np.ndarray]]:
    """Every table of a command's output folder: ``X.npy`` named by the header of ``X.csv``
    (else by its columns in ``summary["files"]``) where they match its width, else ``X.csv``
    alone; NPY files without columns (a final state, modal coordinates) come back as
    plain arrays."""
    tables: Dict[str, Table] = {}
    arrays: Dict[str, np.ndarray] = {}
    files = (summary or {}).get("files", {})
    for npy in sorted(directory.glob("*.npy")):
        data = np.load(npy, allow_pickle=False)
        twin = npy.with_suffix(".csv")
        # The CSV twin's header first: a twin with text columns (campbell's whirl) is wider
        # than its NPY, whose numeric columns summary["files"] names; such a table is read
        # whole from the CSV below, and the NPY stays an array.
        header = _csv_header(twin) if twin.exists() else files.get(npy.name, {}).get("columns") or []
        if data.ndim == 2 and header and len(header) == data.shape[1]:
            tables[npy.stem] = Table(npy.stem, {name: data[:, j].copy() for j, name in enumerate(header)})
        elif data.ndim == 1 and len(header) == 1:
            tables[npy.stem] = Table(npy.stem, {header[0]: data})
        else:
            arrays[npy.stem] = data
    for path in sorted(directory.glob("*.csv")):
        if path.stem not in tables:
            tables[path.stem] = Table(path.stem, _read_csv(path))
    return tables, arrays


class Result:
    """What a gearvib command wrote, in memory.

    ``summary`` is ``summary.json`` as a dict; ``tables`` maps each table's file name (without
    extension) to a :class:`Table`; ``arrays`` holds the NPY files that are not tables;
    ``directory`` is the output folder when one was asked for (``out=``), else ``None`` (the
    files were written to a temporary folder and removed after reading).
    """

    command: str = ""

    def __init__(self, directory: Path, keep: bool):
        self.summary: Dict[str, Any] = json.loads((directory / "summary.json").read_text())
        self.tables, self.arrays = read_tables(directory, self.summary)
        self.files: List[str] = sorted(p.name for p in directory.iterdir())
        self.directory: Optional[Path] = directory if keep else None

    def table(self, name: str) -> Table:
        try:
            return self.tables[name]
        except KeyError:
            raise KeyError(f"{self.command} wrote no table {name!r} (it wrote {', '.join(self.tables)})") from None

    def to_pandas(self, table: Optional[str] = None):
        """A ``pandas.DataFrame`` of one table (the command's main one by default)."""
        return self.table(table or self._main_table).to_pandas()

    _main_table = ""

    def __repr__(self) -> str:
        return f"<{type(self).__name__} of `gearvib {self.command}` on {self.summary.get('model_name')!r}: tables {', '.join(self.tables)}>"

    @staticmethod
    def _pyplot():
        try:
            import matplotlib.pyplot as plt
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("plot() needs matplotlib: pip install matplotlib") from e
        return plt


def _mesh_names(summary: Dict[str, Any]) -> List[str]:
    return [m["mesh"] for m in summary.get("results", {}).get("meshes", [])]


class SimulationResult(Result):
    """The time courses of ``Model.simulate``: ``t`` (s), per mesh its gearing deformation
    ``gd[mesh]`` (m), its rate ``gd_rate[mesh]`` (m/s) and force ``force[mesh]`` (N), the
    ``extrema`` table (mesh index, kind +1 max / −1 min, t_s, gd_m), every requested DOF in
    ``dofs`` and the ``final_state`` ([x; ẋ] in condensed coordinates)."""

    command = "simulate"
    _main_table = "time_courses"

    @property
    def time_courses(self) -> Table:
        return self.table("time_courses")

    @property
    def t(self) -> np.ndarray:
        return self.time_courses["t_s"]

    @property
    def meshes(self) -> List[str]:
        return _mesh_names(self.summary)

    def _per_mesh(self, prefix: str, unit: str) -> Dict[str, np.ndarray]:
        return {m: self.time_courses[f"{prefix}_{m}_{unit}"] for m in self.meshes}

    @property
    def gd(self) -> Dict[str, np.ndarray]:
        return self._per_mesh("gd", "m")

    @property
    def gd_rate(self) -> Dict[str, np.ndarray]:
        return self._per_mesh("gd_rate", "m_per_s")

    @property
    def force(self) -> Dict[str, np.ndarray]:
        return self._per_mesh("force", "n")

    @property
    def bearing_force(self) -> Dict[str, np.ndarray]:
        """Per rolling bearing its force on the shaft, rows × (Fx, Fy, Fz), N."""
        cols = self.time_courses.columns
        names = sorted({c[len("bearing_"):-len("_fx_n")] for c in cols if c.startswith("bearing_") and c.endswith("_fx_n")})
        return {b: np.column_stack([cols[f"bearing_{b}_f{a}_n"] for a in "xyz"]) for b in names}

    @property
    def dofs(self) -> Dict[str, np.ndarray]:
        return {c: v for c, v in self.time_courses.columns.items() if c.startswith("dof_")}

    @property
    def extrema(self) -> Table:
        return self.table("extrema")

    @property
    def final_state(self) -> np.ndarray:
        return self.arrays["final_state"]

    def plot(self, ax=None):
        """The gearing deformation of every mesh over time in µm (like the paper's Figs. 9–10),
        with GD = 0 (contact lost) and GD = −c (inverse mesh); matplotlib is optional."""
        plt = self._pyplot()
        meshes = self.meshes
        if ax is None:
            _, axes = plt.subplots(len(meshes), 1, sharex=True, squeeze=False, figsize=(8, 2.5 * max(len(meshes), 1)))
            axes = axes[:, 0]
        else:
            axes = np.atleast_1d(ax)
        backlash = {m["mesh"]: m["backlash_m"] for m in self.summary["results"]["meshes"]}
        for a, mesh in zip(axes, meshes):
            a.plot(1e3 * self.t, 1e6 * self.gd[mesh], label=f"GD {mesh}")
            a.axhline(0.0, color="k", lw=0.8, label="GD = 0 (contact lost)")
            a.axhline(-1e6 * backlash[mesh], color="r", lw=0.8, label="GD = −c (inverse mesh)")
            a.set_ylabel(f"GD {mesh} [µm]")
            a.legend(loc="upper right", fontsize="small")
        axes[-1].set_xlabel("time [ms]")
        return axes


class SweepResult(Result):
    """A bifurcation sweep (``Model.sweep``): ``points`` (one row per point and direction: the
    parameter, each mesh's GD range, regime and period, …), the located ``extrema`` and the
    ``poincare`` samples of every point's record window (each row names its point by ``row``
    and ``param``)."""

    command = "sweep"
    _main_table = "sweep"

    @property
    def points(self) -> Table:
        return self.table("sweep")

    @property
    def parameter(self) -> str:
        """The swept parameter (``rpm``, ``load``, ``damping:G1``, a key path, …)."""
        settings = self.summary.get("settings", {})
        return settings.get("parameter") or settings.get("sweep", {}).get("parameter", "parameter")

    @property
    def values(self) -> np.ndarray:
        return self.points["param"]

    @property
    def extrema(self) -> Table:
        return self.table("extrema")

    @property
    def poincare(self) -> Table:
        return self.table("poincare")

    def plot(self, mesh: Optional[str] = None, ax=None):
        """The bifurcation diagram of one mesh (the first by default): every located extremum
        of GD (µm) over the parameter (like the paper's Figs. 4–8)."""
        plt = self._pyplot()
        names = [c[len("gd_max_"):-len("_m")] for c in self.points.keys() if c.startswith("gd_max_")]
        mesh = mesh or names[0]
        k = names.index(mesh)
        if ax is None:
            _, ax = plt.subplots(figsize=(8, 4))
        e = self.extrema
        sel = e["mesh"] == k
        ax.plot(e["param"][sel], 1e6 * e["gd_m"][sel], ".", ms=2)
        ax.set_xlabel(self.parameter)
        ax.set_ylabel(f"GD extrema {mesh} [µm]")
        return ax


class CascadeResult(Result):
    """A period-doubling cascade (``Model.cascade``): ``doubling_points`` (the p_k in the
    direction followed) and ``delta`` (δ_k = (p_k − p_{k−1})/(p_{k+1} − p_k), first entry δ₂)
    from ``summary["results"]``; ``evaluations`` is ``cascade.csv`` (every evaluated point in
    evaluation order, its ``kind`` ``chain`` or ``bisection``, then one ``doubling`` row per
    p_k); ``points`` the sweep table of every evaluated point (``evaluations/sweep.csv``: each
    mesh's GD range, regime, periods, drive-section subharmonics, …), row ``k`` = evaluation
    ``k``."""

    command = "cascade"
    _main_table = "cascade"

    def __init__(self, directory: Path, keep: bool):
        super().__init__(directory, keep)
        table = directory / "evaluations" / "sweep.csv"
        if table.exists():
            self.tables["points"] = Table("points", _read_csv(table))

    @property
    def doubling_points(self) -> np.ndarray:
        return np.array(self.summary["results"]["doubling_points"], dtype=np.float64)

    @property
    def delta(self) -> np.ndarray:
        return np.array(self.summary["results"]["delta"], dtype=np.float64)

    @property
    def evaluations(self) -> Table:
        return self.table("cascade")

    @property
    def points(self) -> Table:
        return self.table("points")


class MapResult(Result):
    """A regime map (``Model.map``): ``points`` is ``map.csv`` (one row per point: ``row`` and
    ``col``, the values ``x`` and ``y``, then the columns of a sweep's table: each mesh's GD
    range, regime and period, …), row by row, each row in x order."""

    command = "map"
    _main_table = "map"

    @property
    def points(self) -> Table:
        return self.table("map")

    @property
    def axes(self) -> Dict[str, Any]:
        """The two axes as run: ``{"x": {"parameter", "label", "from", "to", "points"}, "y": …}``."""
        m = self.summary.get("settings", {}).get("map", {})
        return {"x": m.get("x", {}), "y": m.get("y", {})}

    def grid(self, column: str) -> np.ndarray:
        """A numeric column as a (rows = y values) × (columns = x values) array, NaN where a
        point is missing."""
        x, y = self.axes["x"], self.axes["y"]
        g = np.full((int(y["points"]), int(x["points"])), np.nan)
        p = self.points
        g[p["row"].astype(int), p["col"].astype(int)] = p[column]
        return g


class ModesResult(Result):
    """Coupled (or subsystem) modes (``Model.modes``): the ``modes`` table (frequencies, damping,
    type, energy shares) and the mode shapes."""

    command = "modes"
    _main_table = "modes"

    @property
    def modes(self) -> Table:
        return self.table("modes")

    def plot(self, ax=None):
        """The natural frequencies as a stem plot, Hz over mode number."""
        plt = self._pyplot()
        if ax is None:
            _, ax = plt.subplots(figsize=(8, 3))
        m = self.modes
        f = next(m[c] for c in m.keys() if c.endswith("hz") and m[c].dtype.kind == "f")
        ax.stem(np.arange(1, len(f) + 1), f)
        ax.set_xlabel("mode")
        ax.set_ylabel("frequency [Hz]")
        return ax


class CampbellResult(Result):
    """A Campbell (interference) diagram (``Model.campbell``): the ``campbell`` table (per speed
    and mode its damped frequency, log decrement, whirl, …) and, for the drive, the
    ``interference`` crossings with the excitation lines."""

    command = "campbell"
    _main_table = "campbell"

    @property
    def campbell(self) -> Table:
        return self.table("campbell")

    def plot(self, ax=None):
        """Every mode's damped frequency over speed."""
        plt = self._pyplot()
        if ax is None:
            _, ax = plt.subplots(figsize=(8, 5))
        c = self.campbell
        rpm = next(c[k] for k in c.keys() if "rpm" in k)
        freq = next(c[k] for k in c.keys() if k.endswith("hz") and c[k].dtype.kind == "f")
        branch = next((c[k] for k in c.keys() if k in ("branch", "mode")), None)
        if branch is None:
            ax.plot(rpm, freq, ".", ms=2)
        else:
            for j in np.unique(branch):
                sel = branch == j
                ax.plot(rpm[sel], freq[sel], lw=1)
        ax.set_xlabel("speed [rpm]")
        ax.set_ylabel("frequency [Hz]")
        return ax


class ResponseResult(Result):
    """The steady-state linear response (``Model.response``): the ``response`` table, per speed
    and harmonic source the frequency, amplitude and phase of every requested DOF and the
    dynamic force amplitudes of the meshes and bearings."""

    command = "response"
    _main_table = "response"

    @property
    def response(self) -> Table:
        return self.table("response")

    def plot(self, column: Optional[str] = None, ax=None):
        """One amplitude column over speed, per source (the first amplitude by default)."""
        plt = self._pyplot()
        r = self.response
        if ax is None:
            _, ax = plt.subplots(figsize=(8, 4))
        column = column or next(k for k in r.keys() if "_amp_" in k or "amplitude" in k)
        rpm = next(r[k] for k in r.keys() if "rpm" in k)
        source = next((r[k] for k in r.keys() if k == "source"), None)
        groups = [None] if source is None else list(dict.fromkeys(source))
        for g in groups:
            sel = slice(None) if g is None else (source == g)
            ax.semilogy(rpm[sel], r[column][sel], label=g)
        ax.set_xlabel("speed [rpm]")
        ax.set_ylabel(column)
        if source is not None:
            ax.legend(fontsize="small")
        return ax
