"""
A hysteresis loop
=================

The horse's ramp (Fig. 1i): every leg at θ = 3π/2, ω up from 0.35 to 3.0
and back down at 2·10⁻³ a time unit (20 times the paper's rate), σ = 0.01.
Each analysis window's gait is drawn against ω, rising above and falling
below; the transitions rising come at larger ω than the ones falling, the
loop the paper reports.
"""

import matplotlib.pyplot as plt
import numpy as np

import gaitmodes as gm
from gaitmodes.plot import GAIT_COLORS, axis_label

[ramp] = gm.hysteresis("horse", rate=2e-3, width=60.0, step=30.0, seed=1)
for t in ramp.transitions:
    print(f"{t.direction:>4}: {t.from_gait} → {t.to_gait} at ω = {t.omega:.2f}")

labels = np.array(ramp.labels, dtype=object)
rows = [g for g in gm.GAITS if g in set(labels)]
fig, ax = plt.subplots(figsize=(8, 3.2), constrained_layout=True)
for direction, dy, marker in (("up", 0.15, "^"), ("down", -0.15, "v")):
    sel = ramp.direction == direction
    ys = np.array([rows.index(g) for g in labels[sel]]) + dy
    ax.scatter(
        ramp.omega_mid[sel], ys, c=[GAIT_COLORS[g] for g in labels[sel]], marker=marker, s=18
    )
ax.set_yticks(range(len(rows)), rows)
ax.set_xlabel(axis_label("omega"))
ax.set_title("the horse's gait along the ramp: ▲ ω rising, ▼ ω falling", fontsize=10)
