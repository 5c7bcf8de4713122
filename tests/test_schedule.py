"""ω(t) schedules: knots, interpolation, the paper's sweep, conversions, errors."""

import math

import numpy as np
import pytest

import gaitmodes as gm
from gaitmodes import ConfigError
from gaitmodes.schedule import Schedule, as_schedule


def test_interpolation_is_piecewise_linear_and_constant_outside():
    s = Schedule([(1.0, 0.5), (3.0, 2.5), (4.0, 2.0)])
    t = np.array([-5.0, 1.0, 2.0, 2.5, 3.0, 3.5, 4.0, 9.0])
    np.testing.assert_allclose(s(t), [0.5, 0.5, 1.5, 2.0, 2.5, 2.25, 2.0, 2.0], rtol=1e-15)
    assert s.times.tolist() == [1.0, 3.0, 4.0] and s.values.tolist() == [0.5, 2.5, 2.0]
    assert s.max() == 2.5 and not s.is_constant


def test_the_papers_sweep():
    # ω = 0.35 + 0.0001 t up to 3.0 at t = 26500, then 5.65 - 0.0001 t back
    # to 0.35 at t = 53000 (the paper, Fig. 1i).
    s = Schedule.up_down(0.35, 3.0, rate=1e-4)
    assert s.knots == ((0.0, 0.35), (26500.0, 3.0), (53000.0, 0.35))
    t = np.array([0.0, 10_000.0, 26_500.0, 40_000.0, 53_000.0])
    want = np.where(t < 26500, 0.35 + 1e-4 * t, 5.65 - 1e-4 * t)
    np.testing.assert_allclose(s(t), want, atol=1e-12)
    shifted = Schedule.up_down(0.5, 1.5, rate=0.01, t0=10.0)
    assert shifted.knots == ((10.0, 0.5), (110.0, 1.5), (210.0, 0.5))
    with pytest.raises(ConfigError, match=r"^rate = 0.0: must be a finite number > 0$"):
        Schedule.up_down(rate=0.0)
    with pytest.raises(ConfigError, match=r"^rate = inf: must be a finite number > 0$"):
        Schedule.up_down(rate=math.inf)
    with pytest.raises(ConfigError, match=r"^omega_max = 0.3: must be > omega_min = 0.35$"):
        Schedule.up_down(0.35, 0.3)


def test_constant_and_ramp():
    c = Schedule.constant(1.5)
    assert c.knots == ((0.0, 1.5),) and c.is_constant and c(123.0) == 1.5
    assert c.to_json() == 1.5 and repr(c) == "Schedule.constant(1.5)"
    r = Schedule.ramp(10.0, 1.0, 20.0, 2.0)
    assert r.knots == ((10.0, 1.0), (20.0, 2.0))
    assert (r(0.0), r(15.0), r(30.0)) == (1.0, 1.5, 2.0)
    assert r.to_json() == [[10.0, 1.0], [20.0, 2.0]]
    assert repr(r) == "Schedule([(10.0, 1.0), (20.0, 2.0)])"
    # Two knots of one value are constant too.
    assert Schedule([(0.0, 2.0), (5.0, 2.0)]).is_constant


def test_equality_and_hash_follow_the_knots():
    a = Schedule([(0, 1), (1, 2)])
    b = Schedule([(0.0, 1.0), (1.0, 2.0)])
    c = Schedule([(0.0, 1.0), (1.0, 2.5)])
    assert a == b and hash(a) == hash(b)
    assert a != c and len({a, b, c}) == 2
    assert a != ((0.0, 1.0), (1.0, 2.0))
    # The hash is that of the knots (a constant hash would also be valid, and
    # would make every set or dict of schedules a list).
    assert hash(a) == hash(((0.0, 1.0), (1.0, 2.0))) != hash(c)


def test_as_schedule():
    s = Schedule.constant(2.0)
    assert as_schedule(s) is s
    assert as_schedule(1.5) == Schedule.constant(1.5)
    assert as_schedule(np.float32(0.5)) == Schedule.constant(0.5)
    assert as_schedule(3) == Schedule.constant(3.0)
    assert as_schedule([(0, 1.0), (2, 3.0)]) == Schedule([(0.0, 1.0), (2.0, 3.0)])
    with pytest.raises(
        ConfigError,
        match=r"^omega = '0.35 \+ 1e-4 \* t': expressions are not evaluated; give a number or \(t, omega\) knots$",
    ):
        as_schedule("0.35 + 1e-4 * t")
    with pytest.raises(ConfigError, match=r"^omega = inf: must be finite$"):
        as_schedule(math.inf)
    with pytest.raises(ConfigError, match="expected a number or a list of"):
        as_schedule(True)
    with pytest.raises(ConfigError, match="expected a number or a list of"):
        as_schedule([(0.0, 1.0, 2.0)])


@pytest.mark.parametrize(
    ("knots", "match"),
    [
        ([], r"^omega: a schedule needs at least one knot$"),
        (
            [(0.0, 1.0), (0.0, 2.0)],
            r"^omega knot 1: time = 0.0: must be > 0.0 \(knot times strictly increasing\)$",
        ),
        (
            [(0.0, 1.0), (1.0, 2.0), (0.5, 1.0)],
            r"^omega knot 2: time = 0.5: must be > 1.0 \(knot times strictly increasing\)$",
        ),
        ([(math.nan, 1.0)], r"^omega knot 0: time = nan: must be finite$"),
        ([(0.0, 1.0), (1.0, -math.inf)], r"^omega knot 1: omega = -inf: must be finite$"),
        (
            [("a", 1.0)],
            r"^omega = \[\('a', 1.0\)\]: expected a number or a list of \(t, omega\) pairs$",
        ),
    ],
)
def test_bad_knots(knots, match):
    with pytest.raises(ConfigError, match=match):
        Schedule(knots)


def test_the_engine_follows_the_schedule():
    # With n = 0 each leg obeys dθ/dt = ω(t) - g cos θ on its own; with g = 0
    # too, θ(t) = θ0 + ∫ω, exactly the area under the knots (RK4 integrates a
    # piecewise-linear ω exactly when the knots fall on steps).
    s = Schedule([(0.0, 1.0), (2.0, 3.0), (5.0, 0.5)])
    sim = gm.simulate(
        "horse",
        s,
        t_end=6.0,
        dt=0.01,
        method="rk4",
        init=0.0,
        g=0.0,
        coupling=np.zeros((4, 3)),
        record="all",
        window=None,
    )
    area = 0.5 * (1 + 3) * 2 + 0.5 * (3 + 0.5) * 3 + 0.5 * 1
    np.testing.assert_allclose(sim.final_state[:4], area, rtol=1e-12)
    np.testing.assert_allclose(sim.omega, s(sim.t))


def test_up_down_defaults_are_the_papers_and_spans_are_rounded():
    assert Schedule.up_down() == Schedule.up_down(0.35, 3.0, rate=1e-4)
    assert Schedule.up_down().knots[1] == (26500.0, 3.0)
    # A span that is not a whole number is kept to 1e-6.
    assert Schedule.up_down(0.5, 1.5, rate=0.03).knots[1] == (33.333333, 1.5)
    with pytest.raises(ConfigError, match=r"^omega_max = 1.0: must be > omega_min = 1.0$"):
        Schedule.up_down(1.0, 1.0)
