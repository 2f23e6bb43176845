"""The harness's layers, read from the source of every module (``ast``, no import).

Bottom to top: ``core`` (``astsmc_harness.core.*``: FMU access, scenarios, the closed loop,
metrics, results, SSP, formatting), ``studies`` (``astsmc_harness.studies.*``: sweeps, tuning,
sensitivity, clusters, the surface dynamics of 5.1), ``report`` (``astsmc_harness.report.*``),
and on top the command line and the package's names (``astsmc_harness.__main__``,
``astsmc_harness``). A module imports only from its own layer and the layers below: the report
may use the studies (it runs the surface dynamics of 5.1), the studies never use the report.

Every import counts, also those inside functions and under ``TYPE_CHECKING``: an import put in a
function does not make a cycle go away. Checked: each module is in a layer, every import goes
down or stays in its layer, the modules' imports have no cycle, and no module imports another
module's private name (``from .x import _name``, or ``x._name`` of an imported module ``x``).
The last test runs the same checks on a small package made wrong on purpose.
"""

from __future__ import annotations

import ast
from pathlib import Path

import astsmc_harness

PACKAGE = "astsmc_harness"
PACKAGE_DIR = Path(astsmc_harness.__file__).resolve().parent

#: Layer of a module by its name's prefix (longest prefix wins), bottom (0) to top.
LAYERS = {
    f"{PACKAGE}.core": 0,
    f"{PACKAGE}.studies": 1,
    f"{PACKAGE}.report": 2,
    f"{PACKAGE}.__main__": 3,
    PACKAGE: 3,  # the package's own names (__init__.py): the library's front
}
LAYER_NAMES = ["core", "studies", "report", "command line"]


def modules(pkg_dir: Path, pkg: str) -> dict[str, tuple[Path, bool]]:
    """Module name -> (file, is a package's ``__init__``)."""
    out = {}
    for path in sorted(pkg_dir.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
        parts = [pkg, *path.relative_to(pkg_dir).with_suffix("").parts]
        is_pkg = parts[-1] == "__init__"
        out[".".join(parts[:-1] if is_pkg else parts)] = (path, is_pkg)
    return out


def _resolve(module: str, is_pkg: bool, level: int, name: str | None) -> str:
    base = module.split(".") if is_pkg else module.split(".")[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join(base + ([name] if name else []))


def read_imports(pkg_dir: Path, pkg: str) -> tuple[dict[str, dict[str, int]], list[str]]:
    """Every module's imports of the package's modules (target -> line), and the private names
    imported across modules (``file:line: what``)."""
    mods = modules(pkg_dir, pkg)
    edges: dict[str, dict[str, int]] = {m: {} for m in mods}
    private: list[str] = []
    for mod, (path, is_pkg) in mods.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        bound: dict[str, str] = {}  # local name -> the package module it is
        where = f"{path.relative_to(pkg_dir.parent)}"
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name == pkg or alias.name.startswith(pkg + "."):
                        target = alias.name
                        while target not in mods:
                            target = target.rsplit(".", 1)[0]
                        edges[mod].setdefault(target, node.lineno)
                        if alias.asname:
                            bound[alias.asname] = alias.name
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = _resolve(mod, is_pkg, node.level, node.module)
                elif node.module and (node.module == pkg or node.module.startswith(pkg + ".")):
                    base = node.module
                else:
                    continue
                for alias in node.names:
                    sub = f"{base}.{alias.name}"
                    if sub in mods:  # from . import figures: the module itself
                        edges[mod].setdefault(sub, node.lineno)
                        bound[alias.asname or alias.name] = sub
                        continue
                    edges[mod].setdefault(base, node.lineno)
                    if alias.name.startswith("_") and base != mod:
                        private.append(f"{where}:{node.lineno}: from {base} import {alias.name}")
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in bound
                and node.attr.startswith("_")
                and not (node.attr.startswith("__") and node.attr.endswith("__"))
            ):
                private.append(f"{where}:{node.lineno}: {bound[node.value.id]}.{node.attr}")
    for mod in edges:
        edges[mod].pop(mod, None)
    return edges, private


def layer_of(module: str, layers: dict[str, int] = LAYERS) -> int | None:
    best = None
    for prefix in layers:
        if (module == prefix or module.startswith(prefix + ".")) and (best is None or len(prefix) > len(best)):
            best = prefix
    return None if best is None else layers[best]


def upward_imports(edges: dict[str, dict[str, int]], layers: dict[str, int] = LAYERS) -> list[str]:
    out = []
    for mod, targets in sorted(edges.items()):
        for target, line in sorted(targets.items()):
            a, b = layer_of(mod, layers), layer_of(target, layers)
            if a is not None and b is not None and b > a:
                out.append(f"{mod}:{line} imports {target} ({LAYER_NAMES[a]} -> {LAYER_NAMES[b]})")
    return out


def cycles(edges: dict[str, dict[str, int]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each a cycle."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in edges.get(v, {}):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def test_every_module_is_in_a_layer():
    mods = modules(PACKAGE_DIR, PACKAGE)
    assert len(mods) > 30, sorted(mods)
    assert [m for m in mods if layer_of(m) is None] == []


def test_imports_go_down_the_layers():
    edges, _ = read_imports(PACKAGE_DIR, PACKAGE)
    assert sum(len(t) for t in edges.values()) > 100  # the imports were read
    assert upward_imports(edges) == []


def test_the_modules_imports_have_no_cycle():
    edges, _ = read_imports(PACKAGE_DIR, PACKAGE)
    assert cycles(edges) == []


def test_no_module_imports_another_modules_private_name():
    _, private = read_imports(PACKAGE_DIR, PACKAGE)
    assert private == []


def test_the_checks_find_a_package_made_wrong(tmp_path):
    pkg = tmp_path / "wrong"
    files = {
        "__init__.py": "",
        "core/__init__.py": "",
        # upward: the core uses the report
        "core/a.py": "from ..report.b import table\n",
        # a cycle hidden in a function: c imports d at the top, d imports c when called
        "core/c.py": "from .d import g\n",
        "core/d.py": "def g():\n    from .c import h\n    return h\n",
        "report/__init__.py": "",
        # private names: imported, and read off an imported module
        "report/b.py": "from ..core import a\nfrom ..core.a import _hidden\n\nx = a._cache\ntable = 1\n",
    }
    for name, text in files.items():
        (pkg / name).parent.mkdir(parents=True, exist_ok=True)
        (pkg / name).write_text(text)
    layers = {"wrong.core": 0, "wrong.report": 2, "wrong": 3}
    edges, private = read_imports(pkg, "wrong")
    assert upward_imports(edges, layers) == ["wrong.core.a:1 imports wrong.report.b (core -> report)"]
    # the upward import closes a cycle too (b imports a); c and d are the one hidden in a function
    assert sorted(cycles(edges)) == [["wrong.core.a", "wrong.report.b"], ["wrong.core.c", "wrong.core.d"]]
    assert private == [
        "wrong/report/b.py:2: from wrong.core.a import _hidden",
        "wrong/report/b.py:4: wrong.core.a._cache",
    ]
