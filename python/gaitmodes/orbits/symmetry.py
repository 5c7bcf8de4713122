"""The spatio-temporal symmetries of an orbit and the multipliers each keeps or breaks."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Params
from .flow import Flow
from .multipliers import product_eigvals

__all__ = ["SWAPS", "Symmetry", "symmetries"]

SWAPS: dict[str, tuple[int, int, int, int]] = {
    "left-right": (1, 0, 3, 2),
    "fore-hind": (2, 3, 0, 1),
    "diagonal": (3, 2, 1, 0),
}
"""The leg swaps of the body (leg ``i`` goes to ``SWAPS[name][i]``), in leg order LF, RF, LH, RH."""


@dataclass(frozen=True)
class Symmetry:
    """A spatio-temporal symmetry of an orbit and the multipliers it sorts."""

    swap: str
    """The leg swap (a key of :data:`SWAPS`)."""
    shift: float
    """The time shift as a fraction of the period (0 or 0.5)."""
    keeps: list[complex]
    """Multipliers whose eigenvectors keep the symmetry."""
    breaks: list[complex]
    """Multipliers whose eigenvectors break it."""

    @property
    def name(self) -> str:
        """E.g. ``"left-right, half period"``."""
        return f"{self.swap}, {'half period' if self.shift else 'no shift'}"


def _swap_matrix(p: Params, perm: tuple[int, ...]) -> np.ndarray | None:
    """The linear action of a leg swap on the state, or None if the coupling lacks it."""
    n = np.asarray(p.coupling, dtype=float)
    signs = []
    for x in range(3):
        col, moved = n[:, x], n[list(perm), x]
        if np.array_equal(moved, col):
            signs.append(1.0)
        elif np.array_equal(moved, -col):
            signs.append(-1.0)
        else:
            return None
    s = np.zeros((10, 10))
    for i, j in enumerate(perm):
        s[j, i] = 1.0
    for x in range(3):
        s[4 + x, 4 + x] = s[7 + x, 7 + x] = signs[x]
    return s


def _wrap(x: np.ndarray) -> np.ndarray:
    return (x + np.pi) % (2 * np.pi) - np.pi


def symmetries(
    m: Flow,
    y0: np.ndarray,
    samples: np.ndarray,
    period: float,
    mono: np.ndarray | list[np.ndarray],
) -> list[Symmetry]:
    """The swaps (with no shift or half a period) the orbit has, each sorting the multipliers.

    ``mono`` is the monodromy matrix, or the transition matrices of equal
    segments of the period (multiple shooting) whose product it is.
    """
    blocks = mono if isinstance(mono, list) else [mono]
    out = []
    steps = len(samples) - 1
    half = steps // 2
    body = samples[:-1]
    half_mono: list[list[np.ndarray]] = []  # Φ(T/2), computed once if a symmetry needs it
    for name, perm in SWAPS.items():
        s = _swap_matrix(m.p, perm)
        if s is None:
            continue
        for shift in (0.0, 0.5):
            if shift and steps % 2:
                continue
            k = half if shift else 0
            moved = np.roll(body, -k, axis=0)
            image = body @ s.T
            d_phase = np.abs(_wrap(moved[:, :4] - image[:, :4])).max()
            d_body = np.abs(moved[:, 4:] - image[:, 4:]).max()
            if max(d_phase, d_body) > 1e-6:
                continue
            if shift:
                if not half_mono:
                    seg = len(blocks)
                    half_mono.append(
                        blocks[: seg // 2]
                        if seg > 1 and seg % 2 == 0
                        else [m.flow(y0, period / 2, steps=half)["monodromy"]]
                    )
                # The half-period map followed by the swap: G = S·Φ(T/2).
                first = half_mono[0]
                gamma = product_eigvals([*first[:-1], s @ first[-1]])
                lam = gamma**2
                keeps = [complex(z) for z, g in zip(lam, gamma, strict=True) if g.real >= 0]
                breaks = [complex(z) for z, g in zip(lam, gamma, strict=True) if g.real < 0]
            else:
                # Each segment's map commutes with S: restricted to its
                # even and odd subspaces.
                w, v = np.linalg.eigh(s)
                even, odd = v[:, w > 0], v[:, w < 0]
                keeps = [complex(z) for z in product_eigvals([even.T @ b @ even for b in blocks])]
                breaks = [complex(z) for z in product_eigvals([odd.T @ b @ odd for b in blocks])]
            out.append(
                Symmetry(
                    name, shift, sorted(keeps, key=lambda z: -abs(z)), sorted(breaks, key=abs)[::-1]
                )
            )
    return out
