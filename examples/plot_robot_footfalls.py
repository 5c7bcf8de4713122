"""
A robot's footfalls
===================

The MuJoCo quadruped with each foot's measured load as N_i (the load
feedback of Owaki & Ishiguro's robot), at ω = 1.5 with the horse's
parameters: the feet's contacts in physics beside the oscillators' own
stance. Needs the ``robot`` extra (MuJoCo).
"""

from gaitmodes import robot

r = robot.run("horse", 1.5, t_end=120.0, seed=1)
print(f"the feet in physics: {r.gait.gait}; the oscillators: {r.phase_gait.gait}; fell: {r.fell}")
print(f"speed {r.speed:.3f} m/s, cost of transport {r.cost_of_transport:.2f}")
fig = robot.footfall_figure(r, span=20.0)
