"""Errors and warnings raised by the ASF/AMC/BVH readers, reading a file's text, and the text
rules every reader and the console share.

One line model everywhere: a line ends at ``\\n``, ``\\r\\n`` or a lone ``\\r``; every other
character (``\\x0b``, ``\\x0c``, ``\\x85``, ``\\u2028``...) is an ordinary character of its line,
and words are separated by blanks (spaces and tabs) only.  ``read_text`` turns the file's line
ends into ``\\n`` (one for one, so line numbers do not move); ``split_lines`` does the same for
text.  Messages quote what they found with ``quote`` (at most ~80 characters, on one line).
"""
from __future__ import annotations

import os
import re
import stat
from dataclasses import dataclass

MAX_TEXT_BYTES = 1 << 30  # 1 GiB: the longest CMU or HDM05 file is 50 MB
QUOTE_CHARS = 80


class ParseError(Exception):
    """A file could not be read.  Always names the file, the 1-based line and what was expected."""

    def __init__(self, path: str, line: int | None, message: str):
        self.path = str(path)
        self.line = line
        self.message = message
        super().__init__(self.__str__())

    def __str__(self) -> str:  # "FILE:LINE: message" like a compiler
        where = f"{self.path}:{self.line}" if self.line is not None else self.path
        return one_line(f"{where}: {self.message}")


@dataclass(frozen=True)
class ParseWarning:
    """Something suspicious that did not stop the reader (e.g. a bone missing in a frame)."""

    path: str
    line: int | None
    message: str

    def __str__(self) -> str:
        where = f"{self.path}:{self.line}" if self.line is not None else self.path
        return one_line(f"{where}: {self.message}")


# ---------------------------------------------------------------------------- text rules
_BREAKS = re.compile(r"\r\n?|\n")
_ODD_BLANK = re.compile(r"[^\S \t\n]")  # whitespace other than blanks and \n: ordinary characters here
_WORD = re.compile(r"[^ \t\n]+")
_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029]")


def split_lines(text: str) -> list[str]:
    """The lines of a text (\\n, \\r\\n and lone \\r end a line; a final line end adds no line)."""
    lines = _BREAKS.split(text)
    if lines and lines[-1] == "":
        lines.pop()
    return lines


def normalize_breaks(data: bytes) -> bytes:
    """The bytes with every line end as \\n (one for one: line numbers stay)."""
    if b"\r" not in data:
        return data
    return data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")


def breaks_in_place(data: bytes) -> bytes:
    """The bytes with every line end as \\n and every offset kept: \\r\\n becomes a blank and
    \\n, a lone \\r \\n (for reading a header whose byte offsets index the raw file)."""
    if b"\r" not in data:
        return data
    return data.replace(b"\r\n", b" \n").replace(b"\r", b"\n")


def words(line: str) -> list[str]:
    """The words of a line, separated by blanks (spaces, tabs) only."""
    return _WORD.findall(line)


def word_splitter(text: str):
    """``str.split`` when the text holds no other whitespace (the same words, 3x faster), else
    ``words``."""
    return str.split if _ODD_BLANK.search(text) is None else words


def display(text: str) -> str:
    """Text that can be shown and encoded anywhere: undecodable file-name bytes (os.fsdecode's
    lone surrogates U+DC80..U+DCFF) become the Latin-1 characters of those bytes, any other
    lone surrogate U+FFFD."""
    if text.isascii():
        return text
    try:
        text.encode("utf-8")
        return text
    except UnicodeEncodeError:
        return "".join(chr(ord(c) - 0xDC00) if 0xDC80 <= ord(c) <= 0xDCFF else
                       ("\ufffd" if 0xD800 <= ord(c) <= 0xDFFF else c) for c in text)


def one_line(text: str) -> str:
    """The text on one line: line ends and other control characters shown as escapes."""
    return _CONTROL.sub(lambda m: repr(m.group())[1:-1], display(text)) if _CONTROL.search(text) else display(text)


