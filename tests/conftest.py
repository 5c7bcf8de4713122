import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

HORSE = {
    "g": 0.5,
    "gamma_P": 2.0,
    "gamma_T": 1.8,
    "gamma_B": 4.0,
    "k_P": 3.9,
    "k_T": 4.0,
    "k_B": 16.0,
}


@pytest.fixture
def horse_dict():
    return dict(HORSE)
