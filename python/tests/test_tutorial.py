"""docs/python.md runs end to end: its Python cells, in order, in one namespace (as in a
notebook), from a folder laid out like the repository's root."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_tutorial_runs(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    pytest.importorskip("pandas")
    cells = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "python.md").read_text(), re.S)
    assert len(cells) >= 6
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    (tmp_path / "docs" / "img").mkdir(parents=True)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    namespace = {}
    for i, cell in enumerate(cells):
        exec(compile(cell, f"docs/python.md, cell {i + 1}", "exec"), namespace)
    for figure in ("python-gd-damping.png", "python-sweep.png"):
        assert (tmp_path / "docs" / "img" / figure).stat().st_size > 10_000
    # What the text says about the figure: on the calibrated reference gearbox G1 loses contact
    # (GD < 0) for every damping value, and G2 reaches its back flanks (GD ≤ −c) in every run.
    for run in namespace["runs"].values():
        assert run.gd["G1"].min() < 0
        assert run.extrema["gd_m"][run.extrema["mesh"] == 1].min() <= -12e-6 * (1 - 1e-9)
        assert run.summary["results"]["completed"]
