"""Imports point one way: no module of python/erosion imports, directly or through
others, a module that imports it back, at the top or inside a function; and the
folders are layers (docs/architecture.md): a module imports only from its own folder
or from the ones below it."""

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[2] / "python" / "erosion"


def _graph() -> dict:
    mods = {".".join(p.relative_to(PKG).with_suffix("").parts): p for p in PKG.rglob("*.py")}
    mods = {m.removesuffix(".__init__"): p for m, p in mods.items()}
    graph = {}
    for name, path in mods.items():
        pkg = name.split(".")[:-1] if not path.name == "__init__.py" else name.split(".")
        deps = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = pkg[: len(pkg) - (node.level - 1)] if node.level > 1 else pkg
                    target = ".".join(base + ([node.module] if node.module else []))
                elif node.module and node.module.split(".")[0] == "erosion":
                    target = node.module[len("erosion."):] if node.module != "erosion" else ""
                else:
                    continue
                # each imported name that is a module, else the module it comes from
                subs = {f"{target}.{al.name}".strip(".") for al in node.names} & set(mods)
                for a in (subs if subs else {target} & set(mods)) - {name}:
                    deps.add(a)
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.startswith("erosion."):
                        t = a.name[len("erosion."):]
                        if t in mods and t != name:
                            deps.add(t)
        graph[name] = deps
    return graph


def _cycles(graph: dict) -> list:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle():
    graph = _graph()
    assert "impact.driver" in graph and "case" in graph["impact.driver"]  # the graph is read
    assert _cycles(graph) == []


def _reachable(graph: dict, start: str) -> set:
    seen, todo = set(), [start]
    while todo:
        for w in graph[todo.pop()]:
            if w not in seen:
                seen.add(w)
                todo.append(w)
    return seen


def test_production_modules_do_not_import_the_verification_cases():
    """No production module reaches ``verify/``: only the command line ``run`` does (and
    the API that gathers it), to run a verification case by name."""
    graph = _graph()
    assert "verify.solid.cases" in _reachable(graph, "run")  # the check can fail
    for m in graph:
        if m.split(".")[0] not in ("verify", "run", "api", "__init__"):
            assert not {w for w in _reachable(graph, m) if w.startswith("verify")}, m


#: the product path in a fresh process: its modules, a rigid-plastic curve through the API and a rigid-plastic
#: run from the command line; then --list, which names the book's cases; prints the verification modules
#: loaded after each
_PRODUCT = """
import json, sys
import erosion, erosion.run, erosion.sweep, erosion.curve
out = sys.argv[1]
loaded = lambda: sorted(m for m in sys.modules if m.startswith("erosion.verify"))
seen = {"imports": loaded()}
c = erosion.curve("study", particles=["B"], angles=[90], orientations=1, model="rigid-plastic", out=out + "/curve",
                  workers=1, figures=False, progress=False)
assert len(c.rows) == 1 and c.rows[0]["n"] == 1 and c.rows[0]["n_failed"] == 0
assert erosion.run.main(["default", "--model", "rigid-plastic", "--out", out + "/run", "--quiet", "--no-figures"]) == 0
seen["runs"] = loaded()
assert erosion.run.main(["--list"]) == 0
seen["list"] = loaded()
print(json.dumps(seen))
"""


def test_the_product_path_loads_no_verification_code(tmp_path):
    """Importing erosion's public modules and running the product (an erosion curve, a run from the
    command line) loads nothing of erosion.verify; the commands that need it (--list, which names the
    book's cases) load it then."""
    import json
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", _PRODUCT, str(tmp_path)], capture_output=True, text=True,
                       timeout=240, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    seen = json.loads(r.stdout.splitlines()[-1])
    assert seen["imports"] == [] and seen["runs"] == []
    assert "erosion.verify.book.cases" in seen["list"]  # the check sees a verification module when one loads


#: the package's layers, lowest first: a folder (subpackage) or a top-level module
PY_LAYERS = ("errors", "callmodule", "core", "sets", "io", "geometry", "model", "case", "analysis", "plots",
             "results", "impact", "rigidplastic", "study", "verify", "run", "sweep", "converge", "curve", "remeasure",
             "api",
             "__init__")


def _layer(module: str) -> int:
    return PY_LAYERS.index(module.split(".")[0])


def _upward(graph: dict) -> list:
    return sorted(f"{a} imports {b}" for a, deps in graph.items() for b in deps if _layer(b) > _layer(a))


def test_the_layer_check_finds_an_upward_import():
    assert _upward({"model.solid": {"impact.driver"}, "impact.driver": {"model.solid"}}) == [
        "model.solid imports impact.driver"]


def test_python_modules_import_only_their_own_or_lower_layers():
    graph = _graph()
    unplaced = sorted({m.split(".")[0] for m in graph} - set(PY_LAYERS))
    assert not unplaced, f"modules or folders with no layer in PY_LAYERS: {unplaced}"
    assert len(graph) > 40 and "model.solid" in graph["impact.driver"]  # the graph is read
    bad = _upward(graph)
    assert not bad, "imports that point up:\n" + "\n".join(bad)


# ---------------------------------------------------------------- the Fortran core's folders
FORTRAN = PKG.parents[1] / "fortran"
#: the core's folders, lowest first: a module may use modules of its own folder or of lower ones
LAYERS = ("base", "material", "contact", "solid", "book", "rigidplastic", "api", "app", "tests")


def test_fortran_modules_use_only_their_own_or_lower_folders():
    import re

    where, uses = {}, {}
    for layer in LAYERS:
        for f in sorted((FORTRAN / layer).glob("*.f90")):
            text = f.read_text(encoding="utf-8").lower()
            for m in re.findall(r"^\s*module\s+(\w+)\s*$", text, flags=re.M):
                where[m] = layer
            uses[f] = (layer, set(re.findall(r"^\s*use\s+(sph_\w+)", text, flags=re.M)))
    stray = sorted(p.name for p in FORTRAN.glob("*.f90"))
    assert not stray, f"Fortran files outside the layer folders: {stray}"
    assert len(uses) > 15 and "sph_kinds" in where
    bad = [f"{f.relative_to(FORTRAN)} ({layer}) uses {m} ({where[m]})"
           for f, (layer, ms) in uses.items() for m in sorted(ms)
           if m in where and LAYERS.index(where[m]) > LAYERS.index(layer)]
    unknown = sorted({m for _, ms in uses.values() for m in ms} - set(where))
    assert not unknown, f"modules used but defined in no layer folder: {unknown}"
    assert not bad, "a module uses one of a higher folder:\n" + "\n".join(bad)
