"""Shared test fixtures: data locations and an on-demand Xvfb display for GUI tests.

Markers are applied here (``pytest -m "not gui and not shared"`` runs the fast subset):
``gui`` on every test that starts the app (it uses the ``xdisplay`` fixture or immapp),
``shared`` on every test that needs ../shared/data (``needs_shared``, a ``shared:`` or
../shared path among its parameters, or ``shared_file``/``SHARED``/``shared_pairs`` in its
code; ``shared_param`` marks a parameter whose data is there).
"""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
ASSETS = ROOT / "assets"
DATA = ROOT / "tests" / "data"
SHARED = ROOT.parent / "shared" / "data"
HAVE_SHARED = SHARED.is_dir()
# the processes the tests start (the CLI, the label tools' scripts) run this checkout, whatever
# copy of the package is installed
os.environ["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + [p for p in [os.environ.get("PYTHONPATH")] if p])

needs_shared = pytest.mark.skipif(not HAVE_SHARED, reason="../shared/data is not present")


def context_in(folder, *assets):
    """A console context working in ``folder``, with the named bundled files copied there (a
    project's sources beside it)."""
    from mocapviewer.console import Context
    from mocapviewer.store import MotionStore
    for f in assets:
        shutil.copy(ASSETS / f, Path(folder) / f)
    return Context(MotionStore(), cwd=str(folder))


def ok(ctx, line):
    """Run a console command that must succeed; its result."""
    from mocapviewer.console import run_line
    r = run_line(ctx, line)
    assert r["ok"], r
    return r["result"]


def shared_pairs():
    """Every (asf, amc) pair in ../shared/data (AMCs with their subject's ASF; odd/ files with 07.asf)."""
    if not HAVE_SHARED:
        return []
    pairs = []
    for amc in sorted(SHARED.rglob("*.amc")):
        if amc.parent.name == "dart-deepmimic" or amc.parent.name == "dm_control":
            asf = SHARED / "cmu" / "07" / "07.asf"
        else:
            asfs = sorted(amc.parent.glob("*.asf"))
            subj = amc.stem.split("_")[0]
            named = [a for a in asfs if a.stem == subj]
            asf = named[0] if named else asfs[0]
        pairs.append((asf, amc))
    return pairs


def shared_param(value, shared: bool):
    """A parametrize value, marked ``shared`` when its data is in ../shared/data."""
    return pytest.param(value, marks=pytest.mark.shared) if shared else value


def shared_file(rel: str) -> Path:
    p = SHARED / rel
    if not p.exists():
        pytest.skip(f"{rel} is not in ../shared/data")
    return p


@pytest.fixture(autouse=True)
def _own_state_dir(tmp_path_factory, monkeypatch):
    """Every test reads and writes a state folder of its own, never the user's: a recovery
    file a killed viewer left in ~/.local/state (a reviewer's session) put its prompt over
    the panels the GUI tests click, and tests must never offer or remove a user's recovery."""
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path_factory.mktemp("state")))


@pytest.fixture
def user_dirs(tmp_path, monkeypatch):
    """Config and runtime folders of a fresh user for the GUI tests (never the working directory)."""
    cfg, run = tmp_path / "config", tmp_path / "run"
    cfg.mkdir()
    run.mkdir(mode=0o700)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(cfg))
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(run))
    return cfg, run


@pytest.fixture(scope="session")
def xdisplay():
    """A virtual X display (Xvfb) for the GUI tests; reuses $DISPLAY when it is already set."""
    if os.environ.get("DISPLAY"):
        yield os.environ["DISPLAY"]
        return
    xvfb = shutil.which("Xvfb")
    if not xvfb:
        pytest.fail("Xvfb is not installed (the README's test command installs it)")
    r, w = os.pipe()
    proc = subprocess.Popen([xvfb, "-displayfd", str(w), "-screen", "0", "1920x1080x24", "-nolisten", "tcp",
                             "-noreset"], pass_fds=(w,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(w)
    buf = b""
    with os.fdopen(r, "rb") as fh:
        while not buf.endswith(b"\n"):
            ch = fh.read(1)
            if not ch:
                break
            buf += ch
    if not buf.strip():
        proc.terminate()
        pytest.fail("Xvfb did not start")
    display = f":{buf.decode().strip()}"
    os.environ["DISPLAY"] = display
    try:
        yield display
    finally:
        os.environ.pop("DISPLAY", None)
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()


_SHARED_NAMES = {"shared_file", "SHARED", "shared_pairs", "HAVE_SHARED"}


def _code_names(code) -> set:
    """Global names and imported modules a function's code uses, nested functions included."""
    names = set(code.co_names)
    for c in code.co_consts:
        if hasattr(c, "co_names"):
            names |= _code_names(c)
    return names


def _needs_shared(item) -> bool:
    if any("../shared" in str(m.kwargs.get("reason", "")) for m in item.iter_markers("skipif")):
        return True
    params = getattr(getattr(item, "callspec", None), "params", {})
    for v in params.values():
        for x in (v if isinstance(v, (tuple, list)) else (v,)):
            if (isinstance(x, str) and x.startswith("shared:")) or (isinstance(x, Path) and SHARED in x.parents):
                return True
    fn = getattr(item, "function", None)
    return fn is not None and bool(_code_names(fn.__code__) & _SHARED_NAMES)


def _starts_app(item) -> bool:
    if "xdisplay" in getattr(item, "fixturenames", ()):
        return True
    fn = getattr(item, "function", None)
    return fn is not None and any("immapp" in n for n in _code_names(fn.__code__))


def pytest_collection_modifyitems(config, items):
    for item in items:
        if _starts_app(item):
            item.add_marker(pytest.mark.gui)
        if _needs_shared(item):
            item.add_marker(pytest.mark.shared)
