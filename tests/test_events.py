"""analyse_events on footfall patterns at its edges: a leg that never lands,
a leg that lifts off the instant it lands, stride periods that differ by
less than a thousandth, and a limb phase whose sides straddle 0 (found by mutation testing: each test here failed on a
mutant that the rest of the suite let through). The expected numbers follow
from the event times written in each test."""

import math

import numpy as np
import pytest

from gaitmodes.gait import analyse_events, limb_phase


def trot_events(period=2.0, duty=0.6, strides=40):
    lags = [0.0, 0.5, 0.5, 0.0]
    td = [period * (np.arange(strides) + lag) for lag in lags]
    return td, [x + duty * period for x in td]


def test_a_leg_that_never_lands_leaves_the_others_measured():
    td, lo = trot_events()
    td[1], lo[1] = np.array([]), np.array([])  # RF held up for the whole window
    g = analyse_events(td, lo, (0.0, 80.0))
    assert g.gait == "irregular"
    assert math.isnan(g.phase_lag[1]) and g.lock[1] == 0.0
    # LH half a stride behind LF, RH with it: measured after the missing leg.
    assert g.phase_lag[2] == pytest.approx(0.5, abs=1e-12)
    assert g.phase_lag[3] == pytest.approx(0.0, abs=1e-12)
    assert g.lock[2] == pytest.approx(1.0) and g.lock[3] == pytest.approx(1.0)
    assert g.n_touchdowns == (40, 0, 40, 40)


def test_a_leg_that_lifts_off_as_it_lands_is_in_stance_all_stride():
    # Each lift-off at the instant of the next touchdown: no swing at all, so
    # the stance of a stride runs from one touchdown to the next (duty 1).
    td, lo = trot_events()
    lo[0] = td[0].copy()
    g = analyse_events(td, lo, (0.0, 80.0))
    assert g.duty_factor[0] == pytest.approx(1.0, abs=1e-12)
    assert g.duty_factor[1:] == pytest.approx((0.6, 0.6, 0.6), abs=1e-12)


def test_period_tol_reaches_the_classifier():
    # Footfalls jittered by 1 % of a stride: the legs' mean stride periods
    # differ by about 1e-4 of a stride, far inside the default 5 % and
    # outside a tolerance of 1e-7.
    td, lo = trot_events()
    rng = np.random.default_rng(0)
    td = [x + rng.normal(0.0, 0.02, x.size) for x in td]
    lo = [x + 1.2 for x in td]
    window = (-1.0, 81.0)
    g = analyse_events(td, lo, window)
    spread = (max(g.stride_periods) - min(g.stride_periods)) / g.stride_period
    assert 1e-6 < spread < 1e-2
    assert g.gait == "trot"
    assert analyse_events(td, lo, window, period_tol=1e-7).gait == "irregular"
    assert analyse_events(td, lo, window, period_tol=spread * 1.01).gait == "trot"
    assert analyse_events(td, lo, window, period_tol=spread * 0.99).gait == "irregular"


def test_limb_phase_is_the_circular_midpoint_across_zero():
    # Sides 0.95 and 0.15 (left, right) or 0.15 and 0.95: the nearer way
    # round their midpoint is 0.05, not 0.55 and not 1.05.
    assert limb_phase([0.0, 0.5, 0.05, 0.35]) == pytest.approx(0.05, abs=1e-12)
    assert limb_phase([0.0, 0.5, 0.85, 0.55]) == pytest.approx(0.05, abs=1e-12)
