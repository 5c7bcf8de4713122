"""Bad input is refused before any work, in one voice: exit 2 and one line
``error: NAME = VALUE: allowed …`` naming an option the user can set; the
other exit codes (1 numerical, 3 missing extra, 70 internal) likewise.

One table of CLI cases (exact exit code, a fragment of the line), and the
Python API's twins, which raise :class:`gaitmodes.ConfigError`.
"""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pytest
from click.testing import CliRunner

import gaitmodes as gm
from gaitmodes import ConfigError
from gaitmodes.cli import main

SPEC = """
[params]
sigma = 0.0
[grid]
omega = [0.7, 1.5]
[run]
seeds = 2
t_end = 100.0
window = 50.0
"""
INTERNAL = ("capacity", "first_id", "Traceback", "Error:")


def cli(*args, **kwargs):
    return CliRunner().invoke(main, [str(a) for a in args], **kwargs)


def spec_file(tmp_path, text=SPEC, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


# (command line, exit code, fragment of the one line on stderr)
CASES = [
    # Stability limits: refused at the limit itself, for every method.
    (["simulate", "--dt", "0.25"], 2, "error: --dt = 0.25: allowed dt < 0.25 for method 'euler'"),
    (
        ["simulate", "--method", "heun", "--dt", "0.5", "--omega", "0.5"],
        2,
        "error: --dt = 0.5: allowed dt < 0.5 for method 'heun'",
    ),
    # ω: no negative frequencies, no aliasing, at every knot; the line names dt.
    (["simulate", "--omega", "-1.5"], 2, "error: --omega = -1.5: allowed omega >= 0"),
    (
        ["simulate", "--omega", "628.3185307179587"],
        2,
        "error: --omega = 628.3185307179587: allowed omega <= 50 at dt = 0.01",
    ),
    (["simulate", "--omega", "1e6"], 2, "error: --omega = 1000000.0: allowed omega <= 50"),
    (
        ["simulate", "--omega", "0:1,100:60"],
        2,
        "error: --omega (knot 1) = 60.0: allowed omega <= 50 at dt = 0.01",
    ),
    (
        ["simulate", "--omega", "0:1,100:-1"],
        2,
        "error: --omega (knot 1) = -1.0: allowed omega >= 0",
    ),
    (["hysteresis", "--rate", "1e-9"], 2, "error: --rate = 1e-09: allowed a finite number >="),
    (["hysteresis", "--rate", "0"], 2, "error: --rate = 0.0: allowed a finite number >="),
    (
        ["ensemble", "--n", "1000000000000"],
        2,
        "error: --n = 1000000000000: allowed an integer 1 <= n <= 2**32",
    ),
    (["ensemble", "--n", "0"], 2, "error: --n = 0: allowed an integer 1 <= n <= 2**32"),
    (["ensemble", "--n", "1.5"], 2, "error: --n = '1.5': allowed an integer"),
    (["ensemble", "--threads", "-1"], 2, "error: --threads = -1: allowed an integer 0 <="),
    (["ensemble", "--threads", "100000"], 2, "error: --threads = 100000: allowed an integer 0 <="),
    (["hysteresis", "--threads", "-1"], 2, "error: No such option '--threads'."),
    (["simulate", "--t-end", "abc"], 2, "error: --t-end = 'abc': allowed a number"),
    (["simulate", "--t-end", "-5"], 2, "error: --t-end = -5.0: allowed a finite number > 0"),
    (["simulate", "--t-end", "nan"], 2, "error: --t-end = nan: allowed a finite number > 0"),
    (["simulate", "--t-end", "1e300"], 2, "error: --t-end = 1e+300: allowed t_end / dt <= 2**53"),
    (["simulate", "--seed", "-1"], 2, "error: --seed = -1: allowed an integer 0 <= seed"),
    (["simulate", "--method", "midpoint"], 2, "error: --method = 'midpoint': allowed 'euler'"),
    (["simulate", "--preset", "zebra"], 2, "error: --preset = 'zebra': allowed 'camel', 'horse'"),
    (["simulate", "--init", "upright"], 2, "error: --init = 'upright': allowed 'random', 'stance'"),
    (["simulate", "--init", "nan"], 2, "error: --init = nan: allowed finite values"),
    (["simulate", "--set", "k_B=-1"], 2, "error: k_B = -1.0: allowed a finite number > 0"),
    (["simulate", "--set", "k_B=abc"], 2, "error: --set k_B = 'abc': allowed a number"),
    (["simulate", "--set", "n=" + "[" * 50_000], 2, "allowed a value of at most 10000 characters"),
    (["simulate", "--set", "n=" + "[" * 5_000], 2, "error: --set n = '[[[[[[[[["),
    (["simulate", "--set", "x" * 100_000 + "=1"], 2, "(100002 characters): allowed one of g,"),
    (["simulate", "--window", "50", "--t-end", "10"], 2, "error: --window = 50.0: allowed 0 <"),
    (["simulate", "--plot", "NODIR/f.png"], 2, "allowed a file in an existing folder"),
    (["simulate", "--plot", "f.txt"], 2, "error: --plot = 'f.txt': allowed a file ending in .png"),
    (["hysteresis", "--plot", "NODIR/f.png"], 2, "allowed a file in an existing folder"),
    (["sweep", "--workers", "-2", "SPEC"], 2, "error: --workers = -2: allowed an integer 1 <="),
    (["sweep", "--threads", "-1", "SPEC"], 2, "error: --threads = -1: allowed an integer 0 <="),
    (["sweep", "--plot", "NODIR/m.png", "SPEC"], 2, "allowed a file in an existing folder"),
    (["sweep", "--hildebrand", "h.doc", "SPEC"], 2, "allowed a file ending in .png, .svg, .pdf"),
    (["sweep", "BINARY"], 2, "allowed a TOML text file (this one is not UTF-8 text)"),
    (["sweep", "MISSING"], 2, "allowed a sweep spec file (no such file)"),
    (["sweep"], 2, "error: SPEC.toml = None: allowed a sweep spec file (or --verify DIR)"),
    (["sweep", "--resume", "SPEC"], 2, "allowed a folder that holds a sweep to resume"),
    (["simulate", "--bogus"], 2, "error: No such option '--bogus'."),
]


@pytest.mark.parametrize(
    ("args", "code", "fragment"), CASES, ids=[" ".join(c[0])[:60] for c in CASES]
)
def test_cli_refusals(tmp_path, monkeypatch, args, code, fragment):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bin.toml").write_bytes(bytes(range(256)))
    subs = {"SPEC": spec_file(tmp_path), "BINARY": tmp_path / "bin.toml", "MISSING": "nope.toml"}
    missing = tmp_path / "no-such-folder"  # a folder of this test's own, never made
    args = [str(subs.get(a, a)).replace("NODIR", str(missing)) for a in args]
    if args[0] in ("simulate", "ensemble") and "--t-end" not in args:
        args += ["--t-end", "30", "--window", "10"]
    if args[0] == "sweep":
        args += ["--out", str(tmp_path / "out")]
    r = cli(*args)
    assert r.exit_code == code, r.output
    assert fragment in r.stderr, r.stderr
    # One line, on stderr; nothing on stdout, no internal names, nothing written.
    assert r.stderr.count("\n") == 1 or (args[0] == "sweep" and r.stderr.count("\n") <= 2)
    assert r.stdout == ""
    assert not any(word in r.stderr for word in INTERNAL), r.stderr
    assert len(r.stderr.splitlines()[-1]) < 400
    assert not (tmp_path / "out").exists()
    assert not list(tmp_path.glob("f.*")) and not missing.exists()


def test_huge_initial_phases_run_at_once_and_where_they_should():
    # fmod is exact: 1e17 and 1e19 start where their remainder by 2π says,
    # and (all legs equal, no noise) the legs stay together: a pronk.
    for init in ("1e17", "1e19", "-3e250"):
        t0 = time.process_time()  # CPU time: no loop over 1e17 / 2π turns
        r = cli("simulate", "--init", init, "--t-end", "200", "--window", "100", "--json")
        assert r.exit_code == 0, r.output
        assert json.loads(r.stdout)["gait"] == "pronk"
        assert time.process_time() - t0 < 10
    same = gm.simulate("horse", 1.5, t_end=100, window=50, init=math.fmod(1e17, 2 * math.pi))
    big = gm.simulate("horse", 1.5, t_end=100, window=50, init=1e17)
    for a, b in zip(same.touchdowns, big.touchdowns, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(same.theta, big.theta)


def test_demo_runs_shorter_than_its_default_window(tmp_path):
    r = cli("demo", "--t-end", "10", "--out", tmp_path / "d")
    assert r.exit_code == 0, r.output
    assert "window" not in r.stderr
    assert (tmp_path / "d" / "summary.json").exists()


def test_a_plot_without_a_suffix_is_a_png_and_named_so(tmp_path):
    r = cli("simulate", "--t-end", 100, "--window", 50, "--plot", tmp_path / "f", "--json")
    assert r.exit_code == 0, r.output
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"
    assert json.loads(r.stdout)["plot"] == str(tmp_path / "f.png")
    # Printed on one line as given, however long, markup-like brackets kept.
    d = tmp_path / ("a-long-folder-name-" * 6) / "[bold]x"
    d.mkdir(parents=True)
    r = cli("simulate", "--t-end", 100, "--window", 50, "--plot", d / "g")
    assert f"footfall diagram: {d / 'g.png'}\n" in r.stdout
    assert (d / "g.png").exists() and not (d / "g").exists()


def test_a_failed_plot_keeps_the_json_and_leaves_no_partial_file(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    def disk_full(self, fname, *args, **kwargs):
        with open(fname, "wb") as f:
            f.write(b"half a figure")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", disk_full)
    r = cli("simulate", "--t-end", 100, "--window", 50, "--plot", tmp_path / "f.png", "--json")
    # A fault of the machine while writing: exit 74 naming the path, nothing partial.
    assert r.exit_code == 74, r.stderr
    assert json.loads(r.stdout)["gait"] == "trot"
    assert (
        r.stderr == f"error: could not write {str(tmp_path / 'f.png')!r}: No space left on device\n"
    )
    assert list(tmp_path.iterdir()) == []


def test_internal_errors_and_missing_extras_have_their_exit_codes(monkeypatch):
    import sys

    from gaitmodes.checks import MissingExtra

    module = sys.modules["gaitmodes.simulation"]

    def bug(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(module, "simulate", bug)
    r = cli("simulate", "--t-end", 10)
    assert r.exit_code == 70
    assert r.stderr.startswith("internal error: ZeroDivisionError: 'a bug'; please report it at")
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.output

    def missing(*args, **kwargs):
        raise MissingExtra("the robot extra is missing: pip install 'gaitmodes[robot]'")

    monkeypatch.setattr(module, "simulate", missing)
    r = cli("simulate", "--t-end", 10)
    assert r.exit_code == 3
    assert r.stderr == "error: the robot extra is missing: pip install 'gaitmodes[robot]'\n"


def test_a_rust_panic_is_an_internal_error_or_an_interrupt(monkeypatch):
    # pyo3 raises a panic as PanicException, a BaseException, so `except
    # Exception` misses it; one whose cause was a Ctrl-C is an interrupt.
    import sys

    class PanicException(BaseException):
        pass

    module = sys.modules["gaitmodes.simulation"]
    for message, code in [
        ("index out of bounds: the len is 4 but the index is 4", 70),
        (
            "Failed to access NumPy array API capsule: PyErr { type: <class 'KeyboardInterrupt'> }",
            130,
        ),
    ]:

        def panic(*args, message=message, **kwargs):
            raise PanicException(message)

        monkeypatch.setattr(module, "simulate", panic)
        r = cli("simulate", "--t-end", 10)
        assert r.exit_code == code, r.output
        assert r.stderr.count("\n") == 1 and "Traceback" not in r.output
        assert r.stderr.startswith(
            "internal error: PanicException" if code == 70 else "interrupted"
        )


def test_a_wrong_grid_type_is_one_message(tmp_path):
    bad = SPEC.replace("omega = [0.7, 1.5]", "omega = [0.7, 1.5]\nk_B = [1e308, 1e309]")
    r = cli("sweep", spec_file(tmp_path, bad), "--out", tmp_path / "out")
    assert r.exit_code == 2
    line = r.stderr.strip()
    assert line == (
        "error: grid.k_B = [1e+308, inf]: allowed a list of numbers, a list of preset names, "
        "or { start, stop, num } (s.toml, line 6)"
    )
    assert "valid string" not in line and "Linspace" not in line


@pytest.mark.parametrize(
    ("grid", "fragment"),
    [
        # 10^13 runs: refused at once, nothing allocated for them.
        (
            "omega = { start = 0.4, stop = 3.0, num = 100000 }\n"
            "sigma = { start = 0, stop = 1, num = 100000 }\ng = { start = 0, stop = 1, num = 1000 }",
            "error: grid = '2e+13 runs': allowed at most 1e+07 runs without --yes",
        ),
        (
            "omega = { start = 0.4, stop = 3.0, num = 100000 }\n"
            "sigma = { start = 0, stop = 1, num = 101 }",
            "error: grid = '2.02e+07 runs': allowed at most 1e+07 runs without --yes",
        ),
    ],
)
def test_a_huge_sweep_needs_yes(tmp_path, grid, fragment):
    import resource

    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    text = SPEC.replace("omega = [0.7, 1.5]", grid)
    t0 = time.process_time()  # CPU time: planning does not grow with the runs
    r = cli("sweep", spec_file(tmp_path, text), "--out", tmp_path / "out")
    assert time.process_time() - t0 < 10
    assert r.exit_code == 2, r.output
    assert fragment in r.stderr
    assert not (tmp_path / "out").exists()
    # Planning it did not grow with the runs (a few MB at most, not GB).
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 200_000


def test_the_plan_is_printed_up_front(tmp_path):
    r = cli("sweep", spec_file(tmp_path), "--out", tmp_path / "out", "--no-progress")
    assert r.exit_code == 0, r.output
    first = r.stderr.splitlines()[0]
    assert first.startswith("4 runs in 1 chunks, a store of about ")
    assert " on " in first and " cores" in first


def test_an_unreachable_scheduler_is_one_line_within_its_timeout(tmp_path):
    # The wait is the scheduler timeout (5 s), not dask's own (30 s): timed
    # from after dask's import, with room for a loaded machine.
    import distributed  # noqa: F401

    from gaitmodes.sweeps.run import SCHEDULER_TIMEOUT

    t0 = time.perf_counter()
    r = cli(
        "sweep", spec_file(tmp_path), "--out", tmp_path / "out", "--scheduler", "tcp://127.0.0.1:1"
    )
    assert time.perf_counter() - t0 < SCHEDULER_TIMEOUT + 10
    assert r.exit_code == 2
    assert r.stderr.splitlines()[-1].startswith(
        "error: --scheduler = 'tcp://127.0.0.1:1': allowed the address of a running dask scheduler"
    )
    assert not (tmp_path / "out").exists()


def test_a_new_sweep_needs_an_empty_folder(tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "notes.txt").write_text("mine")
    r = cli("sweep", spec_file(tmp_path), "--out", tmp_path / "out")
    assert r.exit_code == 2
    assert "allowed a new or empty folder (or --resume to finish the sweep there)" in r.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["notes.txt"]


def test_omega_in_params_is_a_constant_for_the_whole_sweep(tmp_path):
    text = SPEC.replace("sigma = 0.0", "omega = 1.5").replace(
        "omega = [0.7, 1.5]", "sigma = [0.0, 0.01]"
    )
    r = cli("sweep", spec_file(tmp_path, text), "--out", tmp_path / "out", "--json")
    assert r.exit_code == 0, r.output
    ds = gm.open_sweep(tmp_path / "out")
    one = gm.simulate("horse", 1.5, t_end=100.0, window=50.0, trajectory_id=0, sigma=0.0)
    assert gm.GAITS[int(ds["gait"].values[0, 0])] == one.gait.gait


# ---- The Python API's twins -------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"t_end": "100"}, "t_end = '100': allowed a finite number > 0"),
        ({"t_end": True}, "t_end = True: allowed a finite number > 0"),
        ({"dt": np.bool_(True)}, "dt = np.True_: allowed a finite number > 0"),
        ({"window": "5"}, "window = '5': allowed a finite number > 0"),
        (
            {"init": ["a", "b", "c", "d"]},
            "init = ['a', 'b', 'c', 'd']: allowed a phase or an array",
        ),
        ({"init": True}, "init = True: allowed a name, a phase (a number), or an array"),
        ({"init": [True] * 4}, "init = [True, True, True, True]: allowed a phase or an array"),
        ({"seed": 1.0}, "seed = 1.0: allowed an integer 0 <= seed <= 2**64 - 1"),
        ({"seed": True}, "seed = True: allowed an integer 0 <= seed <= 2**64 - 1"),
        ({"omega": -1.5}, "omega = -1.5: allowed omega >= 0 (a leg frequency)"),
        ({"omega": 628.3185307179587}, "omega = 628.3185307179587: allowed omega <= 50 at dt"),
        ({"dt": 0.25}, "dt = 0.25: allowed dt < 0.25 for method 'euler'"),
        ({"dt": 0.5, "method": "heun", "omega": 0.5}, "dt = 0.5: allowed dt < 0.5 for method"),
        ({"gamma_P": "2"}, "gamma_P = '2': allowed a finite number >= 0"),
        ({"gamma_P": True}, "gamma_P = True: allowed a finite number >= 0"),
        ({"sigma": "0.1"}, "sigma = '0.1': allowed a finite number >= 0"),
        ({"coupling": [["1"] * 3] * 4}, "n (coupling matrix) = [['1', '1', '1'], ['1'"),
        ({"method": 3}, "method = 3: allowed 'euler', 'heun', 'rk4'"),
        ({"trajectory_id": -1}, "trajectory_id = -1: allowed an integer 0 <= trajectory_id"),
        ({"record_every": True}, "record_every = True: allowed an integer >= 1"),
    ],
)
def test_api_refusals(kwargs, message):
    omega = kwargs.pop("omega", 1.5)
    with pytest.raises(ConfigError) as e:
        gm.simulate("horse", omega, **{"t_end": 10.0, "window": 5.0, **kwargs})
    assert message in str(e.value)
    assert str(e.value).startswith(message.split(":")[0].split(" = ")[0])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"threads": -1}, "threads = -1: allowed an integer 0 <= threads <= "),
        ({"threads": 10**6}, "threads = 1000000: allowed an integer 0 <= threads <= "),
        ({"threads": 1.0}, "threads = 1.0: allowed an integer 0 <= threads <= "),
        ({"n": True}, "n = True: allowed an integer 1 <= n <= 2**32"),
        ({"n": 10**12}, "n = 1000000000000: allowed an integer 1 <= n <= 2**32"),
        ({"n": 10**9}, "n = 1000000000: allowed n <= "),
        ({"chunk": 0}, "chunk = 0: allowed an integer >= 1"),
    ],
)
def test_api_ensemble_refusals(kwargs, message):
    with pytest.raises(ConfigError) as e:
        gm.ensemble("horse", 1.5, **{"n": 2, "t_end": 10.0, "window": 5.0, **kwargs})
    assert str(e.value).startswith(message), str(e.value)


