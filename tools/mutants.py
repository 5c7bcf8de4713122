"""Mutation testing of the Python modules (mutmut) and the Rust core (cargo-mutants).

Usage (``make mutants`` runs ``all``)::

    python tools/mutants.py [python|rust|all] [--jobs N] [--shard K/N]
                            [--in-diff FILE] [--iterate] [--fresh]
                            [--only PATTERN ...]

``python``
    mutmut on the modules in ``PY_MODULES`` against ``tests/``. mutmut 3
    imports the code it mutates from ``./``, ``src/`` or ``source/`` only,
    so the run happens in ``target/mutants/python``: the package as
    ``src/gaitmodes`` (with the built extension), the tests, and a
    pyproject.toml with this project's pytest settings and the mutmut
    section below. mutmut remembers its results there: a rerun tests only
    mutants of functions that changed (``--fresh`` starts over).
    ``--only`` (re)runs just the mutants whose names match the patterns
    (fnmatch, as ``mutmut run`` takes them), e.g. last run's survivors.
``rust``
    cargo-mutants on the core files in ``RUST_FILES`` with the cargo profile
    ``mutants`` (opt-level 1: the dev profile builds the core at 3, slowly).
    ``--shard K/N`` runs one of N slices (for runs longer than one sitting),
    ``--in-diff FILE`` only the mutants in a diff's lines, ``--iterate``
    skips mutants caught by the previous run. Results in
    ``target/mutants/rust/mutants.out``.

Each part ends with a summary per module: killed (caught or timed out),
survived, and not viable (does not build), and the score
killed / (killed + survived). Record it in tests/MUTATION.md.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "target" / "mutants"
PY_MODULES = [
    "gait.py",
    "model.py",
    "schedule.py",
    "simulation.py",
    "state.py",
    "result.py",
    "sweeps/spec.py",
    "sweeps/store.py",
    "sweeps/run.py",
]
RUST_FILES = [
    "model.rs",
    "schedule.rs",
    "integrate.rs",
    "window.rs",
    "run.rs",
    "kernel.rs",
    "kernel/step.rs",
    "kernel/events.rs",
    "kernel/draws.rs",
]
CORE = "crates/gaitmodes-core/src"


def _pyproject(modules: list[str]) -> str:
    """The project's pytest settings for tests/ alone, and the mutmut section."""
    try:
        import tomllib
    except ImportError:  # Python 3.10
        import tomli as tomllib
    pytest_cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"][
        "ini_options"
    ]
    addopts = pytest_cfg["addopts"].replace("--doctest-modules", "").split()
    text = (ROOT / "pyproject.toml").read_text()
    # The project's own pyproject.toml (tests read its version), its pytest
    # section replaced.
    project = re.sub(r"\[tool\.pytest\.ini_options\].*?(?=\n\[|\Z)", "", text, flags=re.S)
    lines = [
        project.rstrip(),
        "",
        "[tool.pytest.ini_options]",
        'testpaths = ["tests"]',
        f"addopts = {json.dumps(' '.join(addopts))}",
        f"xfail_strict = {str(pytest_cfg['xfail_strict']).lower()}",
        f"filterwarnings = {json.dumps(pytest_cfg['filterwarnings'])}",
        f"markers = {json.dumps(pytest_cfg['markers'])}",
        "",
        "[tool.mutmut]",
        'source_paths = ["src/gaitmodes"]',
        'also_copy = ["benches", "examples"]',
        f"only_mutate = {json.dumps([f'src/gaitmodes/{m}' for m in modules])}",
        'pytest_add_cli_args_test_selection = ["tests/"]',
        # Tests that run gaitmodes in another process (marked `subprocess`)
        # never see a mutant, which lives in this process: they could only
        # "kill" one by comparing it with the unmutated code there. The full
        # report (25 s) would rerun for every function it touches; the quick
        # report and the other tests cover the same code.
        'pytest_add_cli_args = ["-m", "not slow and not subprocess", "-k", "not full_report"]',
        # A mutant that makes a run slow (a larger ω, a smaller step) is
        # stopped at 3x the time its tests take unmutated (mutmut's default,
        # 15x, let one such mutant of a function every test calls run 15 min).
        "timeout_multiplier = 3.0",
        # Tests start dask clusters and threads; a worker forked from the
        # process that ran them can deadlock. A fork server stays clean.
        'process_isolation = "forkserver"',
        "timeout_constant = 5.0",
        "",
    ]
    return "\n".join(lines)


def _copy_tree(src: Path, dst: Path) -> None:
    """Mirror ``src`` into ``dst``, keeping mtimes (mutmut compares them)."""
    if dst.exists():
        shutil.rmtree(dst)
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))


