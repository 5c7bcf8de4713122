"""Periodic orbits and their Floquet multipliers (gaitmodes.orbit).

Checked against the equations written out here in NumPy, against scipy's
DOP853 limit cycles (tests/reference.py), against the analytic pronk, against
the engine's own simulations, and by convergence at each method's order.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

import gaitmodes as gm
import reference as ref
from gaitmodes import _engine
from gaitmodes.cli import main
from gaitmodes.gait import GAIT_PATTERNS
from gaitmodes.orbits import SWAPS, ConvergenceError, orbit


def numpy_jacobian(y: np.ndarray, p: dict) -> np.ndarray:
    """∂f/∂y from MODEL.md's equations, by hand."""
    n = ref.COUPLING
    theta, mu = y[:4], y[4:7]
    normal = -p["g"] + n @ mu
    j = np.zeros((10, 10))
    for i in range(4):
        j[i, i] = -normal[i] * np.sin(theta[i])
        j[i, 4:7] = n[i] * np.cos(theta[i])
        j[7:10, i] = n[i] * np.cos(theta[i])
    j[4:7, 7:10] = np.eye(3)
    j[7:10, 4:7] = -np.diag([p["k_P"], p["k_T"], p["k_B"]])
    j[7:10, 7:10] = -np.diag([p["gamma_P"], p["gamma_T"], p["gamma_B"]])
    return j


def engine_jacobian(y: np.ndarray, preset: str, h: float = 1e-4) -> np.ndarray:
    """One Euler step of length h of the variational equations: Φ = I + h·J exactly."""
    p = gm.Params.preset(preset)
    f = _engine.orbit_flow(
        p.row().reshape(1, -1),
        np.asarray(p.coupling, dtype=float).reshape(1, 4, 3),
        1.3,
        y,
        h,
        1,
        method="euler",
    )
    return (f["monodromy"] - np.eye(10)) / h


@pytest.mark.parametrize("preset", ["horse", "camel"])
def test_the_engines_jacobian_is_the_equations(preset: str) -> None:
    rng = np.random.default_rng(3)
    p = ref.params(preset)
    for _ in range(5):
        y = rng.uniform(-3, 3, 10)
        j = engine_jacobian(y, preset)
        np.testing.assert_allclose(j, numpy_jacobian(y, p), atol=1e-9)
        # And central differences of the paper's drift, term by term.
        fd = np.zeros((10, 10))
        for c in range(10):
            e = np.zeros(10)
            e[c] = 1e-6
            fd[:, c] = (ref.paper_drift(y + e, 1.3, p) - ref.paper_drift(y - e, 1.3, p)) / 2e-6
        np.testing.assert_allclose(j, fd, atol=1e-7)


CASES = [
    ("horse", 0.7, "walk"),
    ("horse", 1.5, "trot"),
    ("camel", 1.5, "pace"),
    ("horse", 3.0, "bound"),
]


@pytest.fixture(scope="module")
def orbits() -> dict[tuple[str, float, str], gm.Orbit]:
    return {c: orbit(c[0], c[1], gait=c[2]) for c in CASES}


def implied_symmetries(lags: tuple[float, ...]) -> set[str]:
    """The swaps (with shift 0 or ½) a pattern of lags has: lag[σ(i)] ≡ lag[i] + s."""
    out = set()
    for swap, perm in SWAPS.items():
        for shift, word in ((0.0, "no shift"), (0.5, "half period")):
            d = [(lags[perm[i]] - lags[i] - shift) % 1.0 for i in range(4)]
            if all(min(x, 1 - x) < 1e-6 for x in d):
                out.add(f"{swap}, {word}")
    return out


def test_an_orbits_label_follows_from_its_symmetry(orbits) -> None:
    # Each paper gait's orbit has every symmetry its pattern implies (the
    # walk: left-right with half a period only).
    for (_, _, gait), o in orbits.items():
        assert implied_symmetries(GAIT_PATTERNS[gait]) <= {s.name for s in o.symmetries}, gait
    assert implied_symmetries(GAIT_PATTERNS["walk"]) == {"left-right, half period"}
    # An orbit with no symmetry beside the trot is not called a trot: the
    # camel at 2.3 from the walk's guess (lags 0, 0.526, 0.553, 0.094),
    # both pairs split with the same lead, a transverse gallop by the
    # classifier's rules (with the simulations' tolerance 0.1 it was "trot").
    o = orbit("camel", 2.3, gait="walk", steps=400)
    assert o.symmetries == [] and o.gait == "transverse-gallop", o.phase_lag
    assert gm.classify(o.phase_lag)[0] == "trot"
    assert not {"left-right, half period", "diagonal, no shift"} & {s.name for s in o.symmetries}


