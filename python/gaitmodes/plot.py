"""Footfall (Hildebrand-style) diagrams in the paper's style.

matplotlib is imported only when a plot is drawn.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .gait import GAITS
from .model import LEGS, MODES

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .result import Simulation

__all__ = ["footfall", "save_footfall"]

MODE_COLORS = {"P": "tab:blue", "T": "tab:green", "B": "tab:red"}
"""One colour per body mode, in every figure and in the explorer (μ_P blue, μ_B red)."""
STANCE_COLOR = (0.2, 0.2, 0.2)
"""A foot on the ground, in the explorer's drawings (the footfall figures' black)."""
SWING_COLOR = (0.8, 0.8, 0.8)
"""A foot in the air, in the explorer's drawings: a grey no gait's colour is."""


def load_pyplot() -> Any:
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
    ax.set_ylabel("leg")
    for y in np.arange(0.5, len(legs) - 0.5):
        ax.axhline(y, color="0.6", lw=0.5)
    from matplotlib.patches import Patch

    key = [
        Patch(facecolor="black", label="stance"),
        Patch(facecolor="white", ec="0.5", label="swing"),
    ]
    _legend_outside(ax, handles=key)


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
    plt = load_pyplot()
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
        figsize=(9, 3.4 if not modes else 4.9),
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
        # Each mode a width of its own, the first widest: a mode that lies on
        # another (μ_P on μ_B at zero in a trot or a bound) shows as the wider
        # one's edge around the narrower, not hidden under it.
        for x, name in enumerate(MODES):
            axm.plot(
                t,
                mu[:, x],
                lw=MODE_WIDTHS[x],
                color=MODE_COLORS[name],
                label=axis_label(f"μ_{name}"),
                zorder=2 + x,
            )
        axm.set_ylabel("body mode")
        _legend_outside(axm)
    axes[-1, 0].set_xlabel("time (model units)")
    fig.tight_layout()
    return fig


def axis_label(name: str) -> str:
    """A parameter's symbol for an axis or a legend: ``gamma_P`` → γ with a subscript P.

    From :data:`gaitmodes.model.SYMBOLS` (a name it does not hold is kept);
    ``_X`` subscripts become mathtext ones, the Greek letters stay Unicode.
    """
    import re

    from .model import SYMBOLS

    def sub(m: re.Match[str]) -> str:
        return "$_\\mathrm{" + m.group(1) + "}$"

    return re.sub(r"_([A-Za-z0-9]+)", sub, SYMBOLS.get(name, name))


def save_footfall(sim: Simulation, path: str, **kwargs: Any) -> None:
    """Draw :func:`footfall` and save it (format from the suffix: .png, .svg, .pdf)."""
    plt = load_pyplot()
    fig = footfall(sim, **kwargs)
    try:
        write(fig, path, dpi=150)
    finally:
        plt.close(fig)


MODE_WIDTHS = (3.0, 1.8, 0.9)
"""Line widths of μ_P, μ_T, μ_B (drawn in that order: one on another stays visible)."""

LEG_COLORS: dict[str, tuple[float, float, float]] = {
    "LF": (0.89, 0.10, 0.11),
    "RF": (0.22, 0.49, 0.72),
    "LH": (0.99, 0.55, 0.0),
    "RH": (0.30, 0.69, 0.29),
}
"""One colour per leg (left red and orange, right blue and green), wherever legs are drawn
apart: the robot's video and its footfall strip."""

LEG_MARKERS: dict[str, str] = {"LF": "o", "RF": "s", "LH": "^", "RH": "D"}
"""One marker shape per leg (matplotlib's codes: circle, square, triangle, diamond): where
legs are drawn beside gaits (the explorer's phase circle), a leg is a shape, not a hue."""

