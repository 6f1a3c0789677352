"""The package layers of ``docs/architecture.rst``: each imports only its own
layer and those below it, no import cycle between packages, and no library
module imports the command line.

Every ``import`` statement of every skcross module counts, at module level or
inside a function (a function-level import only delays a cycle to the call
that runs it). A package is a subpackage of skcross (``skcross.models``) or a
top-level module (``skcross._io``); the ``skcross`` package itself, which
re-exports everything, is left out.

The command line (``skcross/cli/``, ``python -m skcross``'s ``__main__``, and
the ``python -m`` build scripts ``build_*.py`` of the shipped models) is the
top layer: a command uses what it needs, and no library module imports a
command.
"""

import ast
from itertools import pairwise
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "skcross"

# the layers of docs/architecture.rst, from the top down: a package imports its own
# layer and the ones below it
LAYERS = [
    {"cli"},
    {"models", "model_selection"},
    {"deploy"},
    {"datasets", "tracking", "metrics", "_pipelines"},
    {"estimators"},
    {"pose"},
    {"_classes", "_docstrings", "_io", "_memory", "_parallel", "_stacklevel", "_version"},
]
LAYER = {package: depth for depth, packages in enumerate(LAYERS) for package in packages}


def _modules(root):
    """``{dotted name: (path, is package)}`` of every module under ``root``."""
    modules = {}
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        if is_package:
            parts = parts[:-1]
        modules[".".join(parts)] = (path, is_package)
    return modules


def _imported(name, is_package, node, modules):
    """The modules of ``modules`` that one import statement of module ``name`` loads."""
    if isinstance(node, ast.Import):
        targets = [alias.name for alias in node.names]
    else:
        if node.level:
            base = name.split(".") if is_package else name.split(".")[:-1]
            base = base[: len(base) - (node.level - 1)]
            prefix = ".".join(base + ([node.module] if node.module else []))
        else:
            prefix = node.module or ""
        # ``from .pkg import _mod`` loads the submodule; ``from .pkg import name``, pkg
        targets = [
            f"{prefix}.{alias.name}" if f"{prefix}.{alias.name}" in modules else prefix
            for alias in node.names
        ]
    found = set()
    for target in targets:
        while target not in modules and "." in target:
            target = target.rsplit(".", 1)[0]
        if target in modules and target != name:
            found.add(target)
    return found


def import_edges(root):
    """``[(importer, imported, "path:line")]`` of every import between modules under ``root``."""
    modules = _modules(root)
    edges = []
    for name, (path, is_package) in modules.items():
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                where = f"{path.relative_to(root.parent)}:{node.lineno}"
                edges += [(name, t, where) for t in _imported(name, is_package, node, modules)]
    return edges


def package_of(module):
    """``skcross.models._files`` -> ``models``; ``skcross._io`` -> ``_io``; ``skcross`` -> None."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def is_command(module):
    """A command-line module, the top layer: ``skcross.cli`` and its modules,
    ``python -m skcross``'s ``__main__``, and the shipped models' build scripts
    (``skcross.models.build_builtin``, ``skcross.tracking.build_track_model``: a
    track model is built from a per-pose model)."""
    name = module.rsplit(".", 1)[-1]
    return package_of(module) == "cli" or name == "__main__" or name.startswith("build_")


def package_cycles(edges):
    """Each cycle of the package graph, as the import lines that make it (the
    command-line modules' imports are the top layer's, not the graph's)."""
    graph = {}
    for importer, imported, where in edges:
        if is_command(importer):
            continue
        a, b = package_of(importer), package_of(imported)
        if a and b and a != b:
            graph.setdefault(a, {}).setdefault(b, where)
    cycles, done = [], set()

    def visit(package, path):
        if package in path:
            loop = path[path.index(package) :] + [package]
            cycles.append([f"{a} -> {b} ({graph[a][b]})" for a, b in pairwise(loop)])
            return
        if package in done:
            return
        for imported in graph.get(package, {}):
            visit(imported, path + [package])
        done.add(package)

    for package in sorted(graph):
        visit(package, [])
    return cycles


def test_no_import_cycle_between_packages():
    cycles = package_cycles(import_edges(ROOT))
    assert not cycles, "\n".join(" ; ".join(cycle) for cycle in cycles)


def test_every_package_has_a_layer():
    packages = {package_of(m) for m in _modules(ROOT)} - {None, "__main__"}
    missing = sorted(packages - set(LAYER))
    assert not missing, f"{missing}: give each a layer here and in docs/architecture.rst"


def test_each_layer_imports_only_its_own_and_those_below():
    upward = [
        f"{where}: {importer} -> {imported}"
        for importer, imported, where in import_edges(ROOT)
        if not is_command(importer)
        and package_of(importer) in LAYER
        and package_of(imported) in LAYER
        and LAYER[package_of(imported)] < LAYER[package_of(importer)]
    ]
    assert not upward, "\n".join(upward)


def test_no_library_module_imports_the_command_line():
    upward = [
        f"{where}: {importer} -> {imported}"
        for importer, imported, where in import_edges(ROOT)
        if is_command(imported) and not is_command(importer)
    ]
    assert not upward, "\n".join(upward)


@pytest.fixture
def toy_package(tmp_path):
    """A package ``toy`` whose ``a`` imports ``b`` inside a function and ``b`` imports ``a``."""
    for sub in ("a", "b"):
        (tmp_path / "toy" / sub).mkdir(parents=True)
        (tmp_path / "toy" / sub / "__init__.py").write_text("")
    (tmp_path / "toy" / "__init__.py").write_text("")
    (tmp_path / "toy" / "a" / "_x.py").write_text("def f():\n    from ..b import _y\n")
    (tmp_path / "toy" / "b" / "_y.py").write_text("from ..a._x import f\n")
    return tmp_path / "toy"


def test_a_function_level_import_makes_a_cycle(toy_package):
    edges = import_edges(toy_package)
    assert ("toy.a._x", "toy.b._y", "toy/a/_x.py:2") in edges
    assert package_cycles(edges) == [["a -> b (toy/a/_x.py:2)", "b -> a (toy/b/_y.py:1)"]]
