"""The claims of MODEL.md, one small function each, in the order the report lists them.

Each claim function takes the :class:`Context` (the plan, the gait cases of
Fig. 1c–h, the sweeps of Fig. 1i–j) and adds its verdicts with ``add``;
:func:`stage_claims` runs the registry :data:`CLAIMS` in order.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ..model import Params
from .render import format_counts, format_fractions, format_spread, plus_minus
from .stages import (
    DIAGONALITY_TOL,
    DUTY_TOL,
    PAPER_DIAGONALITY,
    PAPER_DUTY,
    Plan,
    grid_ensemble,
    label_fractions,
)

__all__ = ["CLAIMS", "Context", "stage_claims"]


@dataclass(frozen=True)
class Context:
    """What every claim may read: the plan and the results of the earlier stages."""

    plan: Plan
    cases: dict[tuple[str, float], dict[str, Any]]
    sweeps: dict[str, Any]
    stability: dict[str, Any] | None = None

    @property
    def n(self) -> int:
        """Seeds per case."""
        return self.plan.seeds


class Add(Protocol):
    """Records one claim's verdict."""

    def __call__(
        self, cid: str, claim: str, paper: str, measured: str, seeds: int, holds: Any, **data: Any
    ) -> None: ...


Claim = Callable[[Context, Add], None]
CLAIMS: list[Claim] = []
"""The claims, in the report's order."""


def claim(f: Claim) -> Claim:
    """Register a claim function (in definition order)."""
    CLAIMS.append(f)
    return f


