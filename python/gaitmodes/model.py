r"""The model's parameters, presets and validation.

The body-coupled oscillator model (Tero et al.) for legs
:math:`i \in \{LF, RF, LH, RH\}` and body modes :math:`X \in \{P, T, B\}`:

.. math::

    N_i = -g + \sum_X n_{iX}\,\mu_X, \qquad
    \dot\theta_i = \omega(t) + N_i \cos\theta_i + \xi_i(t), \qquad
    \ddot\mu_X = -\gamma_X \dot\mu_X - k_X \mu_X + \sum_i n_{iX} \sin\theta_i,

with :math:`\langle \xi_i(t)\xi_j(s)\rangle = \sigma^2 \delta_{ij}\delta(t-s)`.
A leg is in swing while :math:`\sin\theta_i > 0` and in stance otherwise.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from . import _engine
from .errors import ConfigError

__all__ = [
    "LEGS",
    "MEANINGS",
    "MODES",
    "PAPER_COUPLING",
    "PRESETS",
    "SYMBOLS",
    "ConfigError",
    "Params",
    "preset",
]

SYMBOLS: dict[str, str] = {
    "omega": "ω",
    "g": "g",
    "gamma_P": "γ_P",
    "gamma_T": "γ_T",
    "gamma_B": "γ_B",
    "k_P": "k_P",
    "k_T": "k_T",
    "k_B": "k_B",
    "sigma": "σ",
    "n": "n",
    "delta_gamma": "γ_P − γ_T",
}
"""How each parameter is written for a reader (figures, reports): the paper's symbols.

