"""The robot through its body: what load feedback gives in physics, and whether it is cheap.

Writes report/robot-load/ (ignored: generated): results.md (the tables
docs/robot.md quotes), results.json, figures/*.png, and grids/ (the robot
grids' Zarr stores: the study resumes where it was stopped). Every number
comes from ``gaitmodes.robot`` physics runs; nothing is tuned toward a
label. About 30 min on 2 cores:

    make robot-study    (.venv/bin/python tools/robot_load_study.py [--out DIR] [--quick])

Parts: (A) fixed ω over 0.3..4 for both presets, 5 seeds, with load feedback,
with the trunk locked, and with height feedback; (B) ω swept up and down at
two rates; (C) gait maps in (ω, load gain) and (ω, γ_P − γ_T); (D) cost of
transport against speed for each imposed gait and the emergent one, with
95 % intervals, per speed bin; the Froude number at each transition and
Hildebrand's plot beside the model's.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

PRESETS = ("horse", "camel")
OMEGAS = [0.3, 0.4, 0.5, 0.6, 0.7, 0.9, 1.1, 1.3, 1.5, 1.8, 2.2, 2.6, 3.0, 3.5, 4.0]
IMPOSED = ("walk", "trot", "pace", "bound", "transverse-gallop")
COT_OMEGAS = [0.5, 0.7, 1.0, 1.5, 2.0, 2.6, 3.2, 4.0]
RATES = (0.01, 0.005)
T_END, SETTLE = 200.0, 100.0
if "--smoke" in __import__("sys").argv:  # a few seconds of physics per run: the tool itself
    T_END, SETTLE = 12.0, 4.0


def grid_of(out: Path, name: str, spec: dict[str, Any], processes: int) -> Any:
    """A robot grid, run into out/grids/name (resumed if it is there)."""
    from gaitmodes.robot.grid import grid, load_grid_spec

    where = out / "grids" / name
    spec_obj = load_grid_spec(spec)
    t = time.perf_counter()
    ds = grid(spec_obj, where, resume=(where / "robot.zarr").exists(), processes=processes)
    print(f"  {name}: {spec_obj.n_runs} runs, {time.perf_counter() - t:.0f} s", flush=True)
    return ds


def run_settings(seeds: int, **kw: Any) -> dict[str, Any]:
    """The ``[run]`` table every grid of the study shares."""
    return {"seeds": seeds, "t_end": T_END, "settle": SETTLE, **kw}


def sweep_one(job: dict[str, Any]) -> dict[str, Any]:
    """One robot sweep up and down, as plain numbers (with each window's speed)."""
    from gaitmodes import robot

    sw = robot.ramp(
        job["preset"],
        omega_range=(0.3, 4.0),
        rate=job["rate"],
        seed=job["seed"],
        settle=SETTLE,
        feedback=job.get("feedback"),
        trunk=job.get("trunk", "compliant"),
    )
    d = sw.to_dict()
    hip = sw.run.hip_height
    for tr in d["transitions"]:
        # The speed and Froude number of the window where the new gait begins.
        k = int(np.argmin(np.abs(sw.t_mid - tr["t"])))
        v = float(sw.speed[k])
        tr["speed"] = v
        tr["froude"] = v * v / (9.81 * hip)
    return {**job, **d}


def gait_table(ds: Any, preset: str) -> list[dict[str, Any]]:
    """Per ω: the gaits over the seeds from the contacts and from the phases."""
    rows = []
    sub = ds.sel(preset=preset)
    for w in sub["omega"].values:
        at = sub.sel(omega=w)
        rows.append(
            {
                "omega": float(w),
                "gaits": _counts(at["gait_label"].values),
                "phase_gaits": _counts(at["phase_gait_label"].values),
                "duty": float(np.nanmean(at["duty_factor"].values)),
                "speed": float(np.nanmean(at["speed"].values)),
                "fell": int(at["fell"].values.sum()),
                "load": [float(x) for x in np.nanmean(at["load"].values, axis=0)],
                "modes": [float(x) for x in np.nanmean(at["mode_rms"].values, axis=0)],
                "joints": [float(x) for x in np.nanmean(at["joint_rms"].values, axis=0)],
            }
        )
    return rows


def _counts(labels: Any) -> dict[str, int]:
    out: dict[str, int] = {}
    for x in np.asarray(labels).ravel().tolist():
        out[x] = out.get(x, 0) + 1
    return dict(sorted(out.items(), key=lambda kv: -kv[1]))


def map_table(ds: Any) -> dict[str, Any]:
    """A gait map's labels per cell (the seeds' labels joined by '/')."""
    ax = next(d for d in ds["gait"].dims if d not in ("seed", "omega"))
    return {
        "axis": ax,
        "omega": [float(w) for w in ds["omega"].values],
        "rows": {
            f"{float(v):g}": [
                "/".join(ds["gait_label"].sel({ax: v, "omega": w}).values.tolist())
                for w in ds["omega"].values
            ]
            for v in ds[ax].values
        },
    }


def ci95(x: np.ndarray) -> tuple[float, float, float]:
    """Mean and its 95 % interval (Student's t; the mean alone for one value)."""
    from scipy import stats

    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return math.nan, math.nan, math.nan
    m = float(x.mean())
    if x.size == 1:
        return m, m, m
    h = float(stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / math.sqrt(x.size))
    return m, m - h, m + h


def cot_points(ds: Any, preset: str, gait_dim: str | None) -> list[dict[str, Any]]:
    """Each run's speed and cost of transport (not fallen, moving forward).

    Imposed runs do not depend on the seed (σ = 0, fixed offsets): only the
    first seed counts, so that copies of one run do not narrow an interval.
    """
    sub = ds.sel(preset=preset)
    if gait_dim:
        sub = sub.isel(seed=[0])
    out = []
    for w in sub["omega"].values:
        at = sub.sel(omega=w)
        names = at[gait_dim].values if gait_dim else [None]
        for g in names:
            a = at.sel({gait_dim: g}) if gait_dim else at
            for k in range(a.sizes["seed"]):
                r = a.isel(seed=k)
                v, c = float(r["speed"]), float(r["cost_of_transport"])
                if bool(r["fell"]) or not (v > 0.005 and math.isfinite(c)):
                    continue
                out.append(
                    {
                        "omega": float(w),
                        "imposed": None if g is None else str(g),
                        "gait": str(r["gait_label"].values),
                        "speed": v,
                        "cot": c,
                    }
                )
    return out


def cheap_claim(emergent: list[dict[str, Any]], imposed: list[dict[str, Any]]) -> dict[str, Any]:
    """Per speed bin: is the emergent gait the cheapest, or within the cheapest's interval."""
    speeds = [p["speed"] for p in emergent + imposed]
    edges = np.quantile(speeds, np.linspace(0, 1, 6)) if speeds else np.array([])
    bins = []
    for lo, hi in itertools.pairwise(edges):

        def inside(p: dict[str, Any], lo: float = lo, hi: float = hi) -> bool:
            return bool(lo <= p["speed"] <= hi)

        em = [p["cot"] for p in emergent if inside(p)]
        per: dict[str, list[float]] = {}
        for p in imposed:
            if inside(p):
                per.setdefault(str(p["imposed"]), []).append(p["cot"])
        if not em or not per:
            continue
        best_name, best = min(
            ((g, ci95(np.array(v))) for g, v in per.items()), key=lambda x: x[1][0]
        )
        e = ci95(np.array(em))
        if e[0] <= best[0]:
            verdict = "holds"
        elif e[1] <= best[2]:
            verdict = "partly"  # the intervals overlap
        else:
            verdict = "does not hold"
        bins.append(
            {
                "speed": [float(lo), float(hi)],
                "emergent": {"n": len(em), "mean": e[0], "ci": [e[1], e[2]]},
                "cheapest_imposed": best_name,
                "imposed": {
                    g: {
                        "n": len(v),
                        "mean": ci95(np.array(v))[0],
                        "ci": list(ci95(np.array(v))[1:]),
                    }
                    for g, v in per.items()
                },
                "verdict": verdict,
            }
        )
    verdicts = [b["verdict"] for b in bins]
    overall = (
        "holds"
        if verdicts and all(v == "holds" for v in verdicts)
        else "does not hold"
        if verdicts and all(v == "does not hold" for v in verdicts)
        else "partly"
    )
    return {"bins": bins, "overall": overall}


def model_gaits(preset: str, omegas: list[float], seeds: int) -> list[dict[str, Any]]:
    """The model's own gaits at the same ω (t_end 2000, window 200) for Hildebrand's plot."""
    import gaitmodes

    rows = []
    for w in omegas:
        e = gaitmodes.ensemble(preset, omega=w, n=seeds, t_end=2000.0, window=200.0, seed=0)
        for s in e.gaits:
            rows.append(
                {
                    "omega": w,
                    "gait": s.gait,
                    "duty": float(np.mean(s.duty_factor)),
                    "limb_phase": float(gaitmodes.gait.limb_phase(s.phase_lag)),
                }
            )
    return rows


FOOTFALLS = [
    ("horse", 0.4, "compliant"),
    ("horse", 0.4, "rigid"),
    ("horse", 0.9, "compliant"),
    ("horse", 3.0, "compliant"),
    ("camel", 0.9, "compliant"),
    ("camel", 1.5, "compliant"),
]


def footfall_pair(job: dict[str, Any]) -> dict[str, Any]:
    """The robot's contacts (load feedback, seed 0) above the model's footfalls at the same ω."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import gaitmodes
    from gaitmodes import robot
    from gaitmodes.plot import footfall_axes

    p, w, trunk = job["preset"], job["omega"], job["trunk"]
    r = robot.run(p, w, t_end=T_END, settle=SETTLE, feedback="load", trunk=trunk, seed=0)
    sim = gaitmodes.simulate(p, omega=w, t_end=2000.0, window=60.0, seed=1)
    fig, axes = plt.subplots(2, 1, figsize=(9, 3.8))
    t = r.trace_t
    span = max(30.0, 3 * 2 * math.pi / w)
    sel = t >= t[-1] - span
    step = max(1, int(sel.sum() // 2000))
    footfall_axes(axes[0], t[sel][::step], r.trace_contact[sel][::step])
    axes[0].set_title(
        f"{p} robot, load feedback, {trunk} trunk, ω = {w:g}: contacts → {r.gait.gait}",
        fontsize=9,
    )
    ms = sim.t >= sim.t[-1] - span
    footfall_axes(axes[1], sim.t[ms], sim.stance[ms])
    axes[1].set_title(f"the model, ω = {w:g} → {sim.gait.gait}", fontsize=9)
    axes[1].set_xlabel("time (model units)")
    fig.tight_layout()
    name = f"footfall-{p}-{w:g}-{trunk}.png"
    fig.savefig(Path(job["out"]) / "figures" / name, dpi=110)
    plt.close(fig)
    return {**job, "robot": r.gait.gait, "model": sim.gait.gait, "figure": name}


def main() -> None:
    """Run (or resume) the study and write its tables and figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="report/robot-load")
    ap.add_argument("--quick", action="store_true", help="2 seeds, fewer ω: a smoke run")
    ap.add_argument("--processes", type=int, default=0)
    ap.add_argument("--smoke", action="store_true", help="runs of 12 model units: checks the tool")
    a = ap.parse_args()
    out = Path(a.out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    seeds = 2 if a.quick else 5
    omegas = OMEGAS[::3] if a.quick else OMEGAS
    P = a.processes
    t0 = time.perf_counter()
    res: dict[str, Any] = {"seeds": seeds, "t_end": T_END, "settle": SETTLE}

    # (A) fixed ω, three bodies.
    fixed = {}
    for name, kw in (
        ("load", {"feedback": "load"}),
        ("rigid", {"feedback": "load", "trunk": "rigid"}),
        ("height", {"feedback": "height"}),
    ):
        spec = {
            "grid": {"preset": list(PRESETS), "omega": omegas},
            "run": run_settings(seeds, **kw),
        }
        fixed[name] = grid_of(out, f"fixed-{name}", spec, P)
    res["fixed"] = {n: {p: gait_table(ds, p) for p in PRESETS} for n, ds in fixed.items()}

    # (C) gait maps: (ω, load gain) and (ω, γ_P − γ_T) at γ_T = 1.9.
    wmap = omegas[::2] if not a.quick else omegas
    gains = [0.25, 0.5, 1.0, 2.0, 4.0]
    dgam = [-1.0, -0.5, -0.2, 0.2, 0.5, 1.0]
    maps = {
        "gain": grid_of(
            out,
            "map-gain",
            {
                "preset": "horse",
                "grid": {"load_gain": gains, "omega": wmap},
                "run": run_settings(2, feedback="load"),
            },
            P,
        ),
        "gamma": grid_of(
            out,
            "map-gamma",
            {
                "preset": "horse",
                "params": {"gamma_T": 1.9},
                "grid": {"gamma_P": [round(1.9 + d, 3) for d in dgam], "omega": wmap},
                "run": run_settings(2, feedback="load"),
            },
            P,
        ),
    }

    for name, kw in (
        ("height", {"feedback": "height"}),
        ("rigid", {"feedback": "load", "trunk": "rigid"}),
    ):
        maps[f"gamma-{name}"] = grid_of(
            out,
            f"map-gamma-{name}",
            {
                "preset": "horse",
                "params": {"gamma_T": 1.9},
                "grid": {"gamma_P": [round(1.9 + d, 3) for d in dgam], "omega": wmap},
                "run": run_settings(2, **kw),
            },
            P,
        )
    res["maps"] = {name: map_table(ds) for name, ds in maps.items()}

    # (D) imposed gaits: cost of transport against speed.
    imposed = grid_of(
        out,
        "imposed",
        {
            "grid": {"preset": list(PRESETS), "impose": list(IMPOSED), "omega": COT_OMEGAS},
            "run": run_settings(3),
        },
        P,
    )

    # (B) sweeps up and down, two rates, two seeds each.
    from gaitmodes.checks import cores
    from gaitmodes.sweeps.run import Runner

    jobs = [
        (f"{p}-{rate}-{s}", ({"preset": p, "rate": rate, "seed": s, "feedback": "load"},))
        for p in PRESETS
        for rate in RATES
        for s in range(1 if a.quick else 2)
    ] + [
        # Beside them, seed 0: the hips' heights, and the loads with the trunk locked.
        (f"{p}-{rate}-0-{name}", ({"preset": p, "rate": rate, "seed": 0, **kw},))
        for name, kw in (
            ("height", {"feedback": "height"}),
            ("rigid", {"feedback": "load", "trunk": "rigid"}),
        )
        for p in PRESETS
        for rate in RATES
    ]
    cache = out / "sweeps.json"
    sweeps: dict[str, Any] = json.loads(cache.read_text()) if cache.exists() else {}
    todo = [j for j in jobs if j[0] not in sweeps]
    if todo:
        t = time.perf_counter()
        r = Runner(None, None, 1)

        def keep(key: str, d: dict[str, Any]) -> None:
            sweeps[key] = d
            cache.write_text(json.dumps(sweeps))

        with r:
            r.map(sweep_one, todo, keep, processes=min(len(todo), P or cores()))
        print(f"  sweeps: {len(todo)}, {time.perf_counter() - t:.0f} s", flush=True)
    res["sweeps"] = sweeps

    # The claim: cheapest gait per speed bin.
    res["cot"] = {}
    for p in PRESETS:
        em = cot_points(fixed["load"], p, None)
        im = cot_points(imposed, p, "impose")
        res["cot"][p] = {"emergent": em, "imposed": im, "claim": cheap_claim(em, im)}

    res["model_hildebrand"] = {p: model_gaits(p, omegas, seeds) for p in PRESETS}
    pairs: dict[str, Any] = {}
    r = Runner(None, None, 1)
    with r:
        r.map(
            footfall_pair,
            [
                (f"{p}-{w}-{tr}", ({"preset": p, "omega": w, "trunk": tr, "out": str(out)},))
                for p, w, tr in FOOTFALLS
            ],
            lambda key, d: pairs.__setitem__(key, d),
            processes=P or cores(),
        )
    res["footfalls"] = [pairs[k] for k in sorted(pairs)]
    figures(out, fixed, maps, imposed, res)
    res["elapsed_s"] = round(time.perf_counter() - t0, 1)
    (out / "results.json").write_text(json.dumps(res, indent=1, default=float))
    (out / "results.md").write_text(markdown(res))
    print(f"wrote {out}/results.md in {res['elapsed_s']} s")


def figures(
    out: Path, fixed: dict[str, Any], maps: dict[str, Any], imposed: Any, res: dict[str, Any]
) -> None:
    """Gait maps, Hildebrand's plot, cost of transport against speed, footfalls."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gaitmodes.plot import GAIT_COLORS, gait_map_2d, hildebrand

    fig = gait_map_2d(maps["gain"], "omega", "load_gain")
    fig.savefig(out / "figures" / "map-gain.png", dpi=120)
    plt.close(fig)
    ds = (
        maps["gamma"]
        .assign_coords(gamma_P=maps["gamma"]["gamma_P"] - 1.9)
        .rename({"gamma_P": "gamma_P_minus_gamma_T"})
    )
    fig = gait_map_2d(ds, "omega", "gamma_P_minus_gamma_T")
    fig.savefig(out / "figures" / "map-gamma.png", dpi=120)
    plt.close(fig)
    for name in ("height", "rigid"):
        g = maps[f"gamma-{name}"]
        ds = g.assign_coords(gamma_P=g["gamma_P"] - 1.9).rename(
            {"gamma_P": "gamma_P_minus_gamma_T"}
        )
        fig = gait_map_2d(ds, "omega", "gamma_P_minus_gamma_T")
        fig.savefig(out / "figures" / f"map-gamma-{name}.png", dpi=120)
        plt.close(fig)
    for name, ds in fixed.items():
        fig = gait_map_2d(ds, "omega", "preset")
        fig.savefig(out / "figures" / f"fixed-{name}.png", dpi=120)
        plt.close(fig)
    fig = hildebrand(fixed["load"])
    ax = fig.axes[0]
    for p, marker in zip(PRESETS, ("s", "^"), strict=True):
        rows = res["model_hildebrand"][p]
        ax.scatter(
            [r["limb_phase"] for r in rows],
            [r["duty"] for r in rows],
            s=30,
            facecolors="none",
            edgecolors=[GAIT_COLORS[r["gait"]] for r in rows],
            marker=marker,
            label=f"model, {p}",
        )
    ax.set_title("duty factor against limb phase: robot runs (dots), the model (open)", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.savefig(out / "figures" / "hildebrand.png", dpi=120)
    plt.close(fig)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, p in zip(axes, PRESETS, strict=True):
        c = res["cot"][p]
        for g in IMPOSED:
            pts = [q for q in c["imposed"] if q["imposed"] == g]
            if pts:
                ax.scatter(
                    [q["speed"] for q in pts],
                    [q["cot"] for q in pts],
                    s=10,
                    color=GAIT_COLORS.get(g, "0.5"),
                    label=f"{g} imposed",
                    alpha=0.7,
                )
        em = c["emergent"]
        ax.scatter(
            [q["speed"] for q in em],
            [q["cot"] for q in em],
            s=22,
            marker="x",
            color="black",
            label="emergent (load feedback)",
        )
        ax.set_title(f"{p}: cost of transport against speed", fontsize=9)
        ax.set_xlabel("speed (m/s)")
        ax.set_ylim(0, 4)
    axes[0].set_ylabel("cost of transport")
    axes[1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1))
    fig.tight_layout()
    fig.savefig(out / "figures" / "cot.png", dpi=120)
    plt.close(fig)


def markdown(res: dict[str, Any]) -> str:
    """The tables of results.md."""
    lines = ["# The robot through its body: results", ""]
    lines.append(
        f"{res['seeds']} seeds per point, t_end {res['t_end']}, settle {res['settle']} "
        "(model units; the controller runs open loop for `settle` first)."
    )
    for name, per in res["fixed"].items():
        lines += [
            "",
            f"## Fixed ω, {name}",
            "",
            "| ω | horse (contacts) | horse (phases) | camel (contacts) | camel (phases) |",
            "| --- | --- | --- | --- | --- |",
        ]
        for h, c in zip(per["horse"], per["camel"], strict=True):
            lines.append(
                f"| {h['omega']:g} | {_g(h['gaits'])} | {_g(h['phase_gaits'])} | "
                f"{_g(c['gaits'])} | {_g(c['phase_gaits'])} |"
            )
        lines += [
            "",
            "| ω | horse duty | horse load LF RF LH RH | horse joints roll twist pitch (rad) |",
            "| --- | --- | --- | --- |",
        ]
        for h in per["horse"]:
            lines.append(
                f"| {h['omega']:g} | {h['duty']:.2f} | {' '.join(f'{x:.2f}' for x in h['load'])} | "
                f"{' '.join(f'{x:.4f}' for x in h['joints'])} |"
            )
    lines += [
        "",
        "## Sweeps up and down",
        "",
        "| preset | feedback, trunk | rate | seed | transitions (ω, Froude) | loops |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for d in sorted(res["sweeps"].values(), key=lambda d: (d["feedback"], d["trunk"], d["preset"])):
        tr = "; ".join(
            f"{t['direction']} {t['from']}→{t['to']} at {t['omega']:.2f} (Fr {t['froude']:.3f})"
            for t in d["transitions"]
        )
        loops = (
            "; ".join(
                f"{h['gaits']} up {h['omega_up']:.2f}, down {h['omega_down']:.2f} "
                f"(width {h['width']:.2f})"
                for h in d["hysteresis"]
            )
            or "none"
        )
        lines.append(
            f"| {d['preset']} | {d['feedback']}, {d['trunk']} | {d['rate']} | {d['seed']} | "
            f"{tr or 'none'} | {loops} |"
        )
    for name, m in res.get("maps", {}).items():
        lines += [
            "",
            f"## Gait map {name} ({m['axis']} against ω)",
            "",
            "| " + m["axis"] + " | " + " | ".join(f"{w:g}" for w in m["omega"]) + " |",
            "|---" * (len(m["omega"]) + 1) + "|",
        ]
        for v, cells in m["rows"].items():
            lines.append(f"| {v} | " + " | ".join(cells) + " |")
    lines += ["", "## Footfalls: the robot above, the model below", ""]
    for f in res.get("footfalls", []):
        lines += [
            f"{f['preset']}, ω = {f['omega']:g}, {f['trunk']} trunk: robot {f['robot']}, "
            f"model {f['model']}",
            "",
            f"![{f['figure']}](figures/{f['figure']})",
            "",
        ]
    lines += ["", "## Is the emergent gait the cheapest?", ""]
    for p, c in res["cot"].items():
        lines += [
            f"### {p}: {c['claim']['overall']}",
            "",
            "| speed (m/s) | emergent CoT (95 %) | cheapest imposed | its CoT (95 %) | verdict |",
            "| --- | --- | --- | --- | --- |",
        ]
        for b in c["claim"]["bins"]:
            e, g = b["emergent"], b["imposed"][b["cheapest_imposed"]]
            em = f"{e['mean']:.2f} [{e['ci'][0]:.2f}, {e['ci'][1]:.2f}] (n={e['n']})"
            im = f"{g['mean']:.2f} [{g['ci'][0]:.2f}, {g['ci'][1]:.2f}] (n={g['n']})"
            span = f"{b['speed'][0]:.3f}–{b['speed'][1]:.3f}"
            lines.append(f"| {span} | {em} | {b['cheapest_imposed']} | {im} | {b['verdict']} |")
        lines.append("")
    return "\n".join(lines) + "\n"


def _g(counts: dict[str, int]) -> str:
    return ", ".join(f"{g} {n}" for g, n in counts.items())


if __name__ == "__main__":
    main()
