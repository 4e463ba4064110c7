"""Start-up: each command line path, run in a fresh interpreter, imports only what it uses
(checked in ``sys.modules``), the compiled kernels load only when they pay off, and a
read-only install keeps numba's cache in the user's cache folder."""
from __future__ import annotations

import json
import os
import resource
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ASSETS, ROOT

HEAVY = ("numpy", "scipy", "scipy.spatial", "scipy.signal", "scipy.interpolate", "scipy.sparse", "scipy.ndimage",
         "scipy.fft", "numba", "moderngl", "glfw", "imgui_bundle", "mocapviewer.core.kinematics",
         "mocapviewer.console", "mocapviewer.store")
PROBE = """
import contextlib, io, json, sys
out = io.StringIO()
with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
    {code}
print(json.dumps([m for m in {heavy!r} if m in sys.modules]))
"""


def imported(code: str, env: dict | None = None) -> set:
    """The heavy modules a fresh interpreter has imported after running ``code``."""
    src = PROBE.format(code=code.replace("\n", "\n    "), heavy=HEAVY)
    base = {k: v for k, v in os.environ.items() if k != "MOCAPVIEWER_JIT"}
    env = {**base, "PYTHONPATH": str(ROOT), **(env or {})}
    r = subprocess.run([sys.executable, "-c", src], env=env, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return set(json.loads(r.stdout.splitlines()[-1]))


def cli(*args) -> str:
    return f"from mocapviewer.cli import main\nmain({list(map(str, args))!r})"


A07, M07 = ASSETS / "07.asf", ASSETS / "07_01.amc"


def test_import_mocapviewer_and_the_dispatch_import_nothing_heavy():
    assert imported("import mocapviewer") == set()
    assert imported(cli("--help")) == set()
    assert imported("import mocapviewer; mocapviewer.load") >= {"numpy"}  # the lazy names still work


def test_send_imports_neither_numpy_nor_scipy_nor_numba(tmp_path):
    # no viewer is running: the client fails with one line, after importing only what it needs
    got = imported(cli("send", "frame 10"), env={"XDG_RUNTIME_DIR": str(tmp_path)})
    assert got == set()


def test_info_needs_no_fk_no_scipy_and_no_numba():
    assert imported(cli("info", A07, M07, "--json")) == {"numpy"}


def test_positions_needs_fk_but_no_scipy_or_numba():
    assert imported(cli("positions", A07, M07, "--frame", "100", "--json")) == {"numpy", "mocapviewer.core.kinematics"}


def test_footplants_and_period_import_what_they_use():
    got = imported(cli("footplants", A07, M07, "--json"))
    assert got == {"numpy", "mocapviewer.core.kinematics", "mocapviewer.console", "mocapviewer.store"}
    got = imported(cli("period", A07, M07, "--json"))
    assert "numba" not in got and not got & {"moderngl", "glfw", "imgui_bundle"}


def test_the_kernels_load_for_a_long_file_or_when_forced():
    from mocapviewer.core import _jit
    if not _jit.have_numba():
        pytest.skip("numba is not installed")
    assert "numba" in imported(cli("info", A07, M07), env={"MOCAPVIEWER_JIT": "1"})
    assert "numba" not in imported(cli("positions", A07, M07, "--frame", "1"), env={"MOCAPVIEWER_JIT": "0"})
    # a fresh process stays on numpy until its work pays for loading, then switches; a loaded
    # kernel is always used
    probe = ("from mocapviewer.core import _jit\n"
             "n = _jit.frames_to_pay('amc')\n"
             "assert 25_000 < n < 60_000 and 60_000 < _jit.frames_to_pay('fk') < 150_000\n"
             "assert not _jit.use_kernels('amc', n // 2) and not _jit.use_kernels('amc', n // 3)\n"
             "assert _jit.use_kernels('amc', n // 3)  # the work so far (7/6 n) has paid\n"
             "c0 = _jit.cost_to_load('fk')\n"
             "_jit.loaded('amc')  # as after a first kernel: the next one costs less\n"
             "assert _jit.use_kernels('amc', 1) and _jit.cost_to_load('fk') < c0")
    assert "numba" not in imported(probe)


def _read_only(cmd: list[str], tree: Path) -> list[str]:
    """``cmd`` run with ``tree`` read-only: a read-only bind mount for root (chmod does not
    stop root), the write bits removed otherwise."""
    if os.geteuid() != 0:
        for p in [tree, *tree.rglob("*")]:
            p.chmod(p.stat().st_mode & ~0o222)
        return cmd
    if not shutil.which("unshare"):
        pytest.skip("running as root without unshare: cannot make a read-only folder")
    probe = subprocess.run(["unshare", "-m", "sh", "-c", f"mount --bind -o ro {tree} {tree}"], capture_output=True)
    if probe.returncode != 0:
        pytest.skip("cannot make a read-only bind mount here")
    return ["unshare", "-m", "sh", "-c", f'mount --bind -o ro "$0" "$0" && exec "$@"', str(tree), *cmd]


def test_a_read_only_install_caches_the_kernels_in_the_user_folder(tmp_path):
    """The kernels compile once (one line says so), into $XDG_CACHE_HOME/numba, and the next
    run loads them from there: nothing is written beside the read-only sources."""
    from mocapviewer.core import _jit
    if not _jit.have_numba():
        pytest.skip("numba is not installed")
    tree = tmp_path / "site"
    shutil.copytree(ROOT / "mocapviewer", tree / "mocapviewer", ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    env = {**os.environ, "PYTHONPATH": str(tree), "XDG_CACHE_HOME": str(cache), "MOCAPVIEWER_JIT": "1",
           "PYTHONDONTWRITEBYTECODE": "1"}
    env.pop("NUMBA_CACHE_DIR", None)
    code = ("import sys, mocapviewer; m = mocapviewer.load(sys.argv[1], sys.argv[2]); "
            "print(repr(float(m.global_positions().sum())), mocapviewer.__file__)")
    cmd = _read_only([sys.executable, "-c", code, str(A07), str(M07)], tree)
    runs = []
    for _ in range(2):
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        r = subprocess.run(cmd, env=env, cwd=tmp_path, capture_output=True, text=True, timeout=600)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        assert r.returncode == 0, r.stderr
        runs.append((r.stdout, r.stderr, r1.ru_utime - r0.ru_utime))
    ref = __import__("mocapviewer").load(A07, M07).global_positions().sum()
    value, where = runs[0][0].split()
    assert float(value) == pytest.approx(ref) and runs[1][0] == runs[0][0]
    assert Path(where).is_relative_to(tree)
    assert "compiling" in runs[0][1] and "compiling" not in runs[1][1]
    assert list((cache / "numba").rglob("*.nbi")), "no numba index in the user's cache folder"
    assert not list(tree.rglob("__pycache__"))
    assert runs[1][2] < 0.5 * runs[0][2]  # the second run loads, it does not compile again


def test_the_compile_line_is_said_only_while_no_kernel_of_a_group_is_cached(tmp_path, capsys):
    """A group's kernel that no run has called yet has no cache: the line must not come back at
    every run for it."""
    from types import SimpleNamespace as NS
    from mocapviewer.core import _jit
    have = tmp_path / "index"
    have.write_text("")

    def disp(path):
        return NS(_cache=NS(_cache_file=NS(_index_path=str(path))))
    old = dict(_jit._state)
    try:
        _jit._state["announced"] = False
        _jit.announce_compile(disp(have), disp(tmp_path / "never-called"))
        assert capsys.readouterr().err == ""
        _jit.announce_compile()
        assert capsys.readouterr().err == ""
        _jit.announce_compile(disp(tmp_path / "a"), disp(tmp_path / "b"))
        assert "compiling the fast kernels" in capsys.readouterr().err
    finally:
        _jit._state.clear()
        _jit._state.update(old)
