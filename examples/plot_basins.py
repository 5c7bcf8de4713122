"""
Basins: where several gaits are stable
======================================

256 random starts at each of 9 values of ω (the camel, σ = 0): the share
of the starts that end in each gait. Where two gaits share the starts,
both are stable there, and which one a run shows depends on where it
started (the basins), as the ramps' hysteresis does on where it came from.
"""

from collections import Counter

import matplotlib.pyplot as plt
import numpy as np

import gaitmodes as gm
from gaitmodes.plot import GAIT_COLORS, axis_label

omegas = np.round(np.linspace(0.6, 3.0, 9), 2)
n = 256
shares = []
for w in omegas:
    ens = gm.ensemble("camel", float(w), n=n, t_end=1500.0, window=150.0, seed=3)
    shares.append(Counter(str(g) for g in ens.labels))
    print(f"ω = {w:.2f}: " + ", ".join(f"{g} {k}" for g, k in shares[-1].most_common(3)))

gaits = [g for g in gm.GAITS if any(g in s for s in shares)]
fig, ax = plt.subplots(figsize=(8, 3.4), constrained_layout=True)
bottom = np.zeros(len(omegas))
for g in gaits:
    y = np.array([s.get(g, 0) / n for s in shares])
    ax.bar(omegas, y, width=0.24, bottom=bottom, color=GAIT_COLORS[g], label=g)
    bottom += y
ax.set_xlabel(axis_label("omega"))
ax.set_ylabel("share of the random starts")
ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
