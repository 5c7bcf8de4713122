"""Figures name parameters by their symbols (issue 27): ω, γ_P, never ``gamma_P``."""

from __future__ import annotations

import re

import pytest

import gaitmodes as gm
from gaitmodes.model import SYMBOLS
from gaitmodes.plot import axis_label

ASCII_NAMES = re.compile(r"\b(omega|gamma|sigma|delta_gamma)\b|[A-Za-z]_[A-Z]\b")
"""What an axis must not read: a parameter's spelling in code."""


def texts(fig):
    """Every axis label, title and legend entry of a figure."""
    out = []
    for ax in fig.axes:
        out += [ax.get_xlabel(), ax.get_ylabel()]
        leg = ax.get_legend()
        if leg is not None:
            out += [t.get_text() for t in leg.get_texts()]
    return [t for t in out if t]


def test_every_parameter_has_a_symbol_and_its_label_draws_subscripts():
    for name in gm.Params.field_names():
        assert name in SYMBOLS
    assert axis_label("omega") == "ω"
    assert axis_label("gamma_P") == r"γ$_\mathrm{P}$"
    assert axis_label("delta_gamma") == r"γ$_\mathrm{P}$ − γ$_\mathrm{T}$"
    assert axis_label("k_B") == r"k$_\mathrm{B}$"
    assert axis_label("μ_T") == r"μ$_\mathrm{T}$"
    assert axis_label("speed") == "speed"


def test_the_figures_axes_read_symbols_not_code_names():
    from matplotlib.figure import Figure

    from gaitmodes import plot

    plot.load_pyplot()
    c = gm.continuation(
        "horse", param="gamma_P", param_range=(1.9, 2.1), switch=False, gaits=("trot",)
    )
    figs: list[Figure] = [plot.bifurcation_diagram(c)]
    sim = gm.simulate("horse", 1.5, t_end=50.0, window=20.0, record="window")
    figs.append(plot.footfall(sim))
    for fig in figs:
        got = texts(fig)
        assert got, "no labels"
        for t in got:
            assert not ASCII_NAMES.search(re.sub(r"\$[^$]*\$", "", t)), t
    assert figs[0].axes[0].get_xlabel() == r"γ$_\mathrm{P}$"


@pytest.mark.parametrize("param", ["delta_gamma", "g"])
def test_the_curves_figure_names_its_second_parameter(param):
    from matplotlib.lines import Line2D

    from gaitmodes import plot
    from gaitmodes.curves import Curves

    plot.load_pyplot()
    fig = plot.plane_diagram(Curves(param=param, base=0.0, curves=[]))
    ax = fig.axes[0]
    assert ax.get_xlabel() == "ω" and ax.get_ylabel() == axis_label(param)
    entries = [t.get_text() for t in ax.get_legend().get_texts()]
    assert f"found along {axis_label(param)}" in entries
    assert all(isinstance(h, Line2D) for h in ax.get_legend().legend_handles)


def test_the_bifurcation_diagram_legends_what_it_draws_and_writes_nothing_over_it():
    from gaitmodes import plot

    plot.load_pyplot()
    c = gm.continuation("horse", param_range=(1.2, 2.4), switch=False, gaits=("trot", "bound"))
    tr = [("up", 1.6, "walk", "trot"), ("up", 2.2, "trot", "bound"), ("down", 1.9, "bound", "trot")]
    fig = plot.bifurcation_diagram(c, transitions=tr)
    ax = fig.axes[0]
    entries = [t.get_text() for t in ax.get_legend().get_texts()]
    types = {x.type for x in c.bifurcations} & {"fold", "period-doubling", "torus", "branch-point"}
    assert entries == [
        *dict.fromkeys(b.gait for b in c.branches),
        "stable",
        "unstable",
        *[t for t in ("fold", "period-doubling", "torus", "branch-point") if t in types],
        "sweep, ω up: a transition",
        "sweep, ω down: a transition",
    ]
    assert len(ax.texts) == 0  # no rotated labels colliding with the curves
    # The transitions are marks on the parameter axis, at their ω.
    marks = [ln for ln in ax.lines if ln.get_marker() in ("^", "v") and not ln.get_clip_on()]
    assert sorted(float(ln.get_xdata()[0]) for ln in marks) == [1.6, 1.9, 2.2]
    assert all(float(ln.get_ydata()[0]) == 0.0 for ln in marks)


