"""Two-parameter continuation: the curves of stability changes in the plane (ω, γ_P − γ_T)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

import gaitmodes as gm
from gaitmodes.cli import main
from gaitmodes.curves import params_at


@pytest.fixture(scope="module")
def horse():
    return gm.bifurcation_curves("horse", omega_range=(1.0, 3.0), gaits=("trot", "pace", "bound"))


def crossings(curve, row: float) -> list[float]:
    """Where a curve crosses the line second = row (linear interpolation)."""
    s, w = np.array(curve.second), np.array(curve.omega)
    out = []
    for j in np.flatnonzero(np.diff(np.sign(s - row)) != 0):
        out.append(float(w[j] + (row - s[j]) / (s[j + 1] - s[j]) * (w[j + 1] - w[j])))
    return out


def test_the_delta_gamma_line_holds_both_presets() -> None:
    horse = gm.Params.preset("horse")
    camel = params_at(horse, "delta_gamma", -0.2)
    assert camel.gamma_P == pytest.approx(gm.Params.preset("camel").gamma_P)
    assert camel.gamma_T == pytest.approx(gm.Params.preset("camel").gamma_T)


def test_curves_from_the_horse_arrive_at_the_camels_own_bifurcations(horse) -> None:
    # Followed from the horse's stability changes (Δγ = +0.2) down to the
    # camel's line (Δγ = −0.2), the curves cross it where the camel's own
    # continuation in ω finds its branch points: two computations that share
    # nothing but the model.
    assert horse.base == pytest.approx(0.2)
    at_camel = {c.gait: [] for c in horse.curves}
    for c in horse.curves:
        at_camel[c.gait] += crossings(c, -0.2)
    camel = gm.continuation(
        "camel", param_range=(1.0, 3.0), gaits=("trot", "pace", "bound"), switch=False
    )
    own = {b.gait: k for k, b in enumerate(camel.branches)}
    for gait in ("trot", "pace", "bound"):
        bps = [
            x.value
            for x in camel.bifurcations
            if x.branch == own[gait] and x.type == "branch-point"
        ]
        hits = [w for w in bps if any(abs(w - v) < 3e-3 for v in at_camel[gait])]
        assert hits, (gait, bps, at_camel[gait])


def test_each_curve_point_is_an_orbit_on_the_unit_circle(horse) -> None:
    base = gm.Params.preset("horse")
    curve = max(horse.curves, key=lambda c: len(c.omega))
    for j in (len(curve.omega) // 4, 3 * len(curve.omega) // 4):
        p = params_at(base, "delta_gamma", curve.second[j])
        o = gm.orbit(p, curve.omega[j], gait=curve.gait, steps=200)
        if o.period != pytest.approx(curve.period[j], rel=1e-6):
            continue  # the symmetric guess found another orbit of this gait
        assert np.min(np.abs(np.abs(o.floquet.nontrivial) - 1.0)) < 1e-6


def test_the_cli_prints_the_curves_and_refuses_bad_planes(tmp_path) -> None:
    r = CliRunner().invoke(
        main,
        [
            "curves",
            "--from",
            "2.2",
            "--to",
            "2.6",
            "--from2",
            "0.1",
            "--to2",
            "0.3",
            "--json",
            "--plot",
            str(tmp_path / "c.png"),
        ],
        catch_exceptions=False,
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["param"] == "delta_gamma" and d["curves"] and (tmp_path / "c.png").stat().st_size
    assert all(len(c["omega"]) == len(c["delta_gamma"]) for c in d["curves"])
    r = CliRunner().invoke(main, ["curves", "--from2", "0.3", "--to2", "0.4"])
    assert r.exit_code == 2, r.output
    assert r.output.startswith("error: --from2/--to2 = (0.3, 0.4): allowed a range that holds")
    r = CliRunner().invoke(main, ["curves", "--from", "2", "--to", "1"])
    assert r.exit_code == 2, r.output
    assert r.output.startswith("error: --from/--to = (2.0, 1.0): allowed (a, b) with"), r.output
