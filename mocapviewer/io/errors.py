"""Errors and warnings raised by the ASF/AMC/BVH readers."""
from __future__ import annotations

from dataclasses import dataclass


class ParseError(Exception):
    """A file could not be read.  Always names the file, the 1-based line and what was expected."""

    def __init__(self, path: str, line: int | None, message: str):
        self.path = str(path)
        self.line = line
        self.message = message
        super().__init__(self.__str__())

    def __str__(self) -> str:  # "FILE:LINE: message" like a compiler
        where = f"{self.path}:{self.line}" if self.line is not None else self.path
        return f"{where}: {self.message}"


@dataclass(frozen=True)
class ParseWarning:
    """Something suspicious that did not stop the reader (e.g. a bone missing in a frame)."""

    path: str
    line: int | None
    message: str

    def __str__(self) -> str:
        where = f"{self.path}:{self.line}" if self.line is not None else self.path
        return f"{where}: {self.message}"


def read_text(path, decode: bool = True, what: str = "ASF/AMC text") -> tuple[bytes, str | None]:
    """Read a file's bytes, refusing empty and binary files with a ParseError.

    Returns the raw bytes (for the fast numeric path) and the text decoded as latin-1
    (which never fails, so an odd byte in a comment never stops the reader)."""
    path = str(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError as exc:
        raise ParseError(path, None, f"cannot open file: {exc.strerror or exc}") from None
    if not data or data.isspace():  # (no stripped copy of a large file)
        raise ParseError(path, 1, f"empty file (expected {what})")
    nul = data.find(b"\x00")
    if nul >= 0:
        raise ParseError(path, data.count(b"\n", 0, nul) + 1, "binary data (NUL byte) where text was expected")
    return data, (data.decode("latin-1") if decode else None)
