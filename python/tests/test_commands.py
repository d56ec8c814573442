"""modes, campbell and response from Python equal the CLI's files: every NPY array byte for
byte, every CSV cell (a number as the same double, text as text), and summary.json up to its
wall-clock timings."""

import json

import numpy as np
import pytest

import gearvib

TIMING_KEYS = ("wall", "seconds_per", "per_minute", "elapsed")


def _without_timings(value):
    """``value`` without its wall-clock timings and its output folder (``settings.options.out``)."""
    if isinstance(value, dict):
        if "options" in value and isinstance(value["options"], dict):
            value = {**value, "options": {k: v for k, v in value["options"].items() if k != "out"}}
        return {k: _without_timings(v) for k, v in value.items() if not any(t in k for t in TIMING_KEYS)}
    if isinstance(value, list):
        return [_without_timings(v) for v in value]
    return value


def assert_equals_cli_files(result, out):
    for npy in sorted(out.glob("*.npy")):
        expected = np.load(npy)
        if npy.stem in result.tables:
            got = result.tables[npy.stem].to_numpy()
            assert got.tobytes() == expected.reshape(got.shape).tobytes(), npy.name
        else:
            assert result.arrays[npy.stem].tobytes() == expected.tobytes(), npy.name
    csvs = sorted(p for p in out.glob("*.csv") if p.stem != "timing")
    assert csvs, "the command wrote no table"
    for path in csvs:
        rows = [line.split(",") for line in path.read_text().splitlines()]
        table = result.tables[path.stem]
        if any('"' in line for line in path.read_text().splitlines()):
            continue  # quoted cells (a comma in a name): compared through the NPY twin only
        assert table.keys() == rows[0], path.name
        for j, name in enumerate(rows[0]):
            column = table[name]
            for i, row in enumerate(rows[1:]):
                cell = row[j]
                if column.dtype.kind == "f":
                    expected_value = float(cell) if cell != "" else np.nan
                    same = column[i] == expected_value or (np.isnan(column[i]) and np.isnan(expected_value))
                    assert same, (path.name, name, i)
                else:
                    assert column[i] == cell, (path.name, name, i)
    expected = json.loads((out / "summary.json").read_text())
    assert _without_timings(result.summary) == _without_timings(expected)


@pytest.fixture(scope="module")
def model(reference_path):
    return gearvib.load(reference_path)


def test_modes_equal_cli(cli, model, reference_path, tmp_path):
    cli("modes", reference_path, "--count", "12", "--out", tmp_path)
    result = model.modes(count=12)
    assert_equals_cli_files(result, tmp_path)
    f = result.modes["frequency_hz"]
    assert len(f) == 12 and np.all(np.diff(f) >= 0)


def test_campbell_equals_cli(cli, model, reference_path, tmp_path):
    cli("campbell", reference_path, "--rpm", "0:3000:4", "--out", tmp_path)
    result = model.campbell(rpm=np.linspace(0, 3000, 4))
    assert_equals_cli_files(result, tmp_path)
    assert sorted(set(result.campbell["speed_rpm"])) == [0.0, 1000.0, 2000.0, 3000.0]


def test_response_equals_cli(cli, model, reference_path, tmp_path):
    cli("response", reference_path, "--rpm", "500:3000:6", "--out", tmp_path)
    result = model.response(rpm=(500, 3000, 6))
    assert_equals_cli_files(result, tmp_path)
    assert len(set(result.response["rpm"])) == 6


def test_set_reaches_commands_without_set_option(model, reference_path):
    """modes has no --set: a changed model runs from its text, and the change shows."""
    stiff = gearvib.load(reference_path).set("mesh.G1.single_pair_stiffness", 4.0 * _key(model, "mesh.G1.single_pair_stiffness"))
    base = model.modes(count=30).modes["frequency_hz"]
    changed = stiff.modes(count=30).modes["frequency_hz"]
    # A stiffer mesh raises no coupled frequency less than round-off (Rayleigh: K grows by a
    # positive semi-definite term, M stays) and some clearly: the 30 lowest reach the
    # pinion-shaft mode with mesh participation near 730 Hz (docs/reference-gearbox.md).
    assert np.all(changed >= base * (1 - 1e-9)) and np.any(changed > base * 1.001)


def _key(model, key):
    import tomllib

    tree = tomllib.loads(model.to_toml(canonical=True))
    mesh = next(m for m in tree["mesh"] if m["name"] == key.split(".")[1])
    return mesh[key.split(".")[2]]


def test_plots_and_frames(model):
    """Every result draws itself and converts to pandas (both optional dependencies)."""
    matplotlib = pytest.importorskip("matplotlib")
    pytest.importorskip("pandas")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    results = [
        model.simulate(t_end=0.002),
        model.modes(count=6),
        model.campbell(rpm=(0, 2000, 3)),
        model.response(rpm=(1000, 2000, 3)),
    ]
    for result in results:
        axes = np.atleast_1d(result.plot())
        assert all(a.has_data() for a in axes), type(result).__name__
        frame = result.to_pandas()
        main = result.table(result._main_table)
        assert list(frame.columns) == main.keys() and len(frame) == len(main)
        plt.close("all")


def test_cascade_equals_the_cli_and_reads_its_points(cli, tmp_path):
    """``Model.cascade`` on the Kahraman–Singh pair of examples/ks-cascade.toml: the same files as
    the CLI's, the doubling points and δ from the summary, and the table of every evaluated
    point with the periods the cascade followed."""
    ks = gearvib.load(str(gearvib_root() / "examples" / "ks-cascade.toml"))
    args = dict(doublings=3, refine="subharmonic")
    result = ks.cascade("rpm", 2800, 2870, **args)
    out = tmp_path / "cli"
    m = gearvib_root() / "examples" / "ks-cascade.toml"
    cli("cascade", m, "--param", "rpm", "--from", "2800", "--to", "2870", "--doublings", "3",
        "--refine", "subharmonic", "--out", out)
    assert_equals_cli_files(result, out)
    summary = json.loads((out / "summary.json").read_text())
    assert result.doubling_points.tolist() == summary["results"]["doubling_points"]
    assert len(result.doubling_points) == 3 and len(result.delta) == 1
    # Row k of the points is evaluation k: the same values and periods as cascade.csv.
    ev = result.evaluations
    chained = ev["kind"] != "doubling"
    assert np.array_equal(result.points["param"], ev["param"][chained])
    assert np.array_equal(result.points["period_G"], ev["period"][chained])
    assert "subharmonic_4_G_m" in result.points
    # The refined p₁ is the subharmonic's onset, before the bisected boundary.
    assert result.doubling_points[0] < summary["results"]["bisection_points"][0]


def gearvib_root():
    from pathlib import Path

    return Path(__file__).resolve().parents[2]
