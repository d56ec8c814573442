"""Fixtures of the package's tests: the repository's example model and the `gearvib` binary
whose output the package must reproduce."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "examples" / "reference-gearbox.toml"


def _binary() -> Path:
    """The CLI binary: $GEARVIB_BIN (set by .ci/run), else the release build of the target
    folder ($CARGO_TARGET_DIR or target/), else `gearvib` on PATH."""
    if os.environ.get("GEARVIB_BIN"):
        return Path(os.environ["GEARVIB_BIN"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    candidate = target / "release" / "gearvib"
    if candidate.exists():
        return candidate
    found = shutil.which("gearvib")
    if found:
        return Path(found)
    pytest.fail("no gearvib binary to compare with: build it (cargo build --release) or set GEARVIB_BIN")


@pytest.fixture(scope="session")
def cli():
    """Runs the gearvib binary; returns its completed process (failing the test on exit != 0
    unless check=False)."""
    binary = _binary()

    def run(*args, check=True):
        done = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True)
        if check and done.returncode != 0:
            pytest.fail(f"gearvib {' '.join(map(str, args))} exited with {done.returncode}:\n{done.stderr}")
        return done

    return run


@pytest.fixture(scope="session")
def reference_path():
    return REFERENCE
