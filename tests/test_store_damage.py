"""The sweep store: a kill at any moment loses nothing that was stored, and
damage is detected and repaired.

A kill-anywhere test SIGKILLs a sweep at 20 moments: 17 drawn from a seeded
generator and 3 on conditions that reach nothing written, the set-up and
the chunks on any machine; it resumes each one bit-identically. A damage
test deletes, truncates and alters chunks: --verify finds each, and a resume
recomputes exactly those.
"""

from __future__ import annotations

import json
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import gaitmodes as gm
from gaitmodes.cli import main
from gaitmodes.sweeps import FIELDS, PROGRESS, STORE, verify
from procs import started

EXE = Path(sys.executable).parent / "gaitmodes"
SPEC = """
[params]
sigma = 0.01
[grid]
omega = { start = 0.4, stop = 3.0, num = 12 }
gamma_P = [1.8, 2.2]
[run]
seeds = 8
t_end = 600.0
window = 200.0
chunk = 3
"""


def same(a, b):
    for name in FIELDS:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    assert a.attrs == b.attrs


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    d = tmp_path_factory.mktemp("ref")
    spec = d / "s.toml"
    spec.write_text(SPEC)
    t0 = time.perf_counter()
    subprocess.run(
        [EXE, "sweep", spec, "--out", d / "out", "--no-progress"], check=True, capture_output=True
    )
    return spec, gm.open_sweep(d / "out").load(), time.perf_counter() - t0


def _reached(out: Path, when: str) -> bool:
    """Whether a sweep into ``out`` has reached the stage ``when`` names."""
    if when == "set-up":
        return (out / f".{STORE}.partial").exists() or (out / STORE).exists()
    prog = out / PROGRESS
    try:
        return len(json.loads(prog.read_text())["done"]) >= int(when.split()[1])
    except (OSError, ValueError, KeyError):
        return False


