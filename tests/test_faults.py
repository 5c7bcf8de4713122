"""File-system faults and exit codes that tell the truth (issue 26, §2 and §3).

Outputs are checked before any work (exit 2), a write the system refuses is
exit 74 naming the path with nothing partial left, a closed pipe is exit
141, SIGTERM is exit 143 with what was kept, out of memory is exit 3.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import gaitmodes as gm
from gaitmodes.cli import main
from gaitmodes.files import atomic
from procs import wait_until

GAITMODES = [str(Path(sys.executable).parent / "gaitmodes")]


def cli(*args, **kwargs):
    return CliRunner().invoke(main, [str(a) for a in args], **kwargs)


def run_cli(*args, **kwargs):
    """The command line in a process of its own (signals, pipes, encodings)."""
    return subprocess.run(
        [*GAITMODES, *map(str, args)], capture_output=True, text=True, timeout=120, **kwargs
    )


# --- §2: outputs checked before any work -----------------------------------------


def test_every_unwritable_save_state_is_refused_before_the_run(tmp_path):
    loop = tmp_path / "loop"
    loop.symlink_to(loop)
    os.mkfifo(tmp_path / "fifo.npz")
    cases = [
        (tmp_path / "missing" / "s.npz", "a file in an existing folder"),
        (loop / "s.npz", "a path without a symlink loop"),
        (tmp_path / ("x" * 250 + ".npz"), "a file name of at most"),
        (tmp_path, "is a directory"),
        (tmp_path / "fifo.npz", "a regular file (this is a device, a pipe or a socket)"),
    ]
    for path, why in cases:
        t0 = time.perf_counter()
        r = cli("simulate", "--t-end", 1e6, "--save-state", path)
        assert r.exit_code == 2, (path, r.stderr)
        assert len(r.stderr.splitlines()) == 1 and why in r.stderr, r.stderr
        assert r.stderr.startswith("error: --save-state = ")
        # Before the run: a run of 10⁸ steps would take a minute.
        assert time.perf_counter() - t0 < 20
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fifo.npz", "loop"]


def test_a_state_is_written_to_exactly_its_path_and_never_to_a_device(tmp_path):
    st = gm.simulate("horse", 1.5, t_end=20.0, window=10.0).state
    st.save(tmp_path / "plain")  # no suffix added (np.savez would add .npz)
    assert [p.name for p in tmp_path.iterdir()] == ["plain"]
    back = gm.RunState.load(tmp_path / "plain")
    np.testing.assert_array_equal(back.carry, st.carry)
    with pytest.raises(gm.ConfigError, match="a regular file"):
        st.save("/dev/full")
    with pytest.raises(gm.ConfigError, match="an existing folder"):
        st.save(tmp_path / "no" / "s.npz")


def test_a_failed_write_is_exit_74_naming_the_path_and_leaves_nothing(tmp_path, monkeypatch):
    real_savez = np.savez

    def half_then_full(f, **arrays):
        real_savez(f, **{k: arrays[k] for k in list(arrays)[:3]})
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(np, "savez", half_then_full)
    target = tmp_path / "s.npz"
    r = cli("simulate", "--t-end", 20, "--window", 10, "--save-state", target)
    assert r.exit_code == 74, r.stderr
    assert r.stderr == f"error: could not write {str(target)!r}: No space left on device\n"
    assert list(tmp_path.iterdir()) == []


def test_atomic_keeps_the_old_file_when_the_new_one_fails(tmp_path):
    target = tmp_path / "f.txt"
    target.write_text("old")
    with pytest.raises(gm.OutputError, match="could not write .*f.txt.*: Input/output error"):
        with atomic(target) as tmp:
            tmp.write_text("new, half")
            raise OSError(errno.EIO, "Input/output error")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["f.txt"]
    with atomic(target) as tmp:
        tmp.write_text("new")
    assert target.read_text() == "new"


def _small_disk(tmp_path: Path, size: str) -> Path:
    """A tmpfs of ``size`` (needs root; skipped where it cannot be mounted)."""
    where = tmp_path / "small"
    where.mkdir()
    got = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)],
        capture_output=True,
        check=False,
    )
    if got.returncode != 0:
        pytest.skip("a small tmpfs cannot be mounted here (needs root)")
    return where


def test_a_full_disk_is_exit_74_before_the_run(tmp_path):
    disk = _small_disk(tmp_path, "64k")
    try:
        (disk / "fill").write_bytes(b"\0" * 40_000)
        t0 = time.perf_counter()
        r = run_cli("simulate", "--t-end", 1e6, "--save-state", disk / "s.npz")
        assert r.returncode == 74, r.stderr
        assert "no space left on its file system" in r.stderr
        assert len(r.stderr.splitlines()) == 1
        assert time.perf_counter() - t0 < 30  # before the run of 10⁸ steps
        assert sorted(p.name for p in disk.iterdir()) == ["fill"]
    finally:
        subprocess.run(["umount", str(disk)], check=False)


def test_a_disk_that_fills_during_the_sweep_is_exit_74_and_resumes(tmp_path):
    disk = _small_disk(tmp_path, "8m")
    try:
        spec = tmp_path / "s.toml"
        spec.write_text(
            "[grid]\nomega = {start = 0.5, stop = 3.0, num = 400}\n"
            "[run]\nseeds = 4\nt_end = 20\nwindow = 10\nchunk = 8\n"
        )
        (disk / "fill").write_bytes(b"\0" * 6_500_000)
        r = run_cli("sweep", spec, "--out", disk / "out", "--no-progress")
        assert r.returncode == 74, r.stderr
        last = r.stderr.splitlines()[-1]
        assert last.startswith("error: could not write") and "No space left on device" in last
        assert "Traceback" not in r.stderr and "Future exception" not in r.stderr
        (disk / "fill").unlink()
        r = run_cli("sweep", spec, "--out", disk / "out", "--resume", "--no-progress")
        assert r.returncode == 0, r.stderr
        assert "Future exception" not in r.stderr
        ds = gm.open_sweep(disk / "out")
        assert int((ds["status"] == -1).sum()) == 0
    finally:
        subprocess.run(["umount", str(disk)], check=False)


# --- §2: sweeps: refused before the store, one at a time ----------------------------

SPEC = "[grid]\nomega = [0.7, 1.5]\n[run]\nseeds = 2\nt_end = 40\nwindow = 20\n"


def test_a_refused_spec_leaves_no_store_so_the_fixed_one_runs_there(tmp_path):
    out = tmp_path / "out"
    bad = tmp_path / "bad.toml"
    for text, why in (
        (SPEC.replace("window = 20", "window = 80"), "run.window = 80.0: allowed 0 < window"),
        (
            SPEC.replace("t_end = 40", "t_end = 60\ndt = 0.6").replace("20", "30"),
            "run.dt = 0.6: allowed dt <",
        ),
        (SPEC.replace("t_end = 40", "t_end = 40.005"), "whole number of steps"),
        (SPEC + "method = 'rk4'\n[params]\nsigma = 0.1\n", "method 'rk4' is deterministic"),
        (SPEC.replace("[0.7, 1.5]", "[0.7, 60.0]"), "omega <= 50"),
    ):
        bad.write_text(text)
        r = cli("sweep", bad, "--out", out)
        assert r.exit_code == 2, (text, r.stderr)
        assert why in r.stderr and len(r.stderr.splitlines()) == 1, r.stderr
        assert not out.exists()
    good = tmp_path / "good.toml"
    good.write_text(SPEC)
    r = cli("sweep", good, "--out", out, "--no-progress")
    assert r.exit_code == 0, r.stderr


def test_a_second_sweep_into_a_held_folder_is_refused_naming_the_holder(tmp_path):
    from gaitmodes.sweeps.lock import folder_lock

    out = tmp_path / "out"
    out.mkdir()
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC)
    with folder_lock(out):
        r = run_cli("sweep", spec, "--out", out)
    assert r.returncode == 2, r.stderr
    assert f"process {os.getpid()} on {socket.gethostname()}" in r.stderr
    assert len(r.stderr.splitlines()) == 2  # the plan's line, then the refusal
    assert not (out / "sweep.zarr").exists()
    # Released: the folder (holding only the lock's files) takes a new sweep.
    r = run_cli("sweep", spec, "--out", out)
    assert r.returncode == 0, r.stderr


def test_running_out_of_memory_is_one_line_and_exit_3(monkeypatch, tmp_path):
    import gaitmodes.simulation

    def no_memory(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(gaitmodes.simulation, "ensemble", no_memory)
    r = cli("simulate", "--t-end", 20)
    assert r.exit_code == 3
    assert r.stderr.startswith("error: out of memory:") and len(r.stderr.splitlines()) == 1

    def unmappable(*args, **kwargs):
        raise ImportError("libfoo.so: failed to map segment from shared object")

    monkeypatch.setattr(gaitmodes.simulation, "ensemble", unmappable)
    r = cli("simulate", "--t-end", 20)
    assert r.exit_code == 3 and r.stderr.startswith("error: out of memory:")

    def no_threads(*args, **kwargs):
        raise RuntimeError("can't start new thread")

    monkeypatch.setattr(gaitmodes.simulation, "ensemble", no_threads)
    r = cli("simulate", "--t-end", 20)
    assert r.exit_code == 3 and r.stderr.startswith("error: out of memory:")


@pytest.mark.parametrize("kb", [300_000, 400_000, 500_000, 600_000, 700_000])
def test_a_sweep_under_a_small_address_space_is_one_line(tmp_path, kb):
    # Where the limit bites varies (an import, a thread's stack, a mapping, the
    # engine's buffers): at each of these it fits or says so, never exit 70.
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC)
    limit = f"ulimit -v {kb} && exec " + " ".join(map(str, GAITMODES))
    r = subprocess.run(
        ["bash", "-c", f"{limit} sweep {spec} --out {tmp_path / 'out'} --no-progress"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    # Either it fits, or it says so in one line (exit 3); never a traceback or exit 70.
    assert r.returncode in (0, 3), r.stderr
    if r.returncode == 3:
        assert r.stderr.splitlines()[-1].startswith("error: out of memory:")
    assert "Traceback" not in r.stderr


# --- §3: exit codes --------------------------------------------------------------


@pytest.mark.parametrize(
    "args",
    [
        ("simulate", "--t-end", 100),
        ("continue", "--no-switch", "--from", 1.0, "--to", 1.6),
        ("orbit", "--gait", "trot"),
    ],
)
def test_a_closed_pipe_is_exit_141_and_quiet(args):
    # The reader (`true`) has gone before the command writes: its write meets a
    # closed pipe every time (`| head -1` closes it after the first line).
    cmd = " ".join(map(str, [*GAITMODES, *args]))
    r = subprocess.run(
        ["bash", "-c", f"{cmd} | true; echo ${{PIPESTATUS[0]}}"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.stdout.strip() == "141", r.stderr
    assert r.stderr == ""


def test_a_closed_pipe_after_verify_is_141_not_damaged(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC)
    assert cli("sweep", spec, "--out", tmp_path / "o", "--no-progress").exit_code == 0
    cmd = " ".join(map(str, [*GAITMODES, "sweep", "--verify", tmp_path / "o"]))
    r = subprocess.run(
        ["bash", "-c", f"{cmd} | true; echo ${{PIPESTATUS[0]}}"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.stdout.strip() == "141", r.stderr  # not 1, which --verify means as "damaged"
    assert r.stderr == ""


def test_an_ensemble_where_every_run_failed_is_exit_1():
    huge = json.dumps([[1e200] * 3] * 4)
    r = cli("ensemble", "--n", 8, "--t-end", 10, "--window", 5, "--set", f"n={huge}")
    assert r.exit_code == 1, r.stderr
    assert "failed 8" in r.stdout  # the results are printed first
    assert r.stderr == (
        "error: 8 of 8 runs went non-finite (100%; --fail-at = 1); "
        "lower --dt or check the parameters\n"
    )
    r = cli("ensemble", "--n", 8, "--t-end", 10, "--window", 5, "--fail-at", 0.5)
    assert r.exit_code == 0, r.stderr
    r = cli("ensemble", "--n", 8, "--t-end", 10, "--fail-at", 0)
    assert r.exit_code == 2 and "--fail-at = 0" in r.stderr


def test_a_mixed_ensemble_exits_1_only_past_its_threshold():
    import gaitmodes.cli.ensemble as cmd

    with pytest.raises(SystemExit) as e:
        cmd._fail_above({"n": 4, "n_failed": 2}, 0.5)
    assert e.value.code == 1
    assert cmd._fail_above({"n": 4, "n_failed": 1}, 0.5) is None
    assert cmd._fail_above({"n": 4, "n_failed": 3}, 1.0) is None


@pytest.mark.parametrize("encoding", ["ascii", "latin-1"])
def test_an_encoding_without_greek_letters_gets_ascii_spellings(encoding):
    env = {**os.environ, "PYTHONIOENCODING": encoding}
    r = run_cli("simulate", "--t-end", 100, env=env)
    assert r.returncode == 0, r.stderr
    assert "omega = 1.5" in r.stdout and "Traceback" not in r.stderr
    r = run_cli("simulate", "--omega", "-1", env=env)
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1, r.stderr


def _long_sweep(
    tmp_path: Path, *extra: str, **popen: object
) -> tuple[subprocess.Popen, Path, Path]:
    """A sweep of a few minutes in a process of its own, once it has stored a chunk."""
    spec = tmp_path / "s.toml"
    spec.write_text(
        "[grid]\nomega = {start = 0.5, stop = 3.0, num = 64}\n"
        "[run]\nseeds = 64\nt_end = 2000\nwindow = 100\nchunk = 1\n"
    )
    out = tmp_path / "out"
    p = subprocess.Popen(
        [*GAITMODES, "sweep", str(spec), "--out", str(out), "--no-progress", *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # A job started in the background (`make test &`) inherits SIGINT ignored.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        **popen,  # type: ignore[call-overload]
    )

    def a_chunk_is_done() -> bool:
        try:
            return bool(json.loads((out / "progress.json").read_text())["done"])
        except (OSError, ValueError, KeyError):
            return False

    wait_until(a_chunk_is_done, timeout=120, what="a chunk stored")
    return p, spec, out


def test_sigterm_mid_sweep_says_what_was_kept_and_exits_143(tmp_path):
    p, spec, out = _long_sweep(tmp_path, "--threads", "1")
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 143, err
    assert err.splitlines()[-1] == (
        f"terminated (SIGTERM): the finished chunks are stored in {out}; "
        f"'gaitmodes sweep {spec} --out {out} --resume' finishes the sweep"
    )


def test_explore_on_a_port_in_use_is_one_line_and_exit_2():
    with socket.socket() as held:
        held.bind(("127.0.0.1", 0))
        held.listen()
        port = held.getsockname()[1]
        r = run_cli("explore", "--no-browser", "--port", port)
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith(f"error: --port = {port}: allowed a free port (")
    assert len(r.stderr.splitlines()) == 1


def test_ctrl_c_to_the_process_group_of_a_sweep_with_workers_is_one_line(tmp_path):
    """A terminal's Ctrl-C reaches the dask workers too: they leave it to the sweep."""
    p, _, _ = _long_sweep(tmp_path, "--workers", "2", start_new_session=True)
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert "Traceback" not in err and "leaked semaphore" not in err, err
    assert err.splitlines()[-1].startswith("interrupted: the finished chunks are stored in")