def usage_on_one_line(error: str) -> str:
    """A console error (its message, then maybe a ``usage: ...`` line) on one line."""
    first, _, rest = error.partition("\n")
    rest = " ".join(rest.split("\n"))
    return f"{first} ({rest})" if rest else first


def quote(text, n: int = QUOTE_CHARS) -> str:
    """What a message quotes: repr of at most ``n`` characters, with the full length beyond."""
    if isinstance(text, (bytes, bytearray)):
        text = bytes(text).decode("latin-1")
    text = str(text)
    if len(text) <= n:
        return repr(display(text))
    return repr(display(text[:n])) + f"... ({len(text)} characters)"


# ---------------------------------------------------------------------------- reading files
def read_bytes(path, *, limit: int = MAX_TEXT_BYTES, what: str = "a text file") -> bytes:
    """A regular file's bytes, refusing directories, FIFOs, devices and files over ``limit``
    with a ParseError (the file is opened without blocking, so a FIFO never hangs)."""
    path = str(path)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise ParseError(path, None, f"cannot open file: {exc.strerror or exc}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ParseError(path, None, f"not a regular file ({_kind(st.st_mode)}; expected {what})")
        if st.st_size > limit:
            raise ParseError(path, None, f"{_size(st.st_size)} is more than the {_size(limit)} a file may have "
                                         f"(expected {what})")
        chunks, total = [], 0
        while True:  # a file that grows while read (or a /proc file of size 0) stops at the limit too
            block = os.read(fd, min(1 << 24, limit + 1 - total))
            if not block:
                break
            chunks.append(block)
            total += len(block)
            if total > limit:
                raise ParseError(path, None, f"more than the {_size(limit)} a file may have (expected {what})")
    except OSError as exc:
        raise ParseError(path, None, f"cannot read file: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    return chunks[0] if len(chunks) == 1 else b"".join(chunks)


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def _size(n: int) -> str:
    for unit, k in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= k:
            return f"{n / k:.3g} {unit}"
    return f"{n} bytes"


def read_text(path, decode: bool = True, what: str = "ASF/AMC text",
              limit: int = MAX_TEXT_BYTES, normalize: bool = True) -> tuple[bytes, str | None]:
    """Read a file's bytes, refusing empty and binary files with a ParseError.

    Returns the raw bytes (a UTF-8 byte-order mark dropped) with every line end as \\n (for the
    fast numeric path) and the text decoded as latin-1 (which never fails, so an odd byte in a
    comment never stops the reader);
    with ``normalize=False`` the line ends stay as they are (a reader that takes \\r\\n and
    lone \\r itself saves the copy: 6 ms on a 2.5 MB take)."""
    path = str(path)
    data = read_bytes(path, limit=limit, what=what)
    if data.startswith(b"\xef\xbb\xbf"):  # a UTF-8 byte-order mark (Windows editors): not text
        data = data[3:]
    if not data or data.isspace():  # (no stripped copy of a large file)
        raise ParseError(path, 1, f"empty file (expected {what})")
    if normalize:
        data = normalize_breaks(data)
    refuse_binary(path, data)
    return data, (data.decode("latin-1") if decode else None)


def unended_start(data: bytes) -> int | None:
    """Where the last line starts when the file ends inside it: no line end (nor a blank, which
    ends a word) after its last word, which may then be cut short ("0.18" of "0.1871"); None
    when the file ends a line or a word.  For the AMC and BVH readers."""
    start = max(data.rfind(b"\n"), data.rfind(b"\r")) + 1
    return None if start == len(data) or data[-1:] in (b" ", b"\t") else start


def refuse_binary(path: str, data: bytes) -> None:
    """A ParseError at the line of the first NUL byte: binary data is no text of ours."""
    nul = data.find(b"\x00")
    if nul >= 0:
        raise ParseError(path, normalize_breaks(data[:nul]).count(b"\n") + 1,
                         "binary data (NUL byte) where text was expected")
