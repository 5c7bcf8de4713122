"""Floquet multipliers: sorted once, the trivial one named, and products of maps."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Multipliers", "product_eigvals"]


@dataclass(frozen=True)
class Multipliers:
    """An orbit's Floquet multipliers: sorted once, the trivial one named.

    The one value an :class:`Orbit` and every point of a continuation's
    branch carry (``.floquet``).
    """

    values: np.ndarray
    """Every multiplier, the trivial one included, by decreasing modulus."""
    trivial_index: int
    """Index into ``values`` of the trivial one (nearest 1: a shift along the orbit)."""

    @classmethod
    def of(cls, raw: Any) -> Multipliers:
        """The multipliers ``raw`` (any order) sorted by decreasing modulus, ties kept in order."""
        mult = np.asarray(raw, dtype=complex)
        mult = mult[np.argsort(-np.abs(mult), kind="stable")]
        return cls(mult, int(np.argmin(np.abs(mult - 1.0))))

    @property
    def trivial(self) -> complex:
        """The trivial multiplier (nearest 1)."""
        return complex(self.values[self.trivial_index])

    @property
    def trivial_error(self) -> float:
        """``|λ_trivial − 1|``, as computed: a check of the integration."""
        return abs(self.trivial - 1.0)

    @property
    def nontrivial(self) -> np.ndarray:
        """The multipliers without the trivial one (by decreasing modulus)."""
        return np.delete(self.values, self.trivial_index)

    @property
    def leading(self) -> complex:
        """The non-trivial multiplier of largest modulus."""
        rest = self.nontrivial
        return complex(rest[np.argmax(np.abs(rest))])

    @property
    def critical(self) -> complex:
        """The non-trivial multiplier nearest the unit circle."""
        rest = self.nontrivial
        return complex(rest[np.argmin(np.abs(np.abs(rest) - 1.0))])

    @property
    def stable(self) -> bool:
        """Every non-trivial multiplier inside the unit circle."""
        return bool(abs(self.leading) < 1.0)

    @property
    def unstable_count(self) -> int:
        """How many non-trivial multipliers lie outside the unit circle."""
        return int(np.sum(np.abs(self.nontrivial) > 1.0))

    @property
    def crossing(self) -> str:
        """Where the critical multiplier meets the circle.

        ``torus`` (a complex pair), ``period-doubling`` (−1) or ``+1`` (a
        fold or a branch point, told apart by the orbit's symmetries).
        """
        z = self.critical
        if abs(z.imag) > 1e-6:
            return "torus"
        return "period-doubling" if z.real < 0 else "+1"


def product_eigvals(blocks: list[np.ndarray]) -> np.ndarray:
    r"""The eigenvalues of ``blocks[-1] @ … @ blocks[0]``, without forming the product.

    A product of many transition matrices is ill-conditioned: its small
    eigenvalues drown in the rounding of its large ones. With one block this
    is :func:`numpy.linalg.eigvals`. With :math:`m` blocks it is the
    eigenvalues :math:`\mu` of the cyclic block matrix :math:`C`
    (:math:`C_{j+1,j} = \Phi_j`, :math:`C_{0,m-1} = \Phi_{m-1}`): each
    eigenvalue :math:`\lambda` of the product is :math:`\mu^m` for
    :math:`m` of them (:math:`\mu` times the :math:`m`-th roots of unity).
    A backward-stable eigensolver on :math:`C` perturbs each block by its
    own rounding only, so a tiny :math:`\lambda` keeps its relative
    accuracy (the lifted formulation of the periodic eigenproblem). The
    :math:`nm` values of :math:`\mu^m` are grouped into :math:`n` sets of
    :math:`m`, largest first, each giving its mean.
    """
    m = len(blocks)
    if m == 1:
        out: np.ndarray = np.linalg.eigvals(blocks[0])
        return out
    n = blocks[0].shape[0]
    c = np.zeros((n * m, n * m), dtype=np.result_type(*blocks))
    for j, b in enumerate(blocks):
        k = (j + 1) % m
        c[k * n : (k + 1) * n, j * n : (j + 1) * n] = b
    lam = list(np.linalg.eigvals(c) ** m)
    groups = []
    while lam:
        lam.sort(key=lambda z: -abs(z))
        first = lam[0]
        near = sorted(range(len(lam)), key=lambda i: abs(lam[i] - first))[:m]
        groups.append(np.mean([lam[i] for i in near]))
        lam = [z for i, z in enumerate(lam) if i not in set(near)]
    return np.array(groups)