@pytest.mark.parametrize("case", CASES)
def test_the_paper_gaits_are_stable_orbits(case, orbits) -> None:
    o = orbits[case]
    assert o.gait == case[2] and o.winding == (1, 1, 1, 1)
    assert o.stable and abs(o.floquet.leading) < 0.95
    # The trivial multiplier, as computed, at rk4's documented steps.
    assert o.trivial_multiplier_error < 1e-8
    assert o.residual < 1e-10 and o.state[0] == 0.0


@pytest.mark.parametrize("case", CASES)
def test_an_orbit_is_scipys_limit_cycle(case, orbits) -> None:
    # DOP853 from the orbit's state: it is periodic, with the same stride
    # period, lags and duty factors.
    o = orbits[case]
    d = ref.orbit(ref.params(case[0]), case[1], o.state, strides=3, rtol=1e-11)
    assert d["periodicity"] < 1e-6
    assert d["stride_period"] == pytest.approx(o.period, rel=1e-7)
    lag = np.array(d["phase_lag"])
    np.testing.assert_allclose(
        np.cos(2 * np.pi * lag), np.cos(2 * np.pi * np.array(o.phase_lag)), atol=1e-4
    )
    np.testing.assert_allclose(d["duty_factor"], o.duty_factor, atol=1e-4)


def test_the_pronk_is_analytic_and_unstable() -> None:
    # Every leg together leaves the body at rest (each column of n sums to
    # zero): θ' = ω − g cos θ, period 2π/√(ω² − g²).
    for omega in (1.5, 3.0):
        o = orbit("horse", omega, gait="pronk")
        assert o.period == pytest.approx(2 * np.pi / math.sqrt(omega**2 - 0.25), rel=1e-10)
        assert max(o.mode_amplitude) < 1e-12 and o.gait == "pronk"
        assert not o.stable and o.decay_rate < 0
        assert {(s.swap, s.shift) for s in o.symmetries} == {
            ("left-right", 0.0),
            ("fore-hind", 0.0),
            ("diagonal", 0.0),
        }


def _rates_in_simulation(o, eps: float, periods: int) -> np.ndarray:
    """Per-period growth of a perturbation along the leading eigenvector, simulated."""
    w, v = np.linalg.eig(_engine_monodromy(o))
    k = int(np.argmax(np.where(np.abs(w - 1) < 1e-6, 0, np.abs(w))))
    assert abs(abs(w[k]) - abs(o.floquet.leading)) < 1e-12
    direction = np.real(v[:, k]) / np.linalg.norm(np.real(v[:, k]))
    dt = o.period / o.steps
    sim = gm.simulate(
        o.params,
        o.omega,
        t_end=periods * o.steps * dt,
        dt=dt,
        method="rk4",
        init=o.state + eps * direction,
        record="all",
        record_every=o.steps,
        window=o.period,
    )
    lift = np.r_[2 * np.pi * np.ones(4), np.zeros(6)]
    rec = sim._ens.raw["records"][0]
    dist = [np.linalg.norm(rec[j] - (o.state + j * lift)) for j in range(periods + 1)]
    return np.array(dist[1:]) / np.array(dist[:-1])


def test_a_perturbed_orbit_returns_at_the_leading_multipliers_rate_in_simulation(orbits) -> None:
    o = orbits[("horse", 1.5, "trot")]
    rates = _rates_in_simulation(o, 1e-5, 6)
    # Real leading multiplier: each period shrinks the distance by it.
    assert np.allclose(rates[1:], abs(o.floquet.leading), rtol=0.02), rates


def test_an_unstable_orbit_is_left_at_its_multipliers_rate() -> None:
    o = orbit("horse", 1.5, gait="pronk")
    rates = _rates_in_simulation(o, 1e-10, 5)
    assert np.allclose(rates[1:], abs(o.floquet.leading), rtol=0.02), rates


