"""The import rules between the package's layers, read from the source with ``ast``.

Every ``import`` and ``from … import`` of every module counts, at module level and inside functions alike
(a function-level import is a dependency that is only paid later).  The rules are those of the README's
Layout section and of the architecture notes:

* ``numeric/`` never imports sympy;
* the families (declarations) never import kernels (``codegen``, ``numeric``);
* the package imports neither ``benchmarks/`` nor ``paper_figures/``;
* the layers ``codegen`` < ``core`` < ``curves`` < ``export`` / ``verify`` < ``cli`` import only downward,
  ``codegen`` imports nothing from ``core`` or ``io``, ``core`` nothing from ``io``, ``plot``, ``spiro`` or the
  editors, and the root's shared pieces (``validate``, ``files``, ``errors``, ``hooks``, ``queries``) nothing
  from ``core`` or above;
* no module imports itself back through others: the module graph has no cycle.

``KNOWN_VIOLATIONS`` lists, edge by edge, what the code may not yet satisfy: (importer, imported) pairs of
module-name prefixes.  It is empty, and should stay so; an entry that no longer matches any import is reported
(a warning, not a failure) by ``test_known_violations_still_exist`` so that it is removed.

The few calls that go up a layer go through :mod:`symspiral.hooks` (looked up by name, registered by the higher
layer when the package is imported): ``test_every_hook_called_is_provided`` checks that each name the package
looks up is registered after ``import symspiral``, and by the layer that owns it.
"""

from __future__ import annotations

import ast
import pathlib
import warnings
from collections import defaultdict

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PKG = ROOT / "symspiral"

#: (importer prefix, imported prefix) -> why it is tolerated for now.  Emptied as the code is fixed.
KNOWN_VIOLATIONS: dict[tuple[str, str], str] = {}

#: layer -> the layers it must not import
FORBIDDEN = {
    "codegen": {"core", "io", "curves", "export", "verify", "cli"},
    "core": {"curves", "export", "verify", "cli", "io", "plot", "spiro", "editors"},
    "curves": {"export", "verify", "cli"},
    "export": {"verify", "cli"},
    "verify": {"export", "cli"},
    "families": {"codegen", "numeric"},
}
# the root's shared pieces (checks, files, errors, the hooks and the curve protocol's mixin) sit below core
_ABOVE_CORE = {"core", "curves", "export", "verify", "cli", "io", "plot", "spiro", "editors"}
FORBIDDEN.update({name: _ABOVE_CORE for name in ("validate", "files", "errors", "hooks", "queries")})


def _modules() -> dict[str, tuple[pathlib.Path, bool]]:
    mods = {}
    for f in sorted(PKG.rglob("*.py")):
        parts = list(f.relative_to(ROOT).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        if is_pkg:
            parts = parts[:-1]
        mods[".".join(parts)] = (f, is_pkg)
    return mods


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The package module a dotted name lives in (``symspiral.core.spline.Spline`` -> ``symspiral.core.spline``)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def _imports(module: str) -> list[tuple[str, int, bool]]:
    """Every import of ``module``: (absolute dotted target, line, at module level)."""
    path, is_pkg = MODULES[module]
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    top = {id(n) for n in tree.body}
    base = module if is_pkg else module.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno, id(node) in top) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                head = base.split(".")[: len(base.split(".")) - (node.level - 1)]
                full = ".".join(head + ([node.module] if node.module else []))
            else:
                full = node.module or ""
            for a in node.names:  # ``from pkg import submodule`` imports the submodule
                sub = f"{full}.{a.name}"
                out.append((sub if sub in MODULES else full, node.lineno, id(node) in top))
    return out


def _graph() -> dict[str, dict[str, int]]:
    """module -> {imported package module: first line}."""
    g: dict[str, dict[str, int]] = defaultdict(dict)
    for m in MODULES:
        for target, line, _ in _imports(m):
            if target.split(".")[0] == "symspiral":
                t = _resolve(target)
                if t and t != m:
                    g[m].setdefault(t, line)
    return g


GRAPH = _graph()


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _known(a: str, b: str) -> bool:
    return any(a.startswith(x) and b.startswith(y) for x, y in KNOWN_VIOLATIONS)


def _where(a: str, b: str) -> str:
    return f"{MODULES[a][0].relative_to(ROOT)}:{GRAPH[a][b]} imports {b}"