GAIT_COLORS: dict[str, tuple[float, float, float]] = {
    "stand": (0.5, 0.5, 0.5),
    "walk": (1.0, 0.5, 0.05),
    "trot": (0.17, 0.63, 0.17),
    "pace": (0.12, 0.47, 0.71),
    "bound": (0.84, 0.15, 0.16),
    "half-bound": (0.58, 0.4, 0.74),
    "pronk": (0.55, 0.34, 0.29),
    "transverse-gallop": (0.89, 0.47, 0.76),
    "rotary-gallop": (0.74, 0.74, 0.13),
    "irregular": (0.15, 0.15, 0.15),
    "fore-hind-unlocked": (0.09, 0.75, 0.81),
    "left-right-unlocked": (0.0, 0.4, 0.4),
}
"""One colour per gait, in every figure (the gait map, the sweep strips, Hildebrand's plot)."""
if tuple(GAIT_COLORS) != GAITS:  # pragma: no cover - a new gait needs its colour here
    raise RuntimeError("GAIT_COLORS: one colour for each gait of gait.GAITS, in its order")


IN_PHASE: tuple[tuple[str, tuple[tuple[int, int], ...], str], ...] = (
    ("fore pair and hind pair (bound)", ((0, 1), (2, 3)), "bound"),
    ("diagonal pairs (trot)", ((0, 3), (1, 2)), "trot"),
    ("left pair and right pair (pace)", ((0, 2), (1, 3)), "pace"),
)
"""The paper's colours of Fig. 1i–j: a leg in stance in phase with its partner of a pair
(legs in state order) is drawn in that pair's colour, red, green or blue (the gait the
pairing makes: the gait colours of bound, trot and pace). Read from the caption: "the
phase differences between the fore and hind legs, diagonally opposite legs, and left and
right legs are marked in red, green, and blue"; its example, "when the fore and hind legs
are bounding simultaneously, they are marked in red", fixes red as the bound's pairing."""
IN_PHASE_TOL = np.pi / 4
"""Two legs are in phase when their phases differ by less than this (1/8 of a stride)."""
NO_PAIR_COLOR = (0.0, 0.0, 0.0)
"""A leg in stance in phase with no partner (the walk): black, as the paper's stance."""


def in_phase_colors(theta: np.ndarray) -> np.ndarray:
    """Each sample's and leg's colour in the paper's strips, shape (T, 4, 3).

    ``theta`` is (T, 4) phases. The first pairing of :data:`IN_PHASE` that holds
    the leg in phase with its partner gives the colour, else :data:`NO_PAIR_COLOR`.
    """
    theta = np.asarray(theta, dtype=float)
    out = np.empty((*theta.shape, 3))
    out[:] = NO_PAIR_COLOR
    done = np.zeros(theta.shape, dtype=bool)
    for _, pairs, gait in IN_PHASE:
        color = GAIT_COLORS[gait]
        for a, b in pairs:
            d = np.angle(np.exp(1j * (theta[:, a] - theta[:, b])))
            near = np.abs(d) < IN_PHASE_TOL
            for leg in (a, b):
                hit = near & ~done[:, leg]
                out[hit, leg] = color
                done[:, leg] |= near
    return out


STRIP_COLUMNS = 1600
"""Columns of a sweep's stance strip: the samples are binned into them (no moiré)."""


def _strip_image(
    stance: np.ndarray, colors: np.ndarray, columns: int = STRIP_COLUMNS
) -> np.ndarray:
    """RGB image (legs, columns, 3): swing white, stance in its sample's colour.

    ``colors`` is (samples, 3), or (samples, legs, 3) for a colour per leg.
    The samples (tens of thousands along a sweep) are binned into ``columns``
    columns, each drawn as stance where most of its samples are, in the colour
    of its middle sample: an image the screen shows as it is, where drawing
    every sample aliased into moiré.
    """
    n = stance.shape[0]
    cols = min(columns, n)
    edges = np.linspace(0, n, cols + 1).astype(int)
    mid = (edges[:-1] + edges[1:]) // 2
    counts = np.add.reduceat(stance.astype(float), edges[:-1], axis=0)
    share = counts / np.diff(edges)[:, None]
    img = np.ones((stance.shape[1], cols, 3))
    for i in range(stance.shape[1]):
        on = share[:, i] >= 0.5
        leg = colors[mid] if colors.ndim == 2 else colors[mid, i]
        img[i][on] = leg[on]
    return img


