"""The package's imports follow the layers docs/architecture.md declares, without cycles.

Every ``import`` of ``adcs_mj/`` and ``controllers/`` is read with ``ast`` (at module
level and inside functions; not under ``if TYPE_CHECKING:``) and resolved to the
package's own modules. An import from a module of a lower layer (a higher number) is
an upward import; a strongly connected set of modules is a cycle. The ones the page
lists as still out of order are named here, so a new one fails, and so does one that
has gone (the list must shrink with the code).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "architecture.md"
PACKAGES = ("adcs_mj", "controllers", "models")
#: controllers/ and models/ are installed as adcs_mj.controllers and adcs_mj.models
#: (pyproject.toml's package-dir)
ALIASES = {"adcs_mj.controllers": "controllers", "adcs_mj.models": "models"}
#: The package's root: it names its own module only, not every adcs_mj.X
ROOT_PACKAGE = "adcs_mj"

#: docs/architecture.md, "Still out of order": (importer, imported)
KNOWN_UPWARD: set[tuple[str, str]] = set()
KNOWN_CYCLES: list[set[str]] = []


def declared_layers() -> list[tuple[int, str, list[str]]]:
    """The table between the ``layers`` markers of docs/architecture.md."""
    text = DOC.read_text()
    block = re.search(r"<!-- layers.*?-->(.*?)<!-- end layers -->", text, re.S)
    assert block, "docs/architecture.md declares its layers between the markers"
    rows = []
    for line in block.group(1).splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 3 and cells[0].isdigit():
            rows.append((int(cells[0]), cells[1], re.findall(r"`([\w.]+)`", cells[2])))
    assert rows
    return rows


def package_modules() -> dict[str, Path]:
    mods = {}
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            mods[".".join(parts)] = path
    return mods


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    """ids of the import nodes under ``if TYPE_CHECKING:``."""
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If):
            test = node.test
            name = test.id if isinstance(test, ast.Name) else getattr(test, "attr", None)
            if name == "TYPE_CHECKING":
                for sub in node.body:
                    skip.update(id(n) for n in ast.walk(sub))
    return skip


def _canonical(name: str) -> str:
    for alias, real in ALIASES.items():
        if name == alias or name.startswith(alias + "."):
            return real + name[len(alias):]
    return name


def import_graph(mods: dict[str, Path]) -> dict[str, set[str]]:
    """module -> the package's modules it imports."""

    def owner(name: str) -> str | None:
        name = _canonical(name)
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, set[str]] = {}
    for mod, path in mods.items():
        tree = ast.parse(path.read_text(), str(path))
        skip = _type_checking_nodes(tree)
        is_pkg = path.name == "__init__.py"
        targets: set[str] = set()
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = mod.split(".")[: None if is_pkg else -1]
                    base = base[: len(base) - node.level + 1]
                    src = ".".join(base + ([node.module] if node.module else []))
                else:
                    src = node.module or ""
                # `from pkg import sub` imports the submodule, not only the package
                subs = [f"{src}.{a.name}" for a in node.names
                        if _canonical(f"{src}.{a.name}") in mods]
                names = subs + ([src] if len(subs) < len(node.names) else [])
            else:
                continue
            for n in names:
                target = owner(n)
                if target and target != mod:
                    targets.add(target)
        graph[mod] = targets
    return graph


def layer_of(mod: str, layers) -> int | None:
    best = None
    for number, _, prefixes in layers:
        for p in prefixes:
            inside = mod.startswith(p + ".") and p != ROOT_PACKAGE
            if (mod == p or inside) and (best is None or len(p) > best[1]):
                best = (number, len(p))
    return None if best is None else best[0]


def cycles(graph: dict[str, set[str]]) -> list[set[str]]:
    """Strongly connected sets of more than one module (Tarjan, iteratively)."""
    index, low, on, stack, out = {}, {}, set(), [], []
    counter = 0
    for start in graph:
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on.add(start)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = set()
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.add(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(comp)
    return out


@pytest.fixture(scope="module")
def graph():
    return import_graph(package_modules())


def test_every_module_has_a_declared_layer(graph):
    layers = declared_layers()
    assert [n for n, _, _ in layers] == list(range(len(layers))), "layers numbered 0, 1, ..."
    missing = sorted(m for m in graph if layer_of(m, layers) is None)
    assert not missing, f"modules of no layer in docs/architecture.md: {missing}"


def test_no_import_against_the_declared_order(graph):
    layers = declared_layers()
    upward = {(a, b) for a, targets in graph.items() for b in targets
              if layer_of(b, layers) > layer_of(a, layers)}
    assert upward - KNOWN_UPWARD == set(), "new upward imports (docs/architecture.md)"
    assert KNOWN_UPWARD - upward == set(), "gone: remove them from the known list and the page"


def test_no_import_cycles(graph):
    found = cycles(graph)
    new = [c for c in found if c not in KNOWN_CYCLES]
    assert not new, f"import cycles: {[sorted(c) for c in new]}"
    gone = [c for c in KNOWN_CYCLES if c not in found]
    assert not gone, f"gone: remove them from the known list and the page: {gone}"


def test_the_checker_finds_a_cycle_and_an_upward_import():
    """The two checks see what they look for (a graph made up here)."""
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(g) == [{"a", "b", "c"}]
    layers = [(0, "low", ["x"]), (1, "high", ["y"])]
    assert layer_of("x.sub", layers) == 0 and layer_of("y", layers) == 1
    assert layer_of("z", layers) is None
    assert layer_of(f"{ROOT_PACKAGE}.new", [(0, "root", [ROOT_PACKAGE])]) is None
