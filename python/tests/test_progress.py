"""Progress bars: fed by the library's progress through a callback polled while the run goes
on; tqdm is optional (a fake module stands in for it here, so the test runs without tqdm)."""

import sys
import types

import pytest

import gearvib
from gearvib import _gearvib, _progress


class FakeBar:
    """Records what a tqdm bar is told."""

    made = []

    def __init__(self, total=None, desc="", **kwargs):
        self.total, self.desc, self.values, self.postfix, self.closed = total, desc, [], [], False
        self.n = 0
        FakeBar.made.append(self)

    def refresh(self):
        self.values.append(self.n)

    def set_postfix_str(self, text, refresh=True):
        self.postfix.append(text)

    def close(self):
        self.closed = True


@pytest.fixture
def fake_tqdm(monkeypatch):
    FakeBar.made = []
    package = types.ModuleType("tqdm")
    auto = types.ModuleType("tqdm.auto")
    auto.tqdm = FakeBar
    package.auto = auto
    monkeypatch.setitem(sys.modules, "tqdm", package)
    monkeypatch.setitem(sys.modules, "tqdm.auto", auto)
    return FakeBar


def test_simulate_feeds_a_bar_to_100_percent(reference_path, fake_tqdm):
    sim = gearvib.load(reference_path).simulate(t_end=0.01, progress=True)
    bars = {b.desc: b for b in fake_tqdm.made}
    assert "simulating" in bars, [b.desc for b in fake_tqdm.made]
    bar = bars["simulating"]
    # Percent of the simulated time: never falling, ending at t_end (the run is complete).
    assert bar.total == 100 and bar.values, bar.values
    assert all(a <= b for a, b in zip(bar.values, bar.values[1:])), bar.values
    assert bar.values[-1] == pytest.approx(100.0, abs=0.01)
    assert bar.postfix and bar.postfix[-1].startswith("t = ")
    assert all(b.closed for b in fake_tqdm.made)
    assert sim.summary["results"]["completed"] is True


def test_sweep_counts_points(reference_path, fake_tqdm):
    gearvib.load(reference_path).sweep("rpm", start=2200, stop=2300, steps=2, threads=1, progress=True)
    bar = {b.desc: b for b in fake_tqdm.made}["sweep"]
    assert bar.values[-1] == pytest.approx(100.0) and bar.postfix[-1] == "2/2 points"


def test_no_bars_when_off_or_not_interactive(reference_path, fake_tqdm, monkeypatch):
    model = gearvib.load(reference_path)
    model.simulate(t_end=0.001, progress=False)
    assert fake_tqdm.made == []
    # pytest's stderr is no terminal and this is no notebook: the default draws nothing.
    monkeypatch.setattr(_progress, "_interactive", lambda: False)
    model.simulate(t_end=0.001)
    assert fake_tqdm.made == []
    monkeypatch.setattr(_progress, "_interactive", lambda: True)
    model.simulate(t_end=0.001)
    assert [b.desc for b in fake_tqdm.made if b.desc == "simulating"] == ["simulating"]


def test_without_tqdm_runs_without_bars(reference_path, monkeypatch):
    # A None entry makes `import tqdm` raise ImportError, as if it were not installed.
    monkeypatch.setitem(sys.modules, "tqdm", None)
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    assert _progress.bars(True) is None
    sim = gearvib.load(reference_path).simulate(t_end=0.001, progress=True)
    assert sim.summary["results"]["completed"] is True


def test_a_broken_bar_never_stops_the_run(reference_path, monkeypatch):
    class Broken(FakeBar):
        def refresh(self):
            raise RuntimeError("widget gone")

    auto = types.ModuleType("tqdm.auto")
    auto.tqdm = Broken
    monkeypatch.setitem(sys.modules, "tqdm", types.ModuleType("tqdm"))
    monkeypatch.setitem(sys.modules, "tqdm.auto", auto)
    sim = gearvib.load(reference_path).simulate(t_end=0.002, progress=True)
    assert sim.summary["results"]["completed"] is True


def test_the_native_callback_sees_every_stage_and_its_errors_stop_the_run(reference_path, tmp_path):
    seen = []
    _gearvib.run(["simulate", str(reference_path), "--t-end=0.002", f"--out={tmp_path / 'a'}"], lambda *a: seen.append(a))
    stages = [s for s, _, _ in seen]
    assert stages[0].startswith(("condensing", "reducing housing")) and stages[-1] == "simulating", stages
    fractions = [f for s, f, _ in seen if s == "simulating"]
    assert fractions[-1] == pytest.approx(1.0)

    def fail(*args):
        raise ValueError("from the callback")

    with pytest.raises(ValueError, match="from the callback"):
        _gearvib.run(["simulate", str(reference_path), "--t-end=0.002", f"--out={tmp_path / 'b'}"], fail)
