"""Remote control without a window: the listener, its token file, refusals, and `mocapviewer send`."""
from __future__ import annotations

import json
import os
import socket
import stat
import subprocess
import sys
import threading

import pytest

from conftest import ASSETS


@pytest.fixture
def dirs(tmp_path, monkeypatch):
    run = tmp_path / "run"
    run.mkdir(mode=0o700)
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(run))
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "cfg"))
    return run


@pytest.fixture
def server(dirs):
    from mocapviewer.console import Context, run_line
    from mocapviewer.remote import RemoteServer
    from mocapviewer.store import MotionStore
    store = MotionStore()
    ctx = Context(store)
    srv = RemoteServer(lambda line, cwd=None: run_line(ctx, line))  # queued: pumped by a "GUI" thread below
    stop = threading.Event()

    def gui_loop():
        while not stop.is_set():
            srv.pump()
            stop.wait(0.005)
    th = threading.Thread(target=gui_loop, daemon=True)
    th.start()
    yield srv, store
    stop.set()
    th.join(2)
    srv.close()


def test_endpoint_file_is_private_and_loopback(server, dirs):
    from mocapviewer import remote
    srv, _ = server
    p = remote.endpoint_file()
    assert p.parent == dirs / "mocapviewer"
    assert stat.S_IMODE(p.stat().st_mode) == 0o600
    assert stat.S_IMODE(p.parent.stat().st_mode) == 0o700
    info = json.loads(p.read_text())
    assert info["port"] == srv.port and len(info["token"]) >= 32
    assert srv._srv.server_address[0] == "127.0.0.1"


def test_send_runs_commands_in_the_owner_thread(server):
    from mocapviewer import remote
    srv, store = server
    r = remote.send(f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}")
    assert r["ok"], r
    assert list(store.motions) == ["07_01.amc"]
    r = remote.send("frame 50")
    assert r["ok"] and r["result"]["frame"] == 50
    assert store.frame_of("07_01.amc") == 50
    r = remote.send("frame 5000")
    assert not r["ok"] and "outside" in r["error"]
    r = remote.send("nonsense_cmd")
    assert not r["ok"] and "unknown command" in r["error"]


def test_requests_without_the_token_are_refused(server):
    from mocapviewer import remote
    srv, store = server
    r = remote.send(f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}", token="not-the-token")
    assert not r["ok"] and "refused" in r["error"]
    assert store.motions == {}
    with socket.create_connection(("127.0.0.1", srv.port), timeout=5) as s:
        s.sendall(b'{"line": "list"}\n')
        ans = json.loads(s.makefile().readline())
    assert not ans["ok"] and "refused" in ans["error"]
    with socket.create_connection(("127.0.0.1", srv.port), timeout=5) as s:
        s.sendall(b"list\n")
        ans = json.loads(s.makefile().readline())
    assert not ans["ok"]
    assert srv.refused == 2


def test_no_viewer_gives_a_clear_error(dirs):
    from mocapviewer import remote
    with pytest.raises(remote.RemoteError, match="no running viewer"):
        remote.send("list")
    # a stale file from a viewer that died
    p = remote.endpoint_file()
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    p.write_text(json.dumps({"port": port, "token": "x" * 48, "pid": 1}))
    with pytest.raises(remote.RemoteError, match="not listening"):
        remote.send("list")


def test_cli_send(server):
    srv, store = server
    env = dict(os.environ)
    r = subprocess.run([sys.executable, "-m", "mocapviewer.cli", "send", "load", str(ASSETS / "07_01.amc")],
                       capture_output=True, text=True, timeout=60, env=env)
    assert r.returncode == 0, r.stderr
    assert "loaded 07_01.amc" in r.stdout
    r = subprocess.run([sys.executable, "-m", "mocapviewer.cli", "send", "select", "nope.amc"],
                       capture_output=True, text=True, timeout=60, env=env)
    assert r.returncode == 2 and "unknown motion" in r.stderr


def test_close_removes_only_its_own_file(dirs):
    from mocapviewer.remote import RemoteServer, endpoint_file
    a = RemoteServer(lambda line, cwd=None: {"ok": True}, threaded=True)
    b = RemoteServer(lambda line, cwd=None: {"ok": True}, threaded=True)  # a second viewer took over the file
    a.close()
    assert endpoint_file().exists()
    b.close()
    assert not endpoint_file().exists()


def test_remote_setting_off(dirs, monkeypatch):
    """With remote off in settings.json the viewer does not listen (checked without a window)."""
    from mocapviewer.app import config
    config.save_settings({**config.DEFAULTS, "remote": False})
    assert config.load_settings()["remote"] is False
    pytest.importorskip("imgui_bundle")
    from mocapviewer.app.viewer import App
    app = App([])
    assert app.want_remote is False


