"""The paper reproduced, claim by claim: ``gaitmodes reproduce`` / ``make reproduce``.

Every number comes from the batch engine; every run is keyed by a seed and a
trajectory id, so the report is reproducible bit for bit. The output folder
holds ``index.html`` (self-contained), ``report.md``, ``report.json`` (every
number in the report) and ``figures/*.png|svg``.
"""

from __future__ import annotations

import base64
import json
import math
import re
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .model import PRESETS, Params
from .result import Ensemble
from .simulate import ensemble

__all__ = ["CONFIGS", "Plan", "reproduce"]

CONFIGS: tuple[tuple[str, float, str, str], ...] = (
    ("horse", 0.7, "walk", "1c"),
    ("horse", 1.5, "trot", "1d"),
    ("horse", 3.0, "bound", "1e"),
    ("camel", 0.7, "walk", "1f"),
    ("camel", 1.5, "pace", "1g"),
    ("camel", 3.0, "bound", "1h"),
)
"""(preset, ω, gait the paper reports, figure panel)."""

PAPER_DUTY = {"walk": 0.69, "trot": 0.61, "bound": 0.60}
DUTY_TOL = 0.02
PAPER_DIAGONALITY = 0.2
DIAGONALITY_TOL = 0.05


@dataclass(frozen=True)
class Plan:
    """How much to run. ``Plan.full()`` is the report; ``Plan.quick()`` a short check."""

    quick: bool
    seeds: int
    t_end: float
    window: float
    plot_span: float
    sweep_rate: float
    sweep_seeds: int
    sweep_sigma: float
    sweep_width: float
    sweep_step: float
    sens_seeds: int
    sens_t_end: float
    scan_t_end: float
    dt: float = 0.01
    method: str = "euler"
    seed: int = 1

    @classmethod
    def full(cls) -> Plan:
        """The report as ``make reproduce`` builds it (a few minutes on 2 cores)."""
        return cls(
            quick=False,
            seeds=8,
            t_end=10_000.0,
            window=300.0,
            plot_span=30.0,
            sweep_rate=1e-4,
            sweep_seeds=6,
            sweep_sigma=0.01,
            sweep_width=200.0,
            sweep_step=100.0,
            sens_seeds=4,
            sens_t_end=5_000.0,
            scan_t_end=5_000.0,
        )

    @classmethod
    def quick_plan(cls) -> Plan:
        """A reduced report in well under a minute (fewer seeds, shorter runs)."""
        return cls(
            quick=True,
            seeds=3,
            t_end=3_000.0,
            window=300.0,
            plot_span=30.0,
            sweep_rate=5e-4,
            sweep_seeds=2,
            sweep_sigma=0.01,
            sweep_width=100.0,
            sweep_step=50.0,
            sens_seeds=2,
            sens_t_end=1_500.0,
            scan_t_end=1_500.0,
        )


# ---------------------------------------------------------------------------
# Running


def _grid(
    plan: Plan,
    cases: list[tuple[Params, float]],
    seeds: int,
    *,
    t_end: float | None = None,
    window: float | None = None,
    record: str | float = "none",
    first_id: int = 0,
    **kw: Any,
) -> tuple[Ensemble, list[list[int]]]:
    """One engine call for every (case, seed); returns the ensemble and the indices per case."""
    # Seed-major order: seed 0 of every case comes first, so a one-seed grid of
    # the same cases reproduces those runs exactly (same trajectory ids).
    params = [p for _ in range(seeds) for p, _ in cases]
    omegas = [w for _ in range(seeds) for _, w in cases]
    run = {"dt": plan.dt, "method": plan.method, "seed": plan.seed, **kw}
    ens = ensemble(
        params,
        omegas,
        n=len(params),
        t_end=t_end or plan.t_end,
        window=window or plan.window,
        record=record,
        first_id=first_id,
        **run,
    )
    return ens, [[k * len(cases) + c for k in range(seeds)] for c in range(len(cases))]


