"""The layers import in one direction, and no private name crosses a module.

engine <- dynamics <- envs <- bench (inside ``seff_gym``); ``seff_gym`` <- ``baselines`` <-
``training``. Every import counts, at module level or inside a function: a lazy import is
still an arrow.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted(
    p for top in ("seff_gym", "baselines", "training") for p in (ROOT / top).rglob("*.py")
)
RL_LIBRARIES = ("torch", "stable_baselines3", "sb3_contrib", "rl_zoo3", "optuna", "torchrl")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> list[tuple[str, list[str], int]]:
    """``(module, names, line)`` of every import in the file, relative ones resolved."""
    tree = ast.parse(path.read_text())
    package = _module_name(path).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, [], node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            module = ".".join([*base, *(node.module.split(".") if node.module else [])])
            found.append((module, [a.name for a in node.names], node.lineno))
    return found


def _layer(module: str) -> int:
    """0 engine and shared utilities, 1 dynamics, 2 envs (and their PettingZoo views), 3 bench,
    4 baselines, 5 training."""
    if module.startswith("training"):
        return 5
    if module.startswith("baselines"):
        return 4
    if module.startswith("seff_gym.bench"):
        return 3
    if module.startswith(("seff_gym.envs", "seff_gym.multiagent")) or module == "seff_gym":
        return 2
    if module.startswith("seff_gym.dynamics"):
        return 1
    return 0


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_import_points_up_a_layer(path):
    me = _module_name(path)
    if me == "seff_gym":
        pytest.skip("the package's __init__ registers the envs (the top of the core)")
    for module, _, line in _imports(path):
        if module.split(".")[0] not in ("seff_gym", "baselines", "training"):
            continue
        assert _layer(module) <= _layer(me), f"{me}:{line} imports {module} (a layer up)"


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_the_core_needs_no_gymnasium_below_the_envs_and_baselines_no_rl_library(path):
    me = _module_name(path)
    for module, _, line in _imports(path):
        top = module.split(".")[0]
        if _layer(me) <= 1:
            assert top != "gymnasium", f"{me}:{line}: engine and dynamics know no Gymnasium"
        if _layer(me) == 4:
            assert top not in RL_LIBRARIES, f"{me}:{line}: baselines need no RL library"


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_private_name_crosses_a_module(path):
    for module, names, line in _imports(path):
        for name in names:
            private = name.startswith("_") and not name.startswith("__")
            assert not private, f"{path.relative_to(ROOT)}:{line} imports {module}.{name}"
