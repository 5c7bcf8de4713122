"""The report's rendering: Markdown from the numbers, and a self-contained HTML page."""

from __future__ import annotations

import base64
import math
import re
from collections import Counter
from pathlib import Path
from typing import Any

from .stages import label_fractions

__all__ = ["VERDICT_MARKS", "render_html", "render_markdown"]


def plus_minus(mean: float, sd: float, digits: int = 3) -> str:
    """``mean ± sd``, or the mean alone where the spread prints as zero."""
    m, s = f"{mean:.{digits}f}", f"{sd:.{digits}f}"
    return m if float(s) == 0 else f"{m} ± {s}"


def format_spread(d: dict[str, Any]) -> str:
    """Mean, spread and range of a statistic; one number where there is no spread to print.

    (A spread of 1e-17 printed as "0.694 ± 0.000 (range 0.694–0.694)" before.)
    """
    lo, hi = f"{d['min']:.3f}", f"{d['max']:.3f}"
    if lo == hi:
        return f"{d['mean']:.3f} (every run)"
    return f"{plus_minus(d['mean'], d['sd'])} (range {lo}–{hi})"


def _slug(title: str) -> str:
    """An HTML anchor for a heading."""
    return re.sub(r"[^0-9a-z]+", "-", title.lower()).strip("-")


def _contents(parts: list[str]) -> list[str]:
    """A table of contents of the report's ``##`` headings."""
    heads = [p[3:] for p in parts if p.startswith("## ")]
    return ["## Contents", "", *(f"- [{h}](#{_slug(h)})" for h in heads), ""]


def format_fractions(f: dict[str, float]) -> str:
    return ", ".join(f"{k} {v:.0%}" for k, v in f.items())


def format_counts(c: Counter[str]) -> str:
    total = sum(c.values())
    return ", ".join(f"{k} {v / total:.0%}" for k, v in c.most_common())


def _num(x: Any, nd: int = 3) -> str:
    return "—" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{nd}f}"


def _table(header: list[str], rows: list[list[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c).replace("|", "/") for c in r) + " |" for r in rows]
    return "\n".join(lines)


