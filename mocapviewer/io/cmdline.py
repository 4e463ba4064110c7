"""The console's line syntax: shell-like words and quotes, and ``#`` comments where a word
would begin outside quotes (``take#2`` is a name).  Console scripts, the console panel and
``mocapviewer send`` share it; ``send`` splits lines with it without loading the console."""
from __future__ import annotations

import shlex


class LineError(ValueError):
    """A line that cannot be split into words (an unclosed quote...)."""


def strip_comment(line: str) -> str:
    """The line cut at a '#' that begins a word outside quotes."""
    quote = None
    prev = " "
    escaped = False
    for i, ch in enumerate(line):
        if escaped:
            escaped = False
            prev = "x"  # an escaped blank does not end a word
            continue
        elif ch == "\\" and quote != "'":
            escaped = True
        elif quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and prev.isspace():
            return line[:i]
        prev = ch
    return line


def split_words(line: str) -> list[str]:
    try:
        return shlex.split(strip_comment(line), comments=False, posix=True)
    except ValueError as exc:
        raise LineError(f"cannot split the line: {exc}") from None
