"""Imports point one way: no module of python/erosion imports, directly or through
others, a module that imports it back, at the top or inside a function; the folders
are layers (docs/architecture.md): a module imports only from its own folder or from
the ones below it; and the product never imports the separate package of the checks,
erosion_verification (verification/), which imports erosion."""

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[2] / "python" / "erosion"
VERIFICATION = PKG.parents[1] / "verification" / "erosion_verification"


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


def _verification_imports(path: Path) -> list:
    """The lines of a module that import erosion_verification: an import statement, at the top or in
    a function, or a call of importlib.import_module / __import__ with a name of that package."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and not node.level:
            names = [node.module or ""]
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
            fn = node.func
            fname = fn.attr if isinstance(fn, ast.Attribute) else getattr(fn, "id", "")
            if fname in ("import_module", "__import__") and isinstance(node.args[0].value, str):
                names = [node.args[0].value]
        if any(n.split(".")[0] == "erosion_verification" for n in names):
            found.append(node.lineno)
    return found


def test_the_verification_import_finder_finds_each_form(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("import os\nimport erosion_verification.tlsph\ndef g():\n    from erosion_verification import febar\n"
                 "    importlib.import_module('erosion_verification.neck')\n")
    assert _verification_imports(f) == [2, 4, 5]


def test_no_module_of_erosion_imports_the_verification_package():
    """erosion_verification imports erosion, never the other way: no module of the product names
    it in an import, at the top or inside a function."""
    assert (VERIFICATION / "tlsph.py").is_file()  # the checks are where this test says
    assert any(_verification_imports(p) == [] for p in VERIFICATION.glob("*.py"))
    bad = {str(p.relative_to(PKG)): lines for p in sorted(PKG.rglob("*.py")) if (lines := _verification_imports(p))}
    assert not bad, f"modules of erosion that import erosion_verification: {bad}"
    # and the checks do use the product (the direction the imports go)
    text = (VERIFICATION / "tlsph.py").read_text(encoding="utf-8")
    assert "from erosion import core" in text


def test_only_the_command_line_reaches_the_check_cases():
    """The command line's check cases (``solidcases``: elastic-wave, rings, punch) and the book's
    fluid cases (``book``) are reached only by ``run`` (and the API that gathers it), which runs
    them by name; no other module of the product imports them."""
    graph = _graph()
    reach = _reachable(graph, "run")
    assert "solidcases.cases" in reach and "book.cases" in reach  # the check can fail
    for m in graph:
        if m.split(".")[0] not in ("book", "solidcases", "run", "api", "__init__"):
            assert not {w for w in _reachable(graph, m) if w.split(".")[0] in ("book", "solidcases")}, m


#: the product path in a fresh process: its modules, a rigid-plastic curve through the API and a rigid-plastic
#: run from the command line; then --list, which names the book's cases; then the checks' package itself.
#: Prints, after each, the modules loaded of the checks' package (erosion_verification) and of the command
#: line's check cases (erosion.book, erosion.solidcases)
_PRODUCT = """
import json, sys
import erosion, erosion.run, erosion.sweep, erosion.curve, erosion.converge
out = sys.argv[1]
checks = lambda: sorted(m for m in sys.modules if m.split(".")[0] == "erosion_verification")
cases = lambda: sorted(m for m in sys.modules if m.split(".")[:2] in (["erosion", "book"], ["erosion", "solidcases"]))
seen = {"imports": [checks(), cases()]}
c = erosion.curve("study", particles=["B"], angles=[90], orientations=1, model="rigid-plastic", out=out + "/curve",
                  workers=1, figures=False, progress=False)
assert len(c.rows) == 1 and c.rows[0]["n"] == 1 and c.rows[0]["n_failed"] == 0
assert erosion.run.main(["default", "--model", "rigid-plastic", "--out", out + "/run", "--quiet", "--no-figures"]) == 0
seen["runs"] = [checks(), cases()]
assert erosion.run.main(["--list"]) == 0
seen["list"] = [checks(), cases()]
import erosion_verification.tlsph
seen["checks"] = [checks(), cases()]
print(json.dumps(seen))
"""


def test_the_product_path_loads_no_verification_code(tmp_path):
    """Importing erosion's public modules and running the product (an erosion curve, a run from the
    command line) loads no module of erosion_verification, nor the command line's check cases; --list,
    which names the book's cases, loads those, and still nothing of erosion_verification. The last
    import shows that the check sees the package's modules when they load."""
    import json
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", _PRODUCT, str(tmp_path)], capture_output=True, text=True,
                       timeout=240, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    seen = json.loads(r.stdout.splitlines()[-1])
    assert seen["imports"] == [[], []] and seen["runs"] == [[], []]
    assert seen["list"][0] == [] and "erosion.book.cases" in seen["list"][1]
    assert "erosion_verification.tlsph" in seen["checks"][0] and "erosion_verification.febar" in seen["checks"][0]


#: the package's layers, lowest first: a folder (subpackage) or a top-level module
PY_LAYERS = ("errors", "callmodule", "core", "sets", "io", "geometry", "model", "case", "analysis", "plots",
             "results", "impact", "rigidplastic", "study", "book", "solidcases", "run", "sweep", "converge", "curve", "remeasure",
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
#: the core's folders, lowest first: a module may use modules of its own folder or of lower ones; the last,
#: the checks' Fortran (verification/fortran, erosion_verification._core), sits above them all: it uses the
#: core and nothing of the core uses it
LAYERS = ("base", "material", "contact", "solid", "book", "rigidplastic", "api", "app", "tests", "verification")


def _folder(layer: str) -> Path:
    return FORTRAN.parent / "verification" / "fortran" if layer == "verification" else FORTRAN / layer


def test_fortran_modules_use_only_their_own_or_lower_folders():
    import re

    where, uses = {}, {}
    for layer in LAYERS:
        for f in sorted(_folder(layer).glob("*.f90")):
            text = f.read_text(encoding="utf-8").lower()
            for m in re.findall(r"^\s*module\s+(\w+)\s*$", text, flags=re.M):
                where[m] = layer
            uses[f] = (layer, set(re.findall(r"^\s*use\s+(sph_\w+)", text, flags=re.M)))
    stray = sorted(p.name for p in FORTRAN.glob("*.f90"))
    assert not stray, f"Fortran files outside the layer folders: {stray}"
    assert len(uses) > 15 and "sph_kinds" in where and where.get("sph_tlsph") == "verification"
    bad = [f"{f.relative_to(FORTRAN.parent)} ({layer}) uses {m} ({where[m]})"
           for f, (layer, ms) in uses.items() for m in sorted(ms)
           if m in where and LAYERS.index(where[m]) > LAYERS.index(layer)]
    unknown = sorted({m for _, ms in uses.values() for m in ms} - set(where))
    assert not unknown, f"modules used but defined in no layer folder: {unknown}"
    assert not bad, "a module uses one of a higher folder:\n" + "\n".join(bad)
