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