def _stats(x: list[float] | np.ndarray) -> dict[str, float | None]:
    a = np.asarray([v for v in x if v is not None and np.isfinite(v)], dtype=float)
    if not len(a):
        return {"mean": None, "sd": None, "min": None, "max": None, "n": 0}
    return {
        "mean": float(a.mean()),
        "sd": float(a.std(ddof=1)) if len(a) > 1 else 0.0,
        "min": float(a.min()),
        "max": float(a.max()),
        "n": len(a),
    }


def _fractions(labels: list[str]) -> dict[str, float]:
    c = Counter(labels)
    return {k: v / len(labels) for k, v in sorted(c.items(), key=lambda kv: -kv[1])}


def _diagonality(limb_phase: float) -> float:
    return float(min(limb_phase % 1.0, 1.0 - limb_phase % 1.0))


def stage_gaits(plan: Plan, figdir: Path) -> dict[str, Any]:
    """Fig. 1c–h: six runs from random phases, over several seeds, with footfall plots."""
    from .plot import footfall, save

    cases = [(Params.preset(p), w) for p, w, _, _ in CONFIGS]
    ens, groups = _grid(plan, cases, plan.seeds)
    # The drawn run is seed 0 of each case again, recording the last plot_span.
    shown, _ = _grid(plan, cases, 1, record=plan.plot_span)
    out = []
    for c, (preset, omega, expected, panel) in enumerate(CONFIGS):
        gs = [ens.gaits[j] for j in groups[c]]
        labels = [g.gait for g in gs]
        sim = shown[c]
        if not np.array_equal(sim.final_state, ens.raw["state"][groups[c][0]]):
            raise RuntimeError("the drawn run differs from its ensemble member")
        g0 = sim.gait
        stem = str(figdir / f"fig{panel}_{preset}_omega{omega:g}")
        t1 = sim.spec.t_end
        fig = footfall(
            sim,
            window=(t1 - plan.plot_span, t1),
            title=(
                f"Fig. {panel}: {preset}, ω = {omega:g}, t ∈ [{t1 - plan.plot_span:g}, {t1:g}]"
                f" → {g0.gait}{' (' + g0.sequence + ')' if g0.sequence else ''}\n"
                f"duty [{', '.join(f'{x:.2f}' for x in g0.duty_factor)}]  "
                f"lag behind LF [{', '.join(f'{x:.2f}' for x in g0.phase_lag)}]\n"
                f"{plan.method}, dt = {plan.dt:g}, σ = 0, random initial phases "
                f"(seed {plan.seed}, trajectory id {sim.trajectory_id})"
            ),
        )
        paths = save(fig, stem)
        out.append(
            {
                "panel": panel,
                "preset": preset,
                "omega": omega,
                "paper_gait": expected,
                "labels": labels,
                "fraction_expected": labels.count(expected) / len(labels),
                "duty_factor": _stats([float(np.mean(g.duty_factor)) for g in gs]),
                "stride_period": _stats([g.stride_period for g in gs]),
                "min_lock": float(min(min(g.lock) for g in gs)),
                "shown": {
                    **g0.to_dict(),
                    "trajectory_id": sim.trajectory_id,
                    "mode_amplitude": [float(x) for x in sim.mode_amplitude],
                },
                "diagonality": _stats([_diagonality(g.limb_phase) for g in gs if g.gait == "walk"]),
                "sequences": dict(Counter(g.sequence for g in gs if g.sequence)),
                "mode_amplitude": [
                    _stats(
                        [
                            float(ens.raw["mode_max"][j, x] - ens.raw["mode_min"][j, x]) / 2
                            for j in groups[c]
                        ]
                    )
                    for x in range(3)
                ],
                "figure": [Path(p).name for p in paths],
            }
        )
    return {"seeds": plan.seeds, "t_end": plan.t_end, "window": plan.window, "cases": out}