def test_a_sweep_out_behind_a_symlink_loop_or_on_a_file_is_refused(tmp_path):
    loop = tmp_path / "loop"
    loop.symlink_to(loop)
    (tmp_path / "file").write_text("x")
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC)
    for out, why in (
        (loop / "out", "a path without a symlink loop"),
        (tmp_path / "file", "is a file"),
        (tmp_path / "file" / "out", "is not one)"),
    ):
        r = cli("sweep", spec, "--out", out)
        assert r.exit_code == 2, (out, r.stderr)
        assert r.stderr.startswith("error: --out = ") and why in r.stderr, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "loop", "s.toml"]


def test_a_robot_video_that_cannot_be_written_is_refused_before_the_run(tmp_path):
    pytest.importorskip("mujoco")
    loop = tmp_path / "loop"
    loop.symlink_to(loop)
    for video, why in (
        (loop / "v.gif", "a path without a symlink loop"),
        (tmp_path / "no" / "v.gif", "a file in an existing folder"),
        (tmp_path / "v.avi", "a file ending in .gif, .mp4"),
    ):
        t0 = time.perf_counter()
        r = cli("robot", "run", "--t-end", 1e5, "--video", video)
        assert r.exit_code == 2 and why in r.stderr, (video, r.stderr)
        assert time.perf_counter() - t0 < 20  # before a run of 10⁵ model units
    assert sorted(p.name for p in tmp_path.iterdir()) == ["loop"]
