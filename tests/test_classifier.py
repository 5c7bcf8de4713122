"""The gait classifier: its symmetries near every class boundary, and every
threshold just inside and just outside, with default and other tolerances.

Where a test uses a default tolerance it types in the documented value
(docs/gait.md: tol = 0.1, lock_min = 0.9, period_tol = 5 %), never the
package's constant.
"""

import itertools
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import gaitmodes as gm
from gaitmodes.gait import (
    analyse_events,
    classify,
    classify_batch,
    gait_along,
    limb_phase,
    summarise,
)

GAITS_WITH_LAGS = {
    "walk",
    "trot",
    "pace",
    "bound",
    "half-bound",
    "pronk",
    "transverse-gallop",
    "rotary-gallop",
}

# Renaming the legs. New leg k is old leg PERM[k] (legs LF, RF, LH, RH).
LEFT_RIGHT = [1, 0, 3, 2]
FORE_HIND = [2, 3, 0, 1]
DIAGONAL = [3, 2, 1, 0]  # both swaps: LF <-> RH, RF <-> LH


def renamed(lags, perm):
    """The lags of the same footfalls after renaming the legs, again behind the new LF."""
    x = [lags[j] for j in perm]
    return [(v - x[0]) % 1.0 for v in x]


def mirrored(label):
    """A walk's sequence read in the fore-hind mirror: lateral <-> diagonal."""
    gait, seq = label
    return gait, {"lateral": "diagonal", "diagonal": "lateral", None: None}[seq]


MOVES = np.array(
    [np.eye(4)[k] * d for k in range(4) for d in (-1.0, 1.0)]
    + [signs for signs in itertools.product((-1.0, 1.0), repeat=4)]
)
"""Each lag alone either way, and all four together in every combination of directions."""


def decisive(lags, tol):
    """Whether the label stays put when the lags move by 1e-9 (off a tie), by
    every move of :data:`MOVES`.

    The moved rows go to the classifier in one batch (``classify`` is one row
    of ``classify_batch``): a filter of cases, not the property under test.
    """
    rows = np.mod(np.asarray(lags, dtype=float) + 1e-9 * MOVES, 1.0)
    codes, seqs = classify_batch(np.vstack([np.asarray(lags, dtype=float), rows]), tol=tol)
    return bool((codes == codes[0]).all() and (seqs == seqs[0]).all())


def near(t):
    # An offset near a boundary of the classes for tolerance t (or near the
    # middle of a class), moved by up to 0.03 of a stride.
    centres = st.sampled_from([0.0, t, -t, 0.5, 0.5 + t, 0.5 - t, 0.25, 0.75])
    return st.builds(lambda c, d: (c + d) % 1.0, centres, st.floats(-0.03, 0.03))


@st.composite
def footfalls(draw):
    # Lags built from the offsets the classifier decides on: the fore pair's
    # f, the hind pair's h and LF-to-LH q, all near boundaries, and an
    # arbitrary phase c for LF.
    tol = draw(st.sampled_from([0.05, 0.1, 0.2]) | st.floats(0.02, 0.24))
    f, h, q = draw(near(tol)), draw(near(tol)), draw(near(tol))
    c = draw(st.floats(0.0, 1.0, exclude_max=True))
    lags = [c, c + f, c + q, c + q + h]
    return [x % 1.0 for x in lags], tol


@settings(max_examples=300, deadline=None)
@given(footfalls(), st.floats(-10.0, 10.0))
def test_a_time_shift_changes_no_label(case, shift):
    # The footfalls all later by the same fraction of a stride: the same gait.
    lags, tol = case
    assume(decisive(lags, tol))
    shifted = [(x + shift) % 1.0 for x in lags]
    assert classify(shifted, tol=tol) == classify(lags, tol=tol)


@settings(max_examples=300, deadline=None)
@given(footfalls())
def test_the_left_right_swap_keeps_the_label(case):
    lags, tol = case
    assume(decisive(lags, tol))
    assert classify(renamed(lags, LEFT_RIGHT), tol=tol) == classify(lags, tol=tol)


@settings(max_examples=300, deadline=None)
@given(footfalls())
def test_the_fore_hind_swap_mirrors_the_walk_sequence(case):
    # A lateral walk (LH -> LF -> RH -> RF) read fore for hind is a diagonal
    # one (LH -> RF -> RH -> LF); every other label stays.
    lags, tol = case
    assume(decisive(lags, tol))
    label = classify(lags, tol=tol)
    assert classify(renamed(lags, FORE_HIND), tol=tol) == mirrored(label)
    assert classify(renamed(lags, DIAGONAL), tol=tol) == mirrored(label)