def test_a_request_that_timed_out_never_runs_later(dirs):
    from mocapviewer.remote import RemoteServer, send
    ran = []
    srv = RemoteServer(lambda line, cwd=None: ran.append(line) or {"ok": True, "text": "ran"}, timeout=0.3)  # nobody pumps
    try:
        r = send("load x", path=srv.path)
        assert not r["ok"] and "not run" in r["error"]
        assert srv.pump() == 0 and ran == []  # the GUI thread comes back: it must not run it now
        r = send('{"token": "\\u00e9"}', path=srv.path, token="\u00e9")  # a non-ASCII token is refused
        assert not r["ok"] and "token" in r["error"]
    finally:
        srv.close()


def test_a_queued_request_wakes_the_owner_loop(dirs):
    """The viewer's loop sleeps between frames while idle; a request wakes it (``wake``), so
    the answer does not wait for the idle frame.  Here the "GUI" loop sleeps 30 s unless woken."""
    import time
    from mocapviewer.remote import RemoteServer, send
    woken = threading.Event()
    srv = RemoteServer(lambda line, cwd=None: {"ok": True, "text": line}, wake=woken.set)
    stop = threading.Event()

    def idle_loop():
        while not stop.is_set():
            srv.pump()
            woken.wait(30.0)
            woken.clear()
    th = threading.Thread(target=idle_loop, daemon=True)
    th.start()
    try:
        t0 = time.perf_counter()
        r = send("frame 3", path=srv.path)
        assert r["ok"] and r["text"] == "frame 3"
        assert time.perf_counter() - t0 < 10.0  # not the 30 s idle wait
    finally:
        stop.set()
        woken.set()
        th.join(2)
        srv.close()


def test_send_quotes_words_and_keeps_them_as_typed(tmp_path, monkeypatch):
    """The words are sent as typed (quoted again), never rewritten: a motion's name that is
    also a file in this folder (07_01.amc) stays the name; the folder goes with the line."""
    from mocapviewer import cli, remote
    (tmp_path / "sp ace").mkdir()
    (tmp_path / "sp ace" / "07_01.amc").write_text("")
    (tmp_path / "07_01.amc").write_text("")
    monkeypatch.chdir(tmp_path)
    from mocapviewer.console.registry import split_line
    assert split_line(cli._send_line(["load", "sp ace/07_01.amc", "as", "take#2"])) == \
        ["load", "sp ace/07_01.amc", "as", "take#2"]
    assert split_line(cli._send_line(["frame 120 07_01.amc"])) == ["frame", "120", "07_01.amc"]
    sent = []
    monkeypatch.setattr(remote, "send", lambda line, **kw: sent.append((line, kw)) or {"ok": True, "text": ""})
    assert cli.main(["send", "select 07_01.amc"]) == 0
    assert sent == [("select 07_01.amc", {"cwd": str(tmp_path)})]


def test_a_sent_line_reads_its_paths_in_the_sender_s_folder(dirs, tmp_path, monkeypatch):
    """A sent line's relative paths are the sender's (the viewer runs it ``in_folder``, as
    ``guard.run_remote`` does): ``load`` reads the files there, ``save_project`` writes there,
    and motion names that are files there stay names (they came back as absolute paths:
    "unknown motion")."""
    import shutil
    from mocapviewer import remote
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    here = tmp_path / "here"
    here.mkdir()
    for f in ("07.asf", "07_01.amc", "07_02.amc"):
        shutil.copy(ASSETS / f, here / f)
    ctx = Context(MotionStore())
    assert run_line(ctx, f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}")["ok"]

    def handler(line, cwd=None):
        with ctx.in_folder(cwd):
            return run_line(ctx, line)
    srv = remote.RemoteServer(handler, threaded=True)
    monkeypatch.chdir(tmp_path)  # the viewer's own folder: not the sender's
    try:
        said = [remote.send(line, cwd=str(here)) for line in
                ("select 07_01.amc", "load 07.asf 07_02.amc", "save_project p.mvproj")]
    finally:
        srv.close()
    srv = remote.RemoteServer(handler, threaded=True)
    try:
        bad = [remote.send("list", cwd=c) for c in (str(here) + "\0x", str(here / "07.asf"), str(here / "none"))]
    finally:
        srv.close()
    assert all(not r["ok"] and "absolute path of a folder" in r["error"] for r in bad), bad
    assert all(r["ok"] for r in said), said
    assert ctx.store.get("07_02.amc").amc_path == str(here / "07_02.amc")
    assert (here / "p.mvproj").exists() and ctx.cwd is None
