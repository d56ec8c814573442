"""The package's arrays are the CLI's, to the last bit: the same command run in-process, read
from the same NPY files. The CLI runs as a separate process here, so these tests fail if the
package passed an option differently (a float printed with fewer digits, a default changed)."""

import json

import numpy as np

import gearvib
from conftest import ROOT


def test_simulate_gd_equals_cli_npy_bit_for_bit(cli, reference_path, tmp_path):
    out = tmp_path / "cli"
    cli("simulate", reference_path, "--rpm", "2300", "--t-end", "0.01", "--out", out)
    reference = np.load(out / "time_courses.npy")
    header = (out / "time_courses.csv").read_text().splitlines()[0].split(",")

    sim = gearvib.load(reference_path).simulate(rpm=2300, t_end=0.01)

    assert sim.meshes == ["G1", "G2"]
    for mesh in sim.meshes:
        column = reference[:, header.index(f"gd_{mesh}_m")]
        assert sim.gd[mesh].dtype == np.float64
        # Bit for bit, not approximately: the same bytes.
        assert sim.gd[mesh].tobytes() == column.tobytes()
    assert sim.t.tobytes() == reference[:, 0].tobytes()
    assert sim.time_courses.to_numpy().tobytes() == reference.tobytes()
    assert sim.extrema.to_numpy().tobytes() == np.load(out / "extrema.npy").tobytes()
    assert sim.final_state.tobytes() == np.load(out / "final_state.npy").tobytes()
    # Not trivially short arrays (40 points per mesh period), and G2 shows its back-flank
    # impacts (GD below −c/2), so the comparison covers switching dynamics.
    assert len(sim.t) > 100
    assert sim.gd["G2"].min() < -sim.summary["results"]["meshes"][1]["backlash_m"] * 0.5

    expected = json.loads((out / "summary.json").read_text())
    got = sim.summary
    # Everything but the wall-clock timings and the output folder (--out) equals.
    for s in (expected, got):
        for key in ("wall_seconds", "simulated_seconds_per_wall_second"):
            s["results"].pop(key)
        s["settings"]["options"].pop("out")
    assert got["settings"] == expected["settings"]
    assert got["results"] == expected["results"]
    assert got["model"] == expected["model"]
    assert got["model_hash"] == expected["model_hash"]


def test_set_equals_cli_set(cli, reference_path, tmp_path):
    out = tmp_path / "cli"
    cli("simulate", reference_path, "--t-end", "0.004", "--set", "mesh.G1.backlash=1.5e-5", "--out", out)
    model = gearvib.load(reference_path).set("mesh.G1.backlash", 1.5e-5)
    sim = model.simulate(t_end=0.004)
    assert sim.time_courses.to_numpy().tobytes() == np.load(out / "time_courses.npy").tobytes()
    assert sim.summary["results"]["meshes"][0]["backlash_m"] == 1.5e-5


def test_sweep_of_five_points_equals_cli_bit_for_bit(cli, reference_path, tmp_path):
    out = tmp_path / "cli"
    cli(
        "sweep", reference_path, "--param", "rpm", "--from", "2000", "--to", "2400", "--steps", "5",
        "--transient", "10", "--record", "20", "--max-period", "8", "--threads", "2", "--out", out,
    )
    values = np.linspace(2000, 2400, 5)
    sweep = gearvib.load(reference_path).sweep("rpm", values, transient=10, record=20, max_period=8, threads=2)

    assert sweep.values.tolist() == values.tolist()
    for name in ("extrema", "poincare"):
        assert getattr(sweep, name).to_numpy().tobytes() == np.load(out / f"{name}.npy").tobytes()
    # The point table (text columns too) equals the CLI's CSV cell by cell.
    rows = [line.split(",") for line in (out / "sweep.csv").read_text().splitlines()]
    header, body = rows[0], rows[1:]
    assert sweep.points.keys() == header
    assert len(sweep.points) == 5
    for j, name in enumerate(header):
        column = sweep.points[name]
        for i, cell in enumerate(r[j] for r in body):
            if column.dtype.kind == "f":
                # The CSV spells a missing value NaN (or leaves it empty in text-like columns).
                expected = np.nan if cell == "" else float(cell)
                assert column[i] == expected or (np.isnan(column[i]) and np.isnan(expected)), (name, i)
            else:
                assert column[i] == cell, (name, i)
    assert sweep.summary["results"]["points"] == 5
    assert len(np.unique(sweep.extrema["param"])) == 5


def test_map_equals_cli_map_csv(cli, tmp_path):
    """``Model.map`` passes its axes and options as ``gearvib map`` takes them: the same
    map.csv, text and all (the Kahraman–Singh example, 4 × 2 cheap points across its
    contact-loss region)."""
    model = ROOT / "examples" / "kahraman-singh.toml"
    out = tmp_path / "cli"
    cli(
        "map", model, "--x", "rpm:700:1300:4", "--y", "load:0.1:0.3:2", "--transient", "100", "--record", "16",
        "--max-period", "8", "--threads", "2", "--out", out,
    )
    result = gearvib.load(model).map(
        ("rpm", np.linspace(700, 1300, 4)), ("load", (0.1, 0.3, 2)), transient=100, record=16, max_period=8,
        threads=2, out=tmp_path / "py",
    )
    assert (tmp_path / "py" / "map.csv").read_text() == (out / "map.csv").read_text()
    assert len(result.points) == 8
    assert result.axes["x"]["parameter"] == "rpm" and result.axes["y"]["parameter"] == "load_twist"
    assert result.grid("x")[1].tolist() == np.linspace(700, 1300, 4).tolist()
    assert result.grid("y")[:, 0].tolist() == [0.1, 0.3]
    # Not one kind of point only.
    assert len(set(result.points["regime_G"])) >= 2
