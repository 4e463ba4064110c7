"""Acclaim Motion Capture (AMC) reading and writing.

Reading has two paths that give identical results:

* a fast path for the common regular file (every frame lists the same bones in the same
  order, no comments between frames), compiled with numba (io/_amc_jit.py) for files long
  enough to pay for loading it (core/_jit.py), else in numpy: the structure of every line is
  checked with numpy (name bytes and token count per line), the bone names are blanked out
  and all numbers are parsed in one ``np.fromstring`` call.  No Python loop over frames or
  lines.
* an exact line-by-line path for everything else (bones missing in a frame, an incomplete
  last frame, bone lines in varying order, comments, errors).  It is also what produces the
  error message whenever the fast path finds anything wrong.

A file cut inside its last line (a bone line short of values, a number or a bone name cut
short, or any bone line with no line end after it: its last number may be short) loads its
complete frames, the cut frame dropped with a warning, as the BVH reader does;
the same in any other line is a ParseError.  A last frame that lacks whole bone lines keeps
the previous values for them (with a warning), like any frame with missing bones.

Channels come back in degrees (rotations) and file units (translations), in the skeleton's
channel order.
"""
from __future__ import annotations

import re
import warnings as _pywarnings
from pathlib import Path

import numpy as np

from ..core.skeleton import ROT_DOFS, Skeleton
from ..core import _jit
from .atomic import atomic_write_text
from .errors import (ParseError, ParseWarning, breaks_in_place, quote, read_text, split_lines, unended_start,
                     word_splitter, words)
from .limits import DECIMAL, MAX_VALUE, fps_problem, value_problem

_WS = np.zeros(256, bool)
_WS[[9, 10, 13, 32]] = True  # blanks and the line end (the \r of \r\n: _fast refuses a lone \r)


def read_amc(path, skel: Skeleton) -> tuple[np.ndarray, list[ParseWarning]]:
    """Read an AMC for ``skel``.  Returns (channels (frames, n_channels) float64, warnings)."""
    path = str(path)
    # line ends as in the file: the compiled reader takes the \r of \r\n for a blank (and any
    # other \r only in blanks before \n, which the exact reader reads as blank lines), the
    # numpy reader refuses a lone \r, the exact reader splits at every kind of line end
    data, _ = read_text(path, decode=False, normalize=False)
    # the header is parsed from the first bytes only: the whole file is decoded to text only
    # when the exact reader runs (latin-1, breaks_in_place: character offsets are byte offsets)
    head = breaks_in_place(data[:1 << 16]).decode("latin-1")
    header_end, header_lines, radians, warnings = _header(path, head, skel)
    if header_end is None and len(data) > len(head):
        header_end, header_lines, radians, warnings = _header(path, breaks_in_place(data).decode("latin-1"), skel)
    if header_end is None:
        raise ParseError(path, header_lines or 1, "no frames (expected a frame number line after the header)")
    frames = _count_lines(data, header_end) // (1 + sum(1 for j in skel.joints if j.dofs))
    unended = unended_start(data) is not None  # (its last number may be cut: the exact reader)
    if b"\x0b" not in data and b"\x0c" not in data and not unended:  # (numpy takes \v \f for blanks; they are not)
        fast = (_fast_jit if _jit.use_kernels("amc", frames) else _fast)(data, header_end, skel, radians)
        if fast is not None and (fast.size == 0 or np.abs(fast).max() <= MAX_VALUE):
            return fast, warnings
    return _slow(path, data.decode("latin-1"), header_lines, skel, radians, warnings, unended)


def _count_lines(data: bytes, start: int) -> int:
    """Newlines in data[start:] (numpy's count is 8x faster than bytes.count)."""
    return int(np.count_nonzero(np.frombuffer(data, dtype=np.uint8, offset=start) == 10))


