"""The explorer draws with the report's colours (issue 27): one definition, sent in hello."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

pytest.importorskip("starlette")

from matplotlib.colors import to_hex

from gaitmodes.explore.protocol import LIMITS
from gaitmodes.explore.server import STATIC, hello
from gaitmodes.model import LEGS, MODES
from gaitmodes.plot import GAIT_COLORS, LEG_MARKERS, MODE_COLORS, STANCE_COLOR, SWING_COLOR


def test_hello_sends_every_colour_the_report_uses():
    h = hello(LIMITS)
    assert h["mode_colors"] == {m: to_hex(MODE_COLORS[m]) for m in MODES}
    assert h["mode_colors"]["P"] == to_hex("tab:blue") and h["mode_colors"]["B"] == to_hex(
        "tab:red"
    )
    # Legs are shapes on the page, not hues a gait has (they were red, blue, orange, green).
    assert h["leg_markers"] == {leg: LEG_MARKERS[leg] for leg in LEGS}
    assert len(set(h["leg_markers"].values())) == 4 and "leg_colors" not in h
    assert h["stance_color"] == to_hex(STANCE_COLOR) and h["swing_color"] == to_hex(SWING_COLOR)
    # A foot in the air is not drawn in any gait's colour (it was the walk's orange).
    assert h["swing_color"] not in {to_hex(c) for c in GAIT_COLORS.values()}


def _chromatic(text: str) -> list[str]:
    """Hex colours in ``text`` that are not greys (r = g = b)."""
    out = []
    for h in re.findall(r"#([0-9a-fA-F]{6}|[0-9a-fA-F]{3})\b", text):
        rgb = [h[i] * 2 for i in range(3)] if len(h) == 3 else [h[i : i + 2] for i in (0, 2, 4)]
        if len(set(x.lower() for x in rgb)) > 1:
            out.append("#" + h)
    return out


def test_the_page_defines_no_colour_of_its_own():
    js = Path(STATIC / "app.js").read_text()
    assert _chromatic(js) == []  # every colour of the drawings comes from hello
    assert "palette()" in js and "mode_colors" in js and "leg_markers" in js
    # The style sheet: greys only, but for the error line's red (text, not data).
    css = [
        r for r in Path(STATIC / "style.css").read_text().splitlines() if not r.startswith("#error")
    ]
    assert _chromatic("\n".join(css)) == []