def test_the_symmetries_hold_over_many_near_boundary_cases():
    # The same three properties over 5000 drawn cases, and the draw reaches
    # every label with lags, on both sides of the boundaries.
    rng = np.random.default_rng(12)
    seen = set()
    for _ in range(5_000):
        tol = rng.choice([0.05, 0.1, 0.2, rng.uniform(0.02, 0.24)])
        centres = [0.0, tol, -tol, 0.5, 0.5 + tol, 0.5 - tol, 0.25, 0.75]
        f, h, q = (rng.choice(centres) + rng.uniform(-0.03, 0.03) for _ in range(3))
        c = rng.uniform()
        lags = [x % 1.0 for x in (c, c + f, c + q, c + q + h)]
        if not decisive(lags, tol):
            continue
        label = classify(lags, tol=tol)
        seen.add(label)
        shift = rng.uniform(-5, 5)
        assert classify([(x + shift) % 1.0 for x in lags], tol=tol) == label
        assert classify(renamed(lags, LEFT_RIGHT), tol=tol) == label
        assert classify(renamed(lags, FORE_HIND), tol=tol) == mirrored(label)
    assert {g for g, _ in seen} == GAITS_WITH_LAGS
    assert ("walk", "lateral") in seen and ("walk", "diagonal") in seen


E = 1e-6  # just inside / just outside


def lags_with(fore=0.5, hind=0.5, lf_to_lh=0.25):
    """Lags with the given fore offset (RF after LF), hind offset (RH after LH)
    and LH after LF."""
    return [0.0, fore % 1.0, lf_to_lh % 1.0, (lf_to_lh + hind) % 1.0]


def call(lags, tol, **kw):
    # tol None: the default, 0.1 as documented.
    return classify(lags, **kw) if tol is None else classify(lags, tol=tol, **kw)


@pytest.mark.parametrize("tol", [None, 0.05, 0.2])
def test_pairs_in_phase_edge(tol):
    t = 0.1 if tol is None else tol
    # Fore pair offset t: in phase (a bound); past it, split (a half-bound).
    assert call(lags_with(fore=t - E, hind=0.0, lf_to_lh=0.5), tol) == ("bound", None)
    assert call(lags_with(fore=t + E, hind=0.0, lf_to_lh=0.5), tol) == ("half-bound", None)
    assert call(lags_with(fore=-t + E, hind=0.0, lf_to_lh=0.5), tol) == ("bound", None)
    assert call(lags_with(fore=-t - E, hind=0.0, lf_to_lh=0.5), tol) == ("half-bound", None)
    # The hind pair, likewise.
    assert call(lags_with(fore=0.0, hind=t - E, lf_to_lh=0.5), tol) == ("bound", None)
    assert call(lags_with(fore=0.0, hind=t + E, lf_to_lh=0.5), tol) == ("half-bound", None)


@pytest.mark.parametrize("tol", [None, 0.05, 0.2])
def test_pairs_alternating_edge(tol):
    t = 0.1 if tol is None else tol
    trot = dict(hind=0.5, lf_to_lh=0.5)
    assert call(lags_with(fore=0.5 + t - E, **trot), tol) == ("trot", None)
    # Split fore pair, alternating hind pair: an asymmetric gait. The fore
    # lead (the leg landing second) is LF past ½, RF before; the hind lead is LH.
    assert call(lags_with(fore=0.5 + t + E, **trot), tol) == ("transverse-gallop", None)
    assert call(lags_with(fore=0.5 - t + E, **trot), tol) == ("trot", None)
    assert call(lags_with(fore=0.5 - t - E, **trot), tol) == ("rotary-gallop", None)
    assert call(lags_with(hind=0.5 + t - E, fore=0.5, lf_to_lh=0.5), tol) == ("trot", None)
    assert call(lags_with(hind=0.5 + t + E, fore=0.5, lf_to_lh=0.5), tol)[0].endswith("gallop")


@pytest.mark.parametrize("tol", [None, 0.05, 0.2])
def test_limb_phase_edges_between_pace_walk_and_trot(tol):
    t = 0.1 if tol is None else tol

    def by_limb(lam):
        # Both pairs exactly alternating; LH lands lam of a stride before LF.
        return call(lags_with(fore=0.5, hind=0.5, lf_to_lh=-lam), tol)

    assert by_limb(t - E) == ("pace", None)
    assert by_limb(t + E) == ("walk", "lateral")
    assert by_limb(0.5 - t - E) == ("walk", "lateral")
    assert by_limb(0.5 - t + E) == ("trot", None)
    assert by_limb(0.5 + t - E) == ("trot", None)
    assert by_limb(0.5 + t + E) == ("walk", "diagonal")
    assert by_limb(1 - t - E) == ("walk", "diagonal")
    assert by_limb(1 - t + E) == ("pace", None)