def _header(path, text, skel):
    """Parse the header; returns the byte offset of the first frame line (None if absent)."""
    warnings: list[ParseWarning] = []
    radians = skel.angle_unit == "rad"
    pos = 0
    no = 0
    while pos < len(text):
        nl = text.find("\n", pos)
        end = len(text) if nl < 0 else nl + 1
        line = text[pos:end].strip(" \t\n")
        no += 1
        if line and not line.startswith("#"):
            if line.startswith(":"):
                word = words(line)[0]
                kw = word.upper()
                if kw == ":DEGREES":
                    radians = False
                elif kw == ":RADIANS":
                    radians = True
                elif kw != ":FULLY-SPECIFIED":
                    warnings.append(ParseWarning(path, no, f"unknown header keyword {quote(word)} ignored"))
            else:
                return pos, no - 1, radians, warnings
        pos = end
    return None, no, radians, warnings


def _first_frame_layout(data: bytes, start: int, skel: Skeleton):
    """Bone names (bytes) of the first frame, in file order, or None if it is not simple."""
    names = []
    pos = data.find(b"\n", start) + 1
    while 0 < pos < len(data):
        end = data.find(b"\n", pos)
        end = len(data) if end < 0 else end
        line = data[pos:end]
        tok = line.split(None, 1)
        if not tok or tok[0][:1].isdigit():
            break
        names.append(tok[0])
        pos = end + 1
    try:
        joints = [skel.index(n.decode("latin-1")) for n in names]
    except KeyError:
        return None
    if not names or len(set(joints)) != len(joints):
        return None
    return names, joints


def _fast_jit(data: bytes, start: int, skel: Skeleton, radians: bool):
    """Compiled reader for regular files (see io/_amc_jit.py); None when the file is not regular."""
    lay = _first_frame_layout(data, start, skel)
    if lay is None:
        return None
    names, joints = lay
    if len(joints) != sum(1 for j in skel.joints if j.dofs):
        return None  # bones missing from the frames: the exact reader warns about them
    counts = np.array([len(skel.joints[j].dofs) for j in joints], dtype=np.int64)
    name_bytes = np.frombuffer(b"".join(names), dtype=np.uint8)
    name_start = np.concatenate(([0], np.cumsum([len(n) for n in names]))).astype(np.int64)
    per = len(names) + 1
    lines = _count_lines(data, start) + (0 if data.endswith(b"\n") else 1)
    max_frames = (lines + per - 1) // per  # exact for a regular file: no copy to trim it
    col_of = np.concatenate([skel.channel_offset[j] + np.arange(c) for j, c in zip(joints, counts)]).astype(np.int64)
    buf = np.frombuffer(data, dtype=np.uint8)
    try:
        from . import _amc_jit
        out, n, ok = _amc_jit.parse(buf, data, start, per, max_frames, name_bytes, name_start, counts, col_of,
                                    skel.n_channels)
    except Exception:  # numba broken or no cache location: the numpy reader
        _jit.broken("amc")
        return _fast(data, start, skel, radians)
    if not ok or n == 0:
        return None
    out = out[:n] if n == len(out) else out[:n].copy()
    if radians:
        _to_degrees(out, skel)
    return out


