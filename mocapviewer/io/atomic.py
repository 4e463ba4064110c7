"""Atomic file writing: write to a temporary file beside the target, then rename over it."""
from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path


class OverwriteError(Exception):
    """Refused to replace a file that the caller did not allow to be replaced."""


class WriteError(OSError):
    """Writing failed; the message names the file asked for, never the hidden temporary one."""

    def __str__(self) -> str:
        return str(self.strerror)


def atomic_write_text(path, text: str, *, protect: tuple = (), overwrite_source: bool = False) -> Path:
    """Write ``text`` to ``path`` atomically.

    ``protect`` lists source files (e.g. the ASF/AMC a motion was loaded from); writing over
    one of them, or over a read-only file, raises OverwriteError unless ``overwrite_source`` is
    True (the rename below would replace a read-only file: its permission is honoured here).
    A reader never sees a half-written file: the data goes to a temporary file in the same
    folder, is flushed and fsynced, then renamed over the target.
    """
    path = Path(path)
    check_writable(path, protect=protect, overwrite_source=overwrite_source)
    try:
        _write(path, resolved(path), text.encode("utf-8", errors="surrogateescape"))
    except OSError as exc:
        raise WriteError(exc.errno, f"{path}: cannot write: {exc.strerror or exc}") from None
    except UnicodeEncodeError:
        raise WriteError(84, f"{path}: cannot write: the text holds characters that are not Unicode") from None
    return path


def check_writable(path, *, protect: tuple = (), overwrite_source: bool = False) -> None:
    """What ``atomic_write_text`` would refuse, raised before anything is written (a writer of
    two files checks both first): a source in ``protect`` or a read-only file unless asked
    (OverwriteError), a folder that does not exist or a directory in the way (WriteError)."""
    path = Path(path)
    target = resolved(path)
    if not overwrite_source and is_protected(path, protect):
        raise OverwriteError(f"{path}: refusing to overwrite the source file it was loaded from "
                             "(save under another name, or ask to overwrite the source: the word overwrite in the "
                             "console, --overwrite on the command line)")
    if not overwrite_source and is_read_only(target):
        raise OverwriteError(f"{path}: refusing to replace a read-only file "
                             "(save under another name, or make it writable)")
    if not target.parent.is_dir():  # (a typo in a folder name must not leave new folders behind)
        if target.parent.exists():
            raise WriteError(20, f"{path}: cannot write: {target.parent} is a file, not a folder")
        raise WriteError(2, f"{path}: cannot write: the folder {target.parent} does not exist")
    if target.is_dir():
        raise WriteError(21, f"{path}: cannot write: it is a directory")


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write ``data`` (an image, a video frame) to ``path`` atomically, as ``atomic_write_text``
    does (a read-only file is not replaced; OSError as WriteError naming ``path``)."""
    path = Path(path)
    check_writable(path)
    try:
        _write(path, resolved(path), data)
    except OSError as exc:
        raise WriteError(exc.errno, f"{path}: cannot write: {exc.strerror or exc}") from None
    return path


def put_back(path, data: bytes) -> None:
    """Put a file a write just replaced (asked to) back as it was, atomically and with its
    mode, when the write of a pair's other file failed: no refusal (a read-only file was
    replaced as asked)."""
    _write(Path(path), resolved(path), data)


def resolved(path) -> Path:
    """``path`` with its symbolic links followed; WriteError for a loop of them (Python 3.11's
    ``Path.resolve`` raises RuntimeError there)."""
    try:
        return Path(path).resolve()
    except RuntimeError:
        raise WriteError(40, f"{path}: cannot write: a loop of symbolic links") from None


def is_protected(path, protect: tuple) -> bool:
    """Whether ``path`` is one of the files ``protect`` lists (the same file once resolved)."""
    target = resolved(path)

    def same(p):
        try:
            return resolved(p) == target
        except WriteError:  # (a source that is a loop now cannot be this file)
            return False
    return any(p and same(p) for p in protect)


def is_read_only(path) -> bool:
    """Whether ``path`` is an existing file its owner may not write (by its mode bits, not
    ``os.access``: root may write anything, and would replace it unasked)."""
    try:
        st = os.stat(path)
    except OSError:
        return False
    return not os.path.isdir(path) and not st.st_mode & 0o200


def _write(path: Path, target: Path, data: bytes) -> None:
    """(After ``check_writable``: the folder exists, the target is no directory.)"""
    folder = target.parent
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    try:
        # mkstemp makes the file 0600: give it the mode of the file it replaces, or the mode a
        # plain open() would (0666 less the umask)
        try:
            mode = os.stat(target).st_mode & 0o777
        except FileNotFoundError:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode | 0o200)  # writable by the user while it is being written
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def sha256_of(path) -> str:
    """The hex sha256 of a file's bytes (read in blocks)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()
