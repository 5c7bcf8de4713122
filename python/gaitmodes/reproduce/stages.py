"""The reproduction's stages: the gaits of Fig. 1c–h, the sweeps of Fig. 1i–j, sensitivity."""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import asdict, dataclass
from itertools import pairwise
from pathlib import Path
from typing import Any

import numpy as np

from ..model import Params
from ..result import Ensemble
from ..simulation import ensemble

__all__ = [
    "CONFIGS",
    "PAPER_READ",
    "Plan",
    "figure1_runs",
    "stage_figure1",
    "stage_gaits",
    "stage_sensitivity",
    "stage_sweeps",
]

CONFIGS: tuple[tuple[str, float, str, str], ...] = (
    ("horse", 0.7, "walk", "1c"),
    ("horse", 1.5, "trot", "1d"),
    ("horse", 3.0, "bound", "1e"),
    ("camel", 0.7, "walk", "1f"),
    ("camel", 1.5, "pace", "1g"),
    ("camel", 3.0, "bound", "1h"),
)
"""(preset, ω, gait the paper reports, figure panel)."""
PAPER_READ = (9970.0, 10000.0)
"""The time span Fig. 1c–h read the gait off, after random initial phases."""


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
            t_end=PAPER_READ[1],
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
        """A reduced report (fewer seeds, shorter runs): under a minute on two idle cores."""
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