@pytest.mark.parametrize("tol", [None, 0.05, 0.2])
def test_pronk_bound_edge(tol):
    t = 0.1 if tol is None else tol
    assert call(lags_with(fore=0.0, hind=0.0, lf_to_lh=t - E), tol) == ("pronk", None)
    assert call(lags_with(fore=0.0, hind=0.0, lf_to_lh=t + E), tol) == ("bound", None)
    assert call(lags_with(fore=0.0, hind=0.0, lf_to_lh=-t + E), tol) == ("pronk", None)
    # The fore-hind offset is the midpoint of the two sides' (LF-LH 0, RF-RH 2t-2E).
    assert call(lags_with(fore=0.0, hind=2 * (t - E), lf_to_lh=0.0), tol) == ("half-bound", None)


@pytest.mark.parametrize("lock_min", [None, 0.5, 0.99])
def test_lock_edge(lock_min):
    m = 0.9 if lock_min is None else lock_min
    kw = {} if lock_min is None else {"lock_min": lock_min}
    trot = [0.0, 0.5, 0.5, 0.0]
    assert classify(trot, lock=[1.0, 1.0, m, 1.0], **kw) == ("trot", None)
    assert classify(trot, lock=[1.0, 1.0, m - E, 1.0], **kw) == ("irregular", None)
    assert classify(trot, lock=[m - E, 1.0, 1.0, 1.0], **kw) == ("irregular", None)


@pytest.mark.parametrize("period_tol", [None, 0.01, 0.2])
def test_stride_period_spread_edge(period_tol):
    p = 0.05 if period_tol is None else period_tol
    kw = {} if period_tol is None else {"period_tol": period_tol}
    # Periods (2, 2, 2, 2 + d): spread d over the mean 2 + d/4 equals p at
    # d = 2p / (1 - p/4).
    d = 2 * p / (1 - p / 4)
    trot = [0.0, 0.5, 0.5, 0.0]
    inside = [2.0, 2.0, 2.0, 2.0 + d * (1 - E)]
    outside = [2.0, 2.0, 2.0, 2.0 + d * (1 + E)]
    assert classify(trot, stride_periods=inside, **kw) == ("trot", None)
    assert classify(trot, stride_periods=outside, **kw) == ("irregular", None)


def test_stand_and_irregular_by_stride_periods():
    nan = math.nan
    trot = [0.0, 0.5, 0.5, 0.0]
    assert classify([nan] * 4, stride_periods=[nan] * 4) == ("stand", None)
    assert classify(trot, stride_periods=[2.0, 2.0, nan, 2.0]) == ("irregular", None)
    assert classify([0.0, 0.5, nan, 0.0], stride_periods=[2.0] * 4) == ("irregular", None)


def synthetic(lags, duty=0.6, period=2.0, strides=40, jitter=0.0, seed=0):
    rng = np.random.default_rng(seed)
    td = [period * (np.arange(strides) + lag) for lag in lags]
    td = [x + rng.normal(0, jitter * period, len(x)) for x in td]
    lo = [x + duty * period for x in td]
    return td, lo


def test_analyse_events_and_gait_along_pass_their_tolerances_on():
    # A trot whose hind pair is 0.12 of a stride off alternation.
    td, lo = synthetic([0.0, 0.5, 0.5, 0.12])
    window = (0.0, 80.0)
    assert analyse_events(td, lo, window).gait == "transverse-gallop"
    # Within 0.15 of alternation, and the limb phase (midpoint of 0.5 and
    # 0.38) within 0.15 of ½.
    assert analyse_events(td, lo, window, tol=0.15).gait == "trot"
    assert [g.gait for g in gait_along(td, lo, 0.0, 80.0, 20.0)] == ["transverse-gallop"] * 4
    assert [g.gait for g in gait_along(td, lo, 0.0, 80.0, 20.0, tol=0.15)] == ["trot"] * 4
    # Jittered footfalls (a tenth of a stride): lock exp(-(2π·0.1)²/2) ≈ 0.82
    # for the legs behind LF, below the default 0.9 and above 0.75.
    td, lo = synthetic([0.0, 0.5, 0.5, 0.0], jitter=0.1 / np.sqrt(2), strides=400, seed=3)
    g = analyse_events(td, lo, (0.0, 800.0))
    assert min(g.lock) < 0.9 and g.gait == "irregular"
    assert analyse_events(td, lo, (0.0, 800.0), lock_min=0.75, period_tol=0.2).gait == "trot"


def test_summarise_passes_its_tolerances_on():
    args = ([2.0] * 4, [0.6] * 4, [0.0, 0.5, 0.5, 0.12], [1.0] * 4, [10] * 4, (0.0, 20.0))
    assert summarise(*args).gait.endswith("gallop")
    assert summarise(*args, tol=0.3).gait == "trot"
    locked = (*args[:3], [1.0, 1.0, 0.8, 1.0], *args[4:])
    assert summarise(*locked, tol=0.3).gait == "irregular"
    assert summarise(*locked, tol=0.3, lock_min=0.8).gait == "trot"
    spread = ([2.0, 2.0, 2.0, 2.2], *args[1:])
    assert summarise(*spread, tol=0.3).gait == "irregular"
    assert summarise(*spread, tol=0.3, period_tol=0.1).gait == "trot"


