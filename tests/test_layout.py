"""The package layout: imports point one way only, no import cycle, no oversized module, and the
public entry points load lazily.

Layers, lowest first; a module may import modules of its own layer and of the layers below:

    dynamics  <  models  <  planner._validate, planner._commandline
              <  planner.trajectories  <  planner.samples  <  planner.limits  <  planner.planning
              <  planner.simulation  <  planner.io  <  planner.batch
              <  planner.plotting, planner.motion_page
              <  planner.cli, planner.simulation.commands, planner.warm  <  planner (the package's public namespace)

Every ``import`` statement counts: at module level, inside functions and under
``TYPE_CHECKING`` alike (the source is parsed with ``ast``, nothing is imported).
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("dynamics", "models", "planner")
LAYERS = (
    ("dynamics",),
    ("models",),
    ("planner._validate", "planner._commandline"),
    ("planner.trajectories",),
    ("planner.samples",),
    ("planner.limits",),
    ("planner.planning",),
    ("planner.simulation",),
    ("planner.io",),
    ("planner.batch",),
    ("planner.plotting", "planner.motion_page"),
    ("planner.cli", "planner.simulation.commands", "planner.warm"),
    ("planner",),
)
MAX_LINES = 550


def module_files() -> dict[str, Path]:
    """Dotted module name -> file, for every module of the packages."""
    modules = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            modules[".".join(parts)] = path
    return modules


MODULES = module_files()


def layer(module: str) -> int:
    """Index of the module's layer: the longest layer prefix that names it or a parent."""
    best, length = None, -1
    for index, prefixes in enumerate(LAYERS):
        for prefix in prefixes:
            exact = prefix == "planner"  # the package namespace itself, not everything in it
            if (module == prefix or (not exact and module.startswith(prefix + "."))) and len(prefix) > length:
                best, length = index, len(prefix)
    assert best is not None, f"module {module} is in no layer of tests/test_layout.py"
    return best


def imports(module: str, path: Path) -> set[str]:
    """The project modules ``module`` imports (``from X import a`` counts as X.a when that is a
    module, else as X)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            names = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in MODULES else base
                     for alias in node.names]
        else:
            continue
        for name in names:
            while name and name not in MODULES:  # a name inside a module: the module
                name = name.rpartition(".")[0]
            if name and name != module:
                found.add(name)
    return found


GRAPH = {module: imports(module, path) for module, path in MODULES.items()}


def test_every_module_is_in_a_layer():
    assert {"planner.cli", "planner.limits.evaluation", "planner.trajectories.base"} <= set(MODULES)
    for module in MODULES:
        layer(module)


def test_imports_point_down_only():
    upward = [f"{m} (layer {layer(m)}) imports {t} (layer {layer(t)})"
              for m, targets in GRAPH.items() for t in sorted(targets) if layer(t) > layer(m)]
    assert not upward, "\n".join(upward)


def test_no_import_cycle():
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    cycles = []

    def visit(module: str, path: list[str]) -> None:
        state[module] = 1
        for target in sorted(GRAPH[module]):
            if state.get(target) == 1:
                cycles.append(" -> ".join(path[path.index(target):] + [target]))
            elif target not in state:
                visit(target, path + [target])
        state[module] = 2

    for module in sorted(GRAPH):
        if module not in state:
            visit(module, [module])
    assert not cycles, "\n".join(cycles)


def test_the_checker_sees_upward_and_cyclic_imports():
    """The rules are not vacuous: the CLI really imports the check layer, and the check layer
    the trajectories (imports inside functions and under TYPE_CHECKING count)."""
    assert "planner.limits" in GRAPH["planner.cli"]
    assert "planner.trajectories.base" in GRAPH["planner.limits.check"]
    assert layer("planner.limits.check") > layer("planner.samples.sampled")
    assert "dynamics.robot" in GRAPH["planner.limits.check"]  # TYPE_CHECKING only


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_module_is_oversized(module):
    lines = len(MODULES[module].read_text().splitlines())
    assert lines <= MAX_LINES, f"{module}: {lines} lines (one job per module, at most {MAX_LINES})"


def test_public_entry_points_load_lazily():
    """``import planner``, the CLI module (with the batch and size parsers) and the error module
    load neither Drake nor the numerical stack nor Dask: ``limit-check --help`` stays fast."""
    code = ("import sys, planner, planner.cli, dynamics.errors\n"
            "print(sorted(m for m in ('pydrake', 'scipy', 'matplotlib', 'toppra', 'ruckig', 'dask',"
            " 'distributed', 'planner.limits', 'planner.trajectories', 'planner.batch.spec')"
            " if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         timeout=120, check=True).stdout
    assert out.strip() == "[]", out


def test_architecture_layout_names_every_module():
    """The layout block of the architecture page (docs/architecture.md, "## Layout") lists every
    module of the packages, and nothing else."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    block = text[text.index("## Layout"):]
    block = block[block.index("```") + 3:]
    block = block[:block.index("```")]
    listed = {word for word in block.replace("/", " ").split() if word.endswith(".py")}
    files = {path.name for path in MODULES.values()}
    tests = {path.name for path in (ROOT / "tests").glob("test_*.py")}
    assert files - listed == set(), f"modules missing from the layout of docs/architecture.md: {sorted(files - listed)}"
    assert listed - files - tests == set(), f"the layout of docs/architecture.md names no such module: {sorted(listed - files - tests)}"
