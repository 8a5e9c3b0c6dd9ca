"""The package reads as the DAG: every module imports only from its own stage or the stages below it, and no two
modules import each other, directly or around a loop.  Imports inside functions count too."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "pose6daug"

# Lowest first: a module may import from its own layer and from the layers before it.
LAYERS = ["core", "objects", "sim", "sources", "swap", "baselines", "quality", "learn", "report", "plan"]
MAX_LINES = 400


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def imports(path: Path, known: set[str]) -> set[str]:
    """The package's modules that ``path`` imports, anywhere in the file."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            # `from pose6daug.sim import jit` imports the module pose6daug.sim.jit; `from pose6daug.sim.scene import
            # make_env` imports pose6daug.sim.scene
            names = [
                f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in known else node.module
                for a in node.names
            ]
        else:
            continue
        for name in names:
            while name and name not in known:
                name = name.rpartition(".")[0]
            if name:
                out.add(name)
    return out


def graph() -> dict[str, set[str]]:
    mods = modules()
    return {m: imports(p, set(mods)) - {m} for m, p in mods.items()}


def layer(module: str) -> int:
    parts = module.split(".")
    if len(parts) == 1:  # the package root sits with core
        return 0
    return LAYERS.index(parts[1])


def find_cycle(g: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for n in sorted(g.get(m, ())):
            if state.get(n) == 1:
                return stack[stack.index(n) :] + [n]
            if n not in state and (c := visit(n)):
                return c
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(g):
        if m not in state and (c := visit(m)):
            return c
    return None


def test_every_subpackage_has_a_layer():
    subpackages = {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").exists()}
    assert subpackages == set(LAYERS)


def test_no_import_cycle():
    cycle = find_cycle(graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_imports_point_downward():
    upward = [
        f"{m} ({LAYERS[layer(m)]}) imports {n} ({LAYERS[layer(n)]})"
        for m, deps in graph().items()
        for n in deps
        if layer(n) > layer(m)
    ]
    assert not upward, "imports from a higher layer:\n  " + "\n  ".join(sorted(upward))


def test_modules_are_small():
    big = {m: n for m, p in modules().items() if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not big, f"modules over {MAX_LINES} lines: {big}"


@pytest.mark.parametrize(
    "g, cycle",
    [
        ({"a": {"b"}, "b": {"a"}}, True),
        ({"a": {"b"}, "b": {"c"}, "c": {"a"}}, True),
        ({"a": {"b", "c"}, "b": {"c"}, "c": set()}, False),
    ],
)
def test_the_cycle_finder_finds_cycles(g, cycle):
    assert (find_cycle(g) is not None) == cycle


def test_the_checks_see_imports_inside_functions(tmp_path):
    src = tmp_path / "m.py"
    src.write_text("def f():\n    from pose6daug.sim import jit\n    import pose6daug.core.geometry\n")
    assert imports(src, {"pose6daug.sim", "pose6daug.sim.jit", "pose6daug.core.geometry"}) == {
        "pose6daug.sim.jit",
        "pose6daug.core.geometry",
    }