def _fast(data: bytes, start: int, skel: Skeleton, radians: bool):
    """Vectorized reader for regular files; returns None whenever the file is not regular."""
    buf = np.frombuffer(data, dtype=np.uint8)[start:]
    if len(buf) == 0 or _lone_cr(buf):
        return None
    nl = np.flatnonzero(buf == 10)
    ends = nl if buf[-1] == 10 else np.append(nl, len(buf))
    starts = np.concatenate(([0], ends[:-1] + 1))
    if np.any(ends <= starts):  # empty line
        return None
    first = buf[starts]
    is_frame = (first >= 48) & (first <= 57)
    frame_lines = np.flatnonzero(is_frame)
    n_frames = len(frame_lines)
    if n_frames == 0 or frame_lines[0] != 0:
        return None
    per = (len(starts)) // n_frames
    if per * n_frames != len(starts) or np.any(frame_lines != np.arange(n_frames) * per):
        return None
    # a frame number is whole digits ('1.0' would parse as a number below: the readers must agree)
    fs, fl = starts[frame_lines], (ends - starts)[frame_lines]
    at = fs[:, None] + np.arange(int(fl.max()))[None, :]
    ch = buf[np.minimum(at, len(buf) - 1)]
    if np.any((at < (fs + fl)[:, None]) & ~(((ch >= 48) & (ch <= 57)) | _WS[ch])):
        return None
    k = per - 1  # bone lines per frame
    if k == 0:
        return None
    # Bone names of the first frame define the layout.
    names = []
    for i in range(1, per):
        s, e = starts[i], ends[i]
        tok = bytes(buf[s:e]).split(None, 1)
        if not tok:
            return None
        names.append(tok[0])
    try:
        joints = [skel.index(n.decode("latin-1")) for n in names]
    except KeyError:
        return None
    if len(set(joints)) != len(joints):
        return None
    counts = np.array([len(skel.joints[j].dofs) for j in joints], dtype=np.int64)
    # Check every line's name: gather the first L bytes of every bone line and compare them
    # with the first frame's names, then check that a blank follows each name.
    name_len = np.array([len(n) for n in names], dtype=np.int64)
    L = int(name_len.max()) + 1
    bone_rows = np.flatnonzero(~is_frame)
    idx = starts[bone_rows][:, None] + np.arange(L)[None, :]
    np.minimum(idx, len(buf) - 1, out=idx)
    got = buf[idx].reshape(n_frames, k, L)
    expect = np.zeros((k, L), dtype=np.uint8)
    in_name = np.arange(L)[None, :] < name_len[:, None]
    for i, n in enumerate(names):
        expect[i, :len(n)] = np.frombuffer(n, np.uint8)
    if not np.all((got == expect[None]) | ~in_name[None]):
        return None
    if not _WS[got[:, np.arange(k), name_len]].all():
        return None
    # Token count of every line (tokens start where a non-blank follows a blank or a line start).
    nonblank = ~_WS[buf]
    tok_start = nonblank.copy()
    tok_start[1:] &= ~nonblank[:-1]
    ntok = np.add.reduceat(tok_start.astype(np.int32), starts)
    expect_tok = np.concatenate(([1], counts + 1))
    if not np.array_equal(ntok.reshape(n_frames, per), np.broadcast_to(expect_tok, (n_frames, per))):
        return None
    # Blank out the names and parse every number in one call.
    work = buf.copy()
    work[idx.reshape(n_frames, k, L)[:, in_name]] = 32
    with _pywarnings.catch_warnings():
        _pywarnings.simplefilter("ignore")
        try:
            values = np.fromstring(work.tobytes(), sep=" ")
        except ValueError:
            return None
    width = 1 + int(counts.sum())
    if values.size != n_frames * width:
        return None
    values = values.reshape(n_frames, width)
    if not np.all(np.isfinite(values)):
        return None
    if not np.array_equal(values[:, 0], np.arange(1, n_frames + 1)):
        return None
    out = np.zeros((n_frames, skel.n_channels))
    col = 1
    for j, c in zip(joints, counts):
        o = skel.channel_offset[j]
        out[:, o:o + c] = values[:, col:col + c]
        col += c
    if len(set(joints)) != sum(1 for j in skel.joints if j.dofs):
        # some bones with dofs never appear: they stay at zero (rest pose); the slow path
        # reports that as a warning, so let it handle the file.
        return None
    if radians:
        _to_degrees(out, skel)
    return out


def _lone_cr(buf: np.ndarray) -> bool:
    """Whether some \\r of the bytes is not followed by \\n (a line end the numpy reader,
    which counts \\n lines, would miss)."""
    at = np.flatnonzero(buf == 13)
    return bool(at.size) and (at[-1] == buf.size - 1 or bool(np.any(buf[at + 1] != 10)))