def test_a_mode_lying_on_another_stays_visible():
    from gaitmodes import plot

    plot.load_pyplot()
    sim = gm.simulate("horse", 1.5, t_end=50.0, window=20.0, record="window")
    fig = plot.footfall(sim)
    lines = [ln for ln in fig.axes[1].lines if ln.get_label().startswith("μ")]
    widths = [ln.get_linewidth() for ln in lines]
    assert len(lines) == 3 and widths == sorted(widths, reverse=True) and len(set(widths)) == 3
    zs = [ln.get_zorder() for ln in lines]
    assert zs == sorted(zs)  # the narrower on top of the wider


def test_a_gait_map_shows_the_resolution_its_data_has_and_keys_its_opacity(tmp_path):
    from gaitmodes import plot

    plot.load_pyplot()
    spec = {
        "preset": "horse",
        "grid": {"omega": [0.7, 1.5, 3.0], "gamma_P": [1.7, 2.1]},
        "run": {"seeds": 2, "t_end": 40, "window": 20},
    }
    ds = gm.sweep(spec, tmp_path / "out")
    fig = plot.gait_map_2d(ds, "omega", "gamma_P")
    ax = fig.axes[0]
    # Two γ_P samples: ticked at them (not at 0.05 steps between), ω at its three.
    assert list(ax.get_yticks()) == [1.7, 2.1]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["1.7", "2.1"]
    assert list(ax.get_xticks()) == [0.7, 1.5, 3.0]
    assert ax.get_ylabel() == axis_label("gamma_P") and ax.get_xlabel() == "ω"
    # A key for each channel: colour (the legend) and opacity (a bar).
    assert ax.get_legend() is not None
    bars = [a for a in fig.axes if a is not ax]
    assert len(bars) == 1 and "share of the starts" in bars[0].get_xlabel()


def test_the_sweep_figure_has_even_gait_rows_and_one_legend_of_what_it_draws():
    import numpy as np
    from matplotlib.lines import Line2D

    from gaitmodes import plot

    plot.load_pyplot()
    [ramp] = gm.hysteresis(
        "horse",
        rate=0.02,
        omega_range=(0.5, 3.0),
        seeds=1,
        width=20,
        step=10,
        record_every=5,
        seed=1,
    )
    fig = plot.sweep_figure(ramp, ramp.result[0])
    strips, gaits_ax, modes_ax = fig.axes[0], fig.axes[2], fig.axes[3]
    # The strips are binned to columns a screen shows as they are (no moiré).
    img = strips.get_images()[0].get_array()
    assert img.shape[1] <= plot.STRIP_COLUMNS and img.shape[0] == 4
    assert strips.get_images()[0].get_interpolation() == "nearest"
    # Evenly spaced rows, one per gait the sweep shows, in the vocabulary's order.
    ticks = list(gaits_ax.get_yticks())
    names = [t.get_text() for t in gaits_ax.get_yticklabels()]
    assert ticks == list(range(len(names)))
    assert names == [g for g in gm.GAITS if g in set(ramp.labels)]
    # The legend's marks are the panel's marks: grey triangles for the two directions.
    leg = gaits_ax.get_legend()
    entries = [t.get_text() for t in leg.get_texts()]
    assert entries == [
        "window, ω rising",
        "window, ω falling",
        "transition, rising",
        "transition, falling",
    ]
    markers = [h.get_marker() for h in leg.legend_handles if isinstance(h, Line2D)]
    assert markers[:2] == ["^", "v"]
    drawn = {c.get_paths()[0].vertices.shape[0] for c in gaits_ax.collections}
    assert len(gaits_ax.collections) == 2 and drawn
    # The modes' legend: three colours and two line styles, not six entries.
    m = [t.get_text() for t in modes_ax.get_legend().get_texts()]
    assert m == [axis_label("μ_P"), axis_label("μ_T"), axis_label("μ_B"), "ω rising", "ω falling"]
    assert np.isfinite(ramp.omega_mid).all()