def test_api_stance_and_arrays_of_omega():
    # "stance" is one vocabulary for the CLI and the API: every leg at 3π/2.
    a = gm.simulate("horse", 1.5, t_end=50.0, window=20.0, init="stance")
    b = gm.simulate("horse", 1.5, t_end=50.0, window=20.0, init=1.5 * math.pi)
    np.testing.assert_array_equal(a.theta, b.theta)
    assert "stance" in gm.simulate.__globals__["INITS"]
    # One ω per trajectory as a NumPy array, like a list.
    e1 = gm.ensemble("horse", np.array([0.7, 1.5]), n=2, t_end=50.0, window=20.0)
    e2 = gm.ensemble("horse", [0.7, 1.5], n=2, t_end=50.0, window=20.0)
    np.testing.assert_array_equal(e1.raw["state"], e2.raw["state"])
    assert e1.schedules[1] == gm.Schedule.constant(1.5)


def test_api_sweep_refusals(tmp_path):
    with pytest.raises(ConfigError, match=r"^workers = -2: allowed an integer 1 <= workers"):
        gm.sweep(SPEC, tmp_path / "a", workers=-2)
    with pytest.raises(ConfigError, match=r"^scheduler = 'localhost': allowed an address"):
        gm.sweep(SPEC, tmp_path / "a", scheduler="localhost")
    with pytest.raises(ConfigError, match=r"^out = .*: allowed a folder that holds a sweep"):
        gm.sweep(SPEC, tmp_path / "a", resume=True)
    assert not (tmp_path / "a").exists()
    big = SPEC.replace(
        "omega = [0.7, 1.5]",
        "omega = { start = 0.4, stop = 3, num = 100000 }\n"
        "sigma = { start = 0, stop = 1, num = 101 }",
    )
    with pytest.raises(ConfigError, match=r"allowed at most 1e\+07 runs without --yes"):
        gm.sweep(big, tmp_path / "a")
    cost = gm.sweeps.plan(gm.load_spec(big))
    assert cost["n_runs"] == 2 * 100000 * 101