def _engine_monodromy(o) -> np.ndarray:
    p = o.params
    f = _engine.orbit_flow(
        p.row().reshape(1, -1),
        np.asarray(p.coupling, dtype=float).reshape(1, 4, 3),
        o.omega,
        o.state,
        o.period,
        o.steps,
        method=o.method,
    )
    return f["monodromy"]


@pytest.mark.parametrize(("method", "order"), [("euler", 1), ("heun", 2), ("rk4", 4)])
def test_the_multipliers_converge_at_the_methods_order(method: str, order: int) -> None:
    exact = orbit("horse", 1.5, gait="trot", steps=8000, tol=1e-12)
    lead = abs(exact.floquet.leading)
    base = {"euler": 2000, "heun": 400, "rk4": 400}[method]
    errs, trivial = [], []
    for steps in (base, 2 * base, 4 * base):
        o = orbit(
            "horse", 1.5, gait="trot", method=method, steps=steps, init=exact.state, tol=1e-12
        )
        errs.append(abs(abs(o.floquet.leading) - lead))
        trivial.append(o.trivial_multiplier_error)
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    # rk4's observed order approaches 4 from below (3.7, 3.8 here: an h^5
    # term still shows at these steps, and below them rounding does).
    slack = 0.5 if method == "rk4" else 0.3
    assert np.all(np.abs(np.log2(ratios) - order) < slack), (errs, ratios)
    # The trivial multiplier does not shrink at the method's order: it is 1
    # to rounding for every method and step. Newton solves for the period of
    # the discrete map itself, and a one-step method's map is the time-h flow
    # of a modified vector field to every order in h (backward error
    # analysis), whose periodic orbit has an exact multiplier 1. What does
    # converge at the method's order is the rest of the spectrum (above).
    assert max(trivial) < 1e-9, trivial
    if method != "rk4":
        assert max(trivial) < 1e-3 * min(errs), (trivial, errs)


EXPECTED_SYMMETRY = {
    "walk": {("left-right", 0.5)},
    "trot": {("left-right", 0.5), ("fore-hind", 0.5), ("diagonal", 0.0)},
    "pace": {("left-right", 0.5), ("fore-hind", 0.0), ("diagonal", 0.5)},
    "bound": {("left-right", 0.0), ("fore-hind", 0.5), ("diagonal", 0.5)},
}


@pytest.mark.parametrize("case", CASES)
def test_each_orbit_has_its_gaits_symmetry(case, orbits) -> None:
    o = orbits[case]
    assert {(s.swap, s.shift) for s in o.symmetries} == EXPECTED_SYMMETRY[case[2]]
    for s in o.symmetries:
        both = sorted(s.keeps + s.breaks, key=lambda z: (round(abs(z), 9), z.imag))
        mine = sorted(o.multipliers, key=lambda z: (round(abs(z), 9), z.imag))
        np.testing.assert_allclose(np.abs(both), np.abs(mine), atol=1e-8)
        # The trivial multiplier (a shift along the orbit) keeps every symmetry.
        assert min(abs(z - 1) for z in s.keeps) < 1e-8
    # Checked on the orbit itself: the swapped legs' phases, a shift apart.
    t = o.samples
    half = o.steps // 2
    if case[2] == "trot":
        np.testing.assert_allclose(np.cos(t[half:, 1]), np.cos(t[: half + 1, 0]), atol=1e-9)
        np.testing.assert_allclose(t[half:, 5], -t[: half + 1, 5], atol=1e-9)  # μ_T flips


def test_load_is_the_time_mean_of_the_springs(orbits) -> None:
    o = orbits[("horse", 1.5, "trot")]
    s = o.samples[:-1]
    normal = -0.5 + s[:, 4:7] @ ref.COUPLING.T
    r2 = np.cos(s[:, :4]) ** 2 + (normal - np.sin(s[:, :4])) ** 2
    assert o.load == pytest.approx((r2.sum(axis=1) / 2).mean(), rel=1e-12)
    assert o.load_per_stride == pytest.approx(o.load * o.period)
    ds = o.to_xarray()
    assert ds["theta"].shape == (o.steps + 1, 4) and ds.attrs["gait"] == "trot"