def _to_degrees(out, skel):
    for i, j in enumerate(skel.joints):
        for r, d in enumerate(j.dofs):
            if d in ROT_DOFS:
                c = skel.channel_offset[i] + r
                out[:, c] = np.degrees(out[:, c])


class _Cut(ParseError):
    """An error that a file cut inside its last line would give (a short bone line, a number
    cut in half, a bone or frame number cut short).  ``in_frame``: the line belongs to the frame
    being read (False for a frame number cut short: the frame before it is complete)."""

    def __init__(self, path, line, message, in_frame: bool = True):
        super().__init__(path, line, message)
        self.in_frame = in_frame


def _slow(path, text, header_lines, skel: Skeleton, radians: bool, warnings: list, unended: bool = False):
    """The exact reader; ``unended``: the file's last line has no line end after it (a bone line
    there is read as cut: its last number may be short)."""
    lines = split_lines(text)
    split = word_splitter(text)
    last = _last_content_line(lines, header_lines)
    st = _Frames(skel)
    no = header_lines
    try:
        for no in range(header_lines + 1, len(lines) + 1):
            line = lines[no - 1].strip(" \t")
            if line and not line.startswith("#"):
                toks = split(line)
                _slow_line(path, no, line, toks, skel, st)
                if unended and no == len(lines) and not _frame_number(toks):
                    raise _Cut(path, no, "the file ends inside this line, with no line end after it: "
                                         "its last number may be short")
    except _Cut as exc:
        if exc.in_frame:
            dropped, st.cur = st.cur_no, None
        else:
            dropped = st.expected
        if no != last or not (st.frames or st.cur is not None):
            raise ParseError(exc.path, exc.line, exc.message) from None
        kept = len(st.frames) + (st.cur is not None)
        warnings.append(ParseWarning(path, no, f"last frame cut ({exc.message}): frame {kept} (file frame "
                                               f"{dropped}) dropped, the {kept} complete frames are kept"))
    st.drop_empty_last(path, warnings)
    st.close()
    if not st.frames:
        raise ParseError(path, len(lines) or 1, "no frames (expected a frame number line after the header)")
    ch = _fill_missing(path, np.array(st.frames), np.array(st.filled), skel, st.first_frame, warnings)
    if radians:
        _to_degrees(ch, skel)
    return ch, warnings


def _last_content_line(lines, header_lines) -> int:
    """The number of the last line that is neither blank nor a comment."""
    for no in range(len(lines), header_lines, -1):
        line = lines[no - 1].strip(" \t")
        if line and not line.startswith("#"):
            return no
    return 0


class _Frames:
    """The exact reader's frames so far and the frame being read."""

    def __init__(self, skel: Skeleton):
        self.frames, self.filled = [], []
        self.cur = self.cur_fill = self.cur_no = self.cur_line = self.expected = self.first_frame = None
        self.n_ch, self.n_joints = skel.n_channels, skel.n_joints

    def close(self):
        if self.cur is not None:
            self.frames.append(self.cur)
            self.filled.append(self.cur_fill)

    def open(self, n: int, line: int):
        self.close()
        if self.first_frame is None:
            self.first_frame = n
        self.cur, self.cur_fill = np.zeros(self.n_ch), np.zeros(self.n_joints, bool)
        self.cur_no, self.cur_line, self.expected = n, line, n + 1

    def drop_empty_last(self, path, warnings: list) -> None:
        """A last frame with no bone line (the file ends after its frame number: cut there)
        is dropped, said, where frames come before it; it held no value to show."""
        if self.cur is None or self.cur_fill.any() or not self.frames:
            return
        warnings.append(ParseWarning(path, self.cur_line, f"last frame cut (the file ends after its frame number, "
                                                          f"with no bone line): frame {len(self.frames)} (file frame "
                                                          f"{self.cur_no}) dropped, the {len(self.frames)} complete "
                                                          f"frames are kept"))
        self.cur = None


def _frame_number(toks) -> bool:
    return len(toks) == 1 and toks[0].isascii() and toks[0].isdigit()


