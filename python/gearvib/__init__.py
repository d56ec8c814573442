"""gearvib: nonlinear vibration analysis of gear drives, from Python.

    >>> import gearvib
    >>> model = gearvib.load("examples/reference-gearbox.toml")
    >>> model.set("mesh.G1.backlash", 1.2e-5)
    >>> sim = model.simulate(rpm=2300, t_end=0.01)
    >>> sim.gd["G1"]          # NumPy array, m
    >>> sim.summary["results"]["meshes"][0]["regime"]

Each analysis runs the very command of the ``gearvib`` binary in-process (its Rust code, the
GIL released, Ctrl-C honoured; with tqdm installed, the long ones show progress bars in a
notebook or on a terminal, ``progress=False`` turns them off), writes its files into a
temporary folder (or ``out=``) and reads them back: every array equals the command line's NPY output to the last bit, and ``summary``
is its ``summary.json``. Errors raise :class:`GearvibError` with gearvib's message (file, line,
column and key of a bad model).
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from pathlib import Path
from typing import Iterable, List, Optional, Sequence, Tuple, Union

from . import _gearvib, _progress
from ._gearvib import GearvibError, __version__
from ._results import (
    CampbellResult,
    CascadeResult,
    MapResult,
    ModesResult,
    ResponseResult,
    Result,
    SimulationResult,
    SweepResult,
    Table,
)

__all__ = [
    "GearvibError",
    "Model",
    "load",
    "run",
    "Result",
    "SimulationResult",
    "SweepResult",
    "MapResult",
    "CascadeResult",
    "ModesResult",
    "CampbellResult",
    "ResponseResult",
    "Table",
    "__version__",
]

PathLike = Union[str, "os.PathLike[str]"]


def run(*args: str) -> None:
    """Runs a gearvib command in-process, exactly as ``gearvib ARGS…`` on the command line
    would (``gearvib.run("check", "m.toml")``); raises :class:`GearvibError` where the binary
    would exit with 1."""
    _gearvib.run([os.fspath(a) for a in args])


def _number(name: str, value) -> str:
    """An option value as the command line reads it: Python's shortest round-trip form of a
    float is parsed by Rust to the same double."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) and not hasattr(value, "__float__"):
        raise TypeError(f"{name} must be a number, got {value!r}")
    if isinstance(value, int):
        return str(value)
    v = float(value)
    if not math.isfinite(v):
        raise GearvibError(f"{name} must be finite, got {v!r}")
    return repr(v)


def _range(name: str, values) -> str:
    """``START:STOP:COUNT`` from an equally spaced array (numpy.linspace) or a
    ``(start, stop, count)`` tuple."""
    if isinstance(values, tuple) and len(values) == 3:
        start, stop, count = values
    else:
        import numpy as np

        v = np.asarray(values, dtype=float)
        if v.ndim != 1 or v.size < 1:
            raise GearvibError(f"{name} must be a 1-D array of speeds or (start, stop, count)")
        start, stop, count = float(v[0]), float(v[-1]), int(v.size)
        if not np.array_equal(v, np.linspace(start, stop, count)):
            raise GearvibError(
                f"{name} must be equally spaced (numpy.linspace(start, stop, count)): gearvib runs "
                f"START:STOP:COUNT ranges"
            )
    return f"{_number(name, float(start))}:{_number(name, float(stop))}:{int(count)}"


# The options of a sweep's or a map's points: keyword arguments of Model.sweep and Model.map
# under these names, whole numbers and then real ones, in this order on the command line.
_POINT_INTEGERS = ("threads", "transient", "record", "max_transient", "max_period", "max_steps")
_POINT_REALS = ("period_tolerance", "damping_reference", "rtol", "atol")


def _point_options(arguments: dict) -> List[str]:
    """The command-line options of a sweep's or a map's points from the method's arguments
    (``None``: the command's default)."""
    opts = []
    for name in _POINT_INTEGERS + _POINT_REALS:
        value = arguments.get(name)
        if value is None:
            continue
        flag = name.replace("_", "-")
        opts.append(f"--{flag}={int(value)}" if name in _POINT_INTEGERS else f"--{flag}={_number(flag, value)}")
    if arguments.get("cache") is not None:
        opts.append(f"--cache={os.fspath(arguments['cache'])}")
    return opts


