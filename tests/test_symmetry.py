"""Leg permutations map solutions onto solutions (σ = 0), with the expected labels."""

import numpy as np
import pytest

import gaitmodes as gm

Y0 = np.array([0.3, 2.0, 4.1, 5.9, 0.1, -0.2, 0.05, 0.02, 0.3, -0.1])

# Left-right swap: LF<->RF, LH<->RH; μ_P and μ_T change sign, μ_B does not.
LR = ([1, 0, 3, 2], np.array([-1, -1, 1]))
# Fore-hind swap: LF<->LH, RF<->RH; μ_T and μ_B change sign.
FH = ([2, 3, 0, 1], np.array([1, -1, -1]))


def mapped(y, perm, signs):
    z = y.copy()
    z[:4] = y[perm]
    z[4:7] = y[4:7] * signs
    z[7:10] = y[7:10] * signs
    return z


def run(y0, preset="horse", omega=1.5, **kw):
    return gm.simulate(preset, omega, t_end=40.0, init=y0, record="all", window=None, **kw)


@pytest.mark.parametrize(("perm", "signs"), [LR, FH])
@pytest.mark.parametrize(("preset", "omega"), [("horse", 0.7), ("camel", 1.5), ("horse", 3.0)])
def test_permutation_maps_trajectories(perm, signs, preset, omega):
    a = run(Y0, preset, omega)
    b = run(mapped(Y0, perm, signs), preset, omega)
    ya = np.concatenate([a.theta_unwrapped, a.mu, a.dmu], axis=1)
    yb = np.concatenate([b.theta_unwrapped, b.mu, b.dmu], axis=1)
    np.testing.assert_allclose(yb, np.array([mapped(y, perm, signs) for y in ya]), atol=1e-9)


def test_fore_hind_swap_turns_lateral_into_diagonal_walk():
    ens = gm.ensemble("horse", 0.7, n=8, seed=4, t_end=6000)
    g = ens.gaits[0]
    assert g.gait == "walk"
    y = ens.raw["state"][0]
    a = gm.simulate("horse", 0.7, t_end=600, init=y, window=300)
    b = gm.simulate("horse", 0.7, t_end=600, init=mapped(y, *FH), window=300)
    assert a.gait.gait == b.gait.gait == "walk"
    assert {a.gait.sequence, b.gait.sequence} == {"lateral", "diagonal"}
    assert a.gait.limb_phase == pytest.approx(1 - b.gait.limb_phase, abs=1e-6)


def test_left_right_swap_keeps_labels():
    for omega, label in [(0.7, "walk"), (1.5, "trot"), (3.0, "bound")]:
        y = gm.simulate("horse", omega, t_end=6000, seed=2, record="none").final_state
        a = gm.simulate("horse", omega, t_end=600, init=y, window=300)
        b = gm.simulate("horse", omega, t_end=600, init=mapped(y, *LR), window=300)
        assert a.gait.gait == b.gait.gait == label
        assert a.gait.sequence == b.gait.sequence
        np.testing.assert_allclose(
            a.gait.duty_factor, np.array(b.gait.duty_factor)[LR[0]], atol=1e-6
        )


def test_hind_swap_with_pt_swap_maps_trot_onto_pace():
    # Swapping LH<->RH turns the P column of n into the T column and back: it is
    # a symmetry once (gamma_P, k_P) and (gamma_T, k_T) are swapped too, and it
    # turns a trot into a pace.
    horse = gm.Params.preset("horse")
    swapped = horse.replace(
        gamma_P=horse.gamma_T, gamma_T=horse.gamma_P, k_P=horse.k_T, k_T=horse.k_P
    )
    perm = [0, 1, 3, 2]
    y = gm.simulate(horse, 1.5, t_end=6000, seed=1, record="none").final_state
    z = y.copy()
    z[:4] = y[perm]
    z[[4, 5, 7, 8]] = y[[5, 4, 8, 7]]
    a = gm.simulate(horse, 1.5, t_end=300, init=y, window=200, record="all")
    b = gm.simulate(swapped, 1.5, t_end=300, init=z, window=200, record="all")
    assert a.gait.gait == "trot"
    assert b.gait.gait == "pace"
    np.testing.assert_allclose(b.theta_unwrapped, a.theta_unwrapped[:, perm], atol=1e-9)
