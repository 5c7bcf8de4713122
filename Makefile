# The one front door: CI calls these same targets.
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.gaitmodes-installed
SOURCES := $(shell find src crates python -type f \( -name '*.rs' -o -name '*.py' -o -name '*.pyi' -o -name 'Cargo.toml' \) 2>/dev/null) Cargo.toml pyproject.toml
export PYTHONDONTWRITEBYTECODE := 1

.PHONY: install browser egl robot-study test test-python test-rust lint fmt reproduce demo bench planted mutants fuzz dist docs clean

install: $(STAMP)

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

# Build the Rust extension (release) into the package and install the pinned deps.
$(STAMP): $(BIN)/python $(SOURCES)
	$(BIN)/pip install --quiet "maturin==1.16.0"
	VIRTUAL_ENV=$(abspath $(VENV)) $(BIN)/maturin develop --release --quiet --extras dev,explore,robot,docs
	touch $(STAMP)

# The wheel (abi3: one for every CPython >= 3.10) and the sdist, into dist/.
# The wheel is packed from the release build `make install` made (the same
# profile and features: cargo has nothing to compile again).
dist: install
	rm -rf dist
	$(BIN)/maturin build --release --quiet --out dist
	$(BIN)/maturin sdist --out dist >/dev/null

# The documentation site into site/ (Sphinx, strict: a warning is an error):
# the gallery's examples and the tutorial notebook are executed by the build.
docs: install
	$(BIN)/pip install --quiet --no-deps "jupyter-server-mathjax==0.2.6"
	rm -rf site jupyter_execute docs/gallery docs/api/generated
	MPLBACKEND=Agg $(BIN)/sphinx-build -W --keep-going -q -b html docs site

# The checks run side by side once the package is built (lint and the Rust
# tests are mostly compile and single-core type checking; pytest fills the
# cores between): each target's output is printed whole when it ends. The Rust
# tests need no install, so they compile beside the extension's release build
# (whose fat LTO link runs on one core).
test: browser egl
	@echo "install, then lint and pytest; cargo test beside them: each one's output when it ends"
	@$(MAKE) --no-print-directory -j3 --output-sync=target lint test-rust test-python

# Debian's Chromium for the explorer's browser tests (Playwright drives it;
# nothing downloads a browser of its own). Where it cannot be installed, those
# tests are skipped and say why.
browser:
	@command -v chromium >/dev/null 2>&1 || \
	  { timeout 60 apt-get update -qq && \
	    DEBIAN_FRONTEND=noninteractive timeout 180 apt-get install -y -qq chromium; } >/dev/null 2>&1 || \
	  echo "note: Chromium could not be installed (apt-get install chromium): the browser tests are skipped"

# EGL (Debian's libegl1, libegl-mesa0) for MuJoCo's offscreen rendering (the
# robot's video and its test); without it those are skipped and say why.
egl:
	@{ [ -e /usr/lib/x86_64-linux-gnu/libEGL.so.1 ] && [ -e /usr/lib/x86_64-linux-gnu/libEGL_mesa.so.0 ]; } || \
	  { timeout 60 apt-get update -qq && \
	    DEBIAN_FRONTEND=noninteractive timeout 180 apt-get install -y -qq libegl1 libegl-mesa0; } >/dev/null 2>&1 || \
	  echo "note: EGL could not be installed (apt-get install libegl1 libegl-mesa0): the video test is skipped"

# Without make's jobserver (cargo would warn that it cannot open it inside
# `make -j`): cargo schedules its own jobs.
test-rust:
	env -u MAKEFLAGS -u MFLAGS cargo test -p gaitmodes-core --quiet --profile fast

# On every core (pytest-xdist), a test file to a worker so that a file's
# module fixtures are built once; `make test-python PYTEST_WORKERS=0` runs
# in one process.
PYTEST_WORKERS ?= auto
test-python: install dist docs
	$(BIN)/pytest -q -n $(PYTEST_WORKERS) --dist loadfile

# The long fuzzing campaign (tests/test_fuzz.py's `fuzz` profile; `make test`
# runs the short, seeded one): FUZZ_EXAMPLES inputs per target, new ones each run.
FUZZ_EXAMPLES ?= 2000
fuzz: install
	HYPOTHESIS_PROFILE=fuzz GAITMODES_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) $(BIN)/pytest -q -n $(PYTEST_WORKERS) \
	  -p no:cacheprovider --hypothesis-show-statistics tests/test_fuzz.py

lint: install
	$(BIN)/ruff format --check python tests benches tools
	$(BIN)/ruff check python tests benches tools
	$(BIN)/mypy
	$(BIN)/python -m mypy.stubtest gaitmodes._engine
	cargo fmt --all -- --check
	env -u MAKEFLAGS -u MFLAGS cargo clippy --workspace --all-targets --quiet -- -D warnings

fmt: install
	$(BIN)/ruff format python tests benches tools
	$(BIN)/ruff check --fix python tests benches tools
	cargo fmt --all

# The main job: the paper reproduced claim by claim, in report/ (index.html, report.md, report.json, figures/).
reproduce: install
	$(BIN)/gaitmodes reproduce --out report

# The robot study behind docs/robot.md: tables, footfalls and the README's
# animation into report/robot/ (about 6 min).
robot-study: install
	$(BIN)/python tools/robot_load_study.py --out report/robot-load
	$(BIN)/python tools/robot_study.py --out report/robot

demo: install
	$(BIN)/gaitmodes demo --out demo

# Side-by-side benchmarks (not part of `make test`, which runs only a smoke check).
bench: install
	$(BIN)/pip install --quiet -r benches/requirements.txt
	cargo bench -p gaitmodes-core
	$(BIN)/python benches/run.py --write benches/RESULTS.md
	$(BIN)/python benches/memory.py
	$(BIN)/python benches/memory_cli.py
	$(BIN)/python benches/sweep.py
	$(BIN)/python benches/analysis.py
	$(BIN)/python benches/control.py --write benches/RESULTS.md
	$(BIN)/python benches/robot_grid.py --write benches/RESULTS.md

# Each planted bug of tests/planted/ applied to a scratch copy: the suite must
# fail on every one (tools/planted.py; not part of `make test`, ~15 min).
planted: install
	$(BIN)/python tools/planted.py

# Mutation testing (tools/mutants.py; hours on 2 cores, not part of `make test`):
# mutmut on the Python modules, cargo-mutants on the Rust core. MUTANTS passes
# options, e.g. MUTANTS="rust --in-diff change.diff". Scores: tests/MUTATION.md.
mutants: install
	$(BIN)/pip install --quiet "mutmut==3.10.0"
	cargo mutants --version 2>/dev/null | grep -q "27.1.0" || cargo install --locked --quiet cargo-mutants --version 27.1.0
	$(BIN)/python tools/mutants.py $(MUTANTS)

clean:
	rm -rf target $(VENV) demo report dist site jupyter_execute docs/_mathjax docs/gallery docs/api/generated python/gaitmodes/*.so