def _slow_line(path, no, line, toks, skel: Skeleton, st: _Frames):
    """One frame-number or bone line of the exact reader."""
    if line.startswith(":"):
        raise ParseError(path, no, f"expected a frame number or a bone line, found header keyword {quote(toks[0])}")
    if _frame_number(toks):
        tok = toks[0]
        if len(tok) > 9:
            raise ParseError(path, no, f"expected a frame number below 10^9, found {quote(tok)}")
        n = int(tok)
        if st.expected is not None and n != st.expected:
            if str(st.expected).startswith(tok):
                raise _Cut(path, no, f"expected frame number {st.expected}, found {n}", in_frame=False)
            raise ParseError(path, no, f"expected frame number {st.expected}, found {n}")
        st.open(n, no)
        return
    name = toks[0]
    if st.cur is None:
        raise ParseError(path, no, f"expected a frame number before the first bone line, found {quote(name)}")
    if name[0].isdigit() or name[0] in "+-.":
        raise ParseError(path, no, f"expected a frame number (a whole number) or a bone name, found {quote(line)}")
    if not skel.has_joint(name):
        kind = _Cut if len(toks) == 1 and any(j.name.startswith(name) for j in skel.joints) else ParseError
        # a word alone on its line may be the next frame's number, garbled
        number = f", or frame number {st.expected}" if len(toks) == 1 and st.expected is not None else ""
        raise kind(path, no, f"unknown bone {_bone(name)} (expected a bone of the skeleton "
                             f"{quote(skel.name or skel.source or '')}{number})")
    j = skel.index(name)
    dofs = skel.joints[j].dofs
    if len(toks) - 1 != len(dofs):
        kind = _Cut if len(toks) - 1 < len(dofs) else ParseError
        raise kind(path, no, f"bone {_bone(name)}: expected {len(dofs)} values ({' '.join(dofs) or 'no dofs'}), "
                             f"found {len(toks) - 1}")
    if st.cur_fill[j]:
        raise ParseError(path, no, f"bone {_bone(name)} appears twice in frame {st.cur_no}")
    o = skel.channel_offset[j]
    for r, t in enumerate(toks[1:]):
        v = _number(t)
        problem = "expected a number" if v is None else value_problem(v)
        if problem:
            kind = _Cut if v is None and r == len(dofs) - 1 else ParseError
            raise kind(path, no, f"bone {_bone(name)}: {problem}, found {quote(t)}")
        st.cur[o + r] = v
    st.cur_fill[j] = True


def _bone(name: str) -> str:
    """A bone of the skeleton as a message names it: as it is, or quoted when it is long or odd."""
    return name if len(name) <= 80 and name.isprintable() else quote(name)


def _number(t: str) -> float | None:
    """float(t) for a plain ASCII decimal (float() would accept 8_872 and other scripts' digits)."""
    if "_" in t or not t.isascii():
        return None
    try:
        return float(t)
    except ValueError:
        return None


def _fill_missing(path, ch, fill, skel: Skeleton, first_frame, warnings):
    """Missing bones keep the previous frame's value (a bone absent from the very first frame
    keeps the rest pose, zero).  Vectorized over frames: forward-fill by the index of the last
    frame where each joint was present."""
    dof_bones = np.array([len(j.dofs) > 0 for j in skel.joints])
    missing = dof_bones[None, :] & ~fill
    if not missing.any():
        return ch
    F = len(ch)
    idx = np.where(fill, np.arange(F)[:, None], 0)
    np.maximum.accumulate(idx, axis=0, out=idx)
    for j in np.flatnonzero(missing.any(0)):
        o, c = skel.channel_offset[j], skel.channel_count[j]
        ch[:, o:o + c] = ch[idx[:, j], o:o + c]
        if not fill[:, j].any():
            ch[:, o:o + c] = 0.0
    never = [skel.joints[j].name for j in np.flatnonzero(missing.all(0))]
    if never:
        warnings.append(ParseWarning(path, None, f"bones never given in any frame, kept at rest pose: {', '.join(never)}"))
    partial = np.flatnonzero(missing[:, ~missing.all(0)].any(1)) if (~missing.all(0)).any() else []
    for f in partial[:20]:
        names = [skel.joints[j].name for j in np.flatnonzero(missing[f] & ~missing.all(0))]
        warnings.append(ParseWarning(path, None, f"frame {f} (file frame {first_frame + f}): "
                                     f"bones missing, previous values kept: {', '.join(names)}"))
    if len(partial) > 20:
        warnings.append(ParseWarning(path, None, f"... and {len(partial) - 20} more frames with missing bones"))
    return ch


