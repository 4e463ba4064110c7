"""Drive a running viewer from outside: ``mocapviewer send "COMMAND ..."``.

The viewer listens on 127.0.0.1 only, on a free port.  It writes ``{"port", "token", "pid"}``
to ``remote.json`` in ``$XDG_RUNTIME_DIR/mocapviewer/`` (or the user config folder when there
is no runtime dir), in a folder of mode 0700 and a file of mode 0600 (readable only by the
user).  A request is one JSON line ``{"token": ..., "line": "COMMAND ..."}``; the answer is one
JSON line, the console's ``run_line`` dict ``{"command", "ok", "result"|"error", "text"}``.  A
request without the right token is refused (and nothing runs).  The commands run on the
GUI's thread (``RemoteServer.pump`` each frame), exactly as if typed in the console.
The viewer's setting ``remote`` (settings.json) turns the listener off.

Python client::

    from mocapviewer import remote
    remote.send("frame 120")   # -> {"command": "frame 120", "ok": True, ...}
"""
from __future__ import annotations

import hmac
import json
import os
import queue
import secrets
import socket
import socketserver
import threading
from pathlib import Path
from typing import Callable


class RemoteError(Exception):
    pass


MAX_REQUEST = 1 << 20


def runtime_dir() -> Path:
    base = os.environ.get("XDG_RUNTIME_DIR")
    if base and os.path.isdir(base) and os.access(base, os.W_OK):
        d = Path(base) / "mocapviewer"
    else:
        cfg = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
        d = Path(cfg) / "mocapviewer"
    d.mkdir(parents=True, exist_ok=True)
    try:
        os.chmod(d, 0o700)
    except OSError:
        pass
    return d


def endpoint_file() -> Path:
    return runtime_dir() / "remote.json"


def _write_private(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    try:
        os.fchmod(fd, 0o600)
        os.write(fd, text.encode("utf-8"))
    finally:
        os.close(fd)
    os.replace(tmp, path)


class _Handler(socketserver.StreamRequestHandler):
    def handle(self):
        srv: RemoteServer = self.server.owner  # type: ignore[attr-defined]
        try:
            raw = self.rfile.readline(MAX_REQUEST)
            try:
                req = json.loads(raw.decode("utf-8"))
                if not isinstance(req, dict):
                    raise ValueError
            except (ValueError, UnicodeDecodeError):
                self._reply({"ok": False, "error": "refused: expected one JSON line {token, line}"})
                return
            tok = req.get("token")
            if not isinstance(tok, str) or not hmac.compare_digest(tok.encode("utf-8"), srv.token.encode("utf-8")):
                srv.refused += 1
                self._reply({"ok": False, "error": "refused: missing or wrong token"})
                return
            line = req.get("line")
            if not isinstance(line, str):
                self._reply({"ok": False, "error": "expected a command line (string)"})
                return
            self._reply(srv.submit(line))
        except OSError:
            pass

    def _reply(self, obj) -> None:
        self.wfile.write((json.dumps(obj) + "\n").encode("utf-8"))


class _TCP(socketserver.ThreadingMixIn, socketserver.TCPServer):
    daemon_threads = True
    allow_reuse_address = True


class RemoteServer:
    """Listen on 127.0.0.1; requests are queued and run by ``pump`` on the owner's thread.

    ``handler(line) -> dict`` runs the command (the app: ``app.run``).  With ``threaded=True``
    the handler runs directly in the server thread (for headless use and tests)."""

    def __init__(self, handler: Callable[[str], dict], *, path: Path | None = None, threaded: bool = False,
                 timeout: float = 60.0):
        self.handler = handler
        self.token = secrets.token_hex(24)
        self.threaded = threaded
        self.timeout = timeout
        self.refused = 0
        self._q: "queue.Queue" = queue.Queue()
        self._srv = _TCP(("127.0.0.1", 0), _Handler)
        self._srv.owner = self
        self.port = self._srv.server_address[1]
        self.path = path or endpoint_file()
        _write_private(self.path, json.dumps({"port": self.port, "token": self.token, "pid": os.getpid()}))
        self._thread = threading.Thread(target=self._srv.serve_forever, name="mocapviewer-remote", daemon=True)
        self._thread.start()

    def submit(self, line: str) -> dict:
        if self.threaded:
            return self._call(line)
        box: dict = {"lock": threading.Lock()}
        done = threading.Event()
        self._q.put((line, box, done))
        if not done.wait(self.timeout):
            with box["lock"]:
                if not box.get("started"):
                    box["abandoned"] = True  # never run it later: the caller was told it failed
                    return {"command": line, "ok": False, "error": "the viewer did not answer in time (busy?); "
                                                                   "the command was not run"}
            done.wait()  # it is running right now: wait for its answer
        return box["reply"]

    def _call(self, line: str) -> dict:
        try:
            return self.handler(line)
        except Exception as exc:  # never let a bug kill the listener
            return {"command": line, "ok": False, "error": f"internal error: {type(exc).__name__}: {exc}"}

    def pump(self, max_items: int = 16) -> int:
        """Run queued requests (call from the GUI thread every frame); returns how many ran."""
        n = 0
        while n < max_items:
            try:
                line, box, done = self._q.get_nowait()
            except queue.Empty:
                break
            with box["lock"]:
                if box.get("abandoned"):
                    continue
                box["started"] = True
            box["reply"] = self._call(line)
            done.set()
            n += 1
        return n

    def close(self) -> None:
        try:
            self._srv.shutdown()
            self._srv.server_close()
        finally:
            try:
                cur = json.loads(self.path.read_text(encoding="utf-8"))
                if cur.get("token") == self.token:
                    self.path.unlink()
            except (OSError, ValueError):
                pass


def read_endpoint(path: Path | None = None) -> dict:
    p = path or endpoint_file()
    try:
        info = json.loads(p.read_text(encoding="utf-8"))
        return {"port": int(info["port"]), "token": str(info["token"]), "pid": info.get("pid")}
    except FileNotFoundError:
        raise RemoteError(f"no running viewer found ({p} does not exist; is remote control on?)") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise RemoteError(f"cannot read {p}: {exc}") from None


def send(line: str, *, timeout: float = 60.0, path: Path | None = None, token: str | None = None) -> dict:
    """Run one console command in the running viewer; returns its result dict."""
    info = read_endpoint(path)
    tok = info["token"] if token is None else token
    try:
        with socket.create_connection(("127.0.0.1", info["port"]), timeout=timeout) as s:
            s.sendall((json.dumps({"token": tok, "line": line}) + "\n").encode("utf-8"))
            buf = b""
            while not buf.endswith(b"\n"):
                chunk = s.recv(65536)
                if not chunk:
                    break
                buf += chunk
    except ConnectionRefusedError:
        raise RemoteError(f"the viewer is not listening on port {info['port']} (it was closed?)") from None
    except OSError as exc:
        raise RemoteError(f"cannot reach the viewer: {exc}") from None
    try:
        return json.loads(buf.decode("utf-8"))
    except ValueError:
        raise RemoteError("the viewer sent an invalid answer") from None
