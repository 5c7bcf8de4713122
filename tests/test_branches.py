"""Continuation of periodic orbits: branches, stability windows, bifurcations, against simulation."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
from click.testing import CliRunner

import gaitmodes as gm
from gaitmodes.branches import BIFURCATIONS, LOCATE_TOL, Bifurcation, continuation
from gaitmodes.cli import main


@pytest.fixture(scope="module")
def horse():
    return continuation("horse", param_range=(1.0, 2.8), gaits=("trot", "pace", "bound"))


def stable_span(branch) -> tuple[float, float]:
    v = [p.value for p in branch.points if p.stable]
    return min(v), max(v)


def test_the_horses_branches_and_where_they_are_stable(horse) -> None:
    by = {b.gait: b for b in horse.branches if b.parent is None}
    assert set(by) == {"trot", "pace", "bound"}
    lo, hi = stable_span(by["trot"])
    assert 1.1 < lo < 1.3 and 2.2 < hi < 2.5  # trot, the horse's middle gait
    assert not any(p.stable for p in by["pace"].points)  # the horse never paces
    lo, hi = stable_span(by["bound"])
    assert 1.8 < lo < 2.1  # bistable with the trot: the hysteresis loop
    types = {b.type for b in horse.bifurcations}
    assert types <= set(BIFURCATIONS) and "end" in types
    # The trot loses its stability at a symmetry-breaking branch point.
    trot = [b for b in horse.bifurcations if b.branch == 0 and b.type == "branch-point"]
    assert any(2.2 < b.value < 2.5 for b in trot), trot


def test_the_branch_is_the_orbits_found_one_by_one(horse) -> None:
    trot = next(b for b in horse.branches if b.gait == "trot" and b.parent is None)
    for p in trot.points[:: max(1, len(trot.points) // 4)]:
        o = gm.orbit("horse", p.value, init=p.state, steps=horse.steps)
        assert o.period == pytest.approx(p.period, rel=1e-8)
        assert o.stable == p.stable


def test_simulation_settles_only_on_stable_branches(horse) -> None:
    # At ω = 2.1 both the trot and the bound are stable: random starts find
    # one of them, never the unstable pace.
    ens = gm.ensemble("horse", 2.1, n=16, t_end=2000, window=200, method="rk4", seed=3)
    found = set(ens.labels)
    stable_here = {
        b.gait
        for b in horse.branches
        if b.parent is None and any(p.stable and abs(p.value - 2.1) < 0.05 for p in b.points)
    }
    assert stable_here == {"trot", "bound"}
    assert found <= stable_here | {"fore-hind-unlocked", "irregular"}, found
    assert found & stable_here


def test_the_cli_prints_branches_and_bifurcations(tmp_path) -> None:
    r = CliRunner().invoke(
        main,
        [
            "continue",
            "--preset",
            "camel",
            "--from",
            "1.2",
            "--to",
            "1.8",
            "--json",
            "--plot",
            str(tmp_path / "b.png"),
        ],
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["param"] == "omega" and d["branches"]
    for b in d["branches"]:
        assert b["gait"] in gm.GAITS
        for p in b["points"]:
            assert {
                "omega",
                "period",
                "leading_multiplier",
                "stable",
                "mode_amplitude",
                "load",
            } <= set(p)
    for x in d["bifurcations"]:
        assert x["type"] in BIFURCATIONS and "omega" in x and "branch" in x
    assert (tmp_path / "b.png").stat().st_size > 10_000
    pace = next(b for b in d["branches"] if b["gait"] == "pace")
    assert all(p["stable"] for p in pace["points"])  # the camel paces here
    ds = continuation("camel", param_range=(1.4, 1.6), gaits=("pace",)).to_xarray()
    assert np.all(ds["stable"].values) and ds.attrs["branch_gaits"] == "pace"


def test_bad_input_is_refused() -> None:
    for args, fragment in [
        (["--param", "n"], "error: --param = 'n'"),
        (["--from", "2", "--to", "1"], "error: --from/--to = (2.0, 1.0): allowed"),
        (["--step", "0"], "error: --step = 0.0: allowed"),
    ]:
        r = CliRunner().invoke(main, ["continue", *args])
        assert r.exit_code == 2 and r.stderr.startswith(fragment), r.stderr


def test_a_model_parameter_is_continued_within_its_allowed_range() -> None:
    # γ_P down to (almost) 0: the branch stops at the end of the range or
    # where γ_P would leave [0, ∞), never with a refusal from the model.
    c = continuation("horse", param="gamma_P", param_range=(0.05, 3.0), gaits=("trot",), omega=1.5)
    trot = c.branches[0]
    assert [b.parent for b in c.branches[1:]] == [0] * (len(c.branches) - 1)
    at = min(trot.points, key=lambda p: abs(p.value - 2.0))
    assert abs(at.value - 2.0) < 0.2 and at.stable  # the horse's own trot
    assert all(p.value >= 0 for b in c.branches for p in b.points)
    ends = [b for b in c.bifurcations if b.type == "end" and b.branch == 0]
    assert len(ends) == 2 and all("reason" in b for b in ends)


@pytest.mark.subprocess
def test_ctrl_c_stops_a_continuation_within_a_second() -> None:
    # Stopped once it has computed 3 s of CPU (the branches are being
    # followed on two threads, whatever the machine's load); "within a
    # second" is at most a second of work per core after the signal.
    import os
    import signal
    import subprocess
    import sys
    from pathlib import Path

    from procs import assert_prompt, started, stop, wait_for_cpu

    exe = Path(sys.executable).parent / "gaitmodes"
    with started(
        [exe, "continue", "--preset", "horse"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    ) as p:
        wait_for_cpu(p, 3.0)
        s = stop(p)
    assert s.returncode == 130
    assert_prompt(s, cpu=float(os.cpu_count() or 1))
    # click ends the line the terminal echoed ^C on, then the one line.
    assert s.out == b"" and s.err.decode().strip() == "interrupted"


def test_the_branch_off_the_trots_end_joins_the_bounds_start(horse) -> None:
    # The hysteresis loop's skeleton: the trot loses its stability at a
    # symmetry-breaking branch point near ω = 2.38, the bound gains its own
    # at one near 1.89, and the branch switched to at the first is the
    # unstable branch that ends at the second.
    by = {b.gait: k for k, b in enumerate(horse.branches) if b.parent is None}
    trot_end = next(
        x
        for x in horse.bifurcations
        if x.branch == by["trot"] and x.type == "branch-point" and 2.2 < x.value < 2.5
    )
    k = trot_end.switches_to
    off = horse.branches[k]
    assert off.parent == by["trot"] and off.switched_at == trot_end.value
    assert not any(p.stable for p in off.points[1:-1])
    end = next(x for x in horse.bifurcations if x.branch == k and x.type == "end")
    assert end.joins == by["bound"], end
    bound_start = next(
        x
        for x in horse.bifurcations
        if x.branch == by["bound"] and x.type == "branch-point" and 1.8 < x.value < 2.0
    )
    assert bound_start.switches_to == k  # found once, from both ends
    assert min(p.value for p in off.points) == pytest.approx(bound_start.value, abs=2e-3)
    # Its orbits are orbits (found again one by one) and have lost the
    # trot's left-right symmetry (the one its crossing eigenvector broke).
    mid = off.points[len(off.points) // 2]
    o = gm.orbit("horse", mid.value, init=mid.state, steps=horse.steps)
    assert o.period == pytest.approx(mid.period, rel=1e-8) and not o.stable
    trot = gm.orbit("horse", 2.3, gait="trot", steps=horse.steps)
    assert "left-right, half period" in {s.name for s in trot.symmetries}
    assert "left-right, half period" not in {s.name for s in o.symmetries}


def test_switching_can_be_turned_off() -> None:
    c = continuation("horse", param_range=(2.0, 2.6), gaits=("trot",), switch=False)
    assert [b.parent for b in c.branches] == [None]
    assert all(x.switches_to is None for x in c.bifurcations)
    assert all(x.switch is None for x in c.bifurcations)  # nothing tried, nothing reported
    with pytest.raises(gm.ConfigError, match="switch"):
        continuation("horse", switch="yes")


def test_the_bifurcations_have_converged_in_the_steps() -> None:
    # The default 200 steps a period against 400: rk4's error is 16x
    # smaller at 400, so agreement to 1e-5 means both are within ~1e-5.
    def located(steps: int) -> list[tuple[str, float]]:
        c = continuation(
            "horse", param_range=(2.0, 2.7), gaits=("trot",), steps=steps, switch=False
        )
        assert c.steps == steps
        return [(x.type, x.value) for x in c.bifurcations if x.type != "end"]

    coarse, fine = located(200), located(400)
    assert [k for k, _ in coarse] == [k for k, _ in fine] and len(coarse) >= 2
    for (_, a), (_, b) in zip(coarse, fine, strict=True):
        assert a == pytest.approx(b, abs=1e-5)


def test_a_switch_that_falls_back_onto_its_branch_is_refused(horse) -> None:
    # Hand the switch a crossing whose "tangent" is the new branch's
    # direction: the direction it then tries is the old branch's own, and
    # every correction lands back on the (symmetric) trot. It must not
    # report that as a new branch.
    import importlib

    cm = importlib.import_module("gaitmodes.branches")
    trot = next(b for b in horse.branches if b.gait == "trot" and b.parent is None)
    end = next(
        x
        for x in horse.bifurcations
        if x.branch == 0 and x.type == "branch-point" and 2.2 < x.value < 2.5
    )
    p = min(trot.points, key=lambda q: abs(q.value - end.value))
    fam = cm._Family(gm.Params.preset("horse"), 1.5, "omega", "rk4", horse.steps)
    lift = np.r_[2 * np.pi * np.ones(4), np.zeros(6)]
    x = np.r_[p.state[1:], p.period, p.value]
    # The branch's tangent a little before (a regular point), as the
    # continuation hands it over.
    q = min(trot.points, key=lambda q: abs(q.value - (end.value - 0.03)))
    _, jq = fam.residual(np.r_[q.state[1:], q.period, q.value], lift)
    t = cm._tangent(jq, None)
    good = cm._Crossing("branch-point", x, t, p.value, p.period)
    xq = np.r_[q.state[1:], q.period, q.value]
    good.symmetries = frozenset(s.name for s in cm._symmetries_at(fam, xq, lift)[1])
    got = cm._switch(fam, good, lift, 0.1)
    assert got is not None  # the honest crossing gives a branch
    # The same crossing with the new branch's direction as its "tangent".
    _, jac = fam.residual(x, lift)
    null = np.linalg.svd(jac)[2][-2:]
    a = null @ t
    phi = a[1] * null[0] - a[0] * null[1]
    bad = cm._Crossing("branch-point", x, phi / np.linalg.norm(phi), p.value, p.period)
    bad.symmetries = good.symmetries
    assert cm._switch(fam, bad, lift, 0.1) is None


def _crossing_modulus(w: float, steps: int) -> float:
    """|λ| − 1 of the bound's multiplier nearest the unit circle at ω = w, by gm.orbit alone."""
    o = gm.orbit("horse", w, gait="bound", steps=steps)
    # The bound itself, not the asymmetric branch beside it (subcritical: it
    # exists just below the edge, and Newton may land on it).
    assert {"fore-hind, half period", "diagonal, half period"} <= {s.name for s in o.symmetries}
    m = np.delete(o.multipliers, np.argmin(np.abs(o.multipliers - 1.0)))
    return float(np.abs(m[np.argmin(np.abs(np.abs(m) - 1.0))]) - 1.0)


