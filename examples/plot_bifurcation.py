"""
A bifurcation diagram
=====================

The horse's periodic orbits followed in ω by continuation (pseudo-arclength
on the Poincaré map): each branch is a gait, solid where its Floquet
multipliers say it is stable, with the points where it changes stability
and the branches switched to there.
"""

import gaitmodes as gm
from gaitmodes import plot

cont = gm.continuation(
    "horse", param="omega", param_range=(1.0, 2.0), gaits=("trot", "walk"), switch=False
)
for b in cont.bifurcations:
    if b.type != "end":
        print(f"{b.type} on the {cont.branches[b.branch].gait} branch at ω = {b.value:.3f}")
fig = plot.bifurcation_diagram(cont)
