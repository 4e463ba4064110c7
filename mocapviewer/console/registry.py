"""Command registry, parsing and execution: one code path for the console, scripts and the GUI.

A command is a function ``fn(ctx, args) -> result`` registered with ``@command``.  ``args`` is
the list of tokens after the command name (shell-like quoting).  It returns any
JSON-serialisable value, or a ``Reply(data, text)`` when the plain-text form should differ
from the JSON one.  It raises ``CommandError`` for bad input; ``run_line`` turns that into a
one-line message followed by the usage.  Commands that change the document are registered
with ``mutates=True`` and run inside a store transaction (undoable, all-or-nothing).
"""
from __future__ import annotations

import difflib
import json
import math
import shlex
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..io.cmdline import LineError, split_words
from ..store import MotionEntry, MotionStore, StoreError


class CommandError(Exception):
    """A command's own failure.  ``usage``: append the command's usage to the message (wrong
    arguments); a failure of the work itself (a file that does not parse) says what is wrong
    and nothing else."""

    def __init__(self, message: str, usage: bool = True):
        super().__init__(message)
        self.usage = usage


def failed(message: str) -> CommandError:
    """A CommandError without the usage line (the arguments were fine, the work failed)."""
    return CommandError(message, usage=False)


@dataclass
class Reply:
    data: Any
    text: str | None = None


@dataclass
class Command:
    name: str
    fn: Callable
    usage: str
    help: str
    example: str = ""
    mutates: bool | Callable = False  # or a function of the args (e.g. setter vs. query form)
    aliases: tuple[str, ...] = ()
    complete: tuple[str, ...] = ()  # per-argument completion kinds: motion, joint, part, averaged, file, dof


COMMANDS: dict[str, Command] = {}
ALIASES: dict[str, str] = {}


def command(name: str, usage: str, help: str, example: str = "", *, mutates: bool | Callable = False,
            aliases: tuple[str, ...] = (), complete: tuple[str, ...] = ()):
    def deco(fn):
        cmd = Command(name, fn, usage, help, example, mutates, tuple(aliases), tuple(complete))
        COMMANDS[name] = cmd
        for a in aliases:
            ALIASES[a] = name
        return fn
    return deco


def lookup(name: str) -> Command:
    key = ALIASES.get(name, name)
    if key in COMMANDS:
        return COMMANDS[key]
    near = difflib.get_close_matches(name, list(COMMANDS) + list(ALIASES), n=1, cutoff=0.5)
    hint = f" (did you mean {near[0]!r}?)" if near else " (type 'help' for the list)"
    raise CommandError(f"unknown command {name!r}{hint}")


@dataclass
class Context:
    """What a command sees: the store and the folder relative paths start from."""
    store: MotionStore
    cwd: str | None = None

    # argument helpers shared by all commands -------------------------------------------
    def entry(self, name: str) -> MotionEntry:
        try:
            return self.store.get(name)
        except StoreError as exc:
            raise CommandError(str(exc)) from None


def to_int(tok: str, what: str = "value") -> int:
    try:
        return int(tok)
    except (ValueError, TypeError):
        raise CommandError(f"expected a whole number for {what}, found {tok!r}") from None


def to_float(tok: str, what: str = "value") -> float:
    try:
        v = float(tok)
    except (ValueError, TypeError):
        raise CommandError(f"expected a number for {what}, found {tok!r}") from None
    if not math.isfinite(v):
        raise CommandError(f"expected a finite number for {what}, found {tok!r}")
    return v


def to_frame(entry: MotionEntry, tok: str) -> int:
    f = to_int(tok, "a frame")
    n = entry.motion.n_frames
    if not 0 <= f < n:
        raise CommandError(f"frame {f} is outside {entry.name} (frames 0..{n - 1})")
    return f


def to_ratio(tok: str) -> float:
    r = to_float(tok, "the ratio")
    if not 0.0 <= r <= 1.0:
        raise CommandError(f"ratio {tok} is outside [0, 1]")
    return r


def jsonable(x):
    if isinstance(x, Reply):
        x = x.data
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.floating,)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def as_text(result) -> str:
    if isinstance(result, Reply):
        if result.text is not None:
            return result.text
        result = result.data
    if result is None:
        return "ok"
    if isinstance(result, str):
        return result
    return json.dumps(jsonable(result))


def split_line(line: str) -> list[str]:
    try:
        return split_words(line)
    except LineError as exc:
        raise CommandError(str(exc)) from None


def execute(ctx: Context, line: str):
    """Run one typed command line; returns its result or raises CommandError (store unchanged)."""
    toks = split_line(line)
    if not toks:
        return None
    return execute_argv(ctx, toks, label=line.strip())


def execute_argv(ctx: Context, argv: list[str], *, label: str | None = None, merge=None):
    """Run a command given as a list ``[name, arg, ...]`` (GUI widgets, scripts built in code:
    arguments are data, never re-quoted text).  ``label`` names the undo step; ``merge``
    joins it with the previous step of the same key (one slider drag, one undo step)."""
    if not argv:
        return None
    cmd = lookup(argv[0])
    args = list(argv[1:])
    if label is None:
        label = shlex.join([str(a) for a in argv])
    try:
        if cmd.mutates(args) if callable(cmd.mutates) else cmd.mutates:
            with ctx.store.transaction(label, merge=merge):
                return cmd.fn(ctx, args)
        return cmd.fn(ctx, args)
    except CommandError as exc:
        if not exc.usage:
            raise
        raise CommandError(f"{exc}\nusage: {cmd.usage}") from None
    except StoreError as exc:
        raise CommandError(f"{exc}\nusage: {cmd.usage}") from None


def _answer(cmdname: str, call) -> dict:
    try:
        result = call()
        return {"command": cmdname, "ok": True, "result": jsonable(result), "text": as_text(result)}
    except CommandError as exc:
        return {"command": cmdname, "ok": False, "error": str(exc)}
    except Exception as exc:  # a bug: report it, keep the store as the transaction left it
        return {"command": cmdname, "ok": False, "error": f"internal error: {type(exc).__name__}: {exc}"}


def run_line(ctx: Context, line: str) -> dict:
    """Run a line and always return ``{"command", "ok", "result"|"error"}`` (never raises for
    a command's own failure; an unexpected exception is reported as an internal error)."""
    return _answer(line.strip(), lambda: execute(ctx, line))


def run_argv(ctx: Context, argv: list[str], merge=None) -> dict:
    """``run_line`` for a command given as a list of arguments."""
    argv = [str(a) for a in argv]
    return _answer(shlex.join(argv), lambda: execute_argv(ctx, argv, merge=merge))