def _axis(name: str, axis) -> str:
    """``param:start:stop:count`` of a map axis given as ``(param, values)`` (values as
    :func:`_range` takes them) or as that string."""
    if isinstance(axis, str):
        return axis
    if not (isinstance(axis, tuple) and len(axis) == 2 and isinstance(axis[0], str)):
        raise GearvibError(
            f"{name} must be (parameter, values), e.g. ('rpm', numpy.linspace(2000, 2400, 5)), "
            f"or 'parameter:start:stop:count'"
        )
    return f"{axis[0]}:{_range(name, axis[1])}"


class Model:
    """A validated gear-drive model (the TOML format of docs/model-reference.md).

    Create one with :func:`load` or :meth:`Model.from_toml`; change numeric keys with
    :meth:`set`; run analyses with :meth:`simulate`, :meth:`sweep`, :meth:`modes`,
    :meth:`campbell` and :meth:`response`.
    """

    def __init__(self, text: str, path: Optional[Path], label: str, plausibility: bool):
        # path: the file the text came from (None for text); sets: the keys set since, in order.
        self._file = path
        self._label = label
        self._original = text
        self._text = text
        self._sets: List[Tuple[str, float]] = []
        self.plausibility = plausibility
        self._canonical, self.warnings = _gearvib.validate(text, label, plausibility)

    @classmethod
    def from_toml(cls, text: str, *, name: str = "<string>", plausibility: bool = True) -> "Model":
        """A model from TOML text; ``name`` labels it in error messages (and relative file
        paths in it resolve against the current folder)."""
        return cls(text, None, name, plausibility)

    @property
    def path(self) -> Optional[Path]:
        """The model file (``None`` for a model from text)."""
        return self._file

    @property
    def sets(self) -> List[Tuple[str, float]]:
        """The keys changed with :meth:`set`, in order."""
        return list(self._sets)

    def set(self, key: str, value: float) -> "Model":
        """Sets the numeric key ``key`` (a path such as ``mesh.G1.backlash`` or
        ``operating.speed_rpm``, docs/model-reference.md "Key paths") to ``value``, as
        ``--set KEY=VALUE`` does: the text is edited and validated again as the file, so a bad
        key or value raises :class:`GearvibError` naming the file, line and key, and leaves the
        model unchanged. Returns the model (calls chain)."""
        v = float(_number(key, value))
        text = _gearvib.set_number(self._text, key, v)
        canonical, warnings = _gearvib.validate(text, self._label, self.plausibility)
        self._text, self._canonical, self.warnings = text, canonical, warnings
        self._sets.append((key, v))
        return self

    def keys(self) -> List[str]:
        """Every numeric key path of the model (what :meth:`set` accepts)."""
        return _gearvib.numeric_keys(self._text)

    def to_toml(self, canonical: bool = False) -> str:
        """The model's TOML text with every :meth:`set` applied (comments and layout kept);
        ``canonical=True`` gives the model as validated instead, every default explicit."""
        return self._canonical if canonical else self._text

    def __repr__(self) -> str:
        where = f" from {self._file}" if self._file else ""
        return f"<gearvib.Model {self._label!r}{where}, {len(self._sets)} keys set>"

    # -- running commands ------------------------------------------------------------------

    def _model_args(self, tmp: Path, with_set: bool) -> List[str]:
        """The model argument of a command: the file itself with ``--set`` for each changed key
        where the command has ``--set`` (so messages and summary.json name the file, as on the
        command line), else (no ``--set``, a model from text, a file changed since it was
        loaded) the current text written to a temporary file."""
        args: List[str] = []
        if self._file is not None and (with_set or not self._sets) and self._file_unchanged():
            args.append(os.fspath(self._file))
            args += [f"--set={k}={_number(k, v)}" for k, v in self._sets]
        else:
            path = tmp / "model.toml"
            path.write_text(self._text)
            args.append(os.fspath(path))
        if not self.plausibility:
            args.append("--no-plausibility")
        return args

    def _file_unchanged(self) -> bool:
        """Whether the model file still holds the text this model was loaded from (else the
        model runs from its own text, not from the file as it is now)."""
        try:
            return self._file.read_text() == self._original
        except OSError:
            return False

    def _run(
        self,
        command: str,
        result: type,
        options: Sequence[str],
        out: Optional[PathLike],
        with_set: bool,
        progress: Optional[bool] = False,
    ):
        tmp = Path(tempfile.mkdtemp(prefix="gearvib-"))
        bars = _progress.bars(progress)
        try:
            target = Path(out) if out is not None else tmp / command
            _gearvib.run([command, *self._model_args(tmp, with_set), *options, f"--out={os.fspath(target)}"], bars)
            return result(target, keep=out is not None)
        finally:
            if bars is not None:
                bars.close()
            shutil.rmtree(tmp, ignore_errors=True)

    def simulate(
        self,
        rpm: Optional[float] = None,
        load: Optional[float] = None,
        t_end: Optional[float] = None,
        rtol: Optional[float] = None,
        atol: Optional[float] = None,
        dof: Iterable[str] = (),
        points_per_period: Optional[int] = None,
        max_steps: Optional[int] = None,
        cache: Optional[PathLike] = None,
        out: Optional[PathLike] = None,
        progress: Optional[bool] = None,
    ) -> SimulationResult:
        """Time courses of the drive from its static state (``gearvib simulate``).

        ``rpm``: speed of the driving shaft [default: operating.speed_rpm]; ``load``: static
        twist Δφ of the torsional couplings, rad [operating.load_twist]; ``t_end``: simulated
        time, s [analysis.t_end]; ``rtol``, ``atol``: integrator tolerances; ``dof``: extra
        DOFs to record, ``subsystem:node:component[:vel]`` (e.g. ``"driving:7:uy"``);
        ``points_per_period``: output points per mesh period [40]; ``cache``: folder of the
        housing's mode cache; ``out``: keep the files in this folder (a run stopped with Ctrl-C
        leaves there what it computed: its summary says ``completed: false``, ``interrupted:
        true`` and ``t_reached``, how far it got; ``final_state.npy`` continues it);
        ``progress``: progress bars (tqdm, if installed) of the condensation, the housing
        reduction and the integration (simulated time) — by default (``None``) in a notebook or on a terminal,
        ``True`` also elsewhere, ``False`` never.
        """
        opts = []
        for name, value in [("rpm", rpm), ("load-twist", load), ("t-end", t_end), ("rtol", rtol), ("atol", atol)]:
            if value is not None:
                opts.append(f"--{name}={_number(name, value)}")
        if points_per_period is not None:
            opts.append(f"--points-per-period={int(points_per_period)}")
        if max_steps is not None:
            opts.append(f"--max-steps={int(max_steps)}")
        if isinstance(dof, str):
            dof = [dof]
        opts += [f"--dof={d}" for d in dof]
        if cache is not None:
            opts.append(f"--cache={os.fspath(cache)}")
        return self._run("simulate", SimulationResult, opts, out, with_set=True, progress=progress)

    def sweep(
        self,
        param: str,
        values=None,
        *,
        start: Optional[float] = None,
        stop: Optional[float] = None,
        steps: Optional[int] = None,
        direction: str = "up",
        threads: Optional[int] = None,
        chains: Optional[int] = None,
        transient: Optional[int] = None,
        record: Optional[int] = None,
        max_transient: Optional[int] = None,
        max_period: Optional[int] = None,
        period_tolerance: Optional[float] = None,
        damping_reference: Optional[float] = None,
        rtol: Optional[float] = None,
        atol: Optional[float] = None,
        max_steps: Optional[int] = None,
        cache: Optional[PathLike] = None,
        out: Optional[PathLike] = None,
        progress: Optional[bool] = None,
    ) -> SweepResult:
        """A bifurcation diagram (``gearvib sweep``): ``param`` (``rpm``, ``load``,
        ``damping:<mesh>``, ``backlash:<mesh>``, ``te:<mesh>`` or a numeric key path) over
        ``values`` — equally spaced (``numpy.linspace(start, stop, steps)``), or give
        ``start``, ``stop``, ``steps`` — in ``direction`` ``up``, ``down`` or ``both``
        (warm-started chains), on ``threads`` threads [all cores]; the other options are those
        of the command (transient and record periods, period detection, tolerances).
        With ``out``, a sweep stopped with Ctrl-C keeps its finished points there (its summary
        says ``completed: false`` and ``points`` of ``planned_points``), and
        ``gearvib sweep … --resume --out`` (the same options) continues it.
        ``progress``: progress bars (tqdm, if installed) of the condensation, the housing
        reduction and the points — by default (``None``) in a notebook or on a terminal,
        ``True`` also elsewhere, ``False`` never.
        """
        if values is not None:
            if start is not None or stop is not None or steps is not None:
                raise GearvibError("give either values or start, stop and steps")
            start, stop, steps = _range("values", values).split(":")
        elif start is None or stop is None or steps is None:
            raise GearvibError("sweep needs values (an equally spaced array) or start, stop and steps")
        opts = [
            f"--param={param}",
            f"--from={start if isinstance(start, str) else _number('start', float(start))}",
            f"--to={stop if isinstance(stop, str) else _number('stop', float(stop))}",
            f"--steps={int(steps)}",
            f"--direction={direction}",
        ]
        if chains is not None:
            opts.append(f"--chains={int(chains)}")
        opts += _point_options(locals())
        return self._run("sweep", SweepResult, opts, out, with_set=True, progress=progress)

    def map(
        self,
        x,
        y,
        *,
        threads: Optional[int] = None,
        transient: Optional[int] = None,
        record: Optional[int] = None,
        max_transient: Optional[int] = None,
        max_period: Optional[int] = None,
        period_tolerance: Optional[float] = None,
        damping_reference: Optional[float] = None,
        rtol: Optional[float] = None,
        atol: Optional[float] = None,
        max_steps: Optional[int] = None,
        cache: Optional[PathLike] = None,
        out: Optional[PathLike] = None,
        progress: Optional[bool] = None,
    ) -> MapResult:
        """A regime map (``gearvib map``): ``x`` and ``y`` are each ``(param, values)`` —
        a parameter of :meth:`sweep` and an equally spaced array
        (``numpy.linspace(start, stop, count)``) or ``(start, stop, count)`` — or the
        command's ``"param:start:stop:count"``. Each value of ``y`` is a row, a warm-started
        sweep chain over ``x``; rows run side by side on ``threads`` threads [all cores]. The
        other options are those of :meth:`sweep`. With ``out``, a map stopped with Ctrl-C
        keeps its finished points there, and ``gearvib map … --resume --out`` (the same
        options) continues it. ``progress``: progress bars (tqdm, if installed) of the condensation, the housing
        reduction and the points — by default (``None``) in a notebook or on a terminal,
        ``True`` also elsewhere, ``False`` never.
        """
        opts = [f"--x={_axis('x', x)}", f"--y={_axis('y', y)}"]
        opts += _point_options(locals())
        return self._run("map", MapResult, opts, out, with_set=True, progress=progress)

    def cascade(
        self,
        param: str,
        start: float,
        stop: float,
        *,
        tol: Optional[float] = None,
        step: Optional[float] = None,
        doublings: Optional[int] = None,
        max_evaluations: Optional[int] = None,
        period: Optional[str] = None,
        refine: Optional[str] = None,
        transient: Optional[int] = None,
        record: Optional[int] = None,
        max_transient: Optional[int] = None,
        max_period: Optional[int] = None,
        period_tolerance: Optional[float] = None,
        damping_reference: Optional[float] = None,
        rtol: Optional[float] = None,
        atol: Optional[float] = None,
        max_steps: Optional[int] = None,
        cache: Optional[PathLike] = None,
        out: Optional[PathLike] = None,
        progress: Optional[bool] = None,
    ) -> CascadeResult:
        """A period-doubling cascade (``gearvib cascade``): the attractor followed from
        ``start`` towards ``stop`` in ``param`` (a parameter of :meth:`sweep`), every period
        doubling bisected to ``tol`` [1e-5·|stop − start|], with the chain step ``step``
        [|stop − start|/50], up to ``doublings`` [6] points; ``period`` the period followed
        (``auto``, ``strict``, ``cluster``, ``drive``), ``refine`` ``bisection``, ``floquet``
        or ``subharmonic``; the point options are those of :meth:`sweep`. A range without a
        doubling raises :class:`GearvibError` naming the periods seen. With ``out``, every
        evaluation is kept there as it finishes, and ``gearvib cascade … --resume --out`` (the
        same options) continues a stopped one. ``progress`` as in :meth:`sweep`.
        """
        opts = [
            f"--param={param}",
            f"--from={_number('start', float(start))}",
            f"--to={_number('stop', float(stop))}",
        ]
        for name, value in [("tol", tol), ("step", step)]:
            if value is not None:
                opts.append(f"--{name}={_number(name, value)}")
        for name, value in [("doublings", doublings), ("max-evaluations", max_evaluations)]:
            if value is not None:
                opts.append(f"--{name}={int(value)}")
        for name, value in [("period", period), ("refine", refine)]:
            if value is not None:
                opts.append(f"--{name}={value}")
        opts += _point_options(locals())
        return self._run("cascade", CascadeResult, opts, out, with_set=True, progress=progress)

    def modes(
        self,
        count: Optional[int] = None,
        subsystem: Optional[str] = None,
        uncoupled: bool = False,
        cache: Optional[PathLike] = None,
        out: Optional[PathLike] = None,
    ) -> ModesResult:
        """Coupled modes of the drive (``gearvib modes``), or of one ``subsystem`` on its own,
        or of every subsystem (``uncoupled``); ``count`` modes [the command's default]."""
        opts = []
        if count is not None:
            opts.append(f"--modes={int(count)}")
        if subsystem is not None:
            opts.append(f"--subsystem={subsystem}")
        if uncoupled:
            opts.append("--uncoupled")
        if cache is not None:
            opts.append(f"--cache={os.fspath(cache)}")
        return self._run("modes", ModesResult, opts, out, with_set=False)

    def campbell(
        self,
        rpm=None,
        subsystem: Optional[str] = None,
        modes: Optional[int] = None,
        max_frequency: Optional[float] = None,
        cache: Optional[PathLike] = None,
        out: Optional[PathLike] = None,
    ) -> CampbellResult:
        """Campbell (interference) diagram (``gearvib campbell``) over the speeds ``rpm``
        (equally spaced array or ``(start, stop, count)``) [0:6000:61]; of one ``subsystem``
        alone if given; ``modes`` followed, up to ``max_frequency`` (Hz)."""
        opts = []
        if rpm is not None:
            opts.append(f"--rpm={_range('rpm', rpm)}")
        if subsystem is not None:
            opts.append(f"--subsystem={subsystem}")
        if modes is not None:
            opts.append(f"--modes={int(modes)}")
        if max_frequency is not None:
            opts.append(f"--max-frequency={_number('max_frequency', max_frequency)}")
        if cache is not None:
            opts.append(f"--cache={os.fspath(cache)}")
        return self._run("campbell", CampbellResult, opts, out, with_set=False)

    def response(
        self,
        rpm,
        dof: Iterable[str] = (),
        cache: Optional[PathLike] = None,
        out: Optional[PathLike] = None,
    ) -> ResponseResult:
        """Steady-state linear response over the speeds ``rpm`` (``gearvib response``;
        equally spaced array or ``(start, stop, count)``, > 0) at the DOFs ``dof``
        (``subsystem:node:component``) [every gear's ux and uy]."""
        opts = [f"--rpm={_range('rpm', rpm)}"]
        if isinstance(dof, str):
            dof = [dof]
        opts += [f"--dof={d}" for d in dof]
        if cache is not None:
            opts.append(f"--cache={os.fspath(cache)}")
        return self._run("response", ResponseResult, opts, out, with_set=False)


def load(path: PathLike, *, plausibility: bool = True) -> Model:
    """Loads and validates a model file; a bad file raises :class:`GearvibError` with every
    problem found (file, line, column, key path, what was expected). ``plausibility=False``
    accepts physically implausible models (``--no-plausibility``)."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as e:
        raise GearvibError(f"{p}: cannot read model file: {e.strerror or e}") from None
    return Model(text, p, os.fspath(p), plausibility)
