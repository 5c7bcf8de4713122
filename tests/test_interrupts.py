"""Ctrl-C: every command stops within a second (5 s under Dask), exits 130,
prints one line, and keeps what was stored; a partial ensemble is printed
only with --partial, marked incomplete.

Each test runs the installed command with stderr on a terminal (a pty, or
where there is none a pipe with FORCE_COLOR set), as a user at a prompt, and
sends SIGINT once the progress bar shows the work under way: start-up and
speed differ a lot between machines, so it waits for the bar (or for CPU
time spent), never a fixed time. The runs are far longer than the test, so
they are stopped mid-run. "Within a second" is measured as the CPU time the
process spends after the signal (a second of work per core it computes on),
with a generous wall-clock bound for a hang: a loaded machine stretches the
wall time of a prompt stop, but not its CPU time (tests/procs.py).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import gaitmodes as gm
from procs import assert_prompt, cpu_seconds, started, stop, wait_for_cpu

EXE = Path(sys.executable).parent / "gaitmodes"
pytestmark = pytest.mark.subprocess
THREADS = float(os.cpu_count() or 1)
"""CPU seconds a stop within a second may cost a command that computes on every core."""


def interrupt(args, when=rb"\d+:\d\d:\d\d", *, cpu_after=0.0):
    """Run ``gaitmodes ARGS``, Ctrl-C it once stderr matches ``when``.

    ``cpu_after``: CPU seconds it must also have computed since the match
    (work under way for a while, whatever the machine's load). Returns
    (exit code, stdout, stderr without terminal codes, the stop: wall and
    CPU time after the signal, as tests/procs.py measures them).
    """
    import pty
    import select

    env = None
    try:
        master, slave = pty.openpty()
    except OSError:  # no pseudo-terminals here: a pipe that rich is told is one
        master, slave = os.pipe()
        env = {**os.environ, "FORCE_COLOR": "1"}
    # A job started in the background (`make test &`) inherits SIGINT ignored,
    # and Python keeps it so: restore the default, as a terminal has it.
    with started(
        [EXE, *args],
        stdout=subprocess.PIPE,
        stderr=slave,
        text=True,
        env=env,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    ) as proc:
        os.close(slave)
        seen, deadline = b"", time.monotonic() + 120
        try:
            while not re.search(when, seen):
                assert time.monotonic() < deadline, f"no progress shown: {seen[-300:]!r}"
                assert proc.poll() is None, f"finished before the interrupt: {seen[-300:]!r}"
                if select.select([master], [], [], 0.1)[0]:
                    seen += os.read(master, 65536)
            if cpu_after:
                wait_for_cpu(proc, cpu_seconds(proc.pid) + cpu_after)
            stopped = stop(proc, drain=master)
            seen += stopped.terminal
        finally:
            os.close(master)
    err = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", seen.decode(errors="replace"))
    return proc.returncode, stopped.out, err, stopped


def sweep_spec(tmp_path, *, num, seeds, t_end):
    """A sweep over ω, one grid point a chunk, far longer than the test."""
    spec = tmp_path / "s.toml"
    spec.write_text(
        f"[params]\nsigma = 0.0\n[grid]\nomega = {{ start = 0.4, stop = 3.0, num = {num} }}\n"
        f"[run]\nseeds = {seeds}\nt_end = {t_end}\nwindow = 300.0\nchunk = 1\n"
    )
    return spec


def last_line(err):
    """The last line, without what is left of a progress bar drawn on it."""
    line = [x for x in err.replace("\r", "\n").splitlines() if x.strip()][-1]
    return re.sub(r"^.*(?:-:--:--|\d:\d\d:\d\d)\s*(?=\S)", "", line)


def test_the_engine_loads_numpys_api_when_it_is_imported():
    # rust-numpy loads NumPy's C API and its borrow checker lazily, by running
    # Python code, and panics if that fails: a Ctrl-C on the first engine
    # call of a process came out as a PanicException (CI, test_hysteresis_...
    # below). Importing the engine loads both, so no engine call runs that code.
    code = (
        "import numpy, gaitmodes._engine; "
        "print(hasattr(numpy._core.multiarray, '_RUST_NUMPY_BORROW_CHECKING_API'))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout == "True\n"


def test_a_long_simulation_stops_within_a_second():
    # One trajectory of 10^9 steps: a single engine call, stopped mid-run.
    code, out, err, took = interrupt(["simulate", "--t-end", "1e7", "--json", "--progress"])
    assert code == 130 and out == ""
    assert last_line(err) == "interrupted"
    assert_prompt(took)  # one thread


def test_an_ensemble_without_a_bar_stops_within_a_second():
    # The whole ensemble is one engine call (no chunks) and no bar is drawn:
    # wait for it to be computing (its CPU time), then stop it.
    with started(
        [EXE, "ensemble", "--n", "4096", "--t-end", "1e5", "--json", "--no-progress"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    ) as proc:
        wait_for_cpu(proc, 3.0)  # beyond start-up's
        s = stop(proc)
    assert_prompt(s, cpu=THREADS)
    assert s.returncode == 130 and s.out == ""
    assert s.err == "interrupted after 0 of 4096 trajectories\n"


def test_interrupted_ensemble_exits_130_and_prints_nothing():
    args = ["ensemble", "--n", "65536", "--t-end", "1000", "--json", "--progress"]
    # Past the first chunk of 256, so that there are finished runs to (not) print.
    code, out, err, took = interrupt(args, rb"\b(?:[3-9]\d\d|\d{4,})/65536")
    assert code == 130
    assert out == ""
    assert "interrupted after" in err and "of 65536 trajectories" in err
    assert_prompt(took, cpu=THREADS)


def test_interrupted_ensemble_with_partial_prints_what_finished():
    args = ["ensemble", "--n", "65536", "--t-end", "1000", "--json", "--progress", "--partial"]
    # The bar counts the steps of the chunk in flight too: wait for 300, past
    # the first chunk of 256.
    code, out, _, _ = interrupt(args, rb"\b(?:[3-9]\d\d|\d{4,})/65536")
    assert code == 130
    d = json.loads(out)
    done = d["interrupted"]["done"]
    assert d["complete"] is False
    assert d["interrupted"]["requested"] == 65536
    assert 0 < done < 65536 and done % 256 == 0
    assert d["n"] == done == sum(v["count"] for v in d["gaits"].values())
    # The runs that finished are the first ones, as they would be in full.
    full = gm.ensemble("horse", 1.5, n=done, t_end=1000)
    expect = json.loads(json.dumps(full.summary()))
    assert d["gaits"] == expect["gaits"]


def test_hysteresis_shows_progress_and_stops():
    code, out, err, took = interrupt(["hysteresis", "--rate", "1e-5", "--dt", "0.001", "--json"])
    assert "trajectories" in err  # the bar, on a terminal
    assert code == 130 and out == "", err
    assert last_line(err) == "interrupted"
    assert_prompt(took, cpu=THREADS)


def test_an_interrupted_sweep_says_how_to_resume_and_resumes(tmp_path):
    spec = sweep_spec(tmp_path, num=64, seeds=16, t_end=20000.0)
    out_dir = tmp_path / "out"
    code, out, err, took = interrupt(
        ["sweep", spec, "--out", out_dir, "--progress"], rb"[1-9][0-9]*/1024"
    )
    assert code == 130 and out == ""
    assert_prompt(took, cpu=THREADS)
    assert last_line(err) == (
        f"interrupted: the finished chunks are stored in {out_dir}; "
        f"'gaitmodes sweep {spec} --out {out_dir} --resume' finishes the sweep"
    )
    assert "Task was destroyed" not in err and "Traceback" not in err
    report = gm.sweeps.verify(out_dir)
    assert report["done"] >= 1 and report["damaged"] == [] and report["missing"]


@pytest.mark.slow
def test_an_interrupted_dask_sweep_closes_its_cluster_within_5_s(tmp_path):
    spec = sweep_spec(tmp_path, num=16, seeds=64, t_end=30000.0)
    out_dir = tmp_path / "out"
    code, out, err, took = interrupt(
        ["sweep", spec, "--out", out_dir, "--workers", "2", "--progress"],
        rb"runs",
        cpu_after=1.0,
    )
    assert code == 130 and out == ""
    # Closing the cluster waits on its worker processes, which the CPU time
    # of this one does not count: opt-in (-m slow), so timed on the wall.
    assert took.wall < 5.0
    assert last_line(err).startswith("interrupted: the finished chunks are stored in")
    assert "Task was destroyed" not in err and "CancelledError" not in err
    assert "Traceback" not in err
    assert gm.sweeps.verify(out_dir)["damaged"] == []
