"""pyskin's modules import each other without circles (issue #26): readers return arrays, one
loader (pyskin.loading) builds models, bundled names are pyskin.data's. A circle, even through
an import inside a function, is how a reader came to import the model class it feeds."""
from __future__ import annotations

import ast
import functools
import importlib
import subprocess
import sys
from pathlib import Path
from typing import Dict, FrozenSet, List, Set

import pytest

import pyskin

PACKAGE = Path(pyskin.__file__).parent


def _modules() -> Dict[str, Path]:
    out = {}
    for p in PACKAGE.rglob("*.py"):
        parts = list(p.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


@functools.lru_cache(maxsize=1)
def _graph() -> Dict[str, FrozenSet[str]]:
    return {name: frozenset(edges) for name, edges in import_graph().items()}


def import_graph() -> Dict[str, Set[str]]:
    """module -> the pyskin modules it imports anywhere in its text (module level or inside a
    function), without the packages above it (Python initialises those first anyway)."""
    modules = _modules()
    graph: Dict[str, Set[str]] = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        edges: Set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            targets: List[str] = []
            if isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                targets = [base] + [f"{base}.{alias.name}" for alias in node.names]
            elif isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            edges.update(t for t in targets if t in modules and t != name and not name.startswith(t + "."))
        graph[name] = edges
    return graph


def cycles(graph: Dict[str, Set[str]]) -> List[List[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index: Dict[str, int] = {}
    low: Dict[str, int] = {}
    stack: List[str] = []
    on_stack: Set[str] = set()
    found: List[List[str]] = []
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            v, children = work[-1]
            w = next(children, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                component = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    component.append(w)
                    if w == v:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def test_the_cycle_finder_finds_a_circle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_the_graph_sees_imports_inside_functions():
    graph = _graph()
    assert "pyskin.dask" in graph["pyskin.cli"]  # imported only inside cli's dask command
    assert {"pyskin.gltf.reader", "pyskin.bvh.reader", "pyskin.data"} <= graph["pyskin.loading"]
    assert "pyskin.loading" in graph["pyskin.model"]
    assert "pyskin.loading" in graph["pyskin.reference.model"]


def test_no_module_imports_itself_through_others():
    assert cycles({k: set(v) for k, v in _graph().items()}) == []


def test_readers_import_no_model():
    graph = _graph()
    for reader in ("pyskin.gltf", "pyskin.gltf.reader", "pyskin.bvh", "pyskin.bvh.reader", "pyskin.data",
                   "pyskin._checks", "pyskin.loading"):
        assert not graph[reader] & {"pyskin.model", "pyskin.reference", "pyskin.reference.model"}, reader


# Any pyskin module imported first runs pyskin/__init__ first, so these two cover both packages'
# orders; the static graph above covers every module.
LOADER_MODULES = ["pyskin.loading", "pyskin.reference.model"]


def test_each_loader_module_imports_first_in_a_fresh_interpreter():
    """Imported first, each of them initialises completely (no 'partially initialized module')."""
    runs = {name: subprocess.Popen([sys.executable, "-c", f"import importlib; importlib.import_module({name!r})"],
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            for name in LOADER_MODULES}
    failed = {}
    for name, run in runs.items():
        _, err = run.communicate(timeout=120)
        if run.returncode:
            failed[name] = err.strip().splitlines()[-1:]
    assert failed == {}


@pytest.mark.parametrize("backend_name", ["pyskin", "pyskin.reference"])
def test_load_model_is_the_one_loader(backend_name):
    """Both backends' load_model are pyskin.loading.load with their backend: the same model
    from the package, from its model module and from the loader."""
    from numpy.testing import assert_array_equal

    from pyskin import loading

    backend = importlib.import_module(backend_name)
    a = backend.load_model("arm", normalize=False)
    b = loading.load("arm", backend, normalize=False)
    c = loading.load("arm", sys.modules[backend.Model.__module__], normalize=False)
    for m in (b, c):
        assert type(m) is type(a)
        assert m.joint_names == a.joint_names
        assert_array_equal(m.weights_dense(), a.weights_dense())
        assert_array_equal(m.bind_vertices, a.bind_vertices)
