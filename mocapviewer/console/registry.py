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
import re
import shlex
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..io.cmdline import LineError, split_words
from ..io.errors import display, one_line, quote
from ..io.limits import DECIMAL, WHOLE, fps_problem
from ..store import MotionEntry, MotionStore, StoreError
from ..store.evaluate import drag_step


MAX_MESSAGE = 600  # characters of an error message (what it quotes is cut to ~80 already)


class CommandError(Exception):
    """A command's own failure.  ``usage``: append the command's usage to the message (wrong
    arguments); a failure of the work itself (a file that does not parse) says what is wrong
    and nothing else.  ``str()`` is the message on one line, then ``usage: ...`` on a line of
    its own when the command that failed sets ``usage_line``."""

    def __init__(self, message: str, usage: bool = True):
        super().__init__(message)
        msg = one_line(str(message))
        self.message = msg if len(msg) <= MAX_MESSAGE else msg[:MAX_MESSAGE] + "..."
        self.usage = usage
        self.usage_line: str | None = None

    def __str__(self) -> str:
        return self.message + (f"\nusage: {self.usage_line}" if self.usage_line else "")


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


MAX_SUGGEST = 40  # longer names get no "did you mean" (difflib's cost grows with the square of the length)


def lookup(name: str) -> Command:
    key = ALIASES.get(name, name)
    if key in COMMANDS:
        return COMMANDS[key]
    near = difflib.get_close_matches(name, list(COMMANDS) + list(ALIASES), n=1, cutoff=0.5) \
        if len(name) <= MAX_SUGGEST else []
    hint = f" (did you mean {near[0]!r}?)" if near else " (type 'help' for the list)"
    raise CommandError(f"unknown command {quote(name)}{hint}")


@dataclass
class Context:
    """What a command sees: the store and the folder relative paths start from."""
    store: MotionStore
    cwd: str | None = None

    @contextmanager
    def in_folder(self, cwd: str | None):
        """Relative paths start from ``cwd`` meanwhile (None: as they did): a line sent from
        another folder (``mocapviewer send``)."""
        before = self.cwd
        self.cwd = before if cwd is None else cwd
        try:
            yield self
        finally:
            self.cwd = before

    # argument helpers shared by all commands -------------------------------------------
    def entry(self, name: str) -> MotionEntry:
        motions = self.store.motions
        if name not in motions:
            known = list(motions)
            listed = ", ".join(quote(n, 40)[1:-1] for n in known[:MAX_LISTED]) + \
                (f" and {len(known) - MAX_LISTED} more" if len(known) > MAX_LISTED else "")
            raise CommandError(f"unknown motion {quote(name)}" + (f" (loaded: {listed})" if known else
                                                                   " (no motion is loaded)"))
        return self.store.get(name)


MAX_LISTED = 12  # names listed in an "unknown motion" message
_INT, _FLOAT = re.compile(WHOLE), re.compile(DECIMAL)


def to_int(tok: str, what: str = "value") -> int:
    """A whole number in ASCII digits (``1_0``, ``٣`` and ``3.0`` are refused, as the readers
    refuse them)."""
    if not (isinstance(tok, str) and _INT.fullmatch(tok)):
        raise CommandError(f"expected a whole number for {what}, found {quote(tok)}")
    return int(tok)


def to_float(tok: str, what: str = "value") -> float:
    """A finite decimal number in ASCII (no ``_``, no other scripts' digits, no inf or nan)."""
    if not (isinstance(tok, str) and len(tok) <= 400 and _FLOAT.fullmatch(tok)):
        raise CommandError(f"expected a number for {what}, found {quote(tok)}")
    v = float(tok)
    if not math.isfinite(v):
        raise CommandError(f"expected a finite number for {what}, found {quote(tok)}")
    return v


def to_fps(tok: str) -> float:
    """A frame rate within io/limits.py's range (the readers' and the command line's)."""
    problem = fps_problem(to_float(tok, "fps"))
    if problem:
        raise CommandError(problem)
    return float(tok)


def to_frame(entry: MotionEntry, tok: str) -> int:
    f = to_int(tok, "a frame")
    n = entry.motion.n_frames
    if not 0 <= f < n:
        raise CommandError(f"frame {f} is outside {entry.name} (frames 0..{n - 1})")
    return f


