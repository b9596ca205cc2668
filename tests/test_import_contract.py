"""The layer contract, read from the sources' import statements (AST, nothing is imported).

Layers, lowest first; a module may import its own layer and the layers below it, never above:

0. ``scenarios.core``: numba entry point, vector math, sourced-parameter loader (nothing else of ours);
1. ``firing``; 2. ``vehicle``; 3. ``steering``; 4. ``foma_control`` (physics, downwards only);
5. ``scenarios.runtime``: schema, resolution, composition root, compiled loop, metrics;
6. ``hil``: hardware in the loop over CAN (runs the runtime's loop on a real-time host);
7. ``scenarios.outputs``: run files, run folders, Rerun recordings, report;
8. ``scenarios.apps``: the command line and its commands.

Imports inside a function count as well (a lazy import is still a dependency). The imports run at
import time (module body, ``if``/``try`` blocks, class bodies; not ``if TYPE_CHECKING:``) must also
form no cycle. Relative and dynamic imports (``importlib.import_module``, ``__import__``) are refused,
since this reading and the numba cache key's would not see them; installed modules import nothing of
``studies`` or ``tests``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LAYERS = ("scenarios.core", "firing", "vehicle", "steering", "foma_control", "scenarios.runtime", "hil",
          "scenarios.outputs", "scenarios.apps")
PACKAGES = ("scenarios", "firing", "vehicle", "steering", "foma_control", "hil")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def project_modules() -> dict[str, Path]:
    return {module_name(p): p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))}


def layer_of(module: str) -> int | None:
    """Index in :data:`LAYERS` (the longest matching prefix), None for the bare ``scenarios`` package."""
    best = None
    for i, prefix in enumerate(LAYERS):
        matches = module == prefix or module.startswith(prefix + ".")
        if matches and (best is None or len(prefix) > len(LAYERS[best])):
            best = i
    return best


def _is_type_checking(node: ast.AST) -> bool:
    test = getattr(node, "test", None)
    return isinstance(node, ast.If) and (
        (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
        or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")
    )


def module_level_nodes(tree: ast.Module) -> list[ast.AST]:
    """The statements run at import time: the module body, into ``if``/``try``/``with`` blocks and class
    bodies, not into functions nor ``if TYPE_CHECKING:`` blocks."""
    found: list[ast.AST] = []
    todo: list[ast.AST] = list(tree.body)
    while todo:
        node = todo.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)) or _is_type_checking(node):
            continue
        found.append(node)
        todo.extend(ast.iter_child_nodes(node))
    return found


def imports_of(path: Path, modules: dict[str, Path], top_level_only: bool = False) -> set[str]:
    """Project modules that ``path`` imports (``from a.b import c`` names a.b.c when that is a module)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    nodes = module_level_nodes(tree) if top_level_only else list(ast.walk(tree))
    found: set[str] = set()
    for node in nodes:
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            # ``from pkg import mod`` depends on pkg.mod; on pkg (its __init__) only for names that are not modules
            subs = [f"{node.module}.{a.name}" for a in node.names]
            names = subs + ([node.module] if any(s not in modules for s in subs) else [])
        for name in names:
            parts = name.split(".")
            for i in range(len(parts), 0, -1):
                candidate = ".".join(parts[:i])
                if candidate in modules:
                    found.add(candidate)
                    break
    if path.is_relative_to(ROOT):
        found.discard(module_name(path))
    return found


MODULES = project_modules()


def test_every_module_has_a_layer():
    unplaced = [m for m in MODULES if layer_of(m) is None and m != "scenarios"]
    assert not unplaced, f"modules outside every layer: {unplaced}"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_run_downwards(module):
    own = layer_of(module)
    if own is None:
        return
    upward = sorted(dep for dep in imports_of(MODULES[module], MODULES)
                    if (layer_of(dep) or 0) > own)
    assert not upward, f"{module} (layer {LAYERS[own]}) imports from higher layers: {upward}"


def test_foundation_imports_nothing_else_of_the_project():
    for module, path in MODULES.items():
        if layer_of(module) == 0:
            deps = {d for d in imports_of(path, MODULES) if d != "scenarios"}
            outside = sorted(d for d in deps if layer_of(d) != 0)
            assert not outside, f"{module} imports {outside}"