def _draw_strip(
    ax: Axes,
    stance: np.ndarray,
    colors: np.ndarray,
    omega: tuple[float, float],
    *,
    falling: bool = False,
    size: float | None = None,
) -> None:
    """One of a ramp's strips against ω (a falling half reversed, so ω grows to the right)."""
    if falling:
        stance, colors = stance[::-1], colors[::-1]
    ax.imshow(
        _strip_image(stance, colors),
        aspect="auto",
        interpolation="nearest",
        extent=(omega[0], omega[1], len(LEGS) - 0.5, -0.5),
    )
    ax.set_yticks(range(len(LEGS)), LEGS, fontsize=size)


def sweep_figure(sweep: Any, sim: Simulation, *, title: str | None = None) -> Figure:
    """Draw the paper's Fig. 1i/j for one sweep.

    Up and down footfall strips against ω, the gait label along the sweep, and
    the body-mode amplitudes.

    Parameters
    ----------
    sweep : gaitmodes.ramps.Ramp
        The windowed analysis of the sweep.
    sim : Simulation
        The same run with recorded states (for the strips and amplitudes).
    """
    plt = load_pyplot()
    t, stance = sim.t, sim.stance
    omega = sim.schedule(t)
    # The paper's strips: a leg in stance in the colour of the pair it is in phase with.
    colors = in_phase_colors(sim.theta)
    up = t <= sweep.t_turn
    down = ~up
    w_lo, w_hi = float(omega.min()), float(omega.max())
    fig, axes = plt.subplots(
        4, 1, figsize=(11.5, 7.5), sharex=True, gridspec_kw={"height_ratios": [1, 1, 1.1, 1.1]}
    )
    for ax, sel, name in ((axes[0], up, "ω rising"), (axes[1], down, "ω falling")):
        _draw_strip(ax, stance[sel], colors[sel], (w_lo, w_hi), falling=name == "ω falling")
        ax.set_ylabel(name, fontsize=9)
    from matplotlib.patches import Patch

    _legend_outside(
        axes[0],
        title="stance, in phase with",
        handles=[
            *(Patch(color=GAIT_COLORS[gait], label=name) for name, _, gait in IN_PHASE),
            Patch(color=NO_PAIR_COLOR, label="no partner (walk)"),
            Patch(facecolor="white", edgecolor="0.6", label="swing"),
        ],
    )
    from matplotlib.lines import Line2D

    ax = axes[2]
    lab_w = np.array(sweep.labels, dtype=object)
    # One evenly spaced row per gait the sweep shows, in the vocabulary's order.
    rows = [g for g in GAITS if g in set(lab_w)]
    ypos = {g: k for k, g in enumerate(rows)}
    for direction, marker, dy in (("up", "^", 0.18), ("down", "v", -0.18)):
        sel = sweep.direction == direction
        ys = np.array([ypos[g] for g in lab_w[sel]]) + dy
        cs = [GAIT_COLORS.get(g, (0.3, 0.3, 0.3)) for g in lab_w[sel]]
        ax.scatter(sweep.omega_mid[sel], ys, c=cs, marker=marker, s=12, lw=0)
    ax.set_yticks(range(len(rows)), rows)
    ax.set_ylim(-0.6, len(rows) - 0.4)
    ax.set_ylabel("gait")
    for tr in sweep.transitions:
        ax.axvline(tr.omega, color="0.6", lw=0.8, ls="-" if tr.direction == "up" else "--")
    # One short legend for the marks and lines of this panel, as they are drawn.
    grey: dict[str, Any] = {"color": "white", "mfc": "0.45", "mec": "0.45"}
    _legend_outside(
        ax,
        handles=[
            Line2D([], [], marker="^", label="window, ω rising", **grey),
            Line2D([], [], marker="v", label="window, ω falling", **grey),
            Line2D([], [], color="0.6", lw=0.8, ls="-", label="transition, rising"),
            Line2D([], [], color="0.6", lw=0.8, ls="--", label="transition, falling"),
        ],
    )
    ax = axes[3]
    for x, name in enumerate(MODES):
        for direction, ls in (("up", "-"), ("down", "--")):
            sel = sweep.direction == direction
            ax.plot(
                sweep.omega_mid[sel],
                sweep.mode_amplitude[sel, x],
                ls=ls,
                color=MODE_COLORS[name],
                lw=MODE_WIDTHS[x] * 0.6,
            )
    ax.set_ylabel("mode amplitude")
    ax.set_xlabel(axis_label("omega"))
    _legend_outside(
        ax,
        handles=[
            *(
                Line2D([], [], color=MODE_COLORS[m], lw=1.4, label=axis_label(f"μ_{m}"))
                for m in MODES
            ),
            Line2D([], [], color="black", lw=1, ls="-", label="ω rising"),
            Line2D([], [], color="black", lw=1, ls="--", label="ω falling"),
        ],
    )
    ax.set_xlim(w_lo, w_hi)
    fig.suptitle(
        title
        or (
            f"{sweep.params.label()}: ω {w_lo:g} → {w_hi:g} → {w_lo:g}, σ = {sweep.sigma:g}, "
            f"{sim.spec.method}, dt = {sim.spec.dt:g}"
        ),
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def save(fig: Figure, stem: str, formats: tuple[str, ...] = (".png", ".svg")) -> list[str]:
    """Save a figure in several formats and close it; returns the paths."""
    paths = [stem + ext for ext in formats]
    try:
        for path in paths:
            write(fig, path)
    finally:
        load_pyplot().close(fig)
    return paths


def save_figure(fig: Figure, path: str) -> str:
    """Save a figure to ``path`` (format from the suffix) and close it."""
    try:
        write(fig, path)
    finally:
        load_pyplot().close(fig)
    return path


def write(fig: Figure, path: str, dpi: int = 130) -> None:
    """``fig.savefig`` into a file aside, renamed to ``path`` when whole.

    (:func:`~gaitmodes.files.atomic`.)

    The format is ``path``'s suffix; a fault of the write raises
    :class:`~gaitmodes.errors.OutputError` and leaves nothing partial.
    """
    from .files import atomic

    fmt = os.path.splitext(path)[1].lstrip(".").lower() or None
    with atomic(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format=fmt)


def _gait_colors() -> dict[str, Any]:
    return dict(GAIT_COLORS)


def _legend_outside(ax: Any, **kwargs: Any) -> None:
    """A legend to the right of the axes, off the data."""
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0, **kwargs)


