"""How results show themselves in Jupyter: the ``_repr_html_`` of each result.

A :class:`~gaitmodes.Simulation` shows its gait, stride and each leg's duty
factor, lag and lock, with a small footfall diagram; an
:class:`~gaitmodes.Ensemble` its gait tally; an :class:`~gaitmodes.Orbit` its
period, multipliers and stability; a :class:`~gaitmodes.Continuation` its
branches and bifurcations with the diagram. Every colour is the report's
(:mod:`gaitmodes.plot`); every text is escaped.
"""

from __future__ import annotations

import html
from collections import Counter
from typing import TYPE_CHECKING, Any

import numpy as np

from .gait import flag_runs
from .model import LEGS

if TYPE_CHECKING:
    from .branches import Continuation
    from .orbits import Orbit
    from .result import Ensemble, Simulation

__all__ = ["FOOTFALL_SPAN", "continuation_html", "ensemble_html", "orbit_html", "simulation_html"]

FOOTFALL_SPAN = 20.0
"""Time units the footfall diagram of a simulation shows (its last)."""

_STYLE = (
    "font-family:system-ui,sans-serif;font-size:13px;border-collapse:collapse;margin:2px 0 6px 0"
)
_CELL = "padding:1px 8px;text-align:left;border-bottom:1px solid #e4e4e4"


def _hex(rgb: Any) -> str:
    from matplotlib.colors import to_hex

    return str(to_hex(rgb))


def _table(rows: list[tuple[str, str]], head: str | None = None) -> str:
    """Two columns: a name and its (already escaped) value."""
    out = [f'<table style="{_STYLE}">']
    if head:
        out.append(f'<tr><th colspan="2" style="{_CELL};font-size:14px">{head}</th></tr>')
    for name, value in rows:
        out.append(
            f'<tr><td style="{_CELL};color:#555">{html.escape(name)}</td>'
            f'<td style="{_CELL}">{value}</td></tr>'
        )
    out.append("</table>")
    return "".join(out)


def _legs(values: Any, digits: int = 2, skip_first: bool = False) -> str:
    return "&nbsp; ".join(
        f"{leg}&nbsp;{float(v):.{digits}f}"
        for k, (leg, v) in enumerate(zip(LEGS, values, strict=False))
        if not (skip_first and k == 0)
    )


def _gait(name: str) -> str:
    from .plot import GAIT_COLORS

    color = _hex(GAIT_COLORS.get(name, (0.2, 0.2, 0.2)))
    return f'<b style="color:{color}">{html.escape(name)}</b>'


def _footfall_svg(sim: Simulation, span: float = FOOTFALL_SPAN) -> str:
    """The last ``span`` time units of stance, one row per leg.

    From the recorded states, or the events where nothing was recorded.
    """
    from .plot import STANCE_COLOR

    t1 = float(sim.spec.t_end)
    t0 = max(t1 - sim.spec.n_steps * sim.spec.dt, t1 - span)  # the run's start, or span back
    if t1 <= t0:
        return ""
    w, row, left = 360.0, 13.0, 26.0

    def x(t: float) -> float:
        return left + (t - t0) / (t1 - t0) * (w - left - 4)

    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0f}" height="{4 * row + 18:.0f}" '
        f'role="img" aria-label="footfalls, t {t0:g} to {t1:g}">'
    ]
    ink = _hex(STANCE_COLOR)
    intervals = _stance_intervals(sim, t0, t1)
    for i, leg in enumerate(LEGS):
        y = 2 + i * row
        parts.append(
            f'<text x="0" y="{y + 10:.1f}" font-size="11" font-family="sans-serif">{leg}</text>'
        )
        parts.append(
            f'<rect x="{left}" y="{y:.1f}" width="{w - left - 4:.1f}" '
            f'height="{row - 3:.1f}" fill="#f6f6f6"/>'
        )
        for a, b in intervals[i]:
            parts.append(
                f'<rect x="{x(a):.1f}" y="{y:.1f}" width="{max(0.6, x(b) - x(a)):.1f}" '
                f'height="{row - 3:.1f}" fill="{ink}"/>'
            )
    parts.append(
        f'<text x="{left}" y="{4 * row + 14:.1f}" font-size="11" fill="#666" '
        f'font-family="sans-serif">t {t0:g} … {t1:g} (stance dark)</text></svg>'
    )
    return "".join(parts)