def stage_sweeps(plan: Plan, figdir: Path) -> dict[str, Any]:
    """Fig. 1i–j: up-and-down sweeps from θ = 3π/2, transitions and loop widths over seeds."""
    from .hysteresis import hysteresis
    from .plot import save, sweep_figure

    common: dict[str, Any] = {
        "rate": plan.sweep_rate,
        "seed": plan.seed,
        "dt": plan.dt,
        "method": plan.method,
        "width": plan.sweep_width,
        "step": plan.sweep_step,
    }
    out: dict[str, Any] = {"sigma": plan.sweep_sigma, **common, "presets": {}}
    for preset, panel in (("horse", "1i"), ("camel", "1j")):
        shown = hysteresis(preset, sigma=plan.sweep_sigma, seeds=1, record_every=10, **common)[0]
        rest = (
            hysteresis(
                preset, sigma=plan.sweep_sigma, seeds=plan.sweep_seeds - 1, first_id=1, **common
            )
            if plan.sweep_seeds > 1
            else []
        )
        sweeps = [shown, *rest]
        sim = shown.result[0]
        paths = save(
            sweep_figure(
                shown,
                sim,
                title=(
                    f"Fig. {panel}: {preset}, ω = 0.35 → 3.0 → 0.35 at rate {plan.sweep_rate:g}, "
                    f"θ(0) = 3π/2, σ = {plan.sweep_sigma:g}, {plan.method}, dt = {plan.dt:g}, "
                    f"seed {plan.seed}, trajectory 0"
                ),
            ),
            str(figdir / f"fig{panel}_{preset}_sweep"),
        )
        table: dict[tuple[str, str, str], list[float]] = {}
        for s in sweeps:
            for tr in s.transitions:
                table.setdefault((tr.direction, tr.from_gait, tr.to_gait), []).append(tr.omega)
        widths: dict[str, list[float]] = {}
        for s in sweeps:
            for w in s.widths():
                widths.setdefault(w["gaits"], []).append(w["width"])
        out["presets"][preset] = {
            "panel": panel,
            "figure": [Path(p).name for p in paths],
            "per_seed": [
                {
                    "trajectory_id": s.trajectory_id,
                    "transitions": [t.to_dict() for t in s.transitions],
                }
                for s in sweeps
            ],
            "transitions": [
                {"direction": d, "from": a, "to": b, **_stats(v), "seeds_found": len(v)}
                for (d, a, b), v in sorted(
                    table.items(),
                    key=lambda kv: (
                        kv[0][0] != "up",
                        np.mean(kv[1]) * (1 if kv[0][0] == "up" else -1),
                    ),
                )
            ],
            "hysteresis": {k: _stats(v) for k, v in widths.items()},
            "labels_shown": shown.to_dict()["windows"],
            "n_sweeps": len(sweeps),
        }
    return out