def _fmt_value(v: Any) -> str:
    return f"{v:g}" if isinstance(v, (int, float)) else str(v)


def gait_map_1d(ds: Any, x: str = "omega") -> Figure:
    """Fraction of starts ending in each gait against ``x``, one panel per other grid value."""
    from .sweeps import gait_fractions

    plt = load_pyplot()
    frac = gait_fractions(ds)
    others = [d for d in frac.dims if d not in ("gait", x)]
    stacked = frac.stack(panel=others) if others else frac.expand_dims(panel=[0])
    n = stacked.sizes["panel"]
    fig, axes = plt.subplots(n, 1, figsize=(9, 2.4 * n + 0.6), sharex=True, squeeze=False)
    colors = _gait_colors()
    for k in range(n):
        ax = axes[k, 0]
        sub = stacked.isel(panel=k)
        for g in sub["gait"].values:
            f = sub.sel(gait=g)
            if float(f.max()) > 0:
                ax.plot(sub[x], f, marker="o", ms=3, color=colors[str(g)], label=str(g))
        label = ", ".join(f"{d} = {_fmt_value(sub[d].item())}" for d in others) if others else ""
        ax.set_title(label, fontsize=9)
        ax.set_ylabel("fraction")
        ax.set_ylim(-0.03, 1.03)
        _legend_outside(ax)
    axes[-1, 0].set_xlabel(axis_label(x))
    fig.tight_layout()
    return fig


