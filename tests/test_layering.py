"""Layers import one way: every ``quadgym`` module's imports (module level, inside functions,
relative) against the layer table below.

A *part* is a set of packages that may import each other (one box of the architecture
drawing); parts in one layer are siblings and may not import each other; a part may import
any part of a lower layer and never a higher one. :data:`ALLOWED` lists the one sibling import
that is intended, with why.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "quadgym"

# Lowest layer first: {part: top-level names under quadgym/ (package or module)}.
LAYERS: list[dict[str, set[str]]] = [
    # ConfigError, YAML <-> dataclasses, atomic files, the option parser, optional extras
    {"foundation": {"config", "extras", "files", "options"}},
    {"dynamics": {"dynamics"}},
    {"world": {"disturbances", "sensors", "geometry", "fleet"}},
    # controllers read the dynamics and the observation layout, never a task's internals
    {"tasks": {"tasks", "layers"}, "controllers": {"controllers"}},
    # the package root registers the Gymnasium ids of the tasks: it belongs with the envs
    {"envs": {"envs", "<root>"}, "runs": {"runs"}, "report": {"report"}},
    {"training": {"training"}, "evaluation": {"evaluation"}},
    {"sweeps": {"sweeps"}, "export": {"export"}},
    {"cli": {"cli", "__main__"}},
]

# (importing part, imported part) -> (why, the modules it may import)
ALLOWED: dict[tuple[str, str], tuple[str, tuple[str, ...]]] = {
    ("training", "evaluation"): (
        "the periodic and final evaluations of a training run are evaluation's one rollout "
        "and metrics, so training curves and quadgym-evaluate measure the same thing "
        "(architecture.json draws Training -> Evaluation; the reverse is a never-rule)",
        ("quadgym.evaluation.agents", "quadgym.evaluation.metrics", "quadgym.evaluation.rollout"),
    ),
}

# Parts that stay importable without Gymnasium or an RL library (README: the physics needs
# neither), and so import none of them, not even inside a function.
PURE = ("foundation", "dynamics", "world", "tasks", "controllers")
RL_LIBRARIES = ("gymnasium", "stable_baselines3", "torch", "sb3_contrib", "ray")

PART_OF = {name: part for layer in LAYERS for part, names in layer.items() for name in names}
RANK = {part: rank for rank, layer in enumerate(LAYERS) for part in layer}


def module_name(path: Path) -> str:
    """``quadgym/tasks/base.py`` -> ``quadgym.tasks.base``; a package is its ``__init__``."""
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def is_module(name: str) -> bool:
    """Whether ``name`` (``quadgym.x.y``) is a module or package of the tree."""
    path = ROOT.parent.joinpath(*name.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def imported_modules(source: str, module: str, is_package: bool) -> list[tuple[int, str]]:
    """``(line, absolute module name)`` of every import in ``source``, wherever it stands.

    ``from quadgym.x import y`` names ``quadgym.x.y`` where that is a module, else
    ``quadgym.x``; relative imports are resolved against ``module``.
    """
    package = module if is_package else module.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([node.module] if node.module else []))
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                found.append((node.lineno, sub if is_module(sub) else base))
    return found


def part_of(module: str) -> str | None:
    """The part a ``quadgym`` module belongs to (None if the table does not place it)."""
    names = module.split(".")
    return PART_OF.get(names[1] if len(names) > 1 else "<root>")


def violations(path: Path, source: str | None = None) -> list[str]:
    """Every import of the module at ``path`` that breaks the layer table, one line each."""
    module = module_name(path)
    source = path.read_text() if source is None else source
    here = part_of(module)
    out = []
    for line, target in imported_modules(source, module, path.name == "__init__.py"):
        top = target.split(".")[0]
        where = f"{path.relative_to(ROOT.parent)}:{line} imports {target}"
        if here in PURE and top in RL_LIBRARIES:
            out.append(f"{where}: the {here} layer imports no RL library")
        if top != "quadgym":
            continue
        there = part_of(target)
        if there == here:
            continue
        if here is None or there is None:
            out.append(f"{where}: place {target if here else module} in LAYERS")
            continue
        if RANK[there] > RANK[here]:
            out.append(f"{where}: {here} imports the higher layer {there}")
        elif RANK[there] == RANK[here]:
            _, modules = ALLOWED.get((here, there), ("", ()))
            if target not in modules:
                out.append(f"{where}: {here} imports its sibling {there}")
    return out


SOURCES = sorted(ROOT.rglob("*.py"))


def test_every_package_has_a_layer():
    tops = {p.relative_to(ROOT).parts[0].removesuffix(".py") for p in SOURCES}
    tops = {"<root>" if t == "__init__" else t for t in tops}
    assert tops - set(PART_OF) == set(), "place the new package in LAYERS"
    assert set(PART_OF) - tops == set(), "LAYERS names a package that is gone"


def test_layers_import_one_way():
    found = [v for path in SOURCES for v in violations(path)]
    assert found == [], "\n".join(found)


def test_allowed_sibling_imports_are_used():
    """An entry of ALLOWED that nothing needs any more is removed, not kept as a loophole."""
    for (here, there), (_, modules) in ALLOWED.items():
        used = {
            target
            for path in SOURCES
            if part_of(module_name(path)) == here
            for _, target in imported_modules(
                path.read_text(), module_name(path), path.name == "__init__.py"
            )
            if part_of(target) == there
        }
        assert set(modules) == used, (here, there)


@pytest.mark.parametrize(
    ("path", "source", "expect"),
    [
        # a lazy import inside a function counts
        (
            "evaluation/agents.py",
            "def f():\n    from quadgym.training.settings import TrainConfig\n",
            "evaluation imports its sibling training",
        ),
        # relative imports resolve against the module's package
        (
            "dynamics/model.py",
            "from ..tasks import base\n",
            "dynamics imports the higher layer tasks",
        ),
        ("envs/vector.py", "from .. import cli\n", "envs imports the higher layer cli"),
        # the allowed sibling import is limited to its modules
        (
            "training/loop.py",
            "from quadgym.evaluation.runner import run_plan\n",
            "training imports its sibling evaluation",
        ),
        ("tasks/base.py", "import gymnasium as gym\n", "the tasks layer imports no RL library"),
        (
            "controllers/lqr.py",
            "import quadgym.envs\n",
            "controllers imports the higher layer envs",
        ),
    ],
)
def test_the_check_sees_each_kind_of_import(path, source, expect):
    found = violations(ROOT / path, source)
    assert len(found) == 1 and found[0].endswith(expect), found


def test_the_check_accepts_imports_that_point_down():
    source = (
        "from quadgym.dynamics import QuadrotorParams\n"
        "from quadgym.evaluation.rollout import rollout\n"
        "from . import settings\n"
    )
    assert violations(ROOT / "training" / "loop.py", source) == []