``_X`` is a subscript (:func:`gaitmodes.plot.axis_label` draws it as one)."""

MEANINGS: dict[str, str] = {
    "omega": "each leg's own frequency (rad per time unit)",
    "g": "the legs' load at rest: Nᵢ = −g + Σ nᵢₓ μₓ",
    "gamma_P": "damping of the roll mode P (pace)",
    "gamma_T": "damping of the twist mode T (trot)",
    "gamma_B": "damping of the pitch mode B (bound)",
    "k_P": "stiffness of the roll mode P",
    "k_T": "stiffness of the twist mode T",
    "k_B": "stiffness of the pitch mode B",
    "sigma": "intensity of the phase noise ξ_i",
    "n": "coupling signs nᵢₓ: how leg i feels mode X",
}
"""What each parameter is, in a short caption (the explorer's labels, ``--help``)."""

LEGS: tuple[str, ...] = tuple(_engine.LEGS)
"""Leg names in state order: left fore, right fore, left hind, right hind."""
MODES: tuple[str, ...] = tuple(_engine.MODES)
"""Body modes: P roll (pace mode), T spine twist (trot mode), B pitch (bound mode)."""

Row = tuple[float, float, float]
Coupling = tuple[Row, Row, Row, Row]
"""A coupling matrix: rows LF, RF, LH, RH; columns P, T, B."""

PAPER_COUPLING: Coupling = (
    (-1.0, -1.0, -1.0),
    (1.0, 1.0, -1.0),
    (-1.0, 1.0, 1.0),
    (1.0, -1.0, 1.0),
)
"""The paper's coupling signs :math:`n_{iX}` (rows LF, RF, LH, RH; columns P, T, B)."""

_COMMON = {"g": 0.5, "gamma_B": 4.0, "k_P": 3.9, "k_T": 4.0, "k_B": 16.0}
PRESETS: dict[str, dict[str, float]] = {
    "horse": {**_COMMON, "gamma_P": 2.0, "gamma_T": 1.8},
    "camel": {**_COMMON, "gamma_P": 1.8, "gamma_T": 2.0},
}
"""The paper's two parameter sets, the horse's and the camel's (Figs 1c–e and 1f–h)."""


def _allowed(err: Any, name: str) -> str:
    """Pydantic's error as the range the user may set: the field's bounds."""
    if err["type"] not in (
        "greater_than_equal",
        "greater_than",
        "finite_number",
        "float_type",
        "float_parsing",
    ):
        return str(err["msg"]).removeprefix("Value error, ")
    bounds = []
    field = Params.model_fields.get(name)
    for m in field.metadata if field is not None else ():
        for attr, op in (("ge", ">="), ("gt", ">")):
            if getattr(m, attr, None) is not None:
                bounds.append(f" {op} {getattr(m, attr):g}")
    return "a finite number" + "".join(bounds)


def _format_validation(exc: ValidationError) -> str:
    """Every error, each as ``NAME = VALUE: allowed …``, on one line."""
    from .checks import show, trim

    lines = []
    for err in exc.errors():
        loc = str(err["loc"][0]) if err["loc"] else "parameters"
        if err["type"] == "extra_forbidden":
            names = ", ".join(Params.field_names())
            lines.append(f"{trim(loc)}: unknown parameter (allowed: {names})")
        elif loc == "n":
            msg = str(err["msg"]).removeprefix("Value error, ")
            lines.append(f"n (coupling matrix) = {show(err.get('input'))}: {msg}")
        else:
            lines.append(f"{loc} = {show(err.get('input'))}: allowed {_allowed(err, loc)}")
    return "; ".join(lines)


class Params(BaseModel):
    r"""Parameters of the model, everything but :math:`\omega(t)`.

    Parameters
    ----------
    g : float
        Body weight term :math:`g` in :math:`N_i = -g + \dots`.
    gamma_P, gamma_T, gamma_B : float
        Damping :math:`\gamma_X \ge 0` of the roll, twist and pitch modes.
    k_P, k_T, k_B : float
        Stiffness :math:`k_X > 0` of the modes.
    sigma : float
        Noise intensity :math:`\sigma \ge 0`; each step adds
        :math:`\sigma\sqrt{dt}\,\mathcal N(0,1)` to each phase.
    n : tuple of 4 rows of 3 floats
        Coupling matrix :math:`n_{iX}`, rows LF, RF, LH, RH, columns P, T, B;
        ``coupling=`` is the same (the name every function's ``**overrides``
        use, where ``n`` may be a trajectory count).

    Examples
    --------
    >>> p = Params.preset("camel", sigma=0.01)
    >>> (p.gamma_P, p.gamma_T, p.sigma)
    (1.8, 2.0, 0.01)
    >>> Params(k_B=-1.0)
    Traceback (most recent call last):
    ...
    gaitmodes.errors.ConfigError: k_B = -1.0: allowed a finite number > 0
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)

    g: float = 0.5
    gamma_P: float = Field(2.0, ge=0)
    gamma_T: float = Field(1.8, ge=0)
    gamma_B: float = Field(4.0, ge=0)
    k_P: float = Field(3.9, gt=0)
    k_T: float = Field(4.0, gt=0)
    k_B: float = Field(16.0, gt=0)
    sigma: float = Field(0.0, ge=0)
    n: tuple[
        tuple[float, float, float],
        tuple[float, float, float],
        tuple[float, float, float],
        tuple[float, float, float],
    ] = PAPER_COUPLING

    def __init__(self, **data: Any) -> None:
        data = _coupling_as_n(data)
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise ConfigError(_format_validation(exc)) from None

    @field_validator("n", mode="before")
    @classmethod
    def _coupling_shape(cls, v: Any) -> Any:
        try:
            arr = np.asarray(v)
        except (TypeError, ValueError):
            raise ValueError("allowed a 4x3 matrix of numbers (legs x modes)") from None
        if arr.dtype.kind not in "iuf":
            raise ValueError("allowed a 4x3 matrix of numbers (legs x modes)")
        arr = arr.astype(float)
        if arr.shape != (4, 3):
            raise ValueError(f"allowed shape (4, 3) (legs x modes), not {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError("allowed finite entries")
        return tuple(tuple(float(x) for x in row) for row in arr)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of all parameters."""
        return tuple(cls.model_fields)

    @classmethod
    def preset(cls, name: str, **overrides: Any) -> Params:
        """A preset (``"horse"`` or ``"camel"``) with fields overridden by keyword."""
        try:
            base = PRESETS[name]
        except KeyError:
            raise ConfigError(
                f"preset = {name!r}: unknown (allowed: {', '.join(sorted(PRESETS))})"
            ) from None
        return cls(**{**base, **overrides})

    def replace(self, **overrides: Any) -> Params:
        """A copy with some fields changed (validated)."""
        return Params(**{**self.model_dump(), **_coupling_as_n(overrides)})

    @property
    def gamma(self) -> np.ndarray:
        """Damping of P, T, B as an array."""
        return np.array([self.gamma_P, self.gamma_T, self.gamma_B])

    @property
    def k(self) -> np.ndarray:
        """Stiffness of P, T, B as an array."""
        return np.array([self.k_P, self.k_T, self.k_B])

    @property
    def coupling(self) -> np.ndarray:
        """The coupling matrix :math:`n_{iX}` as a (4, 3) array."""
        return np.array(self.n, dtype=float)

    def row(self) -> np.ndarray:
        """The engine's parameter row ``[g, γ_P, γ_T, γ_B, k_P, k_T, k_B, σ]``."""
        return np.array(
            [
                self.g,
                self.gamma_P,
                self.gamma_T,
                self.gamma_B,
                self.k_P,
                self.k_T,
                self.k_B,
                self.sigma,
            ]
        )

    def label(self) -> str:
        """A short name: the closest preset and the fields that differ from it.

        >>> Params.preset("camel", sigma=0.01).label()
        'camel (sigma=0.01)'
        """
        mine = self.model_dump()
        diffs = {}
        for name, values in PRESETS.items():
            ref = Params(**values).model_dump()
            diffs[name] = {k: v for k, v in mine.items() if ref[k] != v}
        # The preset with the fewest differences (the first of a tie).
        best = min(diffs, key=lambda name: len(diffs[name]))
        if not diffs[best]:
            return best
        parts = ", ".join(f"{k}={v:g}" if k != "n" else "n=custom" for k, v in diffs[best].items())
        return f"{best} ({parts})"

    def as_dict(self) -> dict[str, Any]:
        """Plain dict (coupling as nested lists), e.g. for JSON."""
        d = self.model_dump()
        d["n"] = [list(r) for r in self.n]
        return d


def preset(name: str, **overrides: Any) -> Params:
    """Shorthand for :meth:`Params.preset`."""
    return Params.preset(name, **overrides)


def _coupling_as_n(fields: dict[str, Any]) -> dict[str, Any]:
    """``fields`` with ``coupling`` (the API's name for the matrix) as ``n`` (the field's)."""
    if "coupling" not in fields:
        return fields
    if "n" in fields:
        raise ConfigError("coupling and n: give the coupling matrix once (coupling= or n=)")
    out = dict(fields)
    out["n"] = out.pop("coupling")
    return out


def as_params(model: Params | str, overrides: dict[str, Any] | None = None) -> Params:
    """A :class:`Params` from a preset name or a Params, with overrides applied."""
    overrides = overrides or {}
    if isinstance(model, Params):
        return model.replace(**overrides) if overrides else model
    if isinstance(model, str):
        return Params.preset(model, **overrides)
    raise ConfigError(f"model = {model!r}: expected a preset name or a Params")
