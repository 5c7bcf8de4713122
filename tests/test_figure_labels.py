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
    out = [fig._suptitle.get_text()] if fig._suptitle is not None else []
    for ax in fig.axes:
        out += [ax.get_xlabel(), ax.get_ylabel(), ax.get_title(), ax.get_title(loc="left")]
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
    # The strips are the paper's: a leg in stance in its in-phase pair's colour.
    entries0 = [t.get_text() for t in strips.get_legend().get_texts()]
    assert entries0 == [*(n for n, _, _ in plot.IN_PHASE), "no partner (walk)", "swing"]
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


def test_the_strips_colour_each_leg_by_the_pair_it_is_in_phase_with():
    # The paper's Fig. 1i–j: a leg in stance in phase with its partner is red
    # (fore pair and hind pair: bound), green (diagonal: trot) or blue (left
    # and right pairs: pace); in phase with none (the walk) it is black.
    import numpy as np

    from gaitmodes import plot
    from gaitmodes.gait import GAIT_PATTERNS

    C = plot.GAIT_COLORS
    for gait, colour in (("bound", C["bound"]), ("trot", C["trot"]), ("pace", C["pace"])):
        lag = np.array(GAIT_PATTERNS[gait])  # each leg's lag behind LF, in strides
        theta = (1.0 - 2 * np.pi * lag)[None, :]
        got = plot.in_phase_colors(theta)[0]
        assert np.allclose(got, colour), gait
    walk = (1.0 - 2 * np.pi * np.array(GAIT_PATTERNS["walk"]))[None, :]
    assert np.allclose(plot.in_phase_colors(walk)[0], plot.NO_PAIR_COLOR)
    # Within the tolerance (1/8 of a stride) and past it.
    near = np.array([[0.0, np.pi / 4 - 0.01, np.pi, np.pi + np.pi / 4 + 0.01]])
    got = plot.in_phase_colors(near)[0]
    assert np.allclose(got[0], C["bound"]) and np.allclose(got[1], C["bound"])
    assert np.allclose(got[2], plot.NO_PAIR_COLOR) and np.allclose(got[3], plot.NO_PAIR_COLOR)
    # Wrapped phases: 0.05 and 2π − 0.05 are in phase.
    wrap = np.array([[0.05, 2 * np.pi - 0.05, 3.0, 1.0]])
    assert np.allclose(plot.in_phase_colors(wrap)[0][:2], C["bound"])


def _small_figure1():
    from gaitmodes import plot
    from gaitmodes.reproduce.stages import figure1_runs

    plot.load_pyplot()
    cases, sweeps = figure1_runs(t_end=400.0, rate=0.02, seed=2)
    return plot.figure1(cases, sweeps), cases, sweeps


def test_the_composite_figure_1_shares_its_axes_and_writes_the_papers_values():
    import numpy as np

    from gaitmodes import plot

    fig, cases, _ = _small_figure1()
    feet, strips = fig.axes[:6], fig.axes[6:]
    assert len(strips) == 4
    # Shared axes: the six footfall panels one time axis and one leg axis, the
    # four strips one ω axis.
    for ax in feet[1:]:
        assert ax.get_shared_x_axes().joined(feet[0], ax)
        assert ax.get_shared_y_axes().joined(feet[0], ax)
    for ax in strips[1:]:
        assert ax.get_shared_x_axes().joined(strips[0], ax)
    assert strips[-1].get_xlabel() == "ω" and strips[0].get_xlim() == pytest.approx((0.35, 3.0))
    # The paper's values beside the measured ones.
    for ax, c in zip(feet, cases, strict=True):
        title = ax.get_title(loc="left")
        assert f"({c['panel'][-1]}) {c['preset']}, ω = {c['omega']:g}" in title
        assert f"here: {c['sim'].gait.gait}" in title and f"paper: {c['paper_gait']}" in title
        if c["paper_duty"]:
            assert f"duty {c['paper_duty']:.2f}" in title
    assert "paper: walk → trot → bound" in strips[0].get_title(loc="left")
    assert "paper: walk → pace → bound" in strips[2].get_title(loc="left")
    # One legend, of what the strips and panels draw; the strips hold no other colour.
    [leg] = fig.legends
    entries = [t.get_text() for t in leg.get_texts()]
    assert [e for e in entries if e.startswith("in phase: ")] == [
        "in phase: " + name for name, _, _ in plot.IN_PHASE
    ]
    allowed = {tuple(np.round(c, 3)) for c in (*plot.GAIT_COLORS.values(), (1.0, 1.0, 1.0))}
    for ax in strips:
        img = ax.get_images()[0].get_array()
        colours = {tuple(np.round(v, 3)) for v in img.reshape(-1, 3)}
        assert colours <= allowed | {tuple(plot.NO_PAIR_COLOR)}, colours - allowed
    for t in texts(fig):
        assert not ASCII_NAMES.search(re.sub(r"\$[^$]*\$", "", t)), t


def test_the_plane_shows_its_samples_and_reads_unicode():
    import numpy as np

    from gaitmodes import plot
    from gaitmodes.curves import Curves

    plot.load_pyplot()
    xs, ys = [0.5, 0.75, 1.0], [-0.1, 0.0, 0.1]
    grid = [["walk", "walk", "trot"], ["walk", "trot", "trot"], ["pace", "pace", "trot"]]
    fig = plot.plane_diagram(
        Curves(param="delta_gamma", base=0.0, curves=[]),
        gait_map=(xs, ys, grid),
        title="stability changes in (ω, γ_P − γ_T)",
    )
    ax = fig.axes[0]
    # Each sample a tick (a minor one where no major tick is; matplotlib drops a minor
    # tick that falls on a major one).
    for axis, values in ((ax.xaxis, xs), (ax.yaxis, ys)):
        ticks = np.concatenate([axis.get_majorticklocs(), axis.get_minorticklocs()])
        assert all(np.isclose(ticks, v).any() for v in values), (ticks, values)
    assert list(ax.xaxis.get_minorticklocs()) == [0.75]  # between the major 0.5 and 1.0
    entries = [t.get_text() for t in ax.get_legend().get_texts()]
    assert entries[0] == f"a cell per sample: ω every 0.25, {axis_label('delta_gamma')} every 0.1"
    assert ax.get_title() == f"stability changes in (ω, {axis_label('delta_gamma')})"
    for t in texts(fig):
        assert not ASCII_NAMES.search(re.sub(r"\$[^$]*\$", "", t)), t
