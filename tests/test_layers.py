"""The layering of ARCHITECTURE.md, read from the source with ``ast``: every import of every
module of mocapviewer/ (top level and inside functions, relative and absolute) points down
or sideways in

    core < io < analysis < editing < store < console < app < cli

and the module graph has no cycle (also within a layer).  Nothing below app imports the GUI
libraries (moderngl, glfw, imgui)."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parent.parent / "mocapviewer"
LAYERS = ("core", "io", "analysis", "editing", "store", "console", "app", "cli")
GUI_LIBS = ("moderngl", "glfw", "imgui_bundle", "imgui")
# Modules outside the layer folders.  ``mocapviewer`` itself re-exports io's ``load`` and the
# model; ``remote`` is the viewer's remote control (its server runs in app/viewer.py, its
# client is ``mocapviewer send``) and imports nothing of the package.
TOP_LEVEL = {"mocapviewer": "io", "mocapviewer.store": "store", "mocapviewer.remote": "app",
             "mocapviewer.cli": "cli", "mocapviewer.batch": "cli", "mocapviewer.__main__": "cli"}

# The cycle console/cmd_core.py <-> console/cmd_footplants.py (automatic detection on load;
# ``set_footplants`` parsing intervals with cmd_core's helper).  The edit-stack rewrite of
# console/ removes it; then delete this set.  Nothing else may be added here.
def module_names(root: Path) -> dict[str, Path]:
    """{dotted module name: file} of every .py under the package folder ``root``."""
    out = {}
    for p in sorted(root.rglob("*.py")):
        rel = p.relative_to(root.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = p
    return out


def layer_of(mod: str) -> str:
    if mod in TOP_LEVEL:
        return TOP_LEVEL[mod]
    sub = mod.split(".")[1]
    if sub not in LAYERS:
        raise AssertionError(f"{mod}: not in any layer (add it to ARCHITECTURE.md and TOP_LEVEL)")
    return sub


def _resolve(node: ast.ImportFrom, mod: str, is_pkg: bool) -> str:
    if not node.level:
        return node.module or ""
    base = mod.split(".")
    if not is_pkg:
        base = base[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports_of(path: Path, mod: str, known: dict) -> list[tuple[int, str]]:
    """(line, imported module) of every import in the file, function-local ones included;
    ``from X import name`` counts as importing X.name when that is a module."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    is_pkg = path.name == "__init__.py"
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(node, mod, is_pkg)
            subs = [f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in known]
            out += [(node.lineno, s) for s in subs] or [(node.lineno, base)]
        elif (isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "import_module"
              and node.args and isinstance(node.args[0], ast.Constant)):
            out.append((node.lineno, node.args[0].value))
    return out


def import_graph(root: Path):
    """({module: {imported internal module: first line}}, [(module, line, GUI library)])."""
    known = module_names(root)
    pkg = root.name
    edges: dict[str, dict[str, int]] = {m: {} for m in known}
    gui = []
    for mod, path in known.items():
        for line, target in imports_of(path, mod, known):
            top = target.split(".")[0]
            if top == pkg:
                while target not in known:  # an attribute path: the module that holds it
                    target = target.rsplit(".", 1)[0]
                if target != mod:
                    edges[mod].setdefault(target, line)
            elif top in GUI_LIBS:
                gui.append((mod, line, top))
    return edges, gui


def upward_imports(edges) -> list[str]:
    rank = {name: k for k, name in enumerate(LAYERS)}
    bad = []
    for mod, targets in edges.items():
        for t, line in targets.items():
            if rank[layer_of(t)] > rank[layer_of(mod)]:
                bad.append(f"{mod}:{line} imports {t} ({layer_of(mod)} -> {layer_of(t)})")
    return bad


def cycles(edges) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, on, stack, out = {}, {}, set(), [], []
    for root in edges:
        if root in index:
            continue
        work = [(root, iter(sorted(edges[root])))]
        index[root] = low[root] = len(index)
        stack.append(root); on.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w); on.add(w)
                    work.append((w, iter(sorted(edges[w]))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop(); on.discard(w); comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return out


@pytest.fixture(scope="module")
def graph():
    return import_graph(PKG)


def test_every_module_is_in_a_layer(graph):
    edges, _ = graph
    for mod in edges:
        layer_of(mod)


def test_no_import_points_up(graph):
    edges, _ = graph
    bad = upward_imports(edges)
    assert not bad, "imports against the layer order:\n" + "\n".join(bad)


def test_no_import_cycles(graph):
    edges, _ = graph
    found = cycles(edges)
    assert not found, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in found)


def test_no_gui_library_below_app(graph):
    _, gui = graph
    rank = {name: k for k, name in enumerate(LAYERS)}
    bad = [f"{m}:{line} imports {lib}" for m, line, lib in gui if rank[layer_of(m)] < rank["app"]]
    assert not bad, "GUI libraries below app:\n" + "\n".join(bad)


def _fake_package(tmp_path, files: dict) -> Path:
    root = tmp_path / "mocapviewer"
    for rel, text in files.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    for d in [root] + [p for p in root.rglob("*") if p.is_dir()]:
        (d / "__init__.py").touch()
    return root


def test_the_checks_catch_upward_local_imports_and_cycles(tmp_path):
    """The checker itself: a function-local upward import, an absolute one, a GUI import in
    editing, and a cycle within analysis are all reported."""
    root = _fake_package(tmp_path, {
        "core/a.py": "def f():\n    from ..analysis import b\n",
        "io/r.py": "import mocapviewer.editing.e\n",
        "editing/e.py": "def g():\n    import moderngl\n",
        "analysis/b.py": "from .c import X\n",
        "analysis/c.py": "def h():\n    from . import b\n",
        "app/v.py": "from ..editing.e import g\nfrom .. import store\n",
        "store.py": "",
    })
    edges, gui = import_graph(root)
    up = upward_imports(edges)
    assert any(u.startswith("mocapviewer.core.a:2 imports mocapviewer.analysis.b") for u in up)
    assert any(u.startswith("mocapviewer.io.r:1 imports mocapviewer.editing.e") for u in up)
    assert len(up) == 2  # app -> editing and app -> store point down
    assert cycles(edges) == [["mocapviewer.analysis.b", "mocapviewer.analysis.c"]]
    assert gui == [("mocapviewer.editing.e", 2, "moderngl")]
