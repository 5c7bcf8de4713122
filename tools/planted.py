"""Apply each planted bug of tests/planted/ to a scratch copy and require the suite to fail.

Usage: ``python tools/planted.py [NAME ...]`` (``make planted``), from the
repository root with the project's virtual environment.

Each ``tests/planted/NAME.patch`` is a unified diff with a header of
``# ...`` lines: what the bug is, and ``# caught-by: TARGET`` lines naming
the tests meant to catch it (a pytest path or node id, or ``cargo`` for the
Rust suite). For each patch the working tree (tracked and untracked files,
not ignored ones) is copied to ``target/planted/tree``, the patch applied,
the Rust extension rebuilt if a Rust file changed (cargo profile
``planted``: the release build without fat LTO), and the caught-by targets
run. A patch counts as caught when they fail. If they pass, the whole suite
(``cargo test -p gaitmodes-core`` and ``pytest``) runs; a patch it catches
is reported as caught by other tests (its header should be fixed), and a
patch nothing catches fails the run. A patch that no longer applies fails
the run too: the code moved, so re-plant the bug.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WORK = ROOT / "target" / "planted"
TREE = WORK / "tree"
CARGO_TARGET = WORK / "cargo"
EXTENSION = "_engine.abi3.so"


def sh(cmd: list[str], cwd: Path, env: dict[str, str] | None = None) -> bool:
    """Run quietly; True when it succeeds."""
    out = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    return out.returncode == 0


def tracked_files() -> list[str]:
    """The working tree's files that git does not ignore."""
    out = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    )
    return [p for p in out.stdout.decode().split("\0") if p and (ROOT / p).is_file()]


def fresh_tree(files: list[str]) -> None:
    """Copy the working tree's files into TREE.

    Only files that differ are copied, with a new mtime, so that cargo
    rebuilds exactly what a patch (or its undoing) touched.
    """
    if TREE.exists():
        for p in TREE.rglob("*"):
            if p.is_file() and p.relative_to(TREE).as_posix() not in files_set(files):
                p.unlink()
    for rel in files:
        src, dst = ROOT / rel, TREE / rel
        if dst.exists() and dst.read_bytes() == src.read_bytes():
            continue
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(src, dst)
    shutil.copy2(
        ROOT / "python" / "gaitmodes" / EXTENSION, TREE / "python" / "gaitmodes" / EXTENSION
    )


_FILES: frozenset[str] | None = None


def files_set(files: list[str]) -> frozenset[str]:
    """The files TREE should hold (computed once)."""
    global _FILES
    if _FILES is None:
        _FILES = frozenset(files) | {f"python/gaitmodes/{EXTENSION}"}
    return _FILES


def header(patch: Path) -> tuple[str, list[str]]:
    """What a patch's bug is, and the targets meant to catch it."""
    why, caught = [], []
    for line in patch.read_text().splitlines():
        if not line.startswith("#"):
            break
        text = line[1:].strip()
        if text.startswith("caught-by:"):
            caught.append(text.removeprefix("caught-by:").strip())
        else:
            why.append(text)
    return " ".join(why), caught


def patched_files(patch: Path) -> list[str]:
    """The files a patch changes."""
    return [
        line.removeprefix("+++ b/")
        for line in patch.read_text().splitlines()
        if line.startswith("+++ b/")
    ]


def build_extension(env: dict[str, str]) -> bool:
    """Build the extension of TREE (profile planted) and put it in TREE's package."""
    ok = sh(["cargo", "build", "--quiet", "--profile", "planted", "-p", "gaitmodes-py"], TREE, env)
    if ok:
        lib = CARGO_TARGET / "planted" / "lib_engine.so"
        shutil.copy2(lib, TREE / "python" / "gaitmodes" / EXTENSION)
    return ok


def run_target(target: str, env: dict[str, str]) -> bool:
    """True when the target passes."""
    if target == "cargo":
        return sh(["cargo", "test", "--quiet", "-p", "gaitmodes-core"], TREE, env)
    paths = [] if target == "pytest" else [target]
    return sh(
        [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *paths], TREE, env
    )


def main(names: list[str]) -> int:
    """Run the named patches (all when none are named); 1 if one is not caught."""
    patches = sorted((ROOT / "tests" / "planted").glob("*.patch"))
    if names:
        patches = [p for p in patches if p.stem in names]
    files = tracked_files()
    env = {
        **os.environ,
        "CARGO_TARGET_DIR": str(CARGO_TARGET),
        "PYTHONPATH": str(TREE / "python"),
        "PYTHONDONTWRITEBYTECODE": "1",
    }
    # The caught-by targets must pass without a bug, or their failing proves nothing.
    fresh_tree(files)
    targets = sorted({t for p in patches for t in header(p)[1]})
    if not build_extension(env):
        print("the unpatched tree does not build")
        return 1
    broken = [t for t in targets if not run_target(t, env)]
    if broken:
        print(f"these fail with no bug planted; fix them first: {', '.join(broken)}")
        return 1
    failed = []
    for patch in patches:
        t0 = time.time()
        why, caught_by = header(patch)
        fresh_tree(files)
        # From the repository's root: run inside TREE (a folder of the
        # repository), git apply would skip every path outside it, silently.
        applied = sh(["git", "apply", f"--directory={TREE.relative_to(ROOT)}", str(patch)], ROOT)
        changed = [
            f for f in patched_files(patch) if (TREE / f).read_bytes() != (ROOT / f).read_bytes()
        ]
        if not applied or not changed:
            verdict, bad = "DOES NOT APPLY (re-plant it on the current code)", True
        else:
            rust = any(f.endswith((".rs", ".toml")) for f in changed)
            if rust and not build_extension(env):
                verdict, bad = "DOES NOT BUILD (a planted bug must compile: fix the patch)", True
            elif not all(run_target(t, env) for t in caught_by):
                verdict, bad = f"caught by {', '.join(caught_by)}", False
            elif run_target("cargo", env) and run_target("pytest", env):
                verdict, bad = "NOT CAUGHT: the suite passes with this bug", True
            else:
                verdict, bad = "caught, by other tests than its header names", False
        print(f"{patch.stem:<34} {time.time() - t0:6.1f} s  {verdict}", flush=True)
        if bad:
            print(f"    ({why})")
            failed.append(patch.stem)
    fresh_tree(files)
    print(f"{len(patches) - len(failed)} of {len(patches)} planted bugs caught")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