def cli(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def test_the_cli_prints_an_orbit_and_exits_by_the_brief() -> None:
    r = cli("orbit", "--preset", "horse", "--omega", 1.5, "--gait", "trot", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    for key in (
        "gait",
        "period",
        "multipliers",
        "leading_multiplier",
        "trivial_multiplier_error",
        "stable",
        "symmetry",
        "phase_lag",
        "duty_factor",
        "load",
    ):
        assert key in d, key
    assert d["gait"] == "trot" and d["stable"] is True and len(d["multipliers"]) == 10
    assert all(len(z) == 2 for z in d["multipliers"])
    # An unstable orbit is a result; no orbit is a numerical failure; bad input is 2.
    assert cli("orbit", "--gait", "pronk", "--json").exit_code == 0
    r = cli("orbit", "--omega", 0.2)
    assert r.exit_code == 1 and r.stderr.startswith("error: no periodic orbit at omega = 0.2")
    assert r.stderr.count("\n") == 1
    # A tiny ω: the legs stop, and the search gives up at once (no hang).
    import time

    t0 = time.process_time()  # CPU time: a loaded machine does not stretch it
    r = cli("orbit", "--omega", "1e-300")
    assert r.exit_code == 1 and "the legs stop" in r.stderr and time.process_time() - t0 < 5
    for args, fragment in [
        (["--steps", "1000000"], "error: --steps = 1000000: allowed"),
        (["--omega", "-1"], "error: --omega = -1.0: allowed"),
        (["--gait", "gallop"], "error: --gait = 'gallop'"),
        (["--steps", "2"], "error: --steps = 2: allowed"),
        (["--method", "rk5"], "error: --method = 'rk5'"),
    ]:
        r = cli("orbit", *args)
        assert r.exit_code == 2 and r.stderr.startswith(fragment), r.stderr


def test_no_orbit_is_a_status_and_raises_only_when_asked() -> None:
    o = orbit("horse", 0.2)
    assert (o.status, o.success, o.gait) == ("no-convergence", False, "failed")
    assert "the legs stop" in o.message
    assert np.isnan(o.period) and np.isnan(o.load) and len(o.multipliers) == 0
    with pytest.raises(ConvergenceError, match="the legs stop"):
        o.floquet  # noqa: B018 (no multipliers to read)
    d = o.to_dict()
    assert (d["status"], d["success"], d["omega"]) == ("no-convergence", False, 0.2)
    assert "multipliers" not in d
    with pytest.raises(ConvergenceError, match="the legs stop"):
        orbit("horse", 0.2, throw=True)
    found = orbit("horse", 1.5, gait="trot", steps=200)
    assert (found.status, found.success) == ("ok", True)
    assert found.message.startswith("Newton's iteration converged in")
    assert found.to_dict()["status"] == "ok"


def test_the_lasting_state_near_2_2_is_quasi_periodic() -> None:
    # The fore pair in phase, the hind pair alternating, each at its own
    # frequency: a 2-torus. Evidence: a rotation number of the hind legs
    # against the fore legs of about 0.766 (no small-denominator ratio), the
    # section θ_LF ≡ 0 met at ever new values of the LH−LF offset (no cycle),
    # and the forelegs locked together throughout.
    ens = gm.ensemble("horse", 2.2, n=16, t_end=2000, window=200, method="rk4", seed=3)
    j = list(ens.labels).index("fore-hind-unlocked")
    sim = gm.simulate(
        "horse",
        2.2,
        t_end=6000,
        dt=0.01,
        method="rk4",
        init=ens.raw["state"][j],
        record="all",
        record_every=2,
        window=5000,
    )
    th = sim.theta_unwrapped
    d = th[-1] - th[len(th) // 6]
    rho = d[2] / d[0]
    assert 0.76 < rho < 0.772 and abs(d[1] / d[0] - 1) < 1e-4 and abs(d[3] / d[2] - 1) < 1e-4
    lf = np.floor(th[:, 0] / (2 * np.pi))
    at = np.flatnonzero(lf[1:] > lf[:-1])[200:]
    offset = np.mod(th[at, 2] - th[at, 0], 2 * np.pi) / (2 * np.pi)
    assert len(np.unique(np.round(offset, 3))) > 0.3 * len(offset)  # no cycle: a curve
    fore = np.mod(th[at, 1] - th[at, 0] + np.pi, 2 * np.pi) - np.pi
    assert np.abs(fore).max() < 0.1  # the forelegs stay together
    assert sim.gait.gait == "fore-hind-unlocked"
    # It is none of the branches of winding (1, 1, 1, 1): they give 1.
    assert abs(rho - 1) > 0.2


@pytest.mark.parametrize(("omega", "gait"), [(1.5, "trot"), (3.0, "pace"), (0.5, "bound")])
def test_multiple_shooting_finds_the_same_orbit(omega: float, gait: str) -> None:
    # A stable trot, an unstable pace, and a bound whose leading multiplier
    # is about 1e6: the same period and leading multipliers either way.
    one = gm.orbit("horse", omega, gait=gait)
    ten = gm.orbit("horse", omega, gait=gait, segments=10)
    assert ten.segments == 10 and ten.gait == one.gait == gait
    assert ten.period == pytest.approx(one.period, rel=1e-10)
    assert np.abs(ten.multipliers[:3]) == pytest.approx(np.abs(one.multipliers[:3]), rel=1e-7)
    assert [s.name for s in ten.symmetries] == [s.name for s in one.symmetries]
    assert ten.trivial_multiplier_error < 1e-12
    if gait == "bound":
        assert abs(one.floquet.leading) > 1e5  # strongly unstable
        # The segments keep the trivial multiplier's check 10x closer to 1.
        assert ten.trivial_multiplier_error < one.trivial_multiplier_error / 10


def test_a_long_orbits_small_multipliers_come_from_the_segments() -> None:
    # The walk near ω = 0.37 has a period of 62: its body modes decay by
    # ~1e-56 a period, far below the rounding of the product's largest
    # multiplier. The product of all multipliers is det M, which equals the
    # product of the segments' determinants (each well-conditioned).
    from gaitmodes.orbits import Flow

    def log_det(o, s: int) -> float:
        m = Flow(o.params, o.omega, "rk4", o.steps // s)
        per = o.steps // s
        return sum(
            math.log(abs(np.linalg.det(m.flow(o.samples[j * per], o.period / s)["monodromy"])))
            for j in range(s)
        )

    eight = gm.orbit("horse", 0.37, gait="walk", segments=8)
    twenty = gm.orbit("horse", 0.37, gait="walk", segments=20)
    truth = log_det(twenty, 20)
    assert np.log(np.abs(eight.multipliers)).sum() == pytest.approx(truth, rel=1e-9)
    assert np.log(np.abs(twenty.multipliers)).sum() == pytest.approx(truth, rel=1e-9)
    smallest = np.sort(np.abs(eight.multipliers))[:4]
    assert smallest == pytest.approx(np.sort(np.abs(twenty.multipliers))[:4], rel=1e-6)
    assert smallest[0] < 1e-50
    # One shot forms the product: its small multipliers are rounding (~1e-18).
    one = gm.orbit("horse", 0.37, gait="walk")
    assert abs(np.log(np.abs(one.multipliers)).sum() - truth) > 100
    assert np.sort(np.abs(one.multipliers))[0] > 1e-20


def test_the_product_eigenvalues_are_the_products() -> None:
    from gaitmodes.orbits import product_eigvals

    rng = np.random.default_rng(5)
    blocks = [np.eye(6) + 0.3 * rng.standard_normal((6, 6)) for _ in range(5)]
    prod = blocks[4] @ blocks[3] @ blocks[2] @ blocks[1] @ blocks[0]
    want = np.linalg.eigvals(prod)
    got = product_eigvals(blocks)
    assert len(got) == 6
    for z in want:
        assert np.min(np.abs(got - z)) < 1e-10 * max(1.0, abs(z))


def test_segments_are_refused_when_they_do_not_divide_the_steps() -> None:
    with pytest.raises(gm.ConfigError, match=r"^steps = 1000: allowed a multiple of segments = 7"):
        gm.orbit("horse", 1.5, gait="trot", segments=7)
    with pytest.raises(gm.ConfigError, match=r"^segments = 0"):
        gm.orbit("horse", 1.5, gait="trot", segments=0)
    r = CliRunner().invoke(
        main, ["orbit", "--gait", "trot", "--segments", "8", "--json"], catch_exceptions=False
    )
    assert r.exit_code == 0 and json.loads(r.output)["segments"] == 8


def test_multipliers_sort_once_and_name_the_crossing_on_synthetic_values() -> None:
    from gaitmodes.orbits import Multipliers

    # Sorted by decreasing modulus, ties in their order; the trivial one nearest 1.
    m = Multipliers.of([0.2, 1.0 + 1e-9, -0.5, 0.5j])
    assert list(m.values) == [1.0 + 1e-9, -0.5, 0.5j, 0.2]
    assert m.trivial_index == 0 and m.trivial_error == pytest.approx(1e-9)
    assert m.leading == -0.5 and m.stable and m.unstable_count == 0
    # Through +1: a real multiplier beside the trivial one.
    plus = Multipliers.of([1.0, 1.001, 0.3])
    assert plus.crossing == "+1" and plus.unstable_count == 1 and not plus.stable
    # Through −1.
    assert Multipliers.of([1.0, -1.0002, 0.1]).crossing == "period-doubling"
    # A complex pair with a negative real part is a torus, not a period doubling.
    pair = Multipliers.of([1.0, -0.6 + 0.8j, -0.6 - 0.8j, 0.1])
    assert pair.crossing == "torus" and abs(pair.critical) == pytest.approx(1.0)
    assert pair.critical.real < 0


def test_an_orbit_and_a_branch_point_share_one_multipliers_value() -> None:
    o = gm.orbit("horse", 1.5, gait="trot", steps=200)
    c = gm.continuation("horse", param_range=(1.45, 1.55), gaits=("trot",), switch=False, steps=200)
    p = min(c.branches[0].points, key=lambda q: abs(q.value - 1.5))
    assert type(o.floquet) is type(p.floquet)
    q = gm.orbit("horse", p.value, init=p.state, steps=200)
    np.testing.assert_allclose(np.abs(q.floquet.values), np.abs(p.floquet.values), atol=1e-7)
    assert q.floquet.leading == pytest.approx(p.floquet.leading, abs=1e-7)
    with pytest.deprecated_call():
        assert o.leading_multiplier == o.floquet.leading
    with pytest.deprecated_call():
        assert p.leading == p.floquet.leading


def test_an_orbits_mode_amplitude_is_half_the_range_of_its_own_samples() -> None:
    # Against the orbit re-integrated independently (scipy's adaptive DOP853
    # on the reference drift over one period from its state, densely
    # sampled), not against the orbit's own arrays.
    from scipy.integrate import solve_ivp

    o = orbit("horse", 0.7, gait="walk", steps=400)
    p = ref.params("horse")
    sol = solve_ivp(
        lambda t, y: ref.drift(y, 0.7, p),
        (0.0, o.period),
        o.state,
        method="DOP853",
        rtol=1e-11,
        atol=1e-11,
        dense_output=True,
    )
    mu = sol.sol(np.linspace(0.0, o.period, 20001))[4:7].T
    want = (mu.max(axis=0) - mu.min(axis=0)) / 2
    assert min(want) > 1e-3  # the walk moves every mode
    np.testing.assert_allclose(o.mode_amplitude, want, rtol=2e-3)
    # The samples span one period: the end is the start, up to the winding.
    s = o.samples
    np.testing.assert_allclose(s[-1, 4:], s[0, 4:], atol=1e-8)
    np.testing.assert_allclose(s[-1, :4] - s[0, :4], 2 * np.pi * np.ones(4), atol=1e-8)


def test_the_torus_comes_in_two_mirror_forms() -> None:
    # Fore pair in phase with the hind pair alternating, and its fore-hind
    # mirror image: both among random starts at ω = 2.1, with reciprocal
    # rotation numbers (docs/stability.md).
    ens = gm.ensemble("horse", 2.1, n=64, t_end=2000, window=200, method="rk4", seed=3)
    rho: dict[str, list[float]] = {"fore": [], "hind": []}
    for g in ens.gaits:
        if g.gait != "fore-hind-unlocked":
            continue
        fore, hind = g.pairs["fore"]["lag"] % 1.0, g.pairs["hind"]["lag"] % 1.0
        in_phase = "fore" if min(fore, 1 - fore) < 0.05 else "hind"
        other = hind if in_phase == "fore" else fore
        assert abs(other - 0.5) < 0.05  # the other pair alternates
        sp = g.stride_periods
        rho[in_phase].append((sp[0] + sp[1]) / (sp[2] + sp[3]))
    assert rho["fore"] and rho["hind"], rho
    a, b = np.mean(rho["fore"]), np.mean(rho["hind"])
    assert 0.74 < a < 0.78 and abs(a * b - 1.0) < 2e-3, (a, b)