def stage_claims(plan: Plan, gaits: dict[str, Any], sweeps: dict[str, Any]) -> list[dict[str, Any]]:
    """Every claim of MODEL.md: what the paper says, what was measured, whether it holds."""
    claims: list[dict[str, Any]] = []
    cases = {(c["preset"], c["omega"]): c for c in gaits["cases"]}
    n = plan.seeds

    def add(
        cid: str, claim: str, paper: str, measured: str, seeds: int, holds: Any, **data: Any
    ) -> None:
        verdict = {True: "holds", False: "does not hold"}.get(holds, holds)
        claims.append(
            {
                "id": cid,
                "claim": claim,
                "paper": paper,
                "measured": measured,
                "seeds": seeds,
                "verdict": verdict,
                "data": data,
            }
        )

    for (preset, omega), c in cases.items():
        frac = c["fraction_expected"]
        got = ", ".join(f"{k} {v:.0%}" for k, v in _fractions(c["labels"]).items())
        add(
            f"gait-{preset}-{omega:g}",
            f"Fig. {c['panel']}: the {preset} at ω = {omega:g} {c['paper_gait']}s",
            c["paper_gait"],
            got,
            n,
            frac == 1.0 or ("partly" if frac >= 0.5 else False),
        )
    for gait, omega in (("walk", 0.7), ("trot", 1.5), ("bound", 3.0)):
        d = cases[("horse", omega)]["duty_factor"]
        ok = d["mean"] is not None and abs(d["mean"] - PAPER_DUTY[gait]) <= DUTY_TOL
        add(
            f"duty-{gait}",
            f"duty factor of the {gait} (horse, ω = {omega:g})",
            f"{PAPER_DUTY[gait]:.2f}",
            _spread(d),
            d["n"],
            ok,
            tolerance=DUTY_TOL,
        )

    # Standing at ω = 0: the legs settle; which posture they take.
    ens, _ = _grid(
        plan,
        [(Params.preset("horse"), 0.0), (Params.preset("camel"), 0.0)],
        n,
        t_end=300.0,
        window=100.0,
    )
    final = np.mod(ens.raw["state"][:, :4], 2 * np.pi)
    at_stance = np.abs(final - 1.5 * np.pi) < 1e-6
    at_swing = np.abs(final - 0.5 * np.pi) < 1e-6
    all_stance = int(at_stance.all(axis=1).sum())
    lifted = Counter(int(k) for k in at_swing.sum(axis=1)[~at_stance.all(axis=1)])
    still = set(ens.labels) == {"stand"}
    settled = bool((at_stance | at_swing).all())
    add(
        "stand-omega0",
        "with ω = 0 every leg settles into stance at θ = 3π/2",
        "θ_i → 3π/2",
        f"all runs stand still ({_fmt_count(Counter(ens.labels))}); all four legs at 3π/2 in "
        f"{all_stance} of {len(final)} random starts; the others hold "
        + (
            ", ".join(f"{k} leg(s) lifted at θ = π/2 ({v} runs)" for k, v in sorted(lifted.items()))
            or "—"
        )
        + " (t = 300)",
        2 * n,
        True if all_stance == len(final) else ("partly" if still and settled else False),
        all_stance=all_stance,
        runs=len(final),
        lifted=dict(lifted),
        note=(
            "Besides the posture with every leg down, the body's static deflection holds a "
            "lifted leg up: N_i > 0 makes θ = π/2 stable for that leg. The paper's argument "
            "assumes the body at rest (μ = 0)."
        )
        if all_stance < len(final)
        else "",
    )

    # Small ω: the legs stop. Scan to find where they start to move.
    scan = [0.1, 0.2, 0.3, 0.35, 0.4, 0.5]
    cases_s = [(Params.preset(p), w) for p in ("horse", "camel") for w in scan]
    ens, groups = _grid(plan, cases_s, n, t_end=plan.scan_t_end)
    rows: list[dict[str, Any]] = []
    for (p, w), g in zip(cases_s, groups, strict=True):
        rows.append(
            {"preset": p.label(), "omega": w, "fractions": _fractions([ens.labels[j] for j in g])}
        )
    stop_max = {
        preset: max(
            [
                r["omega"]
                for r in rows
                if r["preset"] == preset and r["fractions"].get("stand") == 1.0
            ],
            default=None,
        )
        for preset in ("horse", "camel")
    }
    add(
        "stop-small-omega",
        "for very small ω the legs stop",
        "legs stop",
        "every seed stands "
        + " and ".join(
            f"up to ω = {v:g} ({k})" if v is not None else f"at no ω scanned ({k})"
            for k, v in stop_max.items()
        )
        + "; "
        + "; ".join(
            f"{r['preset']} ω={r['omega']:g}: {_fmt_frac(r['fractions'])}"
            for r in rows
            if r["omega"] in (0.3, 0.35, 0.4)
        ),
        n,
        all(v is not None for v in stop_max.values()),
        scan=rows,
    )

    # Large ω: no stable gait.
    big = [5.0, 8.0, 12.0]
    cases_b = [(Params.preset("horse", sigma=0.01), w) for w in big]
    ens, groups = _grid(plan, cases_b, n, t_end=plan.scan_t_end)
    rows = []
    for (_, w), g in zip(cases_b, groups, strict=True):
        gs = [ens.gaits[j] for j in g]
        rows.append(
            {
                "omega": w,
                "fractions": _fractions([x.gait for x in gs]),
                "min_lock": float(min(min(x.lock) if x.gait != "stand" else 0 for x in gs)),
            }
        )
    irregular = all(r["fractions"].get("irregular", 0) == 1.0 for r in rows)
    add(
        "no-gait-large-omega",
        "for very large ω no stable gait forms",
        "no stable gait",
        "; ".join(
            f"ω={r['omega']:g}: {_fmt_frac(r['fractions'])} (min lock {r['min_lock']:.3f})"
            for r in rows
        )
        + " (horse, σ = 0.01)",
        n,
        irregular,
        scan=rows,
        note=(
            "A locked pronk (all four legs in phase) is what forms here instead; "
            "no walk, trot, pace or bound does."
        )
        if not irregular
        else "",
    )

    # g = 0: walking is not stable.
    walk_omegas = [0.5, 0.7, 1.0]
    cases_g = [(Params.preset(p, g=0.0), w) for p in ("horse", "camel") for w in walk_omegas]
    ens, groups = _grid(plan, cases_g, n)
    rows = [
        {"preset": p.label(), "omega": w, "fractions": _fractions([ens.labels[j] for j in g])}
        for (p, w), g in zip(cases_g, groups, strict=True)
    ]
    walks = sum(r["fractions"].get("walk", 0) for r in rows)
    add(
        "g0-no-walk",
        "with g = 0 walking is not stable",
        "no walk",
        "; ".join(
            f"{r['preset'].split(' ')[0]} ω={r['omega']:g}: {_fmt_frac(r['fractions'])}"
            for r in rows
        ),
        n,
        walks == 0,
        scan=rows,
    )

    # The horse never paces; the camel does.
    omegas = [round(x, 2) for x in np.linspace(0.4, 3.2, 8 if plan.quick else 15)]
    cases_h = [(Params.preset(p), w) for p in ("horse", "camel") for w in omegas]
    ens, groups = _grid(plan, cases_h, n, t_end=plan.scan_t_end)
    per: dict[str, Counter[str]] = {"horse": Counter(), "camel": Counter()}
    for (p, _), g in zip(cases_h, groups, strict=True):
        per[p.label()].update(ens.labels[j] for j in g)
    add(
        "horse-never-paces",
        "the horse never paces (the camel does)",
        "no pace",
        f"horse over ω ∈ [0.4, 3.2] ({len(omegas)} values): {_fmt_count(per['horse'])}; "
        f"camel: {_fmt_count(per['camel'])}",
        n,
        per["horse"]["pace"] == 0 and per["camel"]["pace"] > 0,
        omegas=omegas,
        horse=dict(per["horse"]),
        camel=dict(per["camel"]),
    )

    # Hysteresis.
    loops = []
    for preset, d in sweeps["presets"].items():
        for k, v in d["hysteresis"].items():
            loops.append((preset, k, v))
    ok = bool(loops) and all(
        v["min"] is not None and v["min"] > 0 for _, k, v in loops if "bound" in k
    )
    add(
        "hysteresis",
        "gait transitions along the up-and-down sweep show hysteresis",
        "hysteresis",
        "; ".join(f"{p} {k}: width {_pm(v['mean'], v['sd'])} in ω" for p, k, v in loops)
        + f" (σ = {sweeps['sigma']:g}, rate {sweeps['rate']:g})",
        sweeps["presets"]["horse"]["n_sweeps"],
        ok,
    )

    # Walk diagonality.
    diag = [cases[(p, 0.7)]["diagonality"] for p in ("horse", "camel")]
    means = [d["mean"] for d in diag if d["mean"] is not None]
    ok = bool(means) and all(abs(m - PAPER_DIAGONALITY) <= DIAGONALITY_TOL for m in means)
    add(
        "walk-diagonality",
        "the walk's diagonality (fore–hind phase lag) is about 0.2",
        "≈ 0.2",
        "; ".join(
            f"{p}: {_pm(d['mean'], d['sd'])}"
            for p, d in zip(("horse", "camel"), diag, strict=True)
            if d["mean"] is not None
        )
        + " (limb phase folded to [0, ½]; sequences "
        + ", ".join(f"{p}: {cases[(p, 0.7)]['sequences']}" for p in ("horse", "camel"))
        + ")",
        n,
        ok,
        tolerance=DIAGONALITY_TOL,
    )

    # Resonance: the trot excites the twist, the pace the roll, the bound the pitch.
    dominant = {}
    for (preset, omega), c in cases.items():
        amp = [m["mean"] for m in c["mode_amplitude"]]
        dominant[f"{preset} {omega:g}"] = "PTB"[int(np.argmax(amp))]
    expect = {"horse 1.5": "T", "camel 1.5": "P", "horse 3": "B", "camel 3": "B"}
    add(
        "resonance",
        "each gait rides on one body mode: trot on μ_T, pace on μ_P, bound on μ_B",
        "trot: μ_T large; bound: μ_B",
        ", ".join(f"{k}: μ_{v}" for k, v in dominant.items()),
        n,
        all(dominant[k] == v for k, v in expect.items()),
    )
    return claims