SAMPLE_TICKS = 12
"""An axis of at most this many samples is ticked at its samples (the data's resolution)."""


def _positions(values: np.ndarray) -> tuple[np.ndarray, list[str] | None]:
    """Numeric grid values as they are; names (presets) at 0, 1, … with their labels."""
    if np.issubdtype(values.dtype, np.number):
        return values.astype(float), None
    return np.arange(len(values), dtype=float), [str(v) for v in values]


def _cell_extent(xs: np.ndarray, ys: np.ndarray) -> tuple[float, float, float, float]:
    """Image extent with cells centred on the grid values."""
    dx = (xs[-1] - xs[0]) / (len(xs) - 1) if len(xs) > 1 else 1.0
    dy = (ys[-1] - ys[0]) / (len(ys) - 1) if len(ys) > 1 else 1.0
    return (xs[0] - dx / 2, xs[-1] + dx / 2, ys[0] - dy / 2, ys[-1] + dy / 2)


def gait_map_2d(ds: Any, x: str, y: str) -> Figure:
    """The most frequent gait on the (x, y) plane; opacity is its share of the starts."""
    from matplotlib.colors import to_rgba
    from matplotlib.patches import Patch

    from .sweeps import gait_fractions

    plt = load_pyplot()
    frac = gait_fractions(ds)
    others = [d for d in frac.dims if d not in ("gait", x, y)]
    if others:
        frac = frac.isel({d: 0 for d in others})
    frac = frac.transpose("gait", y, x).fillna(0)
    best = frac.argmax("gait").values
    share = frac.max("gait").values
    colors = _gait_colors()
    gaits = list(frac["gait"].values)
    img = np.zeros((*best.shape, 4))
    for iy in range(best.shape[0]):
        for ix in range(best.shape[1]):
            r, g, b, _ = to_rgba(colors[str(gaits[best[iy, ix]])])
            img[iy, ix] = (r, g, b, 0.25 + 0.75 * share[iy, ix])
    (xs, xnames), (ys, ynames) = _positions(frac[x].values), _positions(frac[y].values)
    fig, ax = plt.subplots(figsize=(8, 5), constrained_layout=True)
    ax.imshow(
        img,
        origin="lower",
        aspect="auto",
        interpolation="nearest",
        extent=_cell_extent(xs, ys),
    )
    # The resolution the data has: an axis of a few samples is ticked at them.
    for set_ticks, pos, names in ((ax.set_xticks, xs, xnames), (ax.set_yticks, ys, ynames)):
        if names is not None:
            set_ticks(pos, names)
        elif len(pos) <= SAMPLE_TICKS:
            set_ticks(pos, [f"{v:g}" for v in pos])
    ax.set_xlabel(axis_label(x))
    ax.set_ylabel(axis_label(y))
    used = [g for g in GAITS if g in {gaits[k] for k in np.unique(best)}]
    _legend_outside(ax, handles=[Patch(color=colors[str(g)], label=str(g)) for g in used])
    # The key of the second channel: opacity is the gait's share of the starts.
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import ListedColormap, Normalize

    alphas = np.linspace(0.25, 1.0, 64)
    key = ListedColormap([(0.35, 0.35, 0.35, a) for a in alphas])
    bar = fig.colorbar(
        ScalarMappable(norm=Normalize(0.0, 1.0), cmap=key),
        ax=ax,
        location="bottom",
        fraction=0.05,
        pad=0.18,
        aspect=40,
    )
    bar.set_label("opacity: the share of the starts in the gait drawn", fontsize=8)
    ax.set_title("the most frequent gait of the random starts", fontsize=9)
    return fig