def _stance_intervals(sim: Simulation, t0: float, t1: float) -> list[list[tuple[float, float]]]:
    t = sim.t
    if len(t) >= 2 and t[-1] >= t1 - 1e-9 and t[0] <= t0 + 1e-9:
        sel = (t >= t0) & (t <= t1)
        ts, st = t[sel], sim.stance[sel]
        out = []
        for i in range(len(LEGS)):
            starts, ends, on = flag_runs(st[:, i])
            out.append(
                [
                    (float(ts[a]), float(ts[min(b, len(ts) - 1)]))
                    for a, b, v in zip(starts, ends, on, strict=True)
                    if v
                ]
            )
        return out
    out = []
    for td, lo in zip(sim.touchdowns, sim.liftoffs, strict=True):
        iv = []
        for a in td[td <= t1]:
            later = lo[lo > a]
            b = float(later[0]) if len(later) else t1
            if b >= t0:
                iv.append((max(float(a), t0), min(b, t1)))
        out.append(iv)
    return out


def simulation_html(sim: Simulation) -> str:
    """A simulation: its gait, stride, each leg's duty factor, lag and lock, its footfalls."""
    g = sim.gait
    seq = f" ({html.escape(g.sequence)} sequence)" if g.sequence else ""
    rows = [
        ("gait", _gait(g.gait) + seq),
        ("stride period", f"{g.stride_period:.3f}"),
        ("duty factor", _legs(g.duty_factor)),
        ("lag behind LF (strides)", _legs(g.phase_lag, skip_first=True)),
        ("lock (1: locked)", _legs(g.lock, skip_first=True)),
        ("window", f"t {g.window[0]:g} … {g.window[1]:g}"),
        (
            "run",
            html.escape(
                f"{sim.params_label()}, {sim.spec.method}, dt = {sim.spec.dt:g}, "
                f"t_end = {sim.spec.t_end:g}"
            ),
        ),
        ("status", html.escape(f"{sim.status}: {sim.message}")),
    ]
    return f"<div>{_table(rows, 'Simulation')}{_footfall_svg(sim)}</div>"


def ensemble_html(ens: Ensemble) -> str:
    """An ensemble: how many runs ended in each gait, as bars in the gaits' colours."""
    from .plot import GAIT_COLORS

    tally = Counter(str(x) for x in ens.labels)
    n = max(1, sum(tally.values()))
    rows = []
    for name, k in tally.most_common():
        color = _hex(GAIT_COLORS.get(name, (0.2, 0.2, 0.2)))
        bar = (
            f'<span style="display:inline-block;width:{160 * k / n:.1f}px;height:10px;'
            f'background:{color};margin-right:6px"></span>{k} ({100 * k / n:.0f} %)'
        )
        rows.append((name, bar))
    head = f"Ensemble of {len(ens)} runs"
    return _table(rows or [("gaits", "none")], head)


def orbit_html(orbit: Orbit) -> str:
    """An orbit: its gait, period, leading multipliers and stability."""
    if not orbit.success:
        return _table([("status", html.escape(f"{orbit.status}: {orbit.message}"))], "Orbit")
    fl = orbit.floquet
    mult = sorted(fl.nontrivial, key=lambda z: -abs(z))[:4]
    shown = ", ".join(
        f"{abs(z):.4f}" + (f"∠{np.angle(z):+.2f}" if abs(z.imag) > 1e-12 else "") for z in mult
    )
    verdict = "stable" if fl.stable else "unstable"
    rows = [
        ("gait", _gait(orbit.gait)),
        ("ω", f"{orbit.omega:g}"),
        ("period", f"{orbit.period:.6f}"),
        ("|multipliers| (largest four, trivial one left out)", shown),
        ("trivial multiplier's error", f"{fl.trivial_error:.1e}"),
        ("stability", f"<b>{verdict}</b> (decay rate {orbit.decay_rate:.4f} a time unit)"),
        ("duty factor", _legs(orbit.duty_factor)),
    ]
    return _table(rows, "Orbit")


def continuation_html(cont: Continuation) -> str:
    """A continuation: its branches and bifurcations, and the diagram."""
    import base64
    import io

    from .plot import bifurcation_diagram, load_pyplot

    rows = [
        (
            f"{b.gait} branch",
            f"{len(b.points)} points, {cont.param} "
            f"{b.points[0].value:.3f} … {b.points[-1].value:.3f}",
        )
        for b in cont.branches
        if b.points
    ]
    rows += [
        (f"{x.type}", f"{cont.branches[x.branch].gait} branch at {cont.param} = {x.value:.4f}")
        for x in cont.bifurcations
        if x.type != "end"
    ]
    plt = load_pyplot()
    fig = bifurcation_diagram(cont)
    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png", dpi=80)
    finally:
        plt.close(fig)
    img = base64.b64encode(buf.getvalue()).decode("ascii")
    return (
        f"<div>{_table(rows, f'Continuation in {html.escape(cont.param)}')}"
        '<img alt="bifurcation diagram" style="max-width:640px" '
        f'src="data:image/png;base64,{img}"/></div>'
    )
