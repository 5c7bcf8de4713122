"""Stance and swing from the feet's contact forces: the on/off state machine, debouncing, events."""

from __future__ import annotations

import numpy as np

from ..gait import flag_runs

OFF_SHARE = 0.5
"""A foot in contact lifts off when its force falls below this share of the
touchdown threshold (a hysteresis band against flicker)."""


def switch(contact: np.ndarray, force: np.ndarray, on: float) -> np.ndarray:
    """One step of the feet's contact state machine.

    A foot out of contact touches down when its force exceeds ``on``; a foot
    in contact lifts off when its force falls below ``OFF_SHARE · on``.
    """
    return np.where(contact, force > OFF_SHARE * on, force > on)


def contact_flags(forces: np.ndarray, on: float) -> np.ndarray:
    """The state machine (:func:`switch`) run over a force trace (n, 4) from no contact."""
    f = np.asarray(forces, dtype=float)
    out = np.zeros(f.shape, dtype=bool)
    state = np.zeros(f.shape[1], dtype=bool)
    for k in range(f.shape[0]):
        state = switch(state, f[k], on)
        out[k] = state
    return out


DEBOUNCE = 0.1
"""Contact changes shorter than this share of the stride 2π/ω are bounces:
a gap in a contact that short is filled, then a contact that short is dropped."""


def _debounce(x: np.ndarray, t: np.ndarray, span: np.ndarray) -> np.ndarray:
    """``x`` with gaps, then contacts, shorter than ``span`` (per sample) removed."""
    y = x.copy()
    for value in (False, True):
        starts, ends, vals = flag_runs(y)
        for a, b, v in zip(starts, ends, vals, strict=True):
            inner = a > 0 and b < len(y)
            if v == value and inner and t[b - 1] - t[a] < span[a]:
                y[a:b] = not value
    return y


def debounced(times: np.ndarray, flags: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Contact flags (n, 4), one row per physics step, with bounces removed.

    A gap in a contact shorter than :data:`DEBOUNCE` of the stride 2π/ω is
    filled, then a contact that short is dropped.
    """
    t = np.asarray(times)
    span = DEBOUNCE * 2 * np.pi / np.maximum(np.abs(np.asarray(omega)), 0.2)
    f = np.asarray(flags, dtype=bool)
    out = np.empty(f.shape, dtype=bool)
    for i in range(f.shape[1]):
        out[:, i] = _debounce(f[:, i], t, span)
    return out


def edges(times: np.ndarray, contact: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Touchdown and lift-off times of each leg: where its flags (n, 4) rise and fall."""
    t = np.asarray(times)
    td, lo = [], []
    for i in range(contact.shape[1]):
        dx = np.diff(contact[:, i].astype(np.int8))
        td.append(t[1:][dx == 1])
        lo.append(t[1:][dx == -1])
    return td, lo


def contact_events(
    times: np.ndarray, flags: np.ndarray, omega: np.ndarray
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Touchdown and lift-off times of each leg from its contact flags (:func:`debounced`)."""
    return edges(times, debounced(times, flags, omega))