def stage_claims(
    plan: Plan,
    gaits: dict[str, Any],
    sweeps: dict[str, Any],
    stability: dict[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """Every claim of MODEL.md: what the paper says, what was measured, whether it holds."""
    claims: list[dict[str, Any]] = []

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

    ctx = Context(plan, {(c["preset"], c["omega"]): c for c in gaits["cases"]}, sweeps, stability)
    for f in CLAIMS:
        f(ctx, add)
    return claims


@claim
def paper_gaits(ctx: Context, add: Add) -> None:
    cases, n = ctx.cases, ctx.n
    for (preset, omega), c in cases.items():
        frac = c["fraction_expected"]
        got = ", ".join(f"{k} {v:.0%}" for k, v in label_fractions(c["labels"]).items())
        add(
            f"gait-{preset}-{omega:g}",
            f"Fig. {c['panel']}: the {preset} at ω = {omega:g} {c['paper_gait']}s",
            c["paper_gait"],
            got,
            n,
            frac == 1.0 or ("partly" if frac >= 0.5 else False),
        )


@claim
def duty_factors(ctx: Context, add: Add) -> None:
    cases = ctx.cases
    for gait, omega in (("walk", 0.7), ("trot", 1.5), ("bound", 3.0)):
        d = cases[("horse", omega)]["duty_factor"]
        ok = d["mean"] is not None and abs(d["mean"] - PAPER_DUTY[gait]) <= DUTY_TOL
        add(
            f"duty-{gait}",
            f"duty factor of the {gait} (horse, ω = {omega:g})",
            f"{PAPER_DUTY[gait]:.2f}",
            format_spread(d),
            d["n"],
            ok,
            tolerance=DUTY_TOL,
        )


@claim
def stand_at_omega0(ctx: Context, add: Add) -> None:
    plan, n = ctx.plan, ctx.n
    # Standing at ω = 0: the legs settle; which posture they take.
    ens, _ = grid_ensemble(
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
        f"all runs stand still ({format_counts(Counter(ens.labels))}); all four legs at 3π/2 in "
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


@claim
def stop_at_small_omega(ctx: Context, add: Add) -> None:
    plan, n = ctx.plan, ctx.n
    # Small ω: the legs stop. Scan to find where they start to move.
    scan = [0.1, 0.2, 0.3, 0.35, 0.4, 0.5]
    cases_s = [(Params.preset(p), w) for p in ("horse", "camel") for w in scan]
    ens, groups = grid_ensemble(plan, cases_s, n, t_end=plan.scan_t_end)
    rows: list[dict[str, Any]] = []
    for (p, w), g in zip(cases_s, groups, strict=True):
        rows.append(
            {
                "preset": p.label(),
                "omega": w,
                "fractions": label_fractions([ens.labels[j] for j in g]),
            }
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
            f"{r['preset']} ω={r['omega']:g}: {format_fractions(r['fractions'])}"
            for r in rows
            if r["omega"] in (0.3, 0.35, 0.4)
        ),
        n,
        all(v is not None for v in stop_max.values()),
        scan=rows,
    )


@claim
def no_gait_at_large_omega(ctx: Context, add: Add) -> None:
    plan, n = ctx.plan, ctx.n
    # Large ω: no stable gait.
    big = [5.0, 8.0, 12.0]
    cases_b = [(Params.preset("horse", sigma=0.01), w) for w in big]
    ens, groups = grid_ensemble(plan, cases_b, n, t_end=plan.scan_t_end)
    rows: list[dict[str, Any]] = []
    for (_, w), g in zip(cases_b, groups, strict=True):
        gs = [ens.gaits[j] for j in g]
        rows.append(
            {
                "omega": w,
                "fractions": label_fractions([x.gait for x in gs]),
                "min_lock": float(min(min(x.lock) if x.gait != "stand" else 0 for x in gs)),
            }
        )
    irregular = all(r["fractions"].get("irregular", 0) == 1.0 for r in rows)
    add(
        "no-gait-large-omega",
        "for very large ω no stable gait forms",
        "no stable gait",
        "; ".join(
            f"ω={r['omega']:g}: {format_fractions(r['fractions'])} (min lock {r['min_lock']:.3f})"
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


@claim
def no_walk_without_gravity(ctx: Context, add: Add) -> None:
    plan, n = ctx.plan, ctx.n
    # g = 0: walking is not stable.
    walk_omegas = [0.5, 0.7, 1.0]
    cases_g = [(Params.preset(p, g=0.0), w) for p in ("horse", "camel") for w in walk_omegas]
    ens, groups = grid_ensemble(plan, cases_g, n)
    rows: list[dict[str, Any]] = [
        {"preset": p.label(), "omega": w, "fractions": label_fractions([ens.labels[j] for j in g])}
        for (p, w), g in zip(cases_g, groups, strict=True)
    ]
    walks = sum(r["fractions"].get("walk", 0) for r in rows)
    add(
        "g0-no-walk",
        "with g = 0 walking is not stable",
        "no walk",
        "; ".join(
            f"{r['preset'].split(' ')[0]} ω={r['omega']:g}: {format_fractions(r['fractions'])}"
            for r in rows
        ),
        n,
        walks == 0,
        scan=rows,
    )


@claim
def horse_never_paces(ctx: Context, add: Add) -> None:
    plan, n = ctx.plan, ctx.n
    # The horse never paces; the camel does.
    omegas = [round(x, 2) for x in np.linspace(0.4, 3.2, 8 if plan.quick else 15)]
    cases_h = [(Params.preset(p), w) for p in ("horse", "camel") for w in omegas]
    ens, groups = grid_ensemble(plan, cases_h, n, t_end=plan.scan_t_end)
    per: dict[str, Counter[str]] = {"horse": Counter(), "camel": Counter()}
    for (p, _), g in zip(cases_h, groups, strict=True):
        per[p.label()].update(ens.labels[j] for j in g)
    add(
        "horse-never-paces",
        "the horse never paces (the camel does)",
        "no pace",
        f"horse over ω ∈ [0.4, 3.2] ({len(omegas)} values): {format_counts(per['horse'])}; "
        f"camel: {format_counts(per['camel'])}",
        n,
        per["horse"]["pace"] == 0 and per["camel"]["pace"] > 0,
        omegas=omegas,
        horse=dict(per["horse"]),
        camel=dict(per["camel"]),
    )


@claim
def hysteresis(ctx: Context, add: Add) -> None:
    sweeps = ctx.sweeps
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
        "; ".join(f"{p} {k}: width {plus_minus(v['mean'], v['sd'])} in ω" for p, k, v in loops)
        + f" (σ = {sweeps['sigma']:g}, rate {sweeps['rate']:g})",
        sweeps["presets"]["horse"]["n_sweeps"],
        ok,
    )


@claim
def walk_diagonality(ctx: Context, add: Add) -> None:
    cases, n = ctx.cases, ctx.n
    # Walk diagonality.
    diag = [cases[(p, 0.7)]["diagonality"] for p in ("horse", "camel")]
    means = [d["mean"] for d in diag if d["mean"] is not None]
    ok = bool(means) and all(abs(m - PAPER_DIAGONALITY) <= DIAGONALITY_TOL for m in means)
    add(
        "walk-diagonality",
        "the walk's diagonality (fore–hind phase lag) is about 0.2",
        "≈ 0.2",
        "; ".join(
            f"{p}: {plus_minus(d['mean'], d['sd'])}"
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


@claim
def resonance(ctx: Context, add: Add) -> None:
    cases, n = ctx.cases, ctx.n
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


@claim
def transitions_at_stability_loss(ctx: Context, add: Add) -> None:
    """Each sweep transition comes where the gait it leaves loses its stability.

    Within the delay of a slow passage through the bifurcation, which
    stage_stability derives.
    """
    if ctx.stability is None:
        return
    rows = [(p, t) for p, d in ctx.stability["presets"].items() for t in d["transitions"]]
    bad = [f"{p} {t['direction']} {t['from']}→{t['to']}" for p, t in rows if not t["explained"]]
    add(
        "transitions-at-stability-loss",
        "each sweep transition falls where the gait it leaves loses stability, within the "
        "delay the ramp explains",
        "(not in the paper: why the gaits switch)",
        "; ".join(
            f"{p} {t['direction']} {t['from']}→{t['to']}: ω = {t['mean']:.3f} observed, "
            + (
                f"{t['predicted']:.3f} predicted (ω_c = {t['omega_c']:.3f} + delay {t['lag']:.3f}, "
                f"within {t['tolerance']:.3f})"
                if t["predicted"] is not None
                else "no stability loss of that branch nearby"
            )
            for p, t in rows
        )
        + (f"; not explained: {', '.join(bad)}" if bad else ""),
        sum(int(d.get("n_sweeps", 0)) for d in ctx.sweeps["presets"].values()),
        not bad or ("partly" if len(bad) < len(rows) else False),
    )


@claim
def lowest_load(ctx: Context, add: Add) -> None:
    """The paper's argument that the body selects the gait of least load, per sweep direction."""
    if ctx.stability is None:
        return
    parts, total, good = [], 0, 0
    for preset, d in ctx.stability["presets"].items():
        for direction, v in d["load"].items():
            n, k = v["windows_with_a_choice"], v["lowest_load"]
            total, good = total + n, good + k
            miss = sorted({round(m["omega"], 2) for m in v["not"]})
            where = f" (not at ω ≈ {miss[0]:g}–{miss[-1]:g})" if miss else ""
            parts.append(f"{preset} {direction}: lowest load in {k} of {n} windows{where}")
    add(
        "lowest-load",
        "where two gaits are stable, the sweep settles into the one of lower leg load",
        "the body selects an energy-efficient gait",
        "; ".join(parts) + " (load: the time mean of Σ|r_i|²/2 over the orbit)",
        sum(int(d.get("n_sweeps", 0)) for d in ctx.sweeps["presets"].values()),
        True if good == total else ("partly" if good else False),
    )
