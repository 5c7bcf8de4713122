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

from gaitmodes import plot
from gaitmodes.reproduce.stages import figure1_runs

cases, sweeps = figure1_runs(t_end=600.0, rate=0.02, seed=1)
for c in cases:
    print(
        f"Fig. {c['panel']}: {c['preset']} at ω = {c['omega']}: {c['sim'].gait.gait} "
        f"(the paper: {c['paper_gait']})"
    )
fig = plot.figure1(cases, sweeps)
