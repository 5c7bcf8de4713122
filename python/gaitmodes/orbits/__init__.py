r"""Periodic orbits of the deterministic model and their Floquet stability.

A gait is a periodic orbit on which each phase winds by :math:`2\pi k_i` per
stride (:math:`k = (1, 1, 1, 1)` for every gait of the paper). :func:`orbit`
finds one by Newton shooting on the Poincaré section
:math:`\theta_{LF} \equiv 0 \pmod{2\pi}`: the unknowns are the other nine
state variables and the period :math:`T`, the equations
:math:`y(T) = y(0) + 2\pi k` (phases lifted, so that winding is part of the
equations, not a wrap-around). The flow and its variational equations are
integrated in the Rust engine (``orbit_flow``: the analytic Jacobian of the
drift, ``steps`` equal steps of the method over one period); the Jacobian
of the discrete map is exact, so Newton converges quadratically.

The Floquet multipliers are the eigenvalues of the monodromy matrix. One of
them is 1 (a shift along the orbit); it is identified, and its distance
from 1 is reported as computed, never deflated first: a check of the
integration (below 1e-8 with rk4 at the default steps; for euler and heun
it shrinks at the method's order as ``steps`` grows). The orbit is stable
when every other multiplier lies inside the unit circle.

Symmetry: the body's coupling is unchanged by the left↔right, fore↔hind and
diagonal swaps of legs (each flips the sign of some modes). An orbit has a
spatio-temporal symmetry :math:`(\sigma, s)` when
:math:`\theta_{\sigma(i)}(t + sT) \equiv \theta_i(t)` and
:math:`\mu_X(t + sT) = \pm\mu_X(t)`, with :math:`s \in \{0, \tfrac12\}`;
e.g. the trot has the left↔right and fore↔hind swaps with half a period and
the diagonal swap with none. Each multiplier is sorted by whether its
eigenvector keeps the symmetry or breaks it: for a half-period symmetry,
:math:`M = G^2` with :math:`G = S\,\Phi(T/2)`, and an eigenvalue
:math:`\gamma` of :math:`G` gives the multiplier :math:`\gamma^2`, kept when
:math:`\operatorname{Re}\gamma > 0`; for a symmetry without shift, :math:`M`
commutes with :math:`S` and the multipliers of its even and odd subspaces
are kept and broken. A symmetry-breaking bifurcation is then told apart
from a fold.

The leg load of the orbit is the time mean over one period of
:math:`\sum_i |r_i|^2/2`, :math:`r_i = (-\cos\theta_i, N_i - \sin\theta_i)`
(``load``), and its integral over the stride (``load_per_stride``).
"""

from ..errors import ConvergenceError
from .find import DEFAULT_STEPS, GUESSES, MAX_SEGMENTS, Orbit, orbit
from .flow import MAX_SECTION_TIME, MAX_STEPS, ORBIT_METHODS, Flow
from .measure import LAG_SNAP, LAG_TOL, measures
from .multipliers import Multipliers, product_eigvals
from .symmetry import SWAPS, Symmetry, symmetries

__all__ = [
    "DEFAULT_STEPS",
    "GUESSES",
    "LAG_SNAP",
    "LAG_TOL",
    "MAX_SECTION_TIME",
    "MAX_SEGMENTS",
    "MAX_STEPS",
    "ORBIT_METHODS",
    "SWAPS",
    "ConvergenceError",
    "Flow",
    "Multipliers",
    "Orbit",
    "Symmetry",
    "measures",
    "orbit",
    "product_eigvals",
    "symmetries",
]