def to_ratio(tok: str) -> float:
    r = to_float(tok, "the ratio")
    if not 0.0 <= r <= 1.0:
        raise CommandError(f"ratio {quote(tok)} is outside [0, 1]")
    return r


class NonFinite(ValueError):
    """A result holds inf or nan, which JSON cannot state."""


def jsonable(x, where: str = "result"):
    """The value as JSON types; NonFinite (naming where) for inf or nan: a result is never
    written with a number JSON does not have."""
    if isinstance(x, Reply):
        x = x.data
    if isinstance(x, dict):
        return {str(k): jsonable(v, f"{where}.{k}") for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v, f"{where}[{i}]") for i, v in enumerate(x)]
    if isinstance(x, np.ndarray):
        if x.dtype.kind == "f" and not np.isfinite(x).all():
            raise NonFinite(f"{where} holds a value that is not a finite number")
        return x.tolist()
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, (float, np.floating)):
        v = float(x)
        if not math.isfinite(v):
            raise NonFinite(f"{where} is {v} (not a finite number)")
        return v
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


MAX_LABEL = 200  # characters of a command line an answer or an undo step repeats


def label_of(text: str) -> str:
    """A command as an answer or an undo step names it: one line of at most MAX_LABEL characters."""
    text = one_line(text)
    return text if len(text) <= MAX_LABEL else text[:MAX_LABEL] + f"... ({len(text)} characters)"


def execute(ctx: Context, line: str):
    """Run one typed command line; returns its result or raises CommandError (store unchanged)."""
    toks = split_line(line)
    if not toks:
        return None
    return execute_argv(ctx, toks, label=label_of(line.strip(" \t")))


def execute_argv(ctx: Context, argv: list[str], *, label: str | None = None, merge=None):
    """Run a command given as a list ``[name, arg, ...]`` (GUI widgets, scripts built in code:
    arguments are data, never re-quoted text).  ``label`` names the undo step; ``merge``
    joins it with the previous step of the same key (one slider drag, one undo step)."""
    if not argv:
        return None
    cmd = lookup(argv[0])
    args = list(argv[1:])
    if label is None:
        label = label_of(shlex.join([str(a) for a in argv]))
    try:
        if cmd.mutates(args) if callable(cmd.mutates) else cmd.mutates:
            with drag_step(merge), ctx.store.transaction(label, merge=merge):
                return cmd.fn(ctx, args)
        return cmd.fn(ctx, args)
    except CommandError as exc:
        if exc.usage and exc.usage_line is None:
            exc.usage_line = cmd.usage
        raise
    except StoreError as exc:
        err = CommandError(str(exc))
        err.usage_line = cmd.usage
        raise err from None


def _answer(cmdname: str, call) -> dict:
    """The answer: ``{"command", "ok": True, "result", "text"}``, or ``{"command", "ok": False,
    "error"}`` where the error is one line, followed by a ``usage: ...`` line when the
    arguments were wrong."""
    cmdname = label_of(cmdname)
    try:
        result = call()
        return {"command": cmdname, "ok": True, "result": jsonable(result), "text": display(as_text(result))}
    except CommandError as exc:
        return {"command": cmdname, "ok": False, "error": str(exc)}
    except NonFinite as exc:
        return {"command": cmdname, "ok": False, "error": one_line(f"the answer cannot be written: {exc}")}
    except Exception as exc:  # a bug: report it, keep the store as the transaction left it
        msg = one_line(f"internal error: {type(exc).__name__}: {exc}")
        return {"command": cmdname, "ok": False, "error": msg if len(msg) <= MAX_MESSAGE else msg[:MAX_MESSAGE] + "..."}


def run_line(ctx: Context, line: str) -> dict:
    """Run a line and always return ``{"command", "ok", "result"|"error"}`` (never raises for
    a command's own failure; an unexpected exception is reported as an internal error)."""
    return _answer(line.strip(" \t"), lambda: execute(ctx, line))


def run_argv(ctx: Context, argv: list[str], merge=None) -> dict:
    """``run_line`` for a command given as a list of arguments."""
    argv = [str(a) for a in argv]
    return _answer(shlex.join(argv), lambda: execute_argv(ctx, argv, merge=merge))