def render_markdown(d: dict[str, Any]) -> str:
    """The report as Markdown (figures linked from ``figures/``)."""
    plan = d["plan"]
    g = d["fig1_gaits"]
    s = d["fig1_sweeps"]
    parts = [
        f"# {d['title']}",
        "",
        f"gaitmodes {d['version']}"
        f"{' — **quick report** (fewer seeds, shorter runs)' if d['quick'] else ''}. "
        f"Built in {d['elapsed_s']} s. Every number below is in `report.json`.",
        "",
        "The paper: Tero, Akiyama, Owaki, Kano, Ishiguro, Kobayashi, *Interlimb neural connection "
        "is not required for gait transition in quadruped locomotion*. The model and its "
        "conventions are stated in the project's `docs/model.md`; the gait labels follow "
        "`docs/gait.md`.",
        "",
        "## Settings",
        "",
        _table(
            ["", "value"],
            [
                ["integrator", f"{plan['method']} (the paper does not give one)"],
                ["time step", f"{plan['dt']} (the paper does not give one)"],
                [
                    "noise σ",
                    f"0 for Fig. 1c–h; {s['sigma']} for the sweeps (the paper does not give σ)",
                ],
                ["seed", plan["seed"]],
                ["random starts per case", plan["seeds"]],
                [
                    "run length (Fig. 1c–h)",
                    f"{plan['t_end']:g}, gait measured over the last {plan['window']:g}",
                ],
                [
                    "sweep",
                    f"ω = 0.35 → 3.0 → 0.35 at rate {plan['sweep_rate']:g}, θ_i(0) = 3π/2, "
                    f"{s['presets']['horse']['n_sweeps']} sweeps per preset",
                ],
                [
                    "sweep analysis",
                    f"windows of {plan['sweep_width']:g} every {plan['sweep_step']:g}",
                ],
            ],
        ),
        "",
        "Presets (common to all figures: g = 0.5, γ_B = 4.0, k_P = 3.9, k_T = 4.0, k_B = 16.0): "
        "horse γ_P = 2.0, γ_T = 1.8; camel γ_P = 1.8, γ_T = 2.0.",
        "",
        "## Claim by claim",
        "",
        _table(
            ["claim", "paper", "measured", "seeds", "verdict"],
            [
                [
                    c["claim"],
                    c["paper"],
                    c["measured"] + (f" — {c['data']['note']}" if c["data"].get("note") else ""),
                    c["seeds"],
                    _verdict(c["verdict"]),
                ]
                for c in d["claims"]
            ],
        ),
        "",
        *(
            [
                "## Figure 1 at a glance",
                "",
                "The six footfall panels (c–h) and the two ramps (i–j) in one figure, as the "
                "paper lays them out, with the paper's gait and duty factor beside the measured "
                "ones in each title. The strips colour a leg in stance by the pair it is in phase "
                "with: the fore pair and the hind pair red (bound), the diagonal pairs green "
                "(trot), the left and right pairs blue (pace), none black (walk); the separate "
                "figures follow.",
                "",
                f"![Figure 1](figures/{g['composite'][0]})",
                "",
            ]
            if g.get("composite")
            else []
        ),
        "## Fig. 1c–h: gaits from random initial phases",
        "",
        f"Each case is run from {g['seeds']} random initial phase sets (σ = 0, {plan['method']}, "
        f"dt = {plan['dt']:g}, t_end = {g['t_end']:g}); the gait is measured over the last "
        f"{g['window']:g} time units and the footfall diagram shows the last "
        f"{plan['plot_span']:g}.",
        "",
        _table(
            [
                "panel",
                "preset",
                "ω",
                "paper",
                "measured (over seeds)",
                "duty factor",
                "stride period",
                "lags LF RF LH RH (shown run)",
                "min lock",
            ],
            [
                [
                    c["panel"],
                    c["preset"],
                    f"{c['omega']:g}",
                    c["paper_gait"],
                    format_fractions(label_fractions(c["labels"])),
                    plus_minus(c["duty_factor"]["mean"], c["duty_factor"]["sd"]),
                    _num(c["stride_period"]["mean"]),
                    " ".join(_num(x, 2) for x in c["shown"]["phase_lag"]),
                    _num(c["min_lock"]),
                ]
                for c in g["cases"]
            ],
        ),
        "",
    ]
    for c in g["cases"]:
        parts += [f"![Fig. {c['panel']}](figures/{c['figure'][0]})", ""]
    parts += [
        "## Fig. 1i–j: the up-and-down sweeps",
        "",
        f"ω rises linearly from 0.35 to 3.0 at rate {s['rate']:g} and falls back, starting from "
        f"θ_i = 3π/2 with σ = {s['sigma']:g} ({s['method']}, dt = {s['dt']:g}, seed {s['seed']}). "
        "Stance is drawn coloured by the in-phase pairs of the gait at that moment: red when the "
        "fore pair and the hind pair each move together (bound), green when the diagonal pairs do "
        "(trot), blue when the left pair and the right pair do (pace); black otherwise (walk and "
        "the rest). Below: the gait label of each window (▲ up, ▼ down) and the body-mode "
        "amplitudes (solid up, dashed down).",
        "",
    ]
    for preset, p in s["presets"].items():
        parts += [
            f"### {preset} (Fig. {p['panel']})",
            "",
            f"![Fig. {p['panel']}](figures/{p['figure'][0]})",
            "",
        ]
        parts += [
            f"Transitions over {p['n_sweeps']} sweeps (trajectory ids 0–{p['n_sweeps'] - 1}):",
            "",
            _table(
                ["direction", "from → to", "ω mean", "sd", "min", "max", "sweeps"],
                [
                    [
                        t["direction"],
                        f"{t['from']} → {t['to']}",
                        _num(t["mean"]),
                        _num(t["sd"]),
                        _num(t["min"]),
                        _num(t["max"]),
                        f"{t['seeds_found']}/{p['n_sweeps']}",
                    ]
                    for t in p["transitions"]
                ],
            ),
            "",
            "Hysteresis loops (ω up − ω down of the same pair of gaits):",
            "",
            _table(
                ["loop", "width mean", "sd", "min", "max"],
                [
                    [k, _num(v["mean"]), _num(v["sd"]), _num(v["min"]), _num(v["max"])]
                    for k, v in p["hysteresis"].items()
                ],
            ),
            "",
        ]
    st = d.get("stability")
    if st:
        parts += [
            "## Why the gaits switch: branches of periodic orbits",
            "",
            "Each gait's periodic orbit followed in ω (rk4, "
            f"{st['steps']} steps a period; docs/stability.md): stable solid, unstable dashed, "
            "bifurcations marked, the sweeps' mean transitions dotted (▲ up, ▼ down). A sweep "
            "at rate r leaves a gait after its branch loses stability at ω_c, by the delay of a "
            "slow passage, √(2 r ln(1/σ) / a) with a the slope of the growth rate "
            "ln|λ|/T past ω_c, plus r·W/2 for the label window W.",
            "",
        ]
        for preset, p in st["presets"].items():
            parts += [f"### {preset}", "", f"![{preset}](figures/{p['figure'][0]})", ""]
            parts += [
                _table(
                    ["gait", "stable for ω in"],
                    [
                        [g, ", ".join(f"[{a:.3f}, {b:.3f}]" for a, b in ws) or "never"]
                        for g, ws in p["windows"].items()
                    ],
                ),
                "",
                _table(
                    [
                        "sweep",
                        "ω observed",
                        "ω_c (stability lost)",
                        "delay",
                        "ω predicted",
                        "explained",
                    ],
                    [
                        [
                            f"{t['direction']} {t['from']} → {t['to']}",
                            _num(t["mean"]),
                            _num(t["omega_c"]),
                            _num(t.get("lag")),
                            _num(t["predicted"]),
                            "yes" if t["explained"] else "no",
                        ]
                        for t in p["transitions"]
                    ],
                ),
                "",
            ]
            if p.get("connections"):
                parts += [
                    "The branches switched to at the branch points, and where they end "
                    "(a branch between two branch points is listed once):",
                    "",
                    _table(
                        ["off", "at ω", "branch", "stable", "ends"],
                        [
                            [
                                r["from"],
                                _num(r["omega"]),
                                r["gait"],
                                "[{:.3f}, {:.3f}]".format(*r["stable"]) if r["stable"] else "no",
                                r["end"],
                            ]
                            for r in p["connections"]
                        ],
                    ),
                    "",
                ]
    plane = st.get("plane") if st else None
    if plane:
        parts += [
            "### From the horse to the camel: the plane (ω, γ_P − γ_T)",
            "",
            "Each stability change of the horse's branches (and each found along γ_P − γ_T at "
            "a gait's own ω, dotted) followed in the plane by two-parameter continuation "
            "(docs/stability.md), over the most frequent gait of "
            f"{plane['map']['seeds']} random starts per cell. The presets are the dashed rows: "
            "the horse at +0.2, the camel at −0.2, γ_P + γ_T fixed.",
            "",
            f"![plane](figures/{plane['figure'][0]})",
            "",
            "Where the curves followed from the horse cross the camel's row:",
            "",
            _table(
                ["branch", "ω at γ_P − γ_T = −0.2"],
                [[g, ", ".join(f"{v:.4f}" for v in vs)] for g, vs in plane["at_camel"].items()],
            ),
            "",
        ]
    if st:
        parts += [
            "## Load and basins",
            "",
            "Where two or more gaits are stable at the same ω, the paper's argument says the "
            "body takes the one of least leg load (the time mean of Σ|r_i|²/2 over the orbit). "
            "Each window of the shown sweep, per direction: is its gait the stable one of lowest "
            "load? And from random starts (deterministic, rk4 or the report's method), the "
            "fraction that ends in each gait, with Wilson 95 % intervals.",
            "",
        ]
        for preset, p in st["presets"].items():
            rows = [
                [
                    direction,
                    v["windows_with_a_choice"],
                    v["lowest_load"],
                    ", ".join(
                        f"{m['omega']:.2f} ({m['gait']}, not {m['lowest']})" for m in v["not"][:6]
                    )
                    + (" …" if len(v["not"]) > 6 else ""),
                ]
                for direction, v in p["load"].items()
            ]
            parts += [
                f"### {preset}",
                "",
                _table(["direction", "windows with a choice", "lowest load", "where not"], rows),
                "",
            ]
            b = p["basins"]
            gaits = sorted({g for r in b["rows"] for g in r["fractions"]})

            def cell(r: dict[str, Any], g: str) -> str:
                if g not in r["fractions"]:
                    return "—"
                f = r["fractions"][g]
                return f"{f['fraction']:.2f} [{f['ci95'][0]:.2f}, {f['ci95'][1]:.2f}]"

            parts += [
                f"Basins: {b['n']} random starts per ω, t_end = {b['t_end']:g}.",
                "",
                _table(
                    ["ω", *gaits],
                    [[f"{r['omega']:g}"] + [cell(r, g) for g in gaits] for r in b["rows"]],
                ),
                "",
            ]
    sens = d["sensitivity"]
    parts += [
        "## What the paper leaves open: time step, integrator, noise",
        "",
        f"The six cases of Fig. 1c–h, {sens['seeds']} random starts each, "
        f"t_end = {sens['t_end']:g}, "
        f"measured over the last {sens['window']:g}.",
        "",
        _table(
            ["variant", "case", "paper", "measured", "duty factor", "stride period"],
            [
                [
                    r["variant"],
                    f"{r['preset']} ω={r['omega']:g}",
                    r["paper_gait"],
                    format_fractions(r["fractions"]),
                    _num(r["duty_factor"]["mean"]),
                    _num(r["stride_period"]["mean"]),
                ]
                for r in sens["rows"]
            ],
        ),
        "",
        "The sweep from equal phases against σ (horse, one sweep each):",
        "",
        _table(
            ["σ", "rate", "gaits seen (windows)", "transitions"],
            [
                [
                    f"{r['sigma']:g}",
                    f"{r['rate']:g}",
                    ", ".join(f"{k} {v}" for k, v in r["gaits_seen"].items()),
                    "; ".join(
                        f"{t['direction']} {t['from']}→{t['to']} at ω={t['omega']:.3f}"
                        for t in r["transitions"]
                    )
                    or "none",
                ]
                for r in sens["sweeps"]
            ],
        ),
        "",
        "With σ = 0 the four legs start equal and stay equal (every mode's forcing cancels), "
        "so the sweep never leaves the pronk: the paper's sweeps need some asymmetry, which "
        "its text attributes to the initial value or noise.",
        "",
    ]
    if "robot" in d:
        from .robot import render_robot

        parts += render_robot(d["robot"])
    # The contents after the title and the opening paragraphs.
    at = parts.index("## Settings")
    return "\n".join([*parts[:at], *_contents(parts), *parts[at:]])


