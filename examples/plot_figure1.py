"""
The paper's Figure 1
====================

Six runs from random phases (Fig. 1c–h: the horse and the camel at
ω = 0.7, 1.5 and 3.0) and the two ramps from θ = 3π/2 (Fig. 1i–j), drawn
as the paper lays them out. The paper runs to t = 10 000 and ramps at
10⁻⁴; this example runs to t = 600 and ramps at 2·10⁻² so that it takes
seconds (``gaitmodes reproduce`` runs the paper's own values). The
strips colour a leg in stance by the pair it is in phase with: red the
fore pair and the hind pair (bound), green the diagonals (trot), blue the
left and right pairs (pace), black none (walk).
"""

import gaitmodes as gm
from gaitmodes import plot
from gaitmodes.reproduce.stages import CONFIGS, PAPER_DUTY

cases = []
for preset, omega, paper_gait, panel in CONFIGS:
    run = gm.simulate(preset, omega, t_end=600.0, window=60.0, record="window", seed=1)
    cases.append(
        {
            "panel": panel,
            "preset": preset,
            "omega": omega,
            "paper_gait": paper_gait,
            "paper_duty": PAPER_DUTY.get(paper_gait),
            "sim": run,
            "window": (570.0, 600.0),
        }
    )
    print(f"Fig. {panel}: {preset} at ω = {omega}: {run.gait.gait} (the paper: {paper_gait})")

sweeps = []
for preset, panel in (("horse", "1i"), ("camel", "1j")):
    [ramp] = gm.hysteresis(preset, rate=0.02, width=20.0, step=10.0, record_every=5, seed=1)
    paper = list(dict.fromkeys(g for p, _, g, _ in CONFIGS if p == preset))
    sweeps.append({"panel": panel, "preset": preset, "sweep": ramp, "sim": ramp.result[0], "paper": paper})

fig = plot.figure1(cases, sweeps)
