"""Headless script runner: ``mocapviewer run SCRIPT`` (or ``-`` for standard input)."""
from __future__ import annotations

import json
import sys

from ..io.errors import split_lines, usage_on_one_line
from ..store import MotionStore
from .registry import Context, run_line


def run_script(lines, *, store: MotionStore | None = None, json_out: bool = False, keep_going: bool = False,
               out=None, err=None, cwd: str | None = None, source: str = "<script>") -> int:
    """Run commands one per line ('#' comments and blank lines skipped).  ``lines``: the
    script's text (split by the readers' line model: \n, \r\n, lone \r) or its lines.

    Stops at the first failing command with status 2 (naming the line) unless ``keep_going``;
    with ``json_out`` every command prints exactly one JSON object on its own line,
    ``{"command", "ok", "result"}`` or ``{"command", "ok", "error"}`` (the error text starts
    with the script's name and line number, ``FILE:LINE: ...``, as on stderr).
    Returns the exit status: 0 when every command succeeded, 2 otherwise."""
    out = out or sys.stdout
    err = err or sys.stderr
    ctx = Context(store or MotionStore(), cwd=cwd)
    status = 0
    if isinstance(lines, str):
        lines = split_lines(lines)
    for no, raw in enumerate(lines, start=1):
        line = raw.strip(" \t")
        if not line or line.startswith("#"):
            continue
        res = run_line(ctx, line)
        if json_out:
            obj = {"command": res["command"], "ok": res["ok"]}
            if res["ok"]:
                obj["result"] = res["result"]
            else:
                obj["error"] = f"{source}:{no}: {usage_on_one_line(res['error'])}"
            out.write(json.dumps(obj, allow_nan=False) + "\n")
        elif res["ok"]:
            out.write(res["text"] + "\n")
        if not res["ok"]:
            status = 2
            if not json_out:
                err.write(f"error: {source}:{no}: {usage_on_one_line(res['error'])}\n")
            if not keep_going:
                break
        out.flush()
    return status