def test_the_bounds_upper_edge_is_located_where_its_multiplier_reaches_one() -> None:
    # Independent of the bisection: the crossing multiplier's modulus is
    # linear in ω near the edge, and two symmetric bound orbits on each side
    # (found by gm.orbit on their own) put its zero at 4.1541241 from both.
    c = continuation("horse", param_range=(3.5, 4.6), gaits=("bound",), switch=False)
    edge = next(b for b in c.bifurcations if b.type == "branch-point" and 4.0 < b.value < 4.3)
    assert isinstance(edge, Bifurcation) and edge.located and edge.width <= LOCATE_TOL
    assert min(edge.bracket) <= edge.value <= max(edge.bracket)
    for a, b in ((4.154, 4.1541), (4.15415, 4.1542)):
        fa, fb = _crossing_modulus(a, c.steps), _crossing_modulus(b, c.steps)
        assert fa * fb > 0  # both on one side
        assert edge.value == pytest.approx(a - fa * (b - a) / (fb - fa), abs=1e-6)
    d = edge.to_dict()
    assert d["omega"] == edge.value and d["located"] is True and len(d["bracket"]) == 2
    with pytest.deprecated_call():
        assert edge["omega"] == edge.value  # the old dict access, for one release


def test_a_bracket_left_wide_is_reported_as_not_located(monkeypatch) -> None:
    # A Newton correction that fails within 1e-4 of the trot's loss of
    # stability (as one may beside a singular point) stops the bisection
    # there: the edge carries its bracket and says it is not located.
    mod = sys.modules["gaitmodes.branches"]
    first = continuation("horse", param_range=(2.2, 2.5), gaits=("trot",), switch=False)
    w_c = next(b.value for b in first.bifurcations if b.type == "branch-point")
    real = mod._correct

    def failing(fam, guess, t, anchor, lift, hasty=False):
        if not hasty and abs(guess[10] - w_c) < 1e-4:
            return None
        return real(fam, guess, t, anchor, lift, hasty)

    monkeypatch.setattr(mod, "_correct", failing)
    c = continuation("horse", param_range=(2.2, 2.5), gaits=("trot",), switch=False)
    edge = next(b for b in c.bifurcations if b.type == "branch-point")
    assert not edge.located and edge.width > LOCATE_TOL
    lo, hi = sorted(edge.bracket)
    assert lo <= w_c <= hi and hi - lo < 1e-3
    assert edge.to_dict()["located"] is False
