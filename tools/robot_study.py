"""The robot study behind docs/robot.md: what the physical body does with the model's legs.

Writes report/robot/ (ignored: generated): results.md (tables),
results.json, footfall figures and the README's GIF. Every number comes
from ``gaitmodes.robot`` runs at the shipped defaults unless a table says
what it varies; nothing here is tuned toward a label. About 70 s on 2 cores:

    make robot-study    (.venv/bin/python tools/robot_study.py [--out report/robot] [--quick])
"""

from __future__ import annotations

import argparse
import json
import math
import time
from multiprocessing import Pool
from pathlib import Path
from typing import Any

import numpy as np

OMEGAS = (0.7, 1.5, 3.0)
PRESETS = ("horse", "camel")


def _height(body: str) -> str | None:
    """The hips' heights for the physical body (loads: tools/robot_load_study.py)."""
    return "height" if body == "physics" else None


def one(job: dict[str, Any]) -> dict[str, Any]:
    """One robot run of a job's settings, as plain numbers."""
    from gaitmodes import robot

    r = robot.run(
        job["preset"],
        job["omega"],
        t_end=job.get("t_end", 200.0),
        body=job["body"],
        feedback=_height(job["body"]),
        seed=job.get("seed", 0),
        stiffness_scale=job.get("s", 1.0),
        damping_scale=job.get("d", 1.0),
        reach=job.get("reach"),
    )
    return {
        **job,
        "gait": r.gait.gait,
        "phase_gait": r.phase_gait.gait,
        "fell": r.fell,
        "speed": r.speed,
        "cot": r.cost_of_transport if math.isfinite(r.cost_of_transport) else None,
        "duty": [round(x, 3) if math.isfinite(x) else None for x in r.gait.duty_factor],
        "phase_duty": [round(x, 3) if math.isfinite(x) else None for x in r.phase_gait.duty_factor],
        "lag": [round(x, 3) if math.isfinite(x) else None for x in r.gait.phase_lag],
        "modes": r.mode_rms,
        "joints": r.joint_rms,
    }


def sweep_job(job: dict[str, Any]) -> dict[str, Any]:
    """One robot sweep, as plain numbers."""
    from gaitmodes import robot

    sw = robot.ramp(
        job["preset"], body=job["body"], feedback=_height(job["body"]), seed=0, rate=job["rate"]
    )
    d = sw.to_dict()
    return {
        **job,
        "transitions": d["transitions"],
        "phase_transitions": d["phase_transitions"],
        "hysteresis": sw.widths(),
        "fell": d["fell"],
        "windows": [
            (w["omega"], w["direction"], w["gait"], w["phase_gait"], w["speed"])
            for w in d["windows"]
        ],
    }


def answer(job: dict[str, Any]) -> dict[str, Any]:
    """The trunk's answer to the legs, against the model's.

    One mode measured on the robot driven by the model's own body (no reach
    reflex, as with the physical body), fitted at the stride's frequency
    against the model's own μ of that mode.
    """
    from gaitmodes import robot

    r = robot.Robot(job["preset"], job["omega"], body="model", seed=0, reach=False)
    fit = robot.modes_of(r.params)  # heights to modes, as the runs fit them
    j = "PTB".index(job["mode"])
    n = round(200.0 / r.dt)
    t, measured, model, theta = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        r.step()
        t[k] = r.t
        measured[k] = (fit @ r.heights())[j]
        y = r.controller.y
        model[k], theta[k] = y[4 + j], y[0]
    keep = t >= 100.0
    t, measured, model, theta = t[keep], measured[keep], model[keep], theta[keep]
    # The stride's frequency: LF's mean phase velocity over the window.
    w = (theta[-1] - theta[0]) / (t[-1] - t[0])
    basis = np.column_stack([np.cos(w * t), np.sin(w * t), np.ones_like(t)])

    def phasor(x: np.ndarray) -> complex:
        a, b, _ = np.linalg.lstsq(basis, x, rcond=None)[0]
        return complex(a, -b)

    ratio = phasor(measured) / phasor(model)
    return {
        **job,
        "amplitude_ratio": abs(ratio),
        "phase_deg": float(np.degrees(np.angle(ratio))),
    }


