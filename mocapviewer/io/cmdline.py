"""The console's line syntax: shell-like words and quotes, and ``#`` comments where a word
would begin outside quotes (``take#2`` is a name).  Console scripts, the console panel and
``mocapviewer send`` share it; ``send`` splits lines with it without loading the console."""
from __future__ import annotations

import re


BLANKS = " \t\r\n"  # what separates words (shlex's whitespace); any other character is part of a word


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
        elif ch == "#" and prev in BLANKS:
            return line[:i]
        prev = ch
    return line


# a piece of a word (plain characters, a quoted part, an escaped character), blanks, or a
# quote or backslash that nothing closes (group 1)
_PIECE = re.compile(r"""[^ \t\r\n'"\\]+|'[^']*'|"(?:[^"\\]|\\[\s\S])*"|\\[\s\S]|[ \t\r\n]+|(['"\\])""")
_DQ_ESCAPE = re.compile(r'\\(["\\])')  # inside double quotes only \" and \\ are escapes


def _unclosed(p: str, rest: str) -> str:
    """shlex's complaint about what nothing closes: a backslash at the end (also inside an
    unclosed double quote, where a backslash escapes the next character), else the quote."""
    if p == "\\":
        return "No escaped character"
    i = 0
    while p == '"' and i < len(rest):
        if rest[i] == "\\":
            if i + 1 == len(rest):
                return "No escaped character"
            i += 1
        i += 1
    return "No closing quotation"


def split_words(line: str) -> list[str]:
    """The words of a line as ``shlex.split(line, posix=True)`` gives them (tested against it),
    in time linear in the line's length (shlex's grows with its square: 46 s for 1M characters)."""
    words, cur, in_word = [], [], False
    for m in _PIECE.finditer(strip_comment(line)):
        p = m.group()
        if m.group(1):
            raise LineError("cannot split the line: " + _unclosed(p, m.string[m.end():]))
        c = p[0]
        if c in BLANKS:
            if in_word:
                words.append("".join(cur))
                cur, in_word = [], False
            continue
        in_word = True
        cur.append(p[1:-1] if c == "'" else _DQ_ESCAPE.sub(r"\1", p[1:-1]) if c == '"' else p[1] if c == "\\" else p)
    if in_word:
        words.append("".join(cur))
    return words