def stage_sensitivity(plan: Plan) -> dict[str, Any]:
    """How the gaits depend on what the paper leaves open: dt, integrator, σ."""
    cases = [(Params.preset(p), w) for p, w, _, _ in CONFIGS]
    variants: list[tuple[str, dict[str, Any]]] = [
        ("dt = 0.01 (euler, σ = 0)", {"dt": 0.01}),
        ("dt = 0.001 (euler, σ = 0)", {"dt": 0.001}),
        ("heun (dt = 0.01, σ = 0)", {"method": "heun"}),
        ("rk4 (dt = 0.01, σ = 0)", {"method": "rk4"}),
        ("σ = 0.01 (euler, dt = 0.01)", {"sigma": 0.01}),
        ("σ = 0.05 (euler, dt = 0.01)", {"sigma": 0.05}),
    ]
    rows = []
    for name, v in variants:
        v = dict(v)
        sigma = v.pop("sigma", 0.0)
        sub = Plan(**{**asdict(plan), **v})
        ens, groups = _grid(
            sub,
            [(p.replace(sigma=sigma), w) for p, w in cases],
            plan.sens_seeds,
            t_end=plan.sens_t_end,
        )
        for (preset, omega, expected, _), g in zip(CONFIGS, groups, strict=True):
            gs = [ens.gaits[j] for j in g]
            rows.append(
                {
                    "variant": name,
                    "preset": preset,
                    "omega": omega,
                    "paper_gait": expected,
                    "fractions": _fractions([x.gait for x in gs]),
                    "duty_factor": _stats([float(np.mean(x.duty_factor)) for x in gs]),
                    "stride_period": _stats([x.stride_period for x in gs]),
                }
            )
    # The sweep from equal phases needs noise; σ = 0 keeps the legs together.
    from .hysteresis import hysteresis

    sweep_rows = []
    for sigma in (0.0, 0.01, 0.05):
        sw = hysteresis(
            "horse",
            sigma=sigma,
            seeds=1,
            rate=max(plan.sweep_rate, 5e-4),
            seed=plan.seed,
            width=100.0,
            step=50.0,
        )[0]
        sweep_rows.append(
            {
                "sigma": sigma,
                "rate": max(plan.sweep_rate, 5e-4),
                "gaits_seen": dict(Counter(sw.labels)),
                "transitions": [t.to_dict() for t in sw.transitions],
            }
        )
    return {
        "seeds": plan.sens_seeds,
        "t_end": plan.sens_t_end,
        "window": plan.window,
        "rows": rows,
        "sweeps": sweep_rows,
    }


