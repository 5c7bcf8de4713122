"""One name, one thing: no module is shadowed by a function of its package."""

from __future__ import annotations

import importlib
import pkgutil
import types
import warnings

import pytest

import gaitmodes as gm

PACKAGES = [
    "gaitmodes",
    "gaitmodes.orbits",
    "gaitmodes.sweeps",
    "gaitmodes.reproduce",
    "gaitmodes.explore",
    "gaitmodes.cli",
]
MOVED = {
    "gaitmodes.orbit": "gaitmodes.orbits",
    "gaitmodes.continuation": "gaitmodes.branches",
    "gaitmodes.simulate": "gaitmodes.simulation",
    "gaitmodes.hysteresis": "gaitmodes.ramps",
}


@pytest.mark.parametrize("name", PACKAGES)
def test_no_submodule_is_shadowed_by_a_name_of_its_package(name) -> None:
    pkg = importlib.import_module(name)
    for info in pkgutil.iter_modules(pkg.__path__):
        full = f"{name}.{info.name}"
        mod = importlib.import_module(full)
        # The package attribute of that name is the module itself.
        assert getattr(pkg, info.name) is mod, full


def test_the_robot_package_too() -> None:
    pytest.importorskip("mujoco")
    test_no_submodule_is_shadowed_by_a_name_of_its_package("gaitmodes.robot")


def test_import_as_gives_the_module() -> None:
    import gaitmodes.branches as b
    import gaitmodes.orbits as o
    import gaitmodes.ramps as r
    import gaitmodes.simulation as s

    assert all(isinstance(m, types.ModuleType) for m in (o, b, s, r))
    assert (o.orbit, b.continuation, s.simulate, r.hysteresis) == (
        gm.orbit,
        gm.continuation,
        gm.simulate,
        gm.hysteresis,
    )
    assert "hysteresis" in gm.__all__ and "Ramp" in gm.__all__
    # The orbit package's pieces are public (the continuation uses them).
    assert {"Flow", "measures", "symmetries", "Multipliers", "product_eigvals"} <= set(o.__all__)


def test_the_old_module_paths_import_with_a_warning_and_keep_the_functions() -> None:
    for old, new in MOVED.items():
        with pytest.warns(DeprecationWarning, match=f"the module {old} is deprecated: use {new}"):
            mod = importlib.import_module(old)
        target = importlib.import_module(new)
        for name in target.__all__:
            assert getattr(mod, name) is getattr(target, name), (old, name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from gaitmodes.orbit import Orbit
    assert Orbit is gm.Orbit
    # Importing an old path does not rebind the package's function.
    assert (
        isinstance(gm.orbit, types.FunctionType)
        and gm.orbit is importlib.import_module("gaitmodes.orbits").orbit
    )
    assert isinstance(gm.simulate, types.FunctionType)


MODEL_FUNCTIONS = ["simulate", "ensemble", "orbit", "continuation", "bifurcation_curves"]


def test_every_model_function_takes_the_model_first_and_overrides() -> None:
    import inspect

    for name in [*MODEL_FUNCTIONS, "hysteresis", "GaitController"]:
        ps = list(inspect.signature(getattr(gm, name)).parameters.values())
        assert ps[0].name == "model", name
        assert ps[-1].kind is inspect.Parameter.VAR_KEYWORD, name
    # bifurcation_curves' overrides reach the model (they were not taken):
    # a bad one is refused by the model's own check, before any work.
    with pytest.raises(gm.ConfigError, match="k_B"):
        gm.bifurcation_curves("horse", k_B=-1.0)


def test_modules_import_only_each_others_public_names() -> None:
    # No `from .x import _private` across the package's modules (the
    # engine's `_engine` is the binding itself).
    import ast
    from pathlib import Path

    root = Path(gm.__file__).parent
    found = []
    for f in root.rglob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and (
                node.level or "gaitmodes" in (node.module or "")
            ):
                for a in node.names:
                    if (
                        a.name.startswith("_")
                        and not a.name.startswith("__")
                        and a.name != "_engine"
                    ):
                        found.append(f"{f.relative_to(root)}: {a.name}")
    assert not found, found