def run_python(jobs: int, fresh: bool, modules: list[str], only: list[str]) -> int:
    """Mutmut over PY_MODULES; returns its exit code."""
    work = OUT / "python"
    if fresh and work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True, exist_ok=True)
    src = work / "src" / "gaitmodes"
    src.parent.mkdir(exist_ok=True)
    # Re-mirror the code and tests; mutmut itself decides what changed.
    _copy_tree(ROOT / "python" / "gaitmodes", src)
    for folder in ("tests", "benches", "examples"):
        _copy_tree(ROOT / folder, work / folder)
    (work / "pyproject.toml").write_text(_pyproject(modules))
    mutmut = Path(sys.executable).parent / "mutmut"
    cmd = [mutmut, "run", "--max-children", str(jobs), *only]
    code = subprocess.run(cmd, cwd=work).returncode
    summarise_python(work)
    return code


def summarise_python(work: Path) -> dict[str, Counter]:
    """Per-module counts from ``mutmut results --all true``."""
    mutmut = Path(sys.executable).parent / "mutmut"
    out = subprocess.run(
        [mutmut, "results", "--all", "true"], cwd=work, capture_output=True, text=True
    ).stdout
    per: dict[str, Counter] = {}
    survivors = []
    for line in out.splitlines():
        m = re.match(r"\s*(gaitmodes\.(\w+)\.\S+): (.+)$", line)
        if not m:
            continue
        name, module, status = m.group(1), m.group(2), m.group(3).strip()
        per.setdefault(module, Counter())[status] += 1
        if status == "survived":
            survivors.append(name)
    _report(
        "Python (mutmut)",
        {
            m: (c["killed"] + c["timeout"], c["survived"], c["no tests"] + c["suspicious"])
            for m, c in per.items()
        },
    )
    (OUT / "python-survivors.txt").write_text("\n".join(survivors) + "\n")
    print(f"survivors: {OUT / 'python-survivors.txt'} (`mutmut show NAME` in {work})")
    return per


def run_rust(jobs: int, shard: str | None, in_diff: str | None, iterate: bool) -> int:
    """cargo-mutants over RUST_FILES; returns its exit code."""
    cmd = ["cargo", "mutants", "-p", "gaitmodes-core", "--profile", "fast", "-j", str(jobs)]
    for f in RUST_FILES:
        cmd += ["-f", f"{CORE}/{f}"]
    cmd += ["--output", str(OUT / "rust")]
    if shard:
        cmd += ["--shard", shard]
    if in_diff:
        cmd += ["--in-diff", in_diff]
    if iterate:
        cmd += ["--iterate"]
    code = subprocess.run(cmd, cwd=ROOT).returncode
    summarise_rust()
    # cargo-mutants exits 2 when some mutants survive: that is a result here.
    return 0 if code in (0, 2, 3) else code


def summarise_rust() -> None:
    """Per-file counts from cargo-mutants' outcomes.json."""
    path = OUT / "rust" / "mutants.out" / "outcomes.json"
    data = json.loads(path.read_text())
    per: dict[str, Counter] = {}
    for o in data["outcomes"]:
        scenario = o["scenario"]
        if not isinstance(scenario, dict):
            continue  # the baseline
        f = Path(scenario["Mutant"]["file"]).name
        per.setdefault(f, Counter())[o["summary"]] += 1
    _report(
        "Rust (cargo-mutants)",
        {
            f: (c["CaughtMutant"] + c["Timeout"], c["MissedMutant"], c["Unviable"])
            for f, c in per.items()
        },
    )
    print(f"survivors: {OUT / 'rust' / 'mutants.out' / 'missed.txt'}")


def _report(title: str, rows: dict[str, tuple[int, int, int]]) -> None:
    print(f"\n{title}\n{'module':<14} {'killed':>7} {'survived':>9} {'other':>6} {'score':>7}")
    tk = ts = 0
    for name, (k, s, o) in sorted(rows.items()):
        tk, ts = tk + k, ts + s
        print(f"{name:<14} {k:>7} {s:>9} {o:>6} {k / max(1, k + s):>7.1%}")
    print(f"{'all':<14} {tk:>7} {ts:>9} {'':>6} {tk / max(1, tk + ts):>7.1%}")


def main() -> int:
    """Parse the arguments and run the parts asked for."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("part", nargs="?", default="all", choices=["python", "rust", "all"])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--shard")
    ap.add_argument("--in-diff")
    ap.add_argument("--iterate", action="store_true")
    ap.add_argument("--fresh", action="store_true")
    ap.add_argument("--modules", nargs="+", default=PY_MODULES, help="Python modules to mutate")
    ap.add_argument("--only", nargs="+", default=[], help="mutmut: only mutants matching these")
    a = ap.parse_args()
    code = 0
    if a.part in ("python", "all"):
        code |= run_python(a.jobs, a.fresh, a.modules, a.only)
    if a.part in ("rust", "all"):
        code |= run_rust(a.jobs, a.shard, a.in_diff, a.iterate)
    return code


if __name__ == "__main__":
    sys.exit(main())