def _pm(mean: float, sd: float) -> str:
    """``mean ± sd``, or the mean alone where every run gave the same number."""
    return f"{mean:.3f}" if sd == 0 else f"{mean:.3f} ± {sd:.3f}"


def _spread(d: dict[str, Any]) -> str:
    """Mean, spread and range of a statistic; one number where there is no spread."""
    if d["min"] == d["max"]:
        return f"{d['mean']:.3f} (every run)"
    return f"{_pm(d['mean'], d['sd'])} (range {d['min']:.3f}–{d['max']:.3f})"


def _slug(title: str) -> str:
    """An HTML anchor for a heading."""
    return re.sub(r"[^0-9a-z]+", "-", title.lower()).strip("-")


def _contents(parts: list[str]) -> list[str]:
    """A table of contents of the report's ``##`` headings."""
    heads = [p[3:] for p in parts if p.startswith("## ")]
    return ["## Contents", "", *(f"- [{h}](#{_slug(h)})" for h in heads), ""]


def _fmt_frac(f: dict[str, float]) -> str:
    return ", ".join(f"{k} {v:.0%}" for k, v in f.items())


def _fmt_count(c: Counter[str]) -> str:
    total = sum(c.values())
    return ", ".join(f"{k} {v / total:.0%}" for k, v in c.most_common())


