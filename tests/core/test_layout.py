"""The package's shape, read from the source's imports (nothing is imported to check it).

- no import cycle among drakegrasp's modules, counting every import statement,
  also those inside functions (a lazy import is still a dependency);
- the core never imports pydrake, directly or through another drakegrasp module;
- no module imports the CLI but the CLI itself.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "drakegrasp"
#: The core: stages and data that never need Drake (architecture.md).
CORE = ("drakegrasp.geometry", "drakegrasp.catalog", "drakegrasp.hardware", "drakegrasp.vision",
        "drakegrasp.planning", "drakegrasp.modelgen", "drakegrasp.execution", "drakegrasp.verification",
        "drakegrasp.config", "drakegrasp.errors",
        "drakegrasp.inputs", "drakegrasp.heap", "drakegrasp.viz.plot",
        "drakegrasp.suites", "drakegrasp.cli.plan", "drakegrasp.cli.common", "drakegrasp.cli.flags")
#: Modules the core reaches only on a path that needs Drake (plan --scene, plan --verify): checked separately.
DRAKE_ONLY_CALLS = {"drakegrasp.cli.plan": {"drakegrasp.cell.camera_planning", "drakegrasp.cli.scene",
                                            "drakegrasp.sim.planar_check"}}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def source_modules() -> dict[str, Path]:
    return {module_name(p): p for p in PACKAGE.rglob("*.py")}


def is_extension(package: str, name: str) -> bool:
    """Whether ``package.name`` is a compiled extension module (built from ``name.c`` beside it)."""
    folder = PACKAGE.parent.joinpath(*package.split("."))
    return (folder / f"{name}.c").is_file()


def imports_of(path: Path, modules: dict[str, Path]) -> tuple[set[str], set[str]]:
    """(drakegrasp modules, other top-level packages) that the file imports anywhere.

    ``from pkg import name`` depends on ``pkg.name`` when that is a module, else on ``pkg``
    (its ``__init__``). Parent packages that Python initializes on the way are not counted:
    they are the package's own structure, not a dependency of the module's code.
    """
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    internal, external = set(), set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + ([base] if base else []))
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base for alias in node.names
                       if not is_extension(base, alias.name)]
        else:
            continue
        for target in targets:
            if target.split(".")[0] == "drakegrasp":
                while target not in modules:
                    target = target.rpartition(".")[0]
                internal.add(target)
            else:
                external.add(target.split(".")[0])
    internal.discard(name)
    return internal, external


def graph():
    modules = source_modules()
    edges, external = {}, {}
    for name, path in modules.items():
        edges[name], external[name] = imports_of(path, modules)
    return edges, external


def find_cycle(edges: dict[str, set[str]]):
    """One import cycle as a list of modules, or None (depth-first search)."""
    state, stack = {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == "open":
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = "done"
        return None

    for node in sorted(edges):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def is_core(name: str) -> bool:
    return any(name == c or name.startswith(c + ".") for c in CORE)


def test_the_cycle_finder_finds_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_no_import_cycle_in_the_package():
    edges, _ = graph()
    assert len(edges) > 40, "the source scan found too few modules"
    assert find_cycle(edges) is None


def test_the_core_never_imports_pydrake():
    edges, external = graph()
    core = [m for m in edges if is_core(m)]
    assert "drakegrasp.planning.fast" in core and "drakegrasp.hardware.puma" in core
    for name in core:
        assert "pydrake" not in external[name], f"{name} imports pydrake"
        reached, todo = set(), [t for t in edges[name] if t not in DRAKE_ONLY_CALLS.get(name, set())]
        while todo:
            target = todo.pop()
            if target in reached:
                continue
            reached.add(target)
            assert not ("pydrake" in external[target] and is_core(target)), f"{name} reaches pydrake via {target}"
            assert is_core(target), f"core module {name} imports {target} of the Drake layer"
            todo.extend(edges[target])


def test_only_the_cli_imports_the_cli():
    edges, _ = graph()
    for name, targets in edges.items():
        if not name.startswith("drakegrasp.cli"):
            assert not any(t.startswith("drakegrasp.cli") for t in targets), f"{name} imports the CLI"


#: The Drake layer (architecture.md): it imports the core and itself, never a front end.
DRAKE_LAYER = ("drakegrasp.cell", "drakegrasp.sim")
#: The front ends: the command line and the views (Meshcat, figures).
FRONT_ENDS = ("drakegrasp.cli", "drakegrasp.viz")


def in_packages(name: str, packages: tuple[str, ...]) -> bool:
    return any(name == p or name.startswith(p + ".") for p in packages)


def test_the_drake_layer_never_imports_a_front_end():
    edges, _ = graph()
    layer = sorted(m for m in edges if in_packages(m, DRAKE_LAYER))
    assert "drakegrasp.sim.suite_run" in layer and "drakegrasp.cell.station" in layer
    for name in layer:
        up = sorted(t for t in edges[name] if in_packages(t, FRONT_ENDS))
        assert not up, f"{name} of the Drake layer imports the front end {', '.join(up)}"


def test_only_the_bench_command_imports_the_benchmarks():
    edges, _ = graph()
    assert "drakegrasp.benchmarks.planners" in edges["drakegrasp.cli.bench"]
    for name, targets in edges.items():
        if name != "drakegrasp.cli.bench" and not name.startswith("drakegrasp.benchmarks"):
            assert not any(t.startswith("drakegrasp.benchmarks") for t in targets), f"{name} imports the benchmarks"
