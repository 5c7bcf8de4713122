import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

# The paper's gaits (Fig. 1c-h).
PAPER_GAITS = {
    ("horse", 0.7): "walk",
    ("horse", 1.5): "trot",
    ("horse", 3.0): "bound",
    ("camel", 0.7): "walk",
    ("camel", 1.5): "pace",
    ("camel", 3.0): "bound",
}


@pytest.fixture(scope="session")
def euler_orbits():
    """The orbit each of the paper's gaits settles on under Euler at dt = 0.01
    (the paper's integrator and the report's step), measured by the
    independent reference: it integrates its own equations with its own
    Euler from a state near the orbit, eight strides, and measures the
    events itself (tests/reference.py). Within 2e-3 of the equations' exact
    limit cycle (test_reference.py)."""
    import gaitmodes as gm
    import reference as ref

    out = {}
    for preset, omega in PAPER_GAITS:
        sim = gm.simulate(preset, omega, t_end=3000, seed=1, record="none")
        out[preset, omega] = ref.stepped_orbit(
            ref.params(preset), omega, sim.final_state, "euler", 0.01, strides=8
        )
    return out