# ---------------------------------------------------------------------------
# The report


def reproduce(
    out: str | Path = "report",
    *,
    quick: bool = False,
    progress: bool | Callable[[str, int, int], None] = False,
) -> dict[str, Any]:
    """Build the reproduction report in ``out``; returns every number in it.

    Parameters
    ----------
    out : path
        Output folder (created).
    quick : bool
        A reduced report (fewer seeds, shorter runs) in well under a minute.
    progress : bool or callable
        A progress bar, or ``progress(stage, done, total)`` after each stage.
    """
    from . import __version__

    plan = Plan.quick_plan() if quick else Plan.full()
    out = Path(out)
    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    stages = ["Fig. 1c–h", "Fig. 1i–j", "claims", "sensitivity", "report"]
    tick = _stage_bar(progress, stages)
    t0 = time.perf_counter()
    tick(0)
    gaits = stage_gaits(plan, figdir)
    tick(1)
    sweeps = stage_sweeps(plan, figdir)
    tick(2)
    claims = stage_claims(plan, gaits, sweeps)
    tick(3)
    sens = stage_sensitivity(plan)
    tick(4)
    data = {
        "title": "gaitmodes: the paper reproduced",
        "version": __version__,
        "quick": plan.quick,
        "plan": asdict(plan),
        "presets": {k: Params.preset(k).as_dict() for k in PRESETS},
        "fig1_gaits": gaits,
        "fig1_sweeps": sweeps,
        "claims": claims,
        "sensitivity": sens,
        "elapsed_s": None,
    }
    data["elapsed_s"] = round(time.perf_counter() - t0, 1)
    md = render_markdown(data)
    (out / "report.md").write_text(md)
    (out / "index.html").write_text(render_html(md, out))
    (out / "report.json").write_text(json.dumps(_clean(data), indent=1, allow_nan=False))
    tick(5)
    return data


def _stage_bar(progress: Any, stages: list[str]) -> Callable[[int], None]:
    if callable(progress):
        return lambda k: progress(stages[min(k, len(stages) - 1)], k, len(stages))
    if not progress:
        return lambda k: None
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    bar = Progress(
        TextColumn("{task.description:<14}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=Console(stderr=True),
    )
    task = bar.add_task(stages[0], total=len(stages))
    bar.start()

    def tick(k: int) -> None:
        bar.update(task, completed=k, description=stages[min(k, len(stages) - 1)])
        if k >= len(stages):
            bar.stop()

    return tick


def _clean(v: Any) -> Any:
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {str(k): _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, (np.floating, np.integer)):
        return _clean(v.item())
    return v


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
                    _fmt_frac(_fractions(c["labels"])),
                    f"{_num(c['duty_factor']['mean'])} ± {_num(c['duty_factor']['sd'])}",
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
                    _fmt_frac(r["fractions"]),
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
    # The contents after the title and the opening paragraphs.
    at = parts.index("## Settings")
    return "\n".join([*parts[:at], *_contents(parts), *parts[at:]])


def _verdict(v: str) -> str:
    return {"holds": "✅ holds", "does not hold": "❌ **does not hold**", "partly": "⚠️ partly"}.get(
        v, v
    )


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
    style = (
        "body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;"
        "line-height:1.45;color:#222}table{border-collapse:collapse;margin:1em 0;font-size:0.9em}"
        "td,th{border:1px solid #ccc;padding:0.3em 0.6em;vertical-align:top}th{background:#f3f3f3}"
        "img{max-width:100%;border:1px solid #eee}code{background:#f6f6f6;padding:0 0.2em}"
    )
    return (
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>gaitmodes: the paper reproduced</title><style>{style}</style></head>"
        f"<body>{body}</body></html>"
    )