VERDICT_MARKS = {"holds": "✓", "does not hold": "✗", "partly": "◐"}
"""A mark for each verdict: text characters that every common font has (DejaVu, Liberation,
Noto Sans), not emoji (✅ ❌ ⚠️ were empty boxes where no emoji font is installed)."""


def _verdict(v: str) -> str:
    mark = VERDICT_MARKS.get(v)
    if mark is None:
        return v
    return f"{mark} **{v}**" if v == "does not hold" else f"{mark} {v}"


def render_html(md: str, out: Path) -> str:
    """Self-contained HTML: the Markdown rendered, figures embedded as data URIs."""
    from markdown_it import MarkdownIt

    body = MarkdownIt("commonmark").enable("table").render(md)

    def embed(m: re.Match[str]) -> str:
        path = out / m.group(1)
        data = base64.b64encode(path.read_bytes()).decode()
        return f'src="data:image/png;base64,{data}"'

    body = re.sub(r'src="(figures/[^"]+\.png)"', embed, body)
    # Anchors for the table of contents.
    body = re.sub(
        r"<h([23])>(.*?)</h\1>",
        lambda m: f'<h{m[1]} id="{_slug(re.sub("<[^>]+>", "", m[2]))}">{m[2]}</h{m[1]}>',
        body,
    )
    # A wide table scrolls inside its own box: the page never scrolls sideways (420 px).
    body = body.replace("<table>", '<div class="wide"><table>').replace(
        "</table>", "</table></div>"
    )
    style = (
        ".wide{overflow-x:auto;max-width:100%}pre{overflow-x:auto}"
        "body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;"
        "line-height:1.45;color:#222}table{border-collapse:collapse;margin:1em 0;font-size:0.9em}"
        "td,th{border:1px solid #ccc;padding:0.3em 0.6em;vertical-align:top}th{background:#f3f3f3}"
        "img{max-width:100%;border:1px solid #eee}code{background:#f6f6f6;padding:0 0.2em}"
    )
    return (
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'>"
        f"<title>gaitmodes: the paper reproduced</title><style>{style}</style></head>"
        f"<body>{body}</body></html>"
    )