def test_the_graph_is_read():
    # the parser sees both module-level and function-level imports (a test that sees nothing passes nothing)
    assert "symspiral.core.problem" in GRAPH["symspiral.core.solver"]  # a module-level import
    assert "symspiral.core.fast" in GRAPH["symspiral.core.solver"]  # a function-level one
    levels = {lvl for m in MODULES for _, _, lvl in _imports(m)}
    assert levels == {True, False}
    assert len(MODULES) > 50


def test_numeric_never_imports_sympy():
    bad = [f"{MODULES[m][0].relative_to(ROOT)}:{line} imports {t}" for m in MODULES if _layer(m) == "numeric"
           for t, line, _ in _imports(m) if t.split(".")[0] in ("sympy", "symengine")
           or (t.startswith("symspiral.") and _layer(_resolve(t) or "") == "symbolic")]
    assert not bad, "numeric/ is arrays only:\n" + "\n".join(bad)


def test_the_package_imports_no_scripts():
    bad = [f"{MODULES[m][0].relative_to(ROOT)}:{line} imports {t}" for m in MODULES
           for t, line, _ in _imports(m) if t.split(".")[0] in ("benchmarks", "paper_figures", "figures", "make_all")]
    assert not bad, "\n".join(bad)


def test_only_the_entry_point_imports_cli():
    bad = [_where(a, b) for a in GRAPH for b in GRAPH[a]
           if _layer(b) == "cli" and _layer(a) != "cli" and a != "symspiral.__main__"]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_layers_import_downward(layer):
    bad = [_where(a, b) for a in GRAPH if _layer(a) == layer for b in GRAPH[a]
           if _layer(b) in FORBIDDEN[layer] and not _known(a, b)]
    assert not bad, f"{layer}/ must not import {sorted(FORBIDDEN[layer])}:\n" + "\n".join(bad)


def _find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    colour: dict[str, int] = {}
    stack: list[str] = []

    def visit(v):
        colour[v] = 1
        stack.append(v)
        for w in sorted(edges.get(v, ())):
            if colour.get(w) == 1:
                return stack[stack.index(w):] + [w]
            if not colour.get(w):
                found = visit(w)
                if found:
                    return found
        colour[v] = 2
        stack.pop()
        return None

    for v in sorted(edges):
        if not colour.get(v):
            found = visit(v)
            if found:
                return found
    return None


def test_no_import_cycle():
    edges = {a: {b for b in bs if not _known(a, b)} for a, bs in GRAPH.items()}
    cycle = _find_cycle(edges)
    assert cycle is None, "import cycle (function-level imports count):\n" + "\n".join(
        _where(a, b) for a, b in zip(cycle[:-1], cycle[1:]))


def test_the_cycle_finder_finds_cycles():
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    # and today's graph, allowlist ignored, has the cycles the allowlist names
    if KNOWN_VIOLATIONS:
        assert _find_cycle({a: set(b) for a, b in GRAPH.items()}) is not None


def test_known_violations_still_exist():
    stale = [k for k in KNOWN_VIOLATIONS
             if not any(a.startswith(k[0]) and b.startswith(k[1]) for a in GRAPH for b in GRAPH[a])]
    if stale:  # a warning: fixing the code must not fail the suite, only ask for the entry to go
        warnings.warn(f"fixed, remove from KNOWN_VIOLATIONS in tests/test_layering.py: {stale}", stacklevel=1)


def test_notebooks_import_only_the_installed_package():
    bad = []
    for nb in sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.py")):
        tree = ast.parse(nb.read_text(encoding="utf-8"), str(nb))
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and node.attr == "path" and getattr(node.value, "id", "") == "sys":
                bad.append(f"{nb.name}:{node.lineno} edits sys.path")
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            bad += [f"{nb.name}:{node.lineno} imports {n}" for n in names
                    if n.split(".")[0] in ("figures", "figures_quintic", "make_all", "paper_figures", "benchmarks")]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("old, new", [
    ("symspiral.export.pens", "symspiral.curves.outline"),
    ("symspiral.codegen.kernels", "symspiral.codegen.evaluation"),
    ("symspiral.codegen.kernels", "symspiral.codegen.outputs"),
    ("symspiral.codegen.bundle", "symspiral.codegen.lambdify_backend"),
    ("symspiral.codegen.bundle", "symspiral.codegen.outputs"),
    ("symspiral.families", "symspiral.families.registry"),
    ("symspiral.verify.interval", "symspiral.verify.balls"),
    ("symspiral.curves.ph", "symspiral.curves.bernstein"),
    ("symspiral.curves.ph", "symspiral.curves.ph_common"),
    ("symspiral.curves.fairness", "symspiral.core.fairness"),
    ("symspiral.core.fit", "symspiral.core.fit_result"),
    ("symspiral.io", "symspiral.files"),
    ("symspiral.curves.queries", "symspiral.queries"),
    ("symspiral.symbolic.functions", "symspiral.special._sympy_classes"),
])
def test_moved_names_keep_their_former_paths(old, new):
    """Code moved to break a cycle is still importable where users found it (the names the old module lists)."""
    import importlib

    was, now = importlib.import_module(old), importlib.import_module(new)
    moved = [n for n in getattr(was, "__all__", ()) if n in getattr(now, "__all__", ())]
    assert moved, f"{old} lists none of {new}'s names"
    assert all(getattr(was, n) is getattr(now, n) for n in moved)