def hildebrand(ds: Any) -> Figure:
    """Hildebrand's plot: mean duty factor against limb phase, one dot per run."""
    plt = load_pyplot()
    code = ds["gait"].values.ravel()
    duty = ds["duty_factor"].mean("leg").values.ravel()
    limb = ds["limb_phase"].values.ravel()
    colors = _gait_colors()
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for c, g in enumerate(GAITS):
        sel = code == c
        if sel.any():
            ax.scatter(limb[sel], duty[sel], s=12, color=colors[g], label=g)
    ax.set_xlabel("limb phase (LF touchdown after LH, fraction of stride)")
    ax.set_ylabel("duty factor")
    ax.set_xlim(0, 1)
    ax.set_title("Hildebrand's plot: duty factor against limb phase, one dot per run", fontsize=9)
    _legend_outside(ax)
    fig.tight_layout()
    return fig


def bifurcation_diagram(
    cont: Any, *, title: str | None = None, transitions: Sequence[tuple[str, float, str, str]] = ()
) -> Figure:
    """Parameter against the largest body mode's amplitude, one line per branch.

    Coloured by gait (the colours of every figure), stable solid, unstable
    dashed, bifurcation points marked (a pronk excites no mode: zero); a
    branch switched to at a branch point is thinner.
    ``transitions`` ``(direction, omega, from, to)`` of sweeps are marks on the
    parameter axis (▲ up, ▼ down, in the colour of the gait arrived at). The
    legend holds what is drawn only.
    """
    plt = load_pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5), constrained_layout=True)
    markers = {"fold": "o", "period-doubling": "s", "torus": "D", "branch-point": "^"}
    for k, b in enumerate(cont.branches):
        x = np.array([p.value for p in b.points])
        y = np.array([max(p.mode_amplitude) for p in b.points])
        st = np.array([p.stable for p in b.points])
        color = GAIT_COLORS.get(b.gait, (0.3, 0.3, 0.3))
        # Runs of equal stability, each drawn with its style (joined at the ends).
        edges = np.flatnonzero(st[1:] != st[:-1]) + 1
        for a, z in zip(np.r_[0, edges], np.r_[edges, len(x)], strict=True):
            seg = slice(max(a - 1, 0), z)
            # A branch switched to at a branch point is drawn thinner.
            lw = (1.8 if st[a] else 1.0) * (0.6 if getattr(b, "parent", None) is not None else 1)
            ax.plot(x[seg], y[seg], color=color, ls="-" if st[a] else "--", lw=lw)
        for bif in cont.bifurcations:
            if bif.branch == k and bif.type in markers:
                v = bif.value
                j = int(np.argmin(np.abs(x - v)))
                ax.plot(v, y[j], markers[bif.type], color=color, mec="black", ms=6)
    # The sweeps' transitions as marks on the parameter axis (▲ up, ▼ down, in the
    # colour of the gait arrived at): no text over the curves.
    from matplotlib.lines import Line2D
    from matplotlib.transforms import blended_transform_factory

    on_axis = blended_transform_factory(ax.transData, ax.transAxes)
    seen_dirs: list[str] = []
    for direction, w, _a, b in transitions:
        if w is None:
            continue
        up = direction == "up"
        ax.plot(
            w,
            0.0,
            "^" if up else "v",
            transform=on_axis,
            clip_on=False,
            ms=7,
            mec="black",
            mew=0.6,
            color=GAIT_COLORS.get(b, (0.5, 0.5, 0.5)),
            zorder=5,
        )
        if direction not in seen_dirs:
            seen_dirs.append(direction)
    gaits = dict.fromkeys(b.gait for b in cont.branches)
    drawn = [t for t in markers if any(x.type == t for x in cont.bifurcations)]
    handles = [Line2D([], [], color=GAIT_COLORS.get(g, "k"), label=g) for g in gaits]
    handles += [Line2D([], [], color="black", ls="-", label="stable")]
    handles += [Line2D([], [], color="black", ls="--", label="unstable")]
    handles += [
        Line2D([], [], color="white", marker=markers[t], mec="black", mfc="grey", label=t)
        for t in drawn
    ]
    handles += [
        Line2D(
            [],
            [],
            color="white",
            marker="^" if d == "up" else "v",
            mec="black",
            mfc="grey",
            label=f"sweep, ω {'up' if d == 'up' else 'down'}: a transition",
        )
        for d in seen_dirs
    ]
    ax.set_xlabel(axis_label(cont.param))
    ax.set_ylabel("amplitude of the largest body mode")
    ax.set_title(title or "branches of periodic orbits")
    _legend_outside(ax, handles=handles)
    return fig