@pytest.mark.subprocess
def test_a_sweep_killed_at_any_moment_resumes_bit_identically(tmp_path, reference):
    # 17 moments drawn as fractions of the reference run's time, and three
    # kills on conditions that reach each stage on any machine, loaded or
    # not: at once (nothing written yet), once the store is being set up, and
    # once 3 chunks are recorded.
    spec, expect, took = reference
    assert len(gm.load_spec(SPEC).chunks()) == 12
    moments: list[float | str] = random.Random(20261216).sample(range(1000), 17)
    moments += ["at once", "set-up", "chunks 3"]
    stages = set()
    for k, m in enumerate(moments):
        out = tmp_path / f"k{k}"
        with started(
            [EXE, "sweep", spec, "--out", out, "--no-progress"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        ) as proc:
            if isinstance(m, int):
                time.sleep(took * m / 1000)
            elif m != "at once":
                deadline = time.monotonic() + 120
                while not _reached(out, m) and proc.poll() is None:
                    assert time.monotonic() < deadline, m
                    time.sleep(0.002)
            proc.send_signal(signal.SIGKILL)
            proc.wait()
        # Where the kill left it: nothing yet, a store being built, a store
        # without progress, or some chunks recorded.
        if (out / STORE).exists():
            prog = out / PROGRESS
            n = len(json.loads(prog.read_text())["done"]) if prog.exists() else -1
            stages.add("store" if n < 0 else f"chunks {n}")
        else:
            stages.add("set-up" if (out / f".{STORE}.partial").exists() else "nothing")
        resumable = (out / STORE).exists() or (out / f".{STORE}.partial").exists()
        r = CliRunner().invoke(
            main,
            ["sweep", str(spec), "--out", str(out), "--no-progress", "--json"]
            + (["--resume"] if resumable else []),
        )
        assert r.exit_code == 0, (m, r.output)
        same(gm.open_sweep(out).load(), expect)
        assert verify(out)["ok"] == 12
    # The moments reached both the set-up and the chunks.
    assert len(stages) >= 3, stages


def chunk_files(store, name="duty_factor"):
    return sorted(p for p in (store / name).iterdir() if not p.name.startswith("."))


def test_damage_is_found_and_repaired(tmp_path, reference):
    spec, expect, _ = reference
    out = tmp_path / "out"
    shutil.copytree(spec.parent / "out", out)
    store = out / STORE
    files = chunk_files(store)  # one per ω (a chunk is one ω, both γ_P)
    assert len(files) == 12
    files[1].unlink()  # deleted
    files[3].write_bytes(files[3].read_bytes()[:10])  # truncated
    data = bytearray(files[5].read_bytes())
    data[-1] ^= 0xFF  # one flipped bit of compressed data
    files[5].write_bytes(bytes(data))
    # A value altered with valid data: the checksum tells.
    import zarr

    root = zarr.open_group(str(store), mode="r+", zarr_format=2)
    root["gait"][7, 0, 0] = (int(root["gait"][7, 0, 0]) + 1) % len(gm.GAITS)
    # A deleted chunk reads as missing, never as a gait.
    lost = int(files[1].name.split(".")[0])
    assert np.isnan(gm.open_sweep(out)["duty_factor"].isel(omega=lost).values).all()

    r = CliRunner().invoke(main, ["sweep", "--verify", str(out), "--json"])
    assert r.exit_code == 1
    report = json.loads(r.stdout)
    damaged = [a for a, _ in report["damaged"]]
    assert report["ok"] == 8 and len(damaged) == 4
    assert "'gaitmodes sweep SPEC.toml --out DIR --resume' recomputes them" in r.stderr

    before = {p.name: p.stat().st_mtime_ns for p in chunk_files(store, "lock")}
    r = CliRunner().invoke(main, ["sweep", str(spec), "--out", str(out), "--resume", "--json"])
    assert r.exit_code == 0, r.output
    same(gm.open_sweep(out).load(), expect)
    assert verify(out)["ok"] == 12 and verify(out)["damaged"] == []
    # Only the damaged chunks were recomputed: the intact ones were not rewritten.
    after = {p.name: p.stat().st_mtime_ns for p in chunk_files(store, "lock")}
    assert sum(before[k] != after[k] for k in before) == 4


@pytest.mark.parametrize(
    ("damage", "fragment"),
    [
        (
            PROGRESS,
            "progress.json = (damaged): allowed a progress file written by gaitmodes; "
            "delete it and run with --resume again",
        ),
        (f"{STORE}/.zmetadata", ".zmetadata = (damaged): allowed the store's metadata"),
    ],
)
def test_damaged_metadata_is_one_clear_line(tmp_path, reference, damage, fragment):
    spec, _, _ = reference
    out = tmp_path / "out"
    shutil.copytree(spec.parent / "out", out)
    (out / damage).write_bytes(b"\x00\xffnot json")
    for args in (
        ["sweep", str(spec), "--out", str(out), "--resume"],
        ["sweep", "--verify", str(out)],
    ):
        r = CliRunner().invoke(main, args)
        assert r.exit_code == 2, r.output
        assert fragment in r.stderr and "Traceback" not in r.output
        assert r.stderr.count("\n") <= 2


def test_a_lost_progress_file_recomputes_everything_identically(tmp_path, reference):
    spec, expect, _ = reference
    out = tmp_path / "out"
    shutil.copytree(spec.parent / "out", out)
    (out / PROGRESS).unlink()
    r = CliRunner().invoke(main, ["sweep", str(spec), "--out", str(out), "--resume", "--json"])
    assert r.exit_code == 0, r.output
    same(gm.open_sweep(out).load(), expect)


def test_non_finite_runs_are_counted_as_such(tmp_path):
    text = SPEC.replace("sigma = 0.01", "sigma = 0.01\nk_B = 1e-300").replace("num = 12", "num = 2")
    spec = tmp_path / "s.toml"
    spec.write_text(text.replace("gamma_P = [1.8, 2.2]", "g = [0.5, 1e300]"))
    r = CliRunner().invoke(main, ["sweep", str(spec), "--out", str(tmp_path / "o"), "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["gaits"].get("non-finite", 0) == d["failed"] > 0
    assert "not run" not in d["gaits"]
