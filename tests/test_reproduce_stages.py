"""The report's stability stage, on branches made by hand: what it counts as a gait's branch at ω."""

from __future__ import annotations

from types import SimpleNamespace

from gaitmodes.reproduce.stages import _nearest, load_comparison


def branch(gait: str, values: list[float], stable: bool, load: float) -> SimpleNamespace:
    pts = [SimpleNamespace(value=v, stable=stable, load=load) for v in values]
    return SimpleNamespace(gait=gait, points=pts)


def test_a_branch_counts_only_where_it_exists() -> None:
    walk = branch("walk", [0.9, 1.0, 1.1, 1.184], True, 0.2)
    assert _nearest(walk, 1.05).value == 1.0  # the nearer end of the step 1.0–1.1
    assert _nearest(walk, 1.184).value == 1.184
    # Past the walk's end (1.184) it does not exist, however near the last point.
    assert _nearest(walk, 1.2) is None and _nearest(walk, 0.89) is None


def test_lowest_load_counts_no_window_beyond_a_branch_end() -> None:
    cont = SimpleNamespace(
        branches=[
            branch("walk", [0.9, 1.0, 1.1, 1.184], True, 0.2),
            branch("trot", [1.15, 1.2, 1.3], True, 0.5),
        ]
    )
    windows = [
        {"direction": "up", "omega": 1.17, "gait": "trot"},  # both exist: a choice, not lowest
        {"direction": "up", "omega": 1.21, "gait": "trot"},  # the walk has ended: no choice
        {"direction": "down", "omega": 1.16, "gait": "walk"},  # a choice, the lowest
    ]
    out = load_comparison(cont, windows)
    assert out["up"] == {
        "windows_with_a_choice": 1,
        "lowest_load": 0,
        "not": [{"omega": 1.17, "gait": "trot", "lowest": "walk"}],
    }
    assert out["down"]["windows_with_a_choice"] == 1 and out["down"]["lowest_load"] == 1
