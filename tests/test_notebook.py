"""Results show themselves in Jupyter (issue 28): the `_repr_html_` of each result."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import gaitmodes as gm
from gaitmodes.plot import GAIT_COLORS, STANCE_COLOR


def hexcolor(rgb) -> str:
    from matplotlib.colors import to_hex

    return to_hex(rgb)


def test_a_simulation_shows_its_gait_duty_factors_and_footfalls():
    sim = gm.simulate("horse", 1.5, t_end=400.0, window=100.0, record="window")
    page = sim._repr_html_()
    g = sim.gait
    assert f'color:{hexcolor(GAIT_COLORS["trot"])}">trot</b>' in page
    for leg, d in zip(gm.LEGS, g.duty_factor, strict=True):
        assert f"{leg}&nbsp;{d:.2f}" in page
    assert f"{g.stride_period:.3f}" in page
    # The footfall diagram: the recorded stance of the last 20 time units,
    # one row per leg, each bar where the states say stance.
    svg = ET.fromstring(page[page.index("<svg") : page.index("</svg>") + 6])
    ns = "{http://www.w3.org/2000/svg}"
    bars = [r for r in svg.iter(ns + "rect") if r.get("fill") == hexcolor(STANCE_COLOR)]
    assert bars
    t, st = sim.t, sim.stance
    sel = t >= 380.0
    share = st[sel].mean()  # the stance share drawn equals the states'
    width = 360.0 - 26.0 - 4
    drawn = sum(float(r.get("width")) for r in bars) / (4 * width)
    assert drawn == pytest.approx(share, abs=0.02)


def test_a_simulation_that_recorded_nothing_draws_from_its_events():
    sim = gm.simulate("camel", 1.5, t_end=400.0, window=100.0, record="none")
    page = sim._repr_html_()
    assert ">pace</b>" in page and "<svg" in page
    assert page.count("<rect") > 8


def test_an_ensemble_shows_its_tally():
    ens = gm.ensemble("camel", 1.5, n=40, t_end=800.0, window=100.0, seed=2)
    page = ens._repr_html_()
    from collections import Counter

    tally = Counter(str(x) for x in ens.labels)
    assert "Ensemble of 40 runs" in page
    for name, k in tally.items():
        assert re.search(rf">{re.escape(name)}</td>.*?</span>{k} \(", page), name
    assert sum(int(k) for k in re.findall(r"</span>(\d+) \(", page)) == 40


def test_an_orbit_shows_its_period_multipliers_and_stability():
    o = gm.orbit("horse", 1.5, gait="trot")
    page = o._repr_html_()
    assert f"{o.period:.6f}" in page
    lead = max(abs(z) for z in o.floquet.nontrivial)
    assert f"{lead:.4f}" in page
    verdict = "stable" if o.floquet.stable else "unstable"
    assert f"<b>{verdict}</b>" in page and o.floquet.stable == (lead < 1)


def test_a_continuation_shows_its_branches_and_its_diagram():
    c = gm.continuation(
        "horse", param="gamma_P", param_range=(1.9, 2.1), switch=False, gaits=("trot",)
    )
    page = c._repr_html_()
    assert "Continuation in gamma_P" in page and "trot branch" in page
    assert 'src="data:image/png;base64,' in page
    pts = c.branches[0].points
    assert f"{pts[0].value:.3f} … {pts[-1].value:.3f}" in page


def test_text_in_the_html_is_escaped():
    from gaitmodes.notebook import _table

    assert "<script>" not in _table([("<script>", "x")])
    assert np.isfinite(1.0)