def test_check_span_poles_loads_no_derivation():
    """In a fresh process: taking check_span_poles (the solver does, on every solve) loads no sympy, and leaves
    ``symspiral.symbolic.derive`` the function (a submodule imported by its own path first would have replaced
    the package's lazy name).  Its former path ``symspiral.families.declared`` is gone: a declaration reaching
    up into the derivation closed a cycle (families -> symbolic.poles -> symbolic.derive -> families)."""
    import subprocess
    import sys

    code = ("import sys\nfrom symspiral.symbolic.poles import check_span_poles\n"
            "print('sympy' in sys.modules)\nfrom symspiral.symbolic import derive\nprint(callable(derive))\n"
            "import symspiral.families.declared as d\nprint(hasattr(d, 'check_span_poles'))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout.split() == ["False", "True", "False"], r.stdout + r.stderr


def _hook_calls() -> dict[str, list[str]]:
    """Every ``provided("name")`` of the package: name -> where."""
    out: dict[str, list[str]] = defaultdict(list)
    for m, (path, _) in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "provided" and node.args:
                arg = node.args[0]
                assert isinstance(arg, ast.Constant) and isinstance(arg.value, str), \
                    f"{path.relative_to(ROOT)}:{node.lineno}: provided() takes a literal name"
                out[arg.value].append(f"{path.relative_to(ROOT)}:{node.lineno}")
    return out


def test_every_hook_called_is_provided():
    """In a fresh process, ``import symspiral`` alone registers every name the package looks up in
    :mod:`symspiral.hooks`, each by a module of a higher layer than the callers (curves for the curves'
    operations, verify for the polish, plot for the plot), and the registered functions are the real ones."""
    import json
    import subprocess
    import sys

    calls = _hook_calls()
    assert {"split", "evolute", "project", "polish", "finish", "plot_spline"} <= set(calls)  # the parser sees them
    code = ("import json, symspiral\nfrom symspiral import hooks\n"
            "print(json.dumps({k: f.__module__ for k, f in hooks._TABLE.items()}))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    owners = json.loads(r.stdout)
    missing = sorted(set(calls) - set(owners))
    assert not missing, "looked up but never provided: " + ", ".join(f"{k} ({calls[k][0]})" for k in missing)
    expected = {"polish": "symspiral.verify.polish", "finish": "symspiral.verify.polish",
                "plot_spline": "symspiral.plot"}
    for name in calls:
        assert owners[name] == expected.get(name, "symspiral.curves.provided"), (name, owners[name])


def test_the_hooks_reach_the_real_functions():
    """A Spline's methods and a PH curve's queries give what the higher layers' functions give."""
    import numpy as np

    import symspiral as ss
    from symspiral.curves import associated, design, geometry
    from symspiral.curves.ph import PHCubic
    from symspiral.verify import polish as vp

    sp = ss.interpolate(np.array([[0.0, 0.0], [1.0, 0.8], [2.2, 0.9], [3.0, 0.2]]))
    assert np.array_equal(sp.reverse().theta, geometry.reverse(sp).theta)
    assert sp.bounding_box() == geometry.bounding_box(sp)
    assert np.array_equal(sp.evolute().sample(8)[1], associated.evolute(sp).sample(8)[1])
    assert np.array_equal(sp.radius_graph().values, design.radius_graph(sp).values)
    assert np.array_equal(sp.with_length(0, 1.2 * sp.ds[0]).ds, design.with_length(sp, 0, 1.2 * sp.ds[0]).ds)
    assert np.array_equal(ss.interpolate(sp.points, polish=True).rho, vp.polish(sp).rho)
    c = PHCubic.from_points((0, 0), (1, 1), (2, 0))
    assert c.bounding_box() == geometry.bounding_box(c)