def support_margin(preset: str, omega: float = 0.7) -> dict[str, Any]:
    """How far the centre of the hips lies inside the stance feet's support.

    Over one stride (one turn of LF's phase) of the controller's own walk
    (open loop, steps of 0.01), each stance foot where the joint map puts it
    under its hip (the robot's hips); the signed distance (m) from the hips'
    centre to the support polygon (negative outside; with two feet, minus
    the distance to their segment).
    """
    from scipy.spatial import ConvexHull

    from gaitmodes import robot

    r = robot.Robot(preset, omega, body="model", seed=0, settle=200.0)
    hips = np.array([r.model.site_pos[h][:2] for h in r.hips])
    hips[:2, 0] += r.model.body("chest").pos[0]
    centre = hips.mean(axis=0)
    c = r.controller
    margins: dict[int, list[float]] = {2: [], 3: [], 4: []}
    theta0 = float(c.y[0])
    while c.y[0] - theta0 < 2 * np.pi:  # one stride of LF
        out = c.step(0.01)
        feet = np.array(
            [hips[i] + [c.forward_kinematics(*out.joints[i])[0], 0.0] for i in range(4)]
        )[out.stance]
        k = len(feet)
        if k == 2:
            a, b = feet
            u = np.clip(np.dot(centre - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
            margins[2].append(-float(np.linalg.norm(centre - (a + u * (b - a)))))
        elif k >= 3:
            eq = ConvexHull(feet).equations
            margins[k].append(-float(np.max(eq[:, :2] @ centre + eq[:, 2])))
    total = sum(len(v) for v in margins.values())
    return {
        "preset": preset,
        "share": {k: len(v) / total for k, v in margins.items()},
        "range": {k: (min(v), max(v)) for k, v in margins.items() if v},
    }


def agreement(
    pool: Any, seeds: range, s: float, reach: bool | None = None
) -> tuple[list[dict[str, Any]], list[list[Any]]]:
    """``--body model`` runs at stiffness scale ``s``: the runs, and a row per preset and ω."""
    jobs = [
        {"preset": p, "omega": w, "body": "model", "seed": seed, "s": s, "reach": reach}
        for p in PRESETS
        for w in OMEGAS
        for seed in seeds
    ]
    runs = pool.map(one, jobs)
    rows = []
    for p in PRESETS:
        for w in OMEGAS:
            these = [r for r in runs if r["preset"] == p and r["omega"] == w]
            same = sum(r["gait"] == r["phase_gait"] and not r["fell"] for r in these)
            rows.append(
                [
                    p,
                    w,
                    these[0]["phase_gait"],
                    f"{same}/{len(these)}",
                    ", ".join(r["gait"] for r in these),
                    sum(r["fell"] for r in these),
                    duty_pair(these, "phase_duty"),
                    duty_pair(these, "duty"),
                ]
            )
    return runs, rows


def duty_pair(runs: list[dict[str, Any]], key: str) -> str:
    """The mean duty factor of the fore and the hind legs over runs, as "fore / hind"."""
    fore = [x for r in runs for x in r[key][:2] if x is not None]
    hind = [x for r in runs for x in r[key][2:] if x is not None]
    mean = lambda xs: sum(xs) / len(xs) if xs else None  # noqa: E731
    return f"{fmt(mean(fore))} / {fmt(mean(hind))}"


def table(rows: list[list[Any]], head: list[str]) -> str:
    """A Markdown table."""
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(str(x) for x in r) + " |" for r in rows]
    return "\n".join(out)


def fmt(x: Any, f: str = "{:.2f}") -> str:
    """A number, or a dash for none."""
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f.format(x)


def main() -> None:
    """Run the study and write its results."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="report/robot")
    ap.add_argument("--quick", action="store_true", help="fewer seeds and a smaller grid")
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    seeds = range(2) if a.quick else range(5)
    t0 = time.perf_counter()
    md: list[str] = [
        "# Robot study: results",
        "",
        "Generated by `tools/robot_study.py` (docs/robot.md explains them).",
        "",
    ]
    res: dict[str, Any] = {}
    with Pool(2) as pool:
        # 1. The model's own body: do the contacts show the phases' gait?
        # 1b. The same without the rule's stiffening (stiffness scale 1/4: S = 1).
        agree, rows = agreement(pool, seeds, 1.0)
        bare, rows_bare = agreement(pool, seeds, 1.0, reach=False)
        soft, rows_soft = agreement(pool, seeds, 0.25)
        res["model_body"], res["model_body_unstiffened"] = agree, soft
        res["model_body_without_reach"] = bare
        rows = [[*r, b[3], b[4]] for r, b in zip(rows, rows_bare, strict=True)]
        md += [
            "## 1. `--body model`: contact labels beside phase labels",
            "",
            table(
                rows,
                [
                    "preset",
                    "ω",
                    "phases",
                    "contacts agree",
                    "contact label by seed",
                    "falls",
                    "duty, phases (fore / hind)",
                    "duty, contacts (fore / hind)",
                    "without the reach reflex",
                    "its labels by seed",
                ],
            ),
            "",
        ]
        rows = [[*r[:4], ", ".join(sorted(set(r[4].split(", "))))] for r in rows_soft]
        md += [
            "### 1b. The same at the unstiffened rule (`--stiffness-scale 0.25`, S = 1)",
            "",
            table(rows, ["preset", "ω", "phases", "contacts agree", "contact labels"]),
            "",
        ]
        # 2. The physical body at a grid of ω.
        grid = (0.5, 0.7, 1.0, 1.5, 2.0, 2.5, 3.0)
        jobs = [
            {"preset": p, "omega": w, "body": b, "seed": 0}
            for p in PRESETS
            for w in grid
            for b in ("physics", "model")
        ]
        phys = pool.map(one, jobs)
        res["omega_grid"] = phys
        rows = []
        for p in PRESETS:
            for w in grid:
                m = next(
                    r for r in phys if r["preset"] == p and r["omega"] == w and r["body"] == "model"
                )
                f = next(
                    r
                    for r in phys
                    if r["preset"] == p and r["omega"] == w and r["body"] == "physics"
                )
                rows.append(
                    [
                        p,
                        w,
                        m["phase_gait"],
                        f["phase_gait"],
                        f["gait"],
                        fmt(f["speed"]),
                        fmt(f["cot"]),
                        fmt(m["speed"]),
                        fmt(m["cot"]),
                        " ".join(f"{k}{v:.3f}" for k, v in f["modes"].items()),
                        "yes" if f["fell"] else "",
                    ]
                )
        md += [
            "## 2. `--body physics` against `--body model` (seed 0)",
            "",
            table(
                rows,
                [
                    "preset",
                    "ω",
                    "model body: gait",
                    "physics: phases",
                    "physics: contacts",
                    "speed m/s",
                    "CoT",
                    "model body speed",
                    "model body CoT",
                    "mode RMS (physics)",
                    "fell",
                ],
            ),
            "",
        ]
        # 2b. The physical body with the reach reflex on (a different body).
        jobs = [
            {"preset": p, "omega": w, "body": "physics", "seed": 0, "reach": True}
            for p in PRESETS
            for w in grid
        ]
        reach = pool.map(one, jobs)
        res["omega_grid_reach"] = reach
        rows = [
            [
                r["preset"],
                r["omega"],
                r["phase_gait"],
                r["gait"],
                fmt(r["speed"]),
                fmt(r["cot"]),
                "yes" if r["fell"] else "",
            ]
            for r in reach
        ]
        md += [
            "### 2b. `--body physics --reach` (seed 0)",
            "",
            table(rows, ["preset", "ω", "phases", "contacts", "speed m/s", "CoT", "fell"]),
            "",
        ]
        # 2c. The trunk's answer to the legs, against the model's.
        jobs = [
            {"gait": "horse trot", "preset": "horse", "omega": 1.5, "mode": "T"},
            {"gait": "camel pace", "preset": "camel", "omega": 1.5, "mode": "P"},
            {"gait": "horse bound", "preset": "horse", "omega": 3.0, "mode": "B"},
        ]
        answers = pool.map(answer, jobs)
        res["trunk_answer"] = answers
        rows = [
            [
                f"{a['gait']}, ω = {a['omega']}",
                a["mode"],
                f"{a['amplitude_ratio']:.3f}",
                f"{a['phase_deg']:.0f}°",
            ]
            for a in answers
        ]
        md += [
            "### 2c. The trunk's answer to the legs (`--body model --no-reach`, seed 0)",
            "",
            "The mode measured from the hips' heights against the model's own μ of that "
            "mode, both fitted at the stride's frequency over the second half of 200 units.",
            "",
            table(rows, ["gait", "mode", "measured / model amplitude", "phase of measured"]),
            "",
        ]
        # 3. The trunk's stiffness and damping.
        ks = (0.25, 1.0, 4.0, 16.0) if not a.quick else (0.25, 4.0)
        ds = (0.25, 1.0, 4.0) if not a.quick else (1.0,)
        jobs = [
            {"preset": p, "omega": w, "body": "physics", "seed": 0, "s": k, "d": d}
            for p in PRESETS
            for w in OMEGAS
            for k in ks
            for d in ds
        ]
        trunk = pool.map(one, jobs)
        res["trunk"] = trunk
        rows = []
        for p in PRESETS:
            for k in ks:
                for d in ds:
                    cells = []
                    for w in OMEGAS:
                        r = next(
                            x
                            for x in trunk
                            if x["preset"] == p and x["omega"] == w and x["s"] == k and x["d"] == d
                        )
                        cells.append(
                            f"{r['phase_gait']} / {r['gait']}" + (" (fell)" if r["fell"] else "")
                        )
                    rows.append([p, k, d, *cells])
        md += [
            "## 3. Trunk stiffness × damping (`--body physics`, seed 0)",
            "",
            "Each cell: the gait of the phases / of the contacts.",
            "",
            table(
                rows, ["preset", "stiffness scale", "damping scale", *[f"ω = {w}" for w in OMEGAS]]
            ),
            "",
        ]
        # 4. Sweeps.
        jobs = [
            {"preset": p, "body": b, "rate": 0.005} for p in PRESETS for b in ("physics", "model")
        ]
        sweeps = pool.map(sweep_job, jobs)
        res["sweeps"] = sweeps
        rows = []
        for s in sweeps:
            trs = (
                "; ".join(
                    f"{t['direction']} {t['omega']:.2f} {t['from']}→{t['to']}"
                    for t in s["transitions"]
                )
                or "none"
            )
            ptrs = (
                "; ".join(
                    f"{t['direction']} {t['omega']:.2f} {t['from']}→{t['to']}"
                    for t in s["phase_transitions"]
                )
                or "none"
            )
            hy = "; ".join(f"{h['gaits']} {h['width']:.2f}" for h in s["hysteresis"]) or "–"
            rows.append([s["preset"], s["body"], trs, ptrs, hy, "yes" if s["fell"] else ""])
        md += [
            "## 4. Sweeps ω 0.4 → 3.0 → 0.4 at rate 0.005 (seed 0)",
            "",
            table(
                rows,
                [
                    "preset",
                    "body",
                    "transitions (contacts)",
                    "transitions (phases)",
                    "hysteresis (contacts)",
                    "fell",
                ],
            ),
            "",
        ]
    # 5. Figures: footfalls from physics beside the model's, and the GIF.
    from gaitmodes import robot
    from gaitmodes.plot import load_pyplot

    plt = load_pyplot()
    figs = []
    for p, w in (("horse", 1.5), ("camel", 1.5), ("horse", 3.0), ("horse", 0.7)):
        for b in ("model", "physics"):
            r = robot.run(p, w, t_end=200.0, body=b, feedback=_height(b), seed=0)
            name = f"footfall_{p}_{w}_{b}.png"
            fig = robot.footfall_figure(r)
            fig.savefig(out / name, dpi=90)
            plt.close(fig)
            figs.append((p, w, b, name))
    # 1c. Where the walk's contacts leave its phases.
    rows = []
    for p, reach_on in ((p, x) for x in (False, True) for p in PRESETS):
        r = robot.run(p, 0.7, t_end=200.0, body="model", seed=0, reach=reach_on)
        t0w, t1w = r.window
        for i, leg in enumerate(("LF", "RF", "LH", "RH")):

            def offsets(
                contact: np.ndarray, phase: np.ndarray, t0w: float = t0w, t1w: float = t1w
            ) -> str:
                c = contact[(contact >= t0w) & (contact <= t1w)]
                ph = phase[(phase >= t0w - 20) & (phase <= t1w + 20)]
                if not len(c) or not len(ph):
                    return "–"
                d = np.array([x - ph[np.argmin(np.abs(ph - x))] for x in c])
                return f"{np.median(d):+.2f} ({len(c)})"

            rows.append(
                [
                    p,
                    "on" if reach_on else "off",
                    leg,
                    offsets(r.touchdowns[i], r.phase_touchdowns[i]),
                    offsets(r.liftoffs[i], r.phase_liftoffs[i]),
                    fmt(float(np.mean(r.trace_contact[r.trace_t >= t0w, i]))),
                ]
            )
    md += [
        "### 1c. The walk (ω = 0.7, `--body model`, seed 0): contact events against the "
        "phases' events",
        "",
        "Median time (model units; the stride is about 18) from each contact event to "
        "the nearest event of the same kind from the phases, with their count, and the "
        "share of the window each foot is in contact (the phases give 0.69-0.70).",
        "",
        table(
            rows,
            ["preset", "reach", "leg", "touchdown offset", "lift-off offset", "contact share"],
        ),
        "",
    ]
    rows = []
    for p in PRESETS:
        m = support_margin(p)
        rows += [
            [
                p,
                k,
                f"{m['share'][k]:.2f}",
                " to ".join(f"{100 * x:+.1f}" for x in m["range"][k]) if k in m["range"] else "–",
            ]
            for k in (2, 3, 4)
        ]
    res["walk_support_margin"] = rows
    md += [
        "### 1d. The walk's support (ω = 0.7, the controller's phases and foot path)",
        "",
        "The share of the stride with k feet in stance by the phases, and the signed "
        "distance (cm) from the hips' centre to their support polygon (negative: outside).",
        "",
        table(rows, ["preset", "feet in stance", "share of the stride", "margin cm"]),
        "",
    ]
    md += ["## 5. Footfalls: physics next to the model's own body", ""]
    for p, w in dict.fromkeys((f[0], f[1]) for f in figs):
        md.append(f"{p}, ω = {w}:")
        md.append("")
        for f in figs:
            if f[0] == p and f[1] == w:
                md.append(f"![{p} {w} {f[2]}]({f[3]})")
        md.append("")
    robot.run(
        "horse",
        3.0,
        t_end=300.0,
        body="physics",
        feedback="height",
        seed=0,
        video=str(out / "robot.gif"),
        video_seconds=6.0,
        fps=20,
    )
    md += [
        "## 6. The README's animation",
        "",
        "`gaitmodes robot run --preset horse --omega 3.0 --t-end 300 --body physics "
        "--video report/robot/robot.gif --video-seconds 6 --fps 20`",
        "",
        "![the robot bounding](robot.gif)",
        "",
    ]
    md.append(f"_Generated in {time.perf_counter() - t0:.0f} s._")
    (out / "results.md").write_text("\n".join(md) + "\n")
    (out / "results.json").write_text(json.dumps(res, indent=1, default=float) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