def plane_diagram(
    curves: Any,
    *,
    gait_map: tuple[Sequence[float], Sequence[float], Sequence[Sequence[str]]] | None = None,
    rows: Sequence[tuple[str, float]] = (),
    title: str | None = None,
) -> Figure:
    """Curves of stability changes in the plane (ω, a second parameter), over a gait map.

    ``gait_map`` is ``(omegas, seconds, labels)`` with ``labels[j][i]`` the
    most frequent gait of random starts at ``(omegas[i], seconds[j])``,
    drawn as faint cells; ``rows`` ``(name, value)`` mark presets as lines.
    Each curve is coloured by the branch that changes stability there.
    """
    from matplotlib.colors import to_rgba
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    plt = load_pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5), constrained_layout=True)
    colors = _gait_colors()
    handles: list[Any] = []
    if gait_map is not None:
        xs, ys, labels = (np.asarray(gait_map[0]), np.asarray(gait_map[1]), gait_map[2])
        img = np.zeros((len(ys), len(xs), 4))
        seen = []
        for j in range(len(ys)):
            for i in range(len(xs)):
                g = str(labels[j][i])
                img[j, i] = to_rgba(colors.get(g, "white"), 0.35)
                if g not in seen:
                    seen.append(g)
        ax.imshow(
            img,
            origin="lower",
            aspect="auto",
            interpolation="nearest",
            extent=_cell_extent(xs, ys),
        )
        # The data's resolution: a cell per sample, its centre a minor tick.
        ax.set_xticks(xs, minor=True)
        ax.set_yticks(ys, minor=True)
        ax.tick_params(which="minor", length=3, color="0.4")
        step = [
            f"{axis_label(n)} every {abs(v[1] - v[0]):g}"
            for n, v in (("omega", xs), (curves.param, ys))
            if len(v) > 1
        ]
        handles += [
            Patch(color="none", label="a cell per sample: " + ", ".join(step)),
            *(Patch(color=colors.get(g, "white"), alpha=0.35, label=g) for g in seen),
        ]
    for c in curves.curves:
        ls = ":" if c.kind == "exchange" else "-"
        ax.plot(c.omega, c.second, ls, color=colors.get(c.gait, "black"), lw=1.6)
    for name, value in rows:
        ax.axhline(value, color="black", lw=0.6, ls="--")
        ax.text(ax.get_xlim()[0], value, f" {name}", va="bottom", fontsize=8)
    handles += [
        Line2D([], [], color=colors.get(g, "k"), label=f"{g} changes stability")
        for g in dict.fromkeys(c.gait for c in curves.curves)
    ]
    handles += [
        Line2D([], [], color="black", ls=":", label=f"found along {axis_label(curves.param)}")
    ]
    ax.set_xlabel(axis_label("omega"))
    ax.set_ylabel(axis_label(curves.param))
    ax.set_title(axis_label(title or "where the branches change stability"), fontsize=10)
    _legend_outside(ax, handles=handles)
    return fig


