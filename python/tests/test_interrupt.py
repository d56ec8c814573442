"""Ctrl-C stops a long run: the package raises KeyboardInterrupt within seconds instead of
finishing the run (which would take a minute or more here), and the folder of ``out=`` keeps
what was finished with ``completed: false`` in its summary."""

import json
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
            model.simulate(t_end=10.0, out=sys.argv[3])
        else:
            model.sweep("rpm", start=1500, stop=3000, steps=60, threads=1, out=sys.argv[3])
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.exit(3)
    print("finished", flush=True)
    """
)


@pytest.mark.parametrize("command, started", [("simulate", "condensed model"), ("sweep", "sweep of")])
def test_ctrl_c_interrupts(reference_path, command, started, tmp_path):
    out = tmp_path / command
    process = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(reference_path), command, str(out)],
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
    lines = rest.splitlines()
    assert "interrupted" in lines and "finished" not in lines
    # 10 s of simulated time take over a minute at the rate of this model (0.1 s per s at
    # best); 60 sweep points about 50 s. The stop comes after the integrator's step in
    # progress (a sweep point's too): well under 15 s even on a loaded machine.
    assert waited < 15.0
    # What was finished is kept, and the summary says the run is not complete.
    results = json.loads((out / "summary.json").read_text())["results"]
    assert results["completed"] is False, results
    if command == "simulate":
        assert results["interrupted"] is True
        assert 0.0 < results["t_reached"] < 10.0
        assert "final_state.npy" in results["error"]
        assert (out / "final_state.npy").is_file() and (out / "time_courses.npy").is_file()
    else:
        assert results["planned_points"] == 60 and results["points"] < 60, results


def test_runs_release_the_gil(reference_path):
    """Another Python thread keeps running while a simulation runs (the GIL is released): it
    gets through many more iterations than it could if the run held the GIL throughout."""
    import threading

    import gearvib

    model = gearvib.load(reference_path)
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.01)

    counter = threading.Thread(target=count)
    counter.start()
    try:
        start = time.monotonic()
        model.simulate(t_end=0.05)
        end = time.monotonic()
    finally:
        done.set()
        counter.join()
    during = [t for t in ticks if start + 0.2 < t < end - 0.1]
    # A 10 ms sleep loop ticks about 100 times a second; a held GIL would stop it for the whole
    # run (over a second here). Half that rate over the run's middle is a clear margin.
    assert end - start > 0.5
    assert len(during) > 0.5 * 100 * (end - start - 0.3)
