"""Footfall (Hildebrand-style) diagrams in the paper's style.

matplotlib is imported only when a plot is drawn.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .model import LEGS, MODES

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .result import Simulation

__all__ = ["footfall", "save_footfall"]

MODE_COLORS = {"P": "tab:blue", "T": "tab:green", "B": "tab:red"}


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def footfall_axes(
    ax: Axes, t: np.ndarray, stance: np.ndarray, *, legs: tuple[str, ...] = LEGS
) -> None:
    """Draw stance (black) and swing (white) bars, one row per leg, top row LF."""
    ax.imshow(
        stance.T.astype(float),
        aspect="auto",
        cmap="gray_r",
        vmin=0,
        vmax=1,
        interpolation="nearest",
        extent=(float(t[0]), float(t[-1]), len(legs) - 0.5, -0.5),
    )
    ax.set_yticks(range(len(legs)), legs)
    for y in np.arange(0.5, len(legs) - 0.5):
        ax.axhline(y, color="0.6", lw=0.5)


def footfall(
    sim: Simulation,
    *,
    window: tuple[float, float] | None = None,
    modes: bool = True,
    title: str | None = None,
) -> Figure:
    """A footfall diagram of a simulation, with the body modes below.

    Parameters
    ----------
    sim : Simulation
        A run with recorded states (``record="window"`` or ``"all"``).
    window : (t0, t1), optional
        Time span to draw (default: everything recorded).
    modes : bool
        Draw μ_P, μ_T, μ_B under the footfalls.
    title : str, optional
        Figure title (default: the gait label, duty factors and lags).
    """
    plt = _pyplot()
    t = sim.t
    if len(t) < 2:
        raise ValueError("footfall needs recorded states: run with record='window' or 'all'")
    sel = np.ones(len(t), dtype=bool)
    if window is not None:
        sel = (t >= window[0]) & (t <= window[1])
    t, stance, mu = t[sel], sim.stance[sel], sim.mu[sel]
    nrows = 2 if modes else 1
    fig, axes = plt.subplots(
        nrows,
        1,
        figsize=(8, 3.2 if not modes else 4.6),
        sharex=True,
        gridspec_kw={"height_ratios": [1.2, 1][:nrows]},
        squeeze=False,
    )
    ax = axes[0, 0]
    footfall_axes(ax, t, stance)
    g = sim.gait
    if title is None:
        duty = ", ".join(f"{x:.2f}" for x in g.duty_factor)
        lag = ", ".join(f"{x:.2f}" for x in g.phase_lag)
        seq = f" ({g.sequence} sequence)" if g.sequence else ""
        title = (
            f"{sim.params_label()}  ω = {sim.schedule.to_json()}  →  {g.gait}{seq}\n"
            f"duty factor [{duty}]   lag behind LF [{lag}]"
        )
    ax.set_title(title, fontsize=9)
    if modes:
        axm = axes[1, 0]
        for x, name in enumerate(MODES):
            axm.plot(t, mu[:, x], lw=1, color=MODE_COLORS[name], label=f"μ_{name}")
        axm.set_ylabel("body mode")
        axm.legend(loc="upper right", fontsize=8, ncol=3)
    axes[-1, 0].set_xlabel("time")
    fig.tight_layout()
    return fig


def save_footfall(sim: Simulation, path: str, **kwargs: Any) -> None:
    """Draw :func:`footfall` and save it (format from the suffix: .png, .svg, .pdf)."""
    plt = _pyplot()
    fig = footfall(sim, **kwargs)
    fig.savefig(path, dpi=150)
    plt.close(fig)
