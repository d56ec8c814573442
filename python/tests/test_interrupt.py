"""Ctrl-C stops a long run: the package raises KeyboardInterrupt within seconds instead of
finishing the run (which would take a minute or more here)."""

import signal
import subprocess
import sys
import textwrap
import time

import pytest

SCRIPT = textwrap.dedent(
    """
    import sys, gearvib
    model = gearvib.load(sys.argv[1])
    try:
        if sys.argv[2] == "simulate":
            model.simulate(t_end=10.0)
        else:
            model.sweep("rpm", start=1500, stop=3000, steps=60, threads=1)
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.exit(3)
    print("finished", flush=True)
    """
)


@pytest.mark.parametrize("command, started", [("simulate", "condensed model"), ("sweep", "sweep of")])
def test_ctrl_c_interrupts(reference_path, command, started):
    process = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(reference_path), command],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        # Wait until the run is under way (its first line), then a little into it.
        for line in process.stdout:
            if line.startswith(started):
                break
        time.sleep(1.0)
        process.send_signal(signal.SIGINT)
        sent = time.monotonic()
        rest, _ = process.communicate(timeout=60)
        waited = time.monotonic() - sent
    finally:
        process.kill()
    assert process.returncode == 3, rest
    assert "interrupted" in rest and "finished" not in rest
    # 10 s of simulated time take over a minute at the rate of this model (0.1 s per s at
    # best); 60 sweep points about 50 s. The stop comes at the next tooth-pair change or
    # after the points in progress: well under 15 s even on a loaded machine.
    assert waited < 15.0