def test_no_import_cycles():
    graph = {m: imports_of(p, MODULES, top_level_only=True) for m, p in MODULES.items()}
    state: dict[str, int] = {}
    cycles: list[list[str]] = []

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        stack.append(node)
        for dep in sorted(graph.get(node, ())):
            if state.get(dep) == 1:
                cycles.append(stack[stack.index(dep):] + [dep])
            elif dep not in state:
                visit(dep, stack)
        stack.pop()
        state[node] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [])
    assert not cycles, f"import cycles: {cycles}"


DYNAMIC_IMPORTS = {"import_module", "__import__"}


def test_every_import_is_static_and_absolute():
    """The contract (and the cache key's scan) read absolute import statements only: a relative import or
    a dynamic one (``importlib.import_module``, ``__import__``) would escape them."""
    found = []
    for module, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.level > 0:
                found.append(f"{module}:{node.lineno}: relative import")
            elif isinstance(node, ast.Call):
                f = node.func
                name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None
                if name in DYNAMIC_IMPORTS:
                    found.append(f"{module}:{node.lineno}: {name}()")
    assert not found, found


def test_installed_packages_import_no_studies_or_tests():
    """``studies`` and ``tests`` are not installed (pyproject's package list): no installed module imports them."""
    found = []
    for module, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            found += [f"{module}:{node.lineno}: {n}" for n in names if n.split(".")[0] in ("studies", "tests")]
    assert not found, found


def test_the_contract_sees_a_violation(tmp_path):
    """The checker itself: an upward import in a foundation module is found."""
    fake = {"scenarios.core.a": tmp_path / "a.py", "scenarios.apps.b": tmp_path / "b.py"}
    fake["scenarios.core.a"].write_text("def f():\n    from scenarios.apps.b import g\n")
    deps = imports_of(fake["scenarios.core.a"], fake)
    assert deps == {"scenarios.apps.b"}
    assert layer_of("scenarios.apps.b") > layer_of("scenarios.core.a")
    fake["scenarios.core.a"].write_text("try:\n    import scenarios.apps.b as b\nexcept ImportError:\n    b = None\n")
    assert imports_of(fake["scenarios.core.a"], fake, top_level_only=True) == {"scenarios.apps.b"}


def test_the_cache_key_covers_every_module_compiled_code_depends_on():
    """:func:`scenarios.core.jit.compiled_sources` (a fast regex scan, run at every import) against this
    file's AST reading: every module with a compiled function and everything it imports, transitively."""
    from scenarios.core import jit

    compiled = {m for m, p in MODULES.items() if jit._COMPILED.search(p.read_text(encoding="utf-8"))}
    assert {"scenarios.runtime.loop", "steering.plant", "vehicle.model", "hil.hostloop"} <= compiled
    want, todo = set(compiled), list(compiled)
    while todo:
        for dep in imports_of(MODULES[todo.pop()], MODULES):
            if dep not in want:
                want.add(dep)
                todo.append(dep)
    got = {module_name(p) for p in jit.compiled_sources()}
    assert got == want
    assert not any(m.startswith(("scenarios.apps", "scenarios.outputs")) for m in got)


def test_the_cache_key_scan_finds_every_compiled_function():
    """The scan's notion of a module with compiled code (:data:`scenarios.core.jit._COMPILED`) against the
    imported modules: every module that defines a numba dispatcher is one the scan names."""
    import importlib

    from numba.core.dispatcher import Dispatcher

    from scenarios.core import jit

    scanned = {m for m, p in MODULES.items() if jit._COMPILED.search(p.read_text(encoding="utf-8"))}
    defining = set()
    for name in MODULES:
        values = vars(importlib.import_module(name)).values()
        if any(isinstance(v, Dispatcher) and getattr(v, "__module__", None) == name for v in values):
            defining.add(name)
    assert defining, "no compiled function found: the check reads nothing"
    assert defining <= scanned, f"compiled code the cache key's scan misses: {sorted(defining - scanned)}"


def test_the_cache_key_scan_reads_imports_as_the_ast_does(tmp_path):
    """The scan's import reading (:func:`scenarios.core.jit._imported_modules`) on the forms ruff writes."""
    from scenarios.core import jit

    text = (
        "from steering import (\n    actuator,  # the tick\n    plant as P,\n)\n"
        "import vehicle.model as VM, firing.loadpath\n"
        "from foma_control.runtime import (\n    wrap,\n)\n"
        "def f():\n    from hil import codec\n"
    )
    path = tmp_path / "m.py"
    path.write_text(text)
    want = imports_of(path, MODULES)
    assert want == {"steering.actuator", "steering.plant", "vehicle.model", "firing.loadpath", "foma_control.runtime",
                    "hil.codec"}
    assert jit._imported_modules(text, MODULES) == want
