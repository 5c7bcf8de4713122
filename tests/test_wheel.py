"""The wheel and the sdist `make dist` builds (issue 28): what they hold, and the wheel alone.

The wheel is installed into a fresh virtual environment, with no Rust
toolchain on PATH and the source tree out of reach (the commands run in a
folder of their own): it imports, simulates, answers `gaitmodes --version`
with its own metadata's version, runs a CLI command, and installs its
extras `[explore]` and `[robot]` (the pinned dependencies come from the
package registry, or pip's cache).

`make test` runs `make dist` first; run alone, these tests skip and say so.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DIST = ROOT / "dist"

pytestmark = pytest.mark.subprocess


def _version() -> str:
    """The one place the version is written: Cargo.toml's [workspace.package]."""
    text = (ROOT / "Cargo.toml").read_text()
    block = text.split("[workspace.package]", 1)[1].split("\n[", 1)[0]
    return re.search(r'^version\s*=\s*"([^"]+)"', block, re.M).group(1)


def _one(pattern: str) -> Path:
    found = sorted(DIST.glob(pattern))
    if not found:
        pytest.skip(f"no {pattern} in dist/ (make dist builds it; make test runs it first)")
    return found[-1]


def test_the_wheel_is_abi3_and_holds_the_package_data():
    whl = _one(f"gaitmodes-{_version()}-*.whl")
    assert "-cp310-abi3-" in whl.name, whl.name  # one wheel for every CPython >= 3.10
    names = set(zipfile.ZipFile(whl).namelist())
    for path in (
        "gaitmodes/__init__.py",
        "gaitmodes/py.typed",
        "gaitmodes/_engine.pyi",
        "gaitmodes/_engine.abi3.so",
        "gaitmodes/explore/static/index.html",
        "gaitmodes/explore/static/app.js",
        "gaitmodes/explore/static/style.css",
        "gaitmodes/robot/quadruped.xml",
    ):
        assert path in names, path
    info = f"gaitmodes-{_version()}.dist-info"
    assert f"{info}/licenses/LICENSE" in names
    meta = zipfile.ZipFile(whl).read(f"{info}/METADATA").decode()
    assert f"Version: {_version()}" in meta and "License-Expression: MIT" in meta
    assert "Provides-Extra: explore" in meta and "Provides-Extra: robot" in meta
    assert [n for n in names if n.endswith(".so")] == ["gaitmodes/_engine.abi3.so"]


def test_the_sdist_holds_what_a_build_needs():
    sdist = _one(f"gaitmodes-{_version()}.tar.gz")
    names = {n.split("/", 1)[1] for n in tarfile.open(sdist).getnames() if "/" in n}
    for path in (
        "pyproject.toml",
        "Cargo.toml",
        "Cargo.lock",
        "LICENSE",
        "README.md",
        "src/lib.rs",
        "crates/gaitmodes-core/Cargo.toml",
        "crates/gaitmodes-core/src/lib.rs",
        "python/gaitmodes/__init__.py",
        "python/gaitmodes/explore/static/app.js",
        "python/gaitmodes/robot/quadruped.xml",
    ):
        assert path in names, path
    assert not any(n.endswith(".so") for n in names)  # built from source, not shipped


def _no_rust_env() -> dict[str, str]:
    """PATH without any folder that holds cargo or rustc; no virtual environment active."""
    keep = [
        p
        for p in os.environ.get("PATH", "").split(os.pathsep)
        if p
        and not (Path(p) / "cargo").exists()
        and not (Path(p) / "rustc").exists()
        and ".venv" not in p
    ]
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH")}
    env["PATH"] = os.pathsep.join(keep)
    return env


def test_the_wheel_alone_installs_imports_simulates_and_runs_its_cli(tmp_path):
    whl = _one(f"gaitmodes-{_version()}-*.whl")
    env = _no_rust_env()
    venv = tmp_path / "venv"
    base = getattr(sys, "_base_executable", sys.executable)
    subprocess.run([base, "-m", "venv", str(venv)], check=True, env=env)
    py, exe = venv / "bin" / "python", venv / "bin" / "gaitmodes"
    work = tmp_path / "elsewhere"  # not the source tree
    work.mkdir()

    def run(*cmd: str | Path) -> subprocess.CompletedProcess[str]:
        out = subprocess.run(
            [str(c) for c in cmd], cwd=work, env=env, capture_output=True, text=True, timeout=900
        )
        assert out.returncode == 0, (cmd, out.stdout[-2000:], out.stderr[-2000:])
        return out

    for tool in ("cargo", "rustc"):
        assert subprocess.run(["which", tool], env=env, capture_output=True).returncode != 0
    run(
        py,
        "-m",
        "pip",
        "install",
        "--quiet",
        "--disable-pip-version-check",
        f"{whl}[explore,robot]",
    )
    probe = run(
        py,
        "-c",
        "import json, importlib.metadata as md, gaitmodes as gm;"
        "s = gm.simulate('horse', 1.5, t_end=300.0, window=100.0);"
        "import gaitmodes.explore.server, gaitmodes.robot, starlette, mujoco;"
        "print(json.dumps({'gait': s.gait.gait, 'version': gm.__version__,"
        " 'meta': md.version('gaitmodes'), 'file': gm.__file__}))",
    )
    got = json.loads(probe.stdout.strip().splitlines()[-1])
    assert got["gait"] == "trot"
    assert got["version"] == got["meta"] == _version()
    assert str(venv) in got["file"] and str(ROOT) not in got["file"]
    assert run(exe, "--version").stdout.strip() == f"gaitmodes, version {_version()}"
    sim = run(exe, "simulate", "--preset", "camel", "--omega", "1.5", "--t-end", "300", "--json")
    assert json.loads(sim.stdout)["gait"] == "pace"
