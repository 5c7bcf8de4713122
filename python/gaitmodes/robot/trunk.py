"""The trunk's compliant joints and their gains from the preset's k and γ."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ..model import Params

TRUNK_JOINTS = ("roll", "twist", "pitch")
"""The trunk's compliant joints, one per body mode P, T, B."""

TRUNK_STIFFENING = 4.0
"""How many times stiffer the trunk joints are than one leg's load deflecting
them by the model's 1/k_X would make them (:func:`trunk_gains`)."""


@dataclass(frozen=True)
class TrunkGains:
    """The trunk joints' stiffness and damping, and what the rule took.

    Stiffness in N·m/rad and damping in N·m·s/rad for roll, twist and pitch;
    each joint's lever (m) and effective inertia (kg·m²); and the time scale
    (s per model unit) at which the joint alone rings at its mode's frequency.
    """

    stiffness: tuple[float, float, float]
    damping: tuple[float, float, float]
    lever: tuple[float, float, float]
    inertia: tuple[float, float, float]
    matched_time_scale: tuple[float, float, float]

    def to_dict(self) -> dict[str, Any]:
        """Per joint name, its numbers."""
        return {
            j: {
                "stiffness": self.stiffness[x],
                "damping": self.damping[x],
                "lever": self.lever[x],
                "inertia": self.inertia[x],
                "matched_time_scale": self.matched_time_scale[x],
            }
            for x, j in enumerate(TRUNK_JOINTS)
        }


def trunk_gains(
    params: Params,
    *,
    weight: float,
    clearance: float,
    lever: Sequence[float],
    inertia: Sequence[float],
    stiffness_scale: float = 1.0,
    damping_scale: float = 1.0,
) -> TrunkGains:
    """The trunk joints' gains from the preset's k and γ (docs/robot.md).

    In the model, one leg lifted (sin θ = 1) pushes mode X with a unit force
    and deflects it by 1/k_X. On the robot a leg lifted takes its share W/4
    of the weight off its corner, a torque (W/4)·r_X about joint X, and one
    model unit of height is the foot's lift C, an angle C/r_X at the corner.
    So ``k_X · (W/4) · r_X² / C`` would deflect the joint by the model's
    1/k_X units for that load; the rule takes :data:`TRUNK_STIFFENING` times
    that,

        K_X = s_K · S · k_X · (W/4) · r_X² / C,   S = 4,

    because the model's body has no ground to strike: in a trot two lifted
    legs deflect the twist by 2/k_T = half a unit, and a robot's lifted
    corners sagging by half the foot's lift put its feet down mid-swing
    (docs/robot.md shows the runs at S = 1). The damping
    keeps the model's damping ratio γ_X / (2√k_X) at the joint's effective
    inertia I_X:

        D_X = s_D · γ_X · √(K_X · I_X / k_X).

    The joint then rings at √(K_X / I_X) rad/s, the model mode's frequency
    √k_X at a time scale of √(k_X I_X / K_X) s per model unit
    (``matched_time_scale``). ``s_K``, ``s_D`` (``stiffness_scale``,
    ``damping_scale``) are 1 unless a study varies them.
    """
    k = (params.k_P, params.k_T, params.k_B)
    g = (params.gamma_P, params.gamma_T, params.gamma_B)
    stiff = tuple(
        stiffness_scale * TRUNK_STIFFENING * kx * (weight / 4) * r * r / clearance
        for kx, r in zip(k, lever, strict=True)
    )
    damp = tuple(
        damping_scale * gx * math.sqrt(kk * i / kx)
        for gx, kk, i, kx in zip(g, stiff, inertia, k, strict=True)
    )
    matched = tuple(math.sqrt(kx * i / kk) for kx, i, kk in zip(k, inertia, stiff, strict=True))
    return TrunkGains(
        stiff,  # type: ignore[arg-type]
        damp,  # type: ignore[arg-type]
        tuple(float(r) for r in lever),  # type: ignore[arg-type]
        tuple(float(i) for i in inertia),  # type: ignore[arg-type]
        matched,  # type: ignore[arg-type]
    )