@pytest.mark.parametrize(
    ("lags", "limb", "sequence"),
    [
        # Lateral: LH -> LF -> RH -> RF, each a quarter stride after the last.
        ((0.0, 0.5, 0.75, 0.25), 0.25, "lateral"),
        # Diagonal: LH -> RF -> RH -> LF.
        ((0.0, 0.5, 0.25, 0.75), 0.75, "diagonal"),
        # LF lands 0.2 of a stride after LH on each side.
        ((0.0, 0.5, 0.8, 0.3), 0.2, "lateral"),
    ],
)
def test_limb_phase_has_a_direction(lags, limb, sequence):
    # Not folded to [0, ½]: λ is how long after its hind foot a fore foot lands.
    td, lo = synthetic(lags)
    g = analyse_events(td, lo, (0.0, 80.0))
    assert g.limb_phase == pytest.approx(limb, abs=1e-12)
    assert (g.gait, g.sequence) == ("walk", sequence)
    assert limb_phase(lags) == pytest.approx(limb, abs=1e-15)


def test_limb_phase_is_the_midpoint_of_the_two_sides():
    # Left side 0.2, right side 0.3: 0.25 (and 0.95 with 0.05 is 0.0, the
    # nearer way round); one side unknown: the other; neither: NaN.
    assert limb_phase([0.0, 0.5, 0.8, 0.2]) == pytest.approx(0.25, abs=1e-15)
    assert limb_phase([0.0, 0.5, 0.05, 0.45]) in (pytest.approx(0.0, abs=1e-15), pytest.approx(1.0))
    assert limb_phase([0.0, math.nan, 0.8, 0.2]) == pytest.approx(0.2)
    assert math.isnan(limb_phase([0.0, 0.5, math.nan, math.nan]))


def test_the_state_near_omega_2_2_is_two_unlocked_pairs():
    # Horse and camel at ω = 2.2: the forelegs in phase at one stride period,
    # the hind legs alternating at another (ratio ≈ 0.76), the pairs drifting
    # against each other. Each pair is locked within itself; the sides are not.
    for preset in ("horse", "camel"):
        sim = gm.simulate(preset, 2.2, t_end=5000, window=300, seed=1)
        g = sim.gait
        assert g.gait == "fore-hind-unlocked", preset
        p = g.pairs
        assert p["fore"]["lock"] > 0.99 and min(p["fore"]["lag"], 1 - p["fore"]["lag"]) < 0.01
        assert p["hind"]["lock"] > 0.98 and abs(p["hind"]["lag"] - 0.5) < 0.01
        assert p["left"]["lock"] < 0.3 and p["right"]["lock"] < 0.3
        assert p["left"]["period_ratio"] == pytest.approx(0.763, abs=0.005)
        # The engine's batch measures and the Python reference agree.
        ref = gm.gait.analyse_events(sim.touchdowns, sim.liftoffs, g.window)
        np.testing.assert_allclose(ref.pair_lag, g.pair_lag, atol=1e-9)
        np.testing.assert_allclose(ref.pair_lock, g.pair_lock, atol=1e-9)
        assert ref.gait == g.gait


def test_classify_pairs_names_each_structure():
    from gaitmodes.gait import classify_pairs

    same = [3.0, 3.0, 3.0, 3.0]
    two = [3.0, 3.0, 3.9, 3.9]
    assert classify_pairs([1.0, 1.0, 0.1, 0.1], two) == "fore-hind-unlocked"
    assert classify_pairs([0.1, 0.1, 1.0, 1.0], [3.0, 3.9, 3.0, 3.9]) == "left-right-unlocked"
    # Locked sides (a gait), a pair whose legs run at different periods, or
    # a pair that itself drifts: not these states.
    assert classify_pairs([1.0, 1.0, 1.0, 1.0], same) is None
    assert classify_pairs([1.0, 1.0, 0.1, 0.1], [3.0, 3.3, 3.9, 3.9]) is None
    assert classify_pairs([1.0, 0.5, 0.1, 0.1], two) is None
    # The new labels come after the old ones: stored codes keep their meaning.
    assert gm.GAITS[:10] == (
        "stand",
        "walk",
        "trot",
        "pace",
        "bound",
        "half-bound",
        "pronk",
        "transverse-gallop",
        "rotary-gallop",
        "irregular",
    )
    assert gm.GAITS[10:] == ("fore-hind-unlocked", "left-right-unlocked")