def _fmt_block(values: np.ndarray) -> np.ndarray:
    """Shortest round-trip repr of every value (exact: nothing lost)."""
    return np.array([repr(float(v)) for v in values.ravel()], dtype=object).reshape(values.shape)


# an AMC states no frame rate: one written at another rate than 120 says it in a comment, which
# mocapviewer reads back (``stated_fps``; other readers skip it and take 120)
RATE_COMMENT = "# frame rate: {fps} fps (other readers take 120)"
_RATE = re.compile(r"#\s*frame rate:\s*(" + DECIMAL + r")\s*fps\b")


def format_amc(skel: Skeleton, channels: np.ndarray, fps: float | None = None) -> str:
    """AMC text (:FULLY-SPECIFIED, :DEGREES) for channels in the skeleton's layout, with
    ``fps`` in a comment where it is not 120 (``RATE_COMMENT``).

    Values are printed with Python's shortest round-trip representation, so reading the file
    back gives the same float64 values bit for bit."""
    channels = np.asarray(channels, dtype=np.float64)
    F = channels.shape[0]
    parts = ["#!OML:ASF written by mocapviewer", ":FULLY-SPECIFIED", ":DEGREES"]
    if fps is not None and rate_note(fps):
        parts.insert(1, RATE_COMMENT.format(fps=f"{float(fps):.12g}"))
    cols = []  # one column of strings per line position within a frame
    cols.append(np.arange(1, F + 1).astype(str).astype(object))  # the frame numbers
    strs = _fmt_block(channels) if F else np.zeros((0, skel.n_channels), dtype=object)
    for i, j in enumerate(skel.joints):
        if not j.dofs:
            continue
        o = skel.channel_offset[i]
        line = np.full(F, j.name, dtype=object)
        for c in range(len(j.dofs)):
            line = line + " " + strs[:, o + c]
        cols.append(line)
    body = np.stack(cols, axis=1).ravel() if F else np.array([], dtype=object)
    return "\n".join(parts + list(body)) + "\n"


def rate_note(fps: float) -> str | None:
    """What a reader of an AMC written from a motion at ``fps`` must be told, or None at
    120 fps: an AMC states no frame rate, and readers take 120."""
    if abs(float(fps) - 120.0) < 1e-9:
        return None
    return (f"AMC states no frame rate and other readers take 120 fps: this motion is {float(fps):g} fps, "
            f"written in a comment mocapviewer reads back (elsewhere: --fps {float(fps):g}, or set the rate by hand)")


def stated_fps(path) -> float | None:
    """The frame rate an AMC's header states in a comment (``RATE_COMMENT``), or None."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096).decode("latin-1")
    except OSError:
        return None  # (the reader says why it cannot read the file)
    for line in head.splitlines():
        line = line.strip()
        if line and not line.startswith(("#", ":")):
            return None  # the first frame: the header is over
        m = _RATE.match(line)
        if m and fps_problem(float(m.group(1))) is None:
            return float(m.group(1))
    return None


def write_amc(skel: Skeleton, channels: np.ndarray, path, *, protect: tuple = (), overwrite_source: bool = False,
              fps: float | None = None) -> Path:
    return atomic_write_text(path, format_amc(skel, channels, fps), protect=protect, overwrite_source=overwrite_source)
