"""An orbit's gait measures over one period: lags, duty factors, mode amplitudes, load."""

from __future__ import annotations

import math

import numpy as np

from ..model import Params

__all__ = ["LAG_SNAP", "LAG_TOL", "measures"]

LAG_TOL = 1e-3
"""The classifier's phase tolerance for an orbit (``tol`` of :func:`~gaitmodes.gait.classify`).

An orbit is exact: a lag its symmetry fixes is 0 or ½ to the precision of
the interpolated crossings (with an even number of steps, to rounding), so
a pair within 1e-3 of in phase or alternating is, and a larger offset is a
real asymmetry. With the simulations' tolerance (0.1) an orbit on an
asymmetric branch near a trot, e.g. lags (0, 0.526, 0.553, 0.094), was
labelled ``trot``; with this one its label follows from its symmetry."""
LAG_SNAP = 1e-5
"""Lags within this of 1 are reported as 0 (the precision of the interpolated crossings)."""


def _crossings(t: np.ndarray, theta: np.ndarray, level0: float) -> list[float]:
    """Times where ``theta`` crosses ``level0 + 2πj`` upwards (linear interpolation)."""
    j = np.floor((theta - level0) / (2 * np.pi))
    idx = np.flatnonzero(j[1:] > j[:-1])
    out = []
    for k in idx:
        level = level0 + 2 * np.pi * j[k + 1]
        a, b = theta[k], theta[k + 1]
        out.append(float(t[k] + (level - a) / (b - a) * (t[k + 1] - t[k])))
    return out


def measures(
    p: Params, samples: np.ndarray, period: float, winding: np.ndarray
) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...], float]:
    """Phase lags, duty factors, mode amplitudes and the mean load over one period."""
    t = np.linspace(0.0, period, len(samples))
    # Two periods of samples, so that every leg's first touchdown has its lift-off.
    again = samples[1:].copy()
    again[:, :4] += 2 * np.pi * winding
    two = np.concatenate([samples, again])
    tt = np.concatenate([t, t[1:] + period])
    lags, duty = [], []
    td0 = None
    for i in range(4):
        td = _crossings(tt, two[:, i], np.pi)
        lo = _crossings(tt, two[:, i], 2 * np.pi)
        if not td:
            return (math.nan,) * 4, (math.nan,) * 4, (math.nan,) * 3, math.nan
        first = td[0]
        if td0 is None:
            td0 = first
        lag = ((first - td0) / period) % 1.0
        # Crossing times are linear interpolations (to about 1e-6 of a
        # stride at the default steps): a lag that close to 1 is 0.
        lags.append(0.0 if lag > 1.0 - LAG_SNAP else float(lag))
        after = [x for x in lo if x > first]
        duty.append(float((after[0] - first) / period) if after else math.nan)
    mu = samples[:-1, 4:7]
    amp = tuple(float(x) for x in (mu.max(axis=0) - mu.min(axis=0)) / 2)
    theta = samples[:-1, :4]
    normal = -p.g + mu @ np.asarray(p.coupling, dtype=float).T
    r2 = np.cos(theta) ** 2 + (normal - np.sin(theta)) ** 2
    load = float((r2.sum(axis=1) / 2).mean())
    return tuple(lags), tuple(duty), amp, load