def grid_ensemble(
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


def label_fractions(labels: list[str]) -> dict[str, float]:
    c = Counter(labels)
    return {k: v / len(labels) for k, v in sorted(c.items(), key=lambda kv: -kv[1])}


def _diagonality(limb_phase: float) -> float:
    return float(min(limb_phase % 1.0, 1.0 - limb_phase % 1.0))


def stage_gaits(plan: Plan, figdir: Path, drawn: dict[str, Any] | None = None) -> dict[str, Any]:
    """Fig. 1c–h: six runs from random phases, over several seeds, with footfall plots.

    ``drawn`` (a dict) receives each panel's drawn run, for :func:`stage_figure1`.
    """
    from ..plot import footfall, save

    cases = [(Params.preset(p), w) for p, w, _, _ in CONFIGS]
    ens, groups = grid_ensemble(plan, cases, plan.seeds)
    # The drawn run is seed 0 of each case again, recording the last plot_span.
    shown, _ = grid_ensemble(plan, cases, 1, record=plan.plot_span)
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
        if drawn is not None:
            drawn[panel] = {
                "panel": panel,
                "preset": preset,
                "omega": omega,
                "paper_gait": expected,
                "paper_duty": PAPER_DUTY.get(expected),
                "sim": sim,
                "window": (t1 - plan.plot_span, t1),
            }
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


def stage_sweeps(plan: Plan, figdir: Path, drawn: dict[str, Any] | None = None) -> dict[str, Any]:
    """Fig. 1i–j: up-and-down sweeps from θ = 3π/2, transitions and loop widths over seeds.

    ``drawn`` (a dict) receives each panel's drawn sweep, for :func:`stage_figure1`.
    """
    from ..plot import save, sweep_figure
    from ..ramps import hysteresis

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
        if drawn is not None:
            paper = list(dict.fromkeys(g for p, _, g, _ in CONFIGS if p == preset))
            drawn[panel] = {
                "panel": panel,
                "preset": preset,
                "sweep": shown,
                "sim": sim,
                "paper": paper,
            }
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


def figure1_runs(
    t_end: float = 600.0, span: float = 30.0, rate: float = 0.02, seed: int = 1
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Short runs of Figure 1's cases, for :func:`gaitmodes.plot.figure1` in seconds.

    The six cases run to ``t_end`` from random phases (``seed``), drawn over the
    last ``span``; the two ramps at ``rate`` (the report runs the paper's own
    10 000 and 10⁻⁴). Returns ``(cases, sweeps)``.
    """
    from ..ramps import hysteresis
    from ..simulation import simulate

    cases = [
        {
            "panel": panel,
            "preset": preset,
            "omega": omega,
            "paper_gait": gait,
            "paper_duty": PAPER_DUTY.get(gait),
            "sim": simulate(
                preset, omega, t_end=t_end, window=2 * span, record="window", seed=seed
            ),
            "window": (t_end - span, t_end),
        }
        for preset, omega, gait, panel in CONFIGS
    ]
    sweeps = []
    for preset, panel in (("horse", "1i"), ("camel", "1j")):
        [ramp] = hysteresis(preset, rate=rate, width=20.0, step=10.0, record_every=5, seed=seed)
        paper = list(dict.fromkeys(g for p, _, g, _ in CONFIGS if p == preset))
        sweeps.append(
            {"panel": panel, "preset": preset, "sweep": ramp, "sim": ramp.result[0], "paper": paper}
        )
    return cases, sweeps


def stage_figure1(figdir: Path, drawn: dict[str, Any]) -> list[str]:
    """The composite Figure 1 (six footfall panels, two sweeps' strips) from the drawn runs."""
    from ..plot import figure1, save

    cases = [drawn[panel] for *_, panel in CONFIGS]
    sweeps = [drawn[p] for p in ("1i", "1j")]
    return [Path(p).name for p in save(figure1(cases, sweeps), str(figdir / "fig1_composite"))]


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
        ens, groups = grid_ensemble(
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
                    "fractions": label_fractions([x.gait for x in gs]),
                    "duty_factor": _stats([float(np.mean(x.duty_factor)) for x in gs]),
                    "stride_period": _stats([x.stride_period for x in gs]),
                }
            )
    # The sweep from equal phases needs noise; σ = 0 keeps the legs together.
    from ..ramps import hysteresis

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


def _stable_windows(branch: Any) -> list[tuple[float, float]]:
    """The runs of stable points of a branch, as parameter intervals (sorted)."""
    out, run = [], []
    for p in sorted(branch.points, key=lambda p: p.value):
        if p.stable:
            run.append(p.value)
        elif run:
            out.append((min(run), max(run)))
            run = []
    if run:
        out.append((min(run), max(run)))
    return out


def _growth_slope(branch: Any, omega_c: float, direction: float) -> float | None:
    """d(ln|λ_lead| / T)/dω just past ``omega_c`` in ``direction``.

    How fast the perturbation's growth rate rises once the branch is unstable.
    """
    pts = [
        (p.value - omega_c, math.log(abs(p.floquet.leading)) / p.period)
        for p in branch.points
        if 0 < (p.value - omega_c) * direction < 0.3
    ]
    if len(pts) < 2:
        return None
    x = np.array([a for a, _ in pts])
    y = np.array([b for _, b in pts])
    slope = float((x @ y) / (x @ x))  # through (ω_c, 0)
    return abs(slope) if slope * direction > 0 else None


def stage_stability(plan: Plan, figdir: Path, sweeps: dict[str, Any]) -> dict[str, Any]:
    """Branches, stability windows and bifurcations per preset; the sweep transitions against them.

    A transition of a sweep at rate r should come after the branch it leaves
    loses its stability at ω_c, by the delay of a slow passage: past ω_c the
    perturbation grows at a rate a·|ω − ω_c| (a measured on the branch), so
    from the noise floor δ₀ ≈ σ it needs ∫ a·r·t dt = ln(1/δ₀), i.e.
    Δω = √(2 r ln(1/δ₀) / a); the windowed label adds r·W/2 (window W).
    """
    from ..branches import continuation
    from ..plot import bifurcation_diagram, save

    steps = 200  # the continuation's default: converged to 1e-5 (docs/stability.md)
    out: dict[str, Any] = {"steps": steps, "presets": {}}
    log_floor = math.log(1.0 / plan.sweep_sigma)
    for preset in ("horse", "camel"):
        # The sweeps' range: below it the walk's periods pass 60 and 200 steps are too few.
        c = continuation(
            preset, param_range=(0.35, 5.0), steps=steps, step=0.15 if plan.quick else 0.1
        )
        sw = sweeps["presets"][preset]
        marks = [(t["direction"], t["mean"], t["from"], t["to"]) for t in sw["transitions"]]
        fig = bifurcation_diagram(
            c, title=f"{preset}: branches of periodic orbits", transitions=marks
        )
        paths = save(fig, str(figdir / f"stability_{preset}"))
        # The gaits' own branches (a switched branch may carry a gait's label too).
        own = [b for b in c.branches if b.parent is None]
        windows = {b.gait: _stable_windows(b) for b in own}
        rows = []
        for t in sw["transitions"]:
            branch = next((b for b in own if b.gait == t["from"]), None)
            up = t["direction"] == "up"
            ends = [hi if up else lo for lo, hi in windows.get(t["from"], [])]
            cand = [e for e in ends if (e <= t["mean"] + 0.05 if up else e >= t["mean"] - 0.05)]
            row: dict[str, Any] = {**t, "omega_c": None, "predicted": None, "explained": False}
            if branch is not None and cand and t["mean"] is not None:
                omega_c = max(cand) if up else min(cand)
                a = _growth_slope(branch, omega_c, 1.0 if up else -1.0)
                lag = plan.sweep_rate * plan.sweep_width / 2
                if a:
                    lag += math.sqrt(2 * plan.sweep_rate * log_floor / a)
                pred = omega_c + lag if up else omega_c - lag
                # Within what was measured: the delay's own size (the
                # prediction is ω_c plus it), twice the seeds' spread, or the
                # windows' ω resolution. No fixed floor: 0.05 let a
                # transition 0.036 before its branch's loss count.
                tol = max(lag, 2 * float(t.get("sd") or 0.0), plan.sweep_rate * plan.sweep_step)
                row.update(
                    omega_c=omega_c,
                    slope=a,
                    lag=lag,
                    predicted=pred,
                    tolerance=tol,
                    explained=abs(t["mean"] - pred) <= tol,
                )
            rows.append(row)
        out["presets"][preset] = {
            "figure": [Path(p).name for p in paths],
            "windows": {g: [list(w) for w in ws] for g, ws in windows.items()},
            "load": load_comparison(c, sw["labels_shown"]),
            "basins": basins(plan, preset),
            "bifurcations": [
                {k: v for k, v in x.to_dict().items() if k != "period"}
                | {"gait": c.branches[x.branch].gait}
                for x in c.bifurcations
            ],
            "transitions": rows,
            "connections": _connections(c),
        }
    out["plane"] = stability_plane(plan, figdir, steps)
    return out


def stability_plane(plan: Plan, figdir: Path, steps: int) -> dict[str, Any]:
    """The horse's stability changes followed in (ω, γ_P − γ_T) down to the camel, over a gait map.

    The map: the most frequent gait of random starts on a grid of the plane
    (the presets' rows exact: γ_P + γ_T fixed), from the same ensembles as
    the basins.
    """
    from ..curves import bifurcation_curves, params_at
    from ..plot import plane_diagram, save

    lo, hi = 0.5, 3.0
    curves = bifurcation_curves(
        "horse",
        omega_range=(lo, hi),
        param_range=(-0.4, 0.4),
        gaits=("walk", "trot", "pace", "bound"),
        steps=steps,
    )
    omegas = [round(float(w), 3) for w in np.arange(lo, hi + 1e-9, 0.25 if plan.quick else 0.125)]
    seconds = [round(float(d), 3) for d in np.arange(-0.4, 0.4 + 1e-9, 0.1)]
    horse = Params.preset("horse")
    cases = [(params_at(horse, "delta_gamma", d), w) for d in seconds for w in omegas]
    seeds = 4
    ens, groups = grid_ensemble(plan, cases, seeds, t_end=plan.scan_t_end)
    labels = [Counter(str(ens.labels[j]) for j in g).most_common(1)[0][0] for g in groups]
    grid = [labels[j * len(omegas) : (j + 1) * len(omegas)] for j in range(len(seconds))]
    fig = plane_diagram(
        curves,
        gait_map=(omegas, seconds, grid),
        rows=[("horse", 0.2), ("camel", -0.2)],
        title="stability changes in (ω, γ_P − γ_T), over the most frequent gait of random starts",
    )
    paths = save(fig, str(figdir / "stability_plane"))
    at_camel: dict[str, list[float]] = {}
    for c in curves.curves:
        s, w = np.array(c.second), np.array(c.omega)
        for j in np.flatnonzero(np.diff(np.sign(s + 0.2)) != 0):
            v = float(w[j] + (-0.2 - s[j]) / (s[j + 1] - s[j]) * (w[j + 1] - w[j]))
            at_camel.setdefault(c.gait, []).append(round(v, 4))
    return {
        "figure": [Path(p).name for p in paths],
        "curves": curves.to_dict(),
        "at_camel": {g: sorted(v) for g, v in at_camel.items()},
        "map": {"omega": omegas, "delta_gamma": seconds, "seeds": seeds, "gait": grid},
    }


def _connections(c: Any) -> list[dict[str, Any]]:
    """Each branch switched to at a branch point: where from, its gait, where it ends."""
    rows = []
    for k, b in enumerate(c.branches):
        if b.parent is None:
            continue
        end = next(x for x in c.bifurcations if x.branch == k and x.type == "end")
        stable = [p.value for p in b.points[1:-1] if p.stable]
        rows.append(
            {
                "from": c.branches[b.parent].gait,
                c.param: b.switched_at,
                "gait": b.gait,
                "stable": [min(stable), max(stable)] if stable else None,
                "joins": c.branches[end.joins].gait if end.joins is not None else None,
                "end": end.reason,
            }
        )
    return rows


def _wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a fraction k/n (95 % by default)."""
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, mid - half), min(1.0, mid + half))


def basins(plan: Plan, preset: str) -> dict[str, Any]:
    """The fraction of random starts that end in each gait against ω, with Wilson 95 % intervals."""
    omegas = [round(float(w), 2) for w in np.arange(0.4, 3.21, 0.2)]
    n = 16 if plan.quick else 64
    cases = [(Params.preset(preset), w) for w in omegas]
    ens, groups = grid_ensemble(plan, cases, n, t_end=plan.scan_t_end)
    rows = []
    for w, g in zip(omegas, groups, strict=True):
        c = Counter(str(ens.labels[j]) for j in g)
        rows.append(
            {
                "omega": w,
                "n": len(g),
                "fractions": {
                    gait: {"fraction": k / len(g), "ci95": list(_wilson(k, len(g)))}
                    for gait, k in c.most_common()
                },
            }
        )
    return {"n": n, "t_end": plan.scan_t_end, "rows": rows}


def _nearest(branch: Any, omega: float) -> Any:
    """The branch's orbit at ``omega``: the nearer end of a step of the branch that spans it.

    None where no step spans ``omega`` (the branch does not exist there): a
    point beyond a branch's end is never reused for an ω it does not reach.
    Where the branch passes ``omega`` more than once (past a fold), the
    nearest of those points.
    """
    pts = branch.points
    cand = [
        min(a, b, key=lambda p: abs(p.value - omega))
        for a, b in pairwise(pts)
        if min(a.value, b.value) <= omega <= max(a.value, b.value)
    ]
    return min(cand, key=lambda p: abs(p.value - omega)) if cand else None


def load_comparison(cont: Any, windows: list[dict[str, Any]]) -> dict[str, Any]:
    """Whether each window of a sweep settled into the stable gait of lowest load at its ω.

    Counted per direction over the windows where two or more gaits are
    stable (where the body has a choice); the ω where it is not, listed.
    """
    out: dict[str, Any] = {}
    for direction in ("up", "down"):
        choice, lowest, misses = 0, 0, []
        for win in windows:
            if win["direction"] != direction:
                continue
            stable = {}
            for b in cont.branches:
                p = _nearest(b, win["omega"])
                if p is not None and p.stable:
                    stable[b.gait] = p.load
            if len(stable) < 2 or win["gait"] not in stable:
                continue
            choice += 1
            best = min(stable, key=lambda g: stable[g])
            if best == win["gait"]:
                lowest += 1
            else:
                misses.append({"omega": win["omega"], "gait": win["gait"], "lowest": best})
        out[direction] = {"windows_with_a_choice": choice, "lowest_load": lowest, "not": misses}
    return out
