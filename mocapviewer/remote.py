"""Drive a running viewer from outside: ``mocapviewer send "COMMAND ..."``.

The viewer listens on 127.0.0.1 only, on a free port.  It writes ``{"port", "token", "pid"}``
to ``remote.json`` in ``$XDG_RUNTIME_DIR/mocapviewer/`` (or the user config folder when there
is no runtime dir), in a folder of mode 0700 and a file of mode 0600 (readable only by the
user).  A request is one JSON line ``{"token": ..., "line": "COMMAND ..."}``; the answer is one
JSON line, the console's ``run_line`` dict ``{"command", "ok", "result"|"error", "text"}``.  A
request without the right token is refused (and nothing runs); every message, malformed or
not, gets one answer line.  A connection silent for IDLE_TIMEOUT seconds is closed; HANDLERS
threads read requests, WAITING more connections may wait for them (beyond, an immediate "busy"
answer).  The commands run on the GUI's thread (``RemoteServer.pump`` each frame), exactly as
if typed in the console.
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


IDLE_TIMEOUT = 5.0  # seconds a connection may stay silent before it is closed
HANDLERS = 4  # threads that read requests (the commands themselves run on the GUI's thread)
WAITING = 32  # connections that may wait for a handler; beyond, a "busy" answer at once
BACKLOG = 256  # connections the kernel queues before they are accepted (a burst beyond it is dropped: SYN retries, or half-open sockets under SYN cookies)


def _error(message: str) -> dict:
    return {"ok": False, "error": message}


class _Handler(socketserver.StreamRequestHandler):
    """One request per connection: every message gets one JSON answer, malformed or not."""
    timeout = IDLE_TIMEOUT

    def handle(self):
        try:
            raw = self.rfile.readline(MAX_REQUEST + 1)
        except (TimeoutError, socket.timeout):
            return self._reply(_error(f"refused: no request within {self.timeout:g} s"))
        except OSError:
            return None
        try:
            self._reply(self._answer(raw))
        except Exception as exc:  # noqa: BLE001 - a bug must not leave the client without an answer
            self._reply(_error(f"internal error: {type(exc).__name__}"))

    def _answer(self, raw: bytes) -> dict:
        srv: RemoteServer = self.server.owner  # type: ignore[attr-defined]
        if len(raw) > MAX_REQUEST:
            return _error(f"refused: a request is one JSON line of at most {MAX_REQUEST >> 20} MiB")
        try:
            req = json.loads(raw.decode("utf-8"))
        except (ValueError, RecursionError):  # (UnicodeDecodeError is a ValueError; deep nesting a RecursionError)
            req = None
        if not isinstance(req, dict):
            return _error("refused: expected one JSON line {token, line}")
        tok = req.get("token")
        if not isinstance(tok, str) or not hmac.compare_digest(tok.encode("utf-8", "surrogatepass"),
                                                              srv.token.encode("utf-8")):
            srv.refused += 1
            return _error("refused: missing or wrong token")
        line, cwd = req.get("line"), req.get("cwd")
        if not isinstance(line, str):
            return _error("expected a command line (string)")
        if cwd is not None and not (isinstance(cwd, str) and "\0" not in cwd and os.path.isabs(cwd)
                                    and os.path.isdir(cwd)):
            return _error("expected the sender's folder as the absolute path of a folder (cwd)")
        return srv.submit(line, cwd)

    def _reply(self, obj) -> None:
        try:
            text = json.dumps(obj, allow_nan=False)
        except (TypeError, ValueError):
            text = json.dumps(_error("internal error: the answer cannot be written as JSON"))
        try:
            self.wfile.write((text + "\n").encode("utf-8"))
        except OSError:
            pass


class _TCP(socketserver.TCPServer):
    """A TCP server whose connections are handled by HANDLERS daemon threads, with at most
    WAITING connections queued for them."""
    allow_reuse_address = True
    request_queue_size = BACKLOG

    def __init__(self, address, handler):
        super().__init__(address, handler)
        self._jobs: "queue.Queue" = queue.Queue(maxsize=WAITING)
        self.handlers = [threading.Thread(target=self._work, name=f"mocapviewer-remote-{i}", daemon=True)
                         for i in range(HANDLERS)]
        for t in self.handlers:
            t.start()

    def process_request(self, request, client_address):
        try:
            self._jobs.put_nowait((request, client_address))
        except queue.Full:
            try:
                request.sendall((json.dumps(_error("refused: the viewer is busy with other connections")) + "\n")
                                .encode("utf-8"))
            except OSError:
                pass
            self.shutdown_request(request)

    def _work(self):
        while True:
            job = self._jobs.get()
            if job is None:
                return
            request, client_address = job
            try:
                self.finish_request(request, client_address)
            except Exception:  # noqa: BLE001 - the handler answers every error itself; nothing to log
                pass
            finally:
                self.shutdown_request(request)

    def server_close(self):
        super().server_close()
        for _ in self.handlers:
            try:
                self._jobs.put_nowait(None)
            except queue.Full:
                break  # (daemon threads: they end with the process)


class RemoteServer:
    """Listen on 127.0.0.1; requests are queued and run by ``pump`` on the owner's thread.

    ``handler(line, cwd=None) -> dict`` runs the command (the app: ``app.run``); ``cwd``, the
    sender's folder where a request names it (``mocapviewer send``'s): its relative paths are
    the sender's.  With ``threaded=True``
    the handler runs directly in the server thread (for headless use and tests).  ``wake()``,
    called from a server thread after a request is queued, makes the owner's loop run ``pump``
    soon (the viewer's loop sleeps a quarter of a second between frames while idle)."""

    def __init__(self, handler: Callable[..., dict], *, path: Path | None = None, threaded: bool = False,
                 timeout: float = 60.0, wake: Callable[[], None] | None = None):
        self.handler = handler
        self.wake = wake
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

    def submit(self, line: str, cwd: str | None = None) -> dict:
        if self.threaded:
            return self._call(line, cwd)
        box: dict = {"lock": threading.Lock()}
        done = threading.Event()
        self._q.put((line, cwd, box, done))
        if self.wake is not None:
            try:
                self.wake()
            except Exception:  # a failed wake only costs the idle frame's wait
                pass
        if not done.wait(self.timeout):
            with box["lock"]:
                if not box.get("started"):
                    box["abandoned"] = True  # never run it later: the caller was told it failed
                    return {"command": line, "ok": False, "error": "the viewer did not answer in time (busy?); "
                                                                   "the command was not run"}
            done.wait()  # it is running right now: wait for its answer
        return box["reply"]

    def _call(self, line: str, cwd: str | None = None) -> dict:
        try:
            return self.handler(line, cwd=cwd)
        except Exception as exc:  # never let a bug kill the listener
            return {"command": line, "ok": False, "error": f"internal error: {type(exc).__name__}: {exc}"}

    def pump(self, max_items: int = 16) -> int:
        """Run queued requests (call from the GUI thread every frame); returns how many ran."""
        n = 0
        while n < max_items:
            try:
                line, cwd, box, done = self._q.get_nowait()
            except queue.Empty:
                break
            with box["lock"]:
                if box.get("abandoned"):
                    continue
                box["started"] = True
            box["reply"] = self._call(line, cwd)
            done.set()
            n += 1
        return n

    def close(self) -> None:
        self.wake = None  # (its owner's loop may be gone: a late request wakes nothing)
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


def send(line: str, *, timeout: float = 60.0, path: Path | None = None, token: str | None = None,
         cwd: str | None = None) -> dict:
    """Run one console command in the running viewer; returns its result dict.  ``cwd``: the
    folder its relative paths are in (the viewer runs in another)."""
    info = read_endpoint(path)
    tok = info["token"] if token is None else token
    try:
        with socket.create_connection(("127.0.0.1", info["port"]), timeout=timeout) as s:
            req = {"token": tok, "line": line} if cwd is None else {"token": tok, "line": line, "cwd": cwd}
            s.sendall((json.dumps(req) + "\n").encode("utf-8"))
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