def figure1(cases: Sequence[dict[str, Any]], sweeps: Sequence[dict[str, Any]]) -> Figure:
    """The paper's Figure 1 in one figure: six footfall panels and the two sweeps' strips.

    ``cases`` (Fig. 1c–h, in order): dicts with ``panel``, ``preset``, ``omega``,
    ``paper_gait``, ``paper_duty`` (or None), ``sim`` (recorded) and ``window``
    ``(t0, t1)``. ``sweeps`` (Fig. 1i–j): ``panel``, ``preset``, ``sweep`` (a
    :class:`~gaitmodes.ramps.Ramp`), ``sim`` (its recorded run) and
    ``paper`` (the gaits the paper reports along it). The footfall panels share
    their axes, and so do the strips (ω); the paper's values are written beside
    the measured ones in each panel's title.
    """
    from matplotlib.patches import Patch

    plt = load_pyplot()
    fig = plt.figure(figsize=(11.0, 8.6), constrained_layout=True)
    outer = fig.add_gridspec(2, 1, height_ratios=[1.15, 1.0])
    top = outer[0].subgridspec(2, 3)
    first: Axes | None = None
    for k, c in enumerate(cases):
        ax = fig.add_subplot(top[k // 3, k % 3], sharex=first, sharey=first)
        first = first or ax
        sim, (t0, t1) = c["sim"], c["window"]
        sel = (sim.t >= t0) & (sim.t <= t1)
        ax.imshow(
            sim.stance[sel].T.astype(float),
            aspect="auto",
            cmap="gray_r",
            vmin=0,
            vmax=1,
            interpolation="nearest",
            extent=(t0, t1, len(LEGS) - 0.5, -0.5),
        )
        for y in np.arange(0.5, len(LEGS) - 0.5):
            ax.axhline(y, color="0.6", lw=0.5)
        ax.set_yticks(range(len(LEGS)), LEGS)
        g = sim.gait
        duty = float(np.mean(g.duty_factor))
        paper = c["paper_gait"] + (f", duty {c['paper_duty']:.2f}" if c.get("paper_duty") else "")
        ax.set_title(
            f"({c['panel'][-1]}) {c['preset']}, ω = {c['omega']:g}\n"
            f"here: {g.gait}, duty {duty:.2f}   paper: {paper}",
            fontsize=9,
            loc="left",
        )
        if k % 3:
            ax.tick_params(labelleft=False)
        if k >= 3:
            ax.set_xlabel("t")
        else:
            ax.tick_params(labelbottom=False)
    bottom = outer[1].subgridspec(len(sweeps) * 2, 1)
    shared: Axes | None = None
    for k, s in enumerate(sweeps):
        sweep, sim = s["sweep"], s["sim"]
        colors = in_phase_colors(sim.theta)
        omega = sim.schedule(sim.t)
        up = sim.t <= sweep.t_turn
        lo, hi = float(omega.min()), float(omega.max())
        for j, (sel, arrow) in enumerate(((up, "↑"), (~up, "↓"))):
            ax = fig.add_subplot(bottom[2 * k + j], sharex=shared)
            shared = shared or ax
            _draw_strip(ax, sim.stance[sel], colors[sel], (lo, hi), falling=arrow == "↓", size=7)
            ax.set_ylabel(arrow, rotation=0, labelpad=8, va="center")
            if j == 0:
                found = "; ".join(
                    arrow_
                    + " "
                    + (
                        ", ".join(
                            f"{t.to_gait} {t.omega:.2f}"
                            for t in sweep.transitions
                            if t.direction == d
                        )
                        or "none"
                    )
                    for arrow_, d in (("↑", "up"), ("↓", "down"))
                )
                ax.set_title(
                    f"({s['panel'][-1]}) {s['preset']}: ω rising (↑) then falling (↓)   "
                    f"here: {found}   paper: {' → '.join(s['paper'])}, with hysteresis",
                    fontsize=9,
                    loc="left",
                )
            if 2 * k + j < 2 * len(sweeps) - 1:
                ax.tick_params(labelbottom=False)
            else:
                ax.set_xlabel(axis_label("omega"))
    fig.legend(
        handles=[
            Patch(facecolor="black", label="stance (c–h); in phase with no partner (i–j)"),
            *(
                Patch(color=GAIT_COLORS[gait], label=f"in phase: {name}")
                for name, _, gait in IN_PHASE
            ),
            Patch(facecolor="white", edgecolor="0.6", label="swing"),
        ],
        loc="outside lower center",
        ncol=3,
        fontsize=8,
        frameon=False,
    )
    fig.suptitle(
        "Figure 1, reproduced: gaits from random phases (c–h) and the ramps (i–j)", fontsize=11
    )
    return fig
