"""BVH (Biovision Hierarchy) reading and writing; docs/formats.md has the details.

Reading: ``read_bvh`` gives the file as it is (:class:`BVH`), ``load_bvh`` a Motion of the
shared model.  The hierarchy is read token by token (any layout, one ROOT per file); the
MOTION rows, one frame per line, by a compiled kernel built on the AMC reader's exact decimal
kernel (core/_jit.py), a line it does not take going to the exact ``float()`` reader, which
names every problem, after which the kernel resumes: the same float64 values bit for bit.
Where the kernel is not worth loading (a short job in a fresh process), a file of plain rows
is read a line at a time with one ``float()`` a value (``_plain_rows``), anything else by the
exact reader.  A cut last row is dropped with a warning, a bad row elsewhere is a ParseError.

The model (``skeleton_from_bvh``): a BVH joint J sits at ``x_P + B_P o_J`` -- its OFFSET turns
with the PARENT -- while a model bone turns with its own rotation (``G = G_parent C M C^-1``,
``end = start + length G d``).  So BVH joint J becomes the bone J that starts at ``x_J`` and
carries J's rotation (C = I, G = B_J), whose vector is the offset its targets (child joints,
End Site) share; when they share none it has length 0 and dof-less connector bones
(``CHILD_offset``, ``JOINT_end``) carry their offsets.  Varying position channels become tx ty
tz dofs (on zero-length bones, so the start is BVH's replaced offset); constant ones fold into
the offsets.  Rotation dofs are the rotation channels reversed: BVH lists the outermost first
(``Zrotation Xrotation Yrotation``: R = Rz Rx Ry), the model applies its first dof first.  The
skeleton keeps a :class:`BVHLayout` to write the file back with the numbers it read.

Writing: a BVH-born motion is written in its own layout when its channels fit it; anything
else with one BVH joint per skeleton joint.  There, a bone's OFFSET is its parent bone's
rest vector in world axes (a BVH joint sits at the start of its bone, our positions are bone
END points), so the BVH rest pose is the skeleton's own (a CMU ASF's stands; the heel point a
reader finds from it is the same), each joint's local BVH rotation is G_p^-1 G = C M C^-1
(the global BVH rotation is G) as Euler angles in ``rotation_order`` (the BVH channel order, e.g. "ZXY") or
by default the bone's dof order completed to three axes; joints that move relative to their
parent (``tx ty tz`` dofs, an ``l`` dof on the parent) get position channels; End Sites close
every leaf; ``scale`` converts the positions.
"""
from __future__ import annotations

import dataclasses
import math
import re
import warnings as _warnings
from decimal import ROUND_DOWN, Decimal, InvalidOperation
from pathlib import Path

import numpy as np

from ..core import _jit
from ..core.motion import Motion
from ..core.skeleton import Joint, Skeleton
from ..core.units import guess_metres_per_unit, unit_name
from .atomic import atomic_write_text
from .errors import ParseError, ParseWarning, quote, read_text, unended_start
from .limits import MAX_FPS, MAX_VALUE, MIN_FPS, fps_problem, value_problem

PLAUSIBLE_M = (1.0, 2.5)  # a rest skeleton larger or smaller (m) after the unit guess is said: it may be wrong


def _rotation():
    from scipy.spatial.transform import Rotation  # scipy loads when first used (start-up)
    return Rotation


# channel spellings (any case) -> (the canonical spelling, the model dof)
CHANNELS = {c.lower(): (c, ("t" if c[1:] == "position" else "r") + c[0].lower())
            for c in ("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")}
POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
ROTATION_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")  # as BVH lists them, outermost first
_HEAD_BYTES = 1 << 16
_BLANKS = re.compile(rb"[^ \t\n]+")


# ---------------------------------------------------------------------------- the file as it is
class BVH:
    """A BVH file as read: joints in file order (parents first), one row per frame."""

    def __init__(self, names, parents, offsets, channels, frame_time, data, end_sites, *, lines=None,
                 fps=None, path="", warnings=None, frames_declared=None):
        self.names = list(names)
        self.parents = np.array(parents, dtype=np.int64)
        self.offsets = np.array(offsets, float).reshape(-1, 3)
        self.channels = [list(c) for c in channels]  # per joint, canonical spellings, file order
        self.frame_time = float(frame_time)
        self.fps = float(fps) if fps else 1.0 / self.frame_time
        self.data = data  # (frames, width) float64
        self.end_sites = dict(end_sites)  # joint index -> (3,) offset
        self.lines = list(lines) if lines is not None else [None] * len(self.names)
        self.path = str(path)
        self.warnings = list(warnings or [])
        self.frames_declared = frames_declared

    @property
    def width(self) -> int:
        return sum(len(c) for c in self.channels)

    def column_offsets(self) -> np.ndarray:
        """Index of each joint's first column in ``data``."""
        return np.concatenate(([0], np.cumsum([len(c) for c in self.channels])))[:-1].astype(np.int64)

    def children(self, j: int) -> list[int]:
        return [k for k in range(len(self.names)) if self.parents[k] == j]

    def fk(self):
        """(F, J, 3) joint positions and (F, J, 3, 3) global rotations, straight from the file's
        definition (a reference for the model, vectorized over frames)."""
        F = self.data.shape[0]
        J = len(self.names)
        G = np.zeros((F, J, 3, 3))
        P = np.zeros((F, J, 3))
        col = 0
        for i in range(J):
            t = self.offsets[i][None].repeat(F, 0)
            R = np.broadcast_to(np.eye(3), (F, 3, 3)).copy()
            for ch in self.channels[i]:
                v = self.data[:, col]
                col += 1
                if ch.endswith("position"):
                    t[:, "XYZ".index(ch[0].upper())] = v
                else:
                    R = R @ _rotation().from_euler(ch[0].lower(), v[:, None], degrees=True).as_matrix()
            p = self.parents[i]
            if p < 0:
                G[:, i] = R
                P[:, i] = t
            else:
                G[:, i] = G[:, p] @ R
                P[:, i] = P[:, p] + np.einsum("fij,fj->fi", G[:, p], t)
        return P, G


def read_bvh(path) -> BVH:
    """Read a BVH file.  Raises ParseError (file, line, what was expected) on bad input."""
    path = str(path)
    data, _ = read_text(path, decode=False, what="BVH text")
    head = _parse_head(path, data)
    rows, warnings = _read_rows(path, data, head)
    return BVH(head.names, head.parents, head.offsets, head.channels, head.frame_time, rows, head.end_sites,
               lines=head.lines, fps=_fps(head.frame_time_text, head.frame_time), path=path, warnings=warnings,
               frames_declared=head.frames)


def load_bvh(path, *, name: str | None = None) -> Motion:
    """Read a BVH file into a Motion of the shared model (see the module doc)."""
    bvh = read_bvh(path)
    skel = skeleton_from_bvh(bvh)
    warnings = list(bvh.warnings)
    size = skel.size() * skel.metres_per_unit  # the rest pose's largest extent (not always its height: a T-pose's span)
    if not PLAUSIBLE_M[0] <= size <= PLAUSIBLE_M[1]:  # (the rigs we know measure 1.15-1.66 m)
        warnings.append(ParseWarning(str(path), None, f"the unit guessed ({unit_name(skel)}; a BVH states none) makes "
                                                      f"the skeleton {size:.2f} m across at rest: set_units if that "
                                                      f"is not its size"))
    return Motion(skel, bvh_channels(bvh, skel), fps=bvh.fps, name=name or Path(path).name, source=str(path),
                  warnings=warnings)


# ---------------------------------------------------------------------------- the hierarchy
class _NeedMore(Exception):
    """The header goes on past the bytes decoded so far."""


class _Tokens:
    """The header's tokens with their line numbers, read one line at a time."""
    _TOK = re.compile(r"[{}]|[^ \t\n{}]+")  # words are separated by blanks only (io/errors.py)

    def __init__(self, path: str, text: str, complete: bool):
        self.path, self.text, self.complete = path, text, complete
        self.pos = 0  # offset of the next unread line
        self.no = 0  # number of the line the last token came from
        self.toks: list[str] = []  # unread tokens of that line, reversed

    def _line(self) -> bool:
        if self.pos >= len(self.text):
            if not self.complete:
                raise _NeedMore
            return False
        nl = self.text.find("\n", self.pos)
        if nl < 0 and not self.complete:
            raise _NeedMore
        end = len(self.text) if nl < 0 else nl + 1
        self.toks = self._TOK.findall(self.text, self.pos, end)[::-1]
        self.pos, self.no = end, self.no + 1
        return True

    def next(self, what: str) -> str:
        while not self.toks:
            if not self._line():
                raise ParseError(self.path, max(self.no, 1), f"unexpected end of file (expected {what})")
        return self.toks.pop()

    def rest_of_line(self) -> list[str]:
        out, self.toks = self.toks[::-1], []
        return out

    def fail(self, what: str, found: str):
        raise ParseError(self.path, self.no, f"expected {what}, found {quote(found)}")

    def keyword(self, word: str, what: str | None = None) -> str:
        t = self.next(what or word)
        if t.upper() != word.upper():
            self.fail(what or word, t)
        return t

    def number(self, what: str) -> float:
        t = self.next(what)
        v = _float(t)
        if v is None:
            self.fail(what + (f" (within ±{MAX_VALUE:g})" if _float(t, limit=False) is not None else ""), t)
        return v


@dataclasses.dataclass
class _Head:
    names: list
    parents: list
    offsets: list
    channels: list
    end_sites: dict
    lines: list
    frames: int
    frames_line: int
    frame_time: float
    frame_time_text: str
    start: int  # byte offset of the first MOTION row
    first_line: int  # its line number
    index: dict  # joint name -> index


def _decode(data: bytes) -> tuple[str, str]:
    """Text of the bytes and the codec used (UTF-8 when valid, else latin-1, which never fails)."""
    try:
        return data.decode("utf-8"), "utf-8"
    except UnicodeDecodeError:
        return data.decode("latin-1"), "latin-1"


def _parse_head(path: str, data: bytes) -> _Head:
    """Parse HIERARCHY .. Frame Time from the first bytes (all of them if the header is longer)."""
    if len(data) > _HEAD_BYTES:
        cut = data.rfind(b"\n", 0, _HEAD_BYTES) + 1
        try:
            return _parse_text(path, data[:cut], complete=False)
        except _NeedMore:
            pass
    return _parse_text(path, data, complete=True)


def _parse_text(path: str, data: bytes, complete: bool) -> _Head:
    text, codec = _decode(data)  # (read_text dropped a byte-order mark)
    tk = _Tokens(path, text, complete)
    tk.keyword("HIERARCHY")
    tk.keyword("ROOT")
    h = _Head([], [], [], [], {}, [], 0, 0, 0.0, "", 0, 0, {})
    _parse_joints(tk, h)
    t = tk.next("MOTION")
    if t.upper() == "ROOT":
        raise ParseError(path, tk.no, f"a second ROOT: one character per file is read (the first, {quote(h.names[0])}, "
                                      f"is at line {h.lines[0]}; split the file into one file per ROOT)")
    if t.upper() != "MOTION":
        tk.fail("MOTION after the hierarchy", t)
    if not any(h.channels):
        raise ParseError(path, tk.no, "no channels in the hierarchy (expected CHANNELS on at least one joint)")
    _parse_motion_header(tk, h)
    h.start = len(text[:tk.pos].encode(codec))
    h.first_line = tk.no + 1
    return h


def _parse_joints(tk: _Tokens, h: _Head):
    """Joints from the ROOT's name to its closing brace (iterative: any depth)."""
    stack = [_open_joint(tk, h, -1)]
    seen = [set()]  # OFFSET / CHANNELS given once per joint
    while stack:
        j = stack[-1]
        name = h.names[j]
        t = tk.next(f"OFFSET, CHANNELS, JOINT, End Site or '}}' in joint {quote(name)}")
        u = t.upper()
        if u in ("OFFSET", "CHANNELS"):
            if u in seen[-1]:
                raise ParseError(tk.path, tk.no, f"joint {quote(name)}: a second {u}")
            seen[-1].add(u)
            if u == "OFFSET":
                h.offsets[j] = [tk.number(f"3 numbers after OFFSET of joint {quote(name)}") for _ in range(3)]
            else:
                h.channels[j] = _channel_list(tk, name)
        elif u == "JOINT":
            stack.append(_open_joint(tk, h, j))
            seen.append(set())
        elif u == "END":
            if j in h.end_sites:
                raise ParseError(tk.path, tk.no, f"joint {quote(name)}: a second End Site")
            h.end_sites[j] = _end_site(tk, name)
        elif t == "}":
            if "OFFSET" not in seen[-1]:
                raise ParseError(tk.path, tk.no, f"joint {quote(name)} (line {h.lines[j]}) has no OFFSET")
            stack.pop()
            seen.pop()
        else:
            tk.fail(f"OFFSET, CHANNELS, JOINT, End Site or '}}' in joint {quote(name)} (opened at line {h.lines[j]})", t)


def _open_joint(tk: _Tokens, h: _Head, parent: int) -> int:
    """The name after ROOT/JOINT (the rest of its line up to '{') and the '{'."""
    first = tk.next("a joint name")
    if first in "{}":
        tk.fail("a joint name", first)
    no, rest = tk.no, tk.rest_of_line()
    brace = rest.index("{") if "{" in rest else None
    name = " ".join([first] + (rest[:brace] if brace is not None else rest))
    if brace is not None:
        tk.toks = rest[brace + 1:][::-1]
    else:
        tk.keyword("{", f"'{{' after joint {quote(name)}")
    if name in h.index:
        raise ParseError(tk.path, no, f"joint name {quote(name)} is used twice (first at line {h.lines[h.index[name]]})")
    h.index[name] = len(h.names)
    h.names.append(name)
    h.parents.append(parent)
    h.offsets.append([0.0, 0.0, 0.0])
    h.channels.append([])
    h.lines.append(no)
    return len(h.names) - 1


def _channel_list(tk: _Tokens, name: str) -> list[str]:
    t = tk.next(f"a channel count after CHANNELS of joint {quote(name)}")
    if not (len(t) == 1 and t.isascii() and t.isdigit() and int(t) <= 6):
        tk.fail(f"a channel count (0 to 6) after CHANNELS of joint {quote(name)}", t)
    out = []
    for _ in range(int(t)):
        c = tk.next(f"{t} channel names for joint {quote(name)}")
        if c.lower() not in CHANNELS:
            tk.fail(f"a channel name (Xposition ... Zrotation) for joint {quote(name)}", c)
        c = CHANNELS[c.lower()][0]
        if c in out:
            raise ParseError(tk.path, tk.no, f"joint {quote(name)}: channel {c} listed twice")
        out.append(c)
    return out


def _end_site(tk: _Tokens, name: str) -> np.ndarray:
    what = f"End Site of joint {quote(name)}"
    tk.keyword("Site", f"'Site' after End in joint {quote(name)}")
    tk.keyword("{", f"'{{' after {what}")
    tk.keyword("OFFSET", f"OFFSET in the {what}")
    off = np.array([tk.number(f"3 numbers after OFFSET of the {what}") for _ in range(3)])
    tk.keyword("}", f"'}}' closing the {what}")
    return off


def _colon_word(tk: _Tokens, word: str, what: str):
    """``WORD:``, ``WORD :`` or ``WORD:VALUE`` (no blank after the colon: the value is the
    next token)."""
    t = tk.next(what)
    head = word.upper() + ":"
    if t.upper() == word.upper():
        tk.keyword(":", f"':' after {what[:-1]}")
    elif t.upper().startswith(head) and len(t) > len(head):
        tk.toks.append(t[len(head):])
    elif t.upper() != head:
        tk.fail(what, t)


def _parse_motion_header(tk: _Tokens, h: _Head):
    _colon_word(tk, "Frames", "Frames:")
    t = tk.next("the number of frames after Frames:")
    if not (t.isascii() and t.isdigit() and len(t) <= 9):
        tk.fail("a whole number of frames after Frames: (below 10^9)", t)
    h.frames, h.frames_line = int(t), tk.no
    tk.keyword("Frame", "Frame Time: after Frames:")
    _colon_word(tk, "Time", "Frame Time:")
    t = tk.next("the frame time in seconds after Frame Time:")
    ft = _float(t)
    if ft is None or not 0.5 / MAX_FPS < ft < 2.0 / MIN_FPS or fps_problem(_fps(t, ft)):
        tk.fail(f"a positive frame time in seconds after Frame Time: (a frame rate of {MIN_FPS:g} to {MAX_FPS:g} fps)", t)
    h.frame_time, h.frame_time_text = ft, t
    if tk.toks:
        tk.fail("the end of the line after the frame time", tk.toks[-1])


def _float(t: str, limit: bool = True) -> float | None:
    """The finite value of a decimal token (within the readers' limits, io/limits.py), or None
    (float() would accept 1_0, inf and nan)."""
    if "_" in t or not t.isascii():
        return None
    try:
        v = float(t)
    except ValueError:
        return None
    return None if (value_problem(v) if limit else not math.isfinite(v)) else v


CAPTURE_RATES = (24, 25, 30, 48, 50, 60, 90, 100, 120, 150, 180, 200, 240, 250, 300, 360, 480, 500, 960, 1000)


def _fps(text: str, ft: float) -> float:
    """1 / frame time, or the whole rate whose period the printed frame time is a rounding of
    when the printed digits pin the rate to 0.1 % (``.0083333`` -> 120; ``0.03`` stays 33.3),
    or a common capture rate whose period it is a rounding or truncation of at its digits
    (``0.00833`` -> 120, not 120.048; ``0.0166`` -> 60)."""
    r = round(1.0 / ft)
    if r >= 1:
        try:
            d = Decimal(text)
            quantum = Decimal(1).scaleb(d.as_tuple().exponent)
            if quantum <= d / 1000 and (Decimal(1) / Decimal(r)).quantize(quantum) == d:
                return float(r)
            # (three significant digits at least: "0.0041" or "0.033" could be another rate)
            digits = len(d.normalize().as_tuple().digits)
            for c in (c for c in CAPTURE_RATES if abs(c * ft - 1.0) < 0.02 and digits >= 3):
                period = Decimal(1) / Decimal(c)
                if d in (period.quantize(quantum), period.quantize(quantum, rounding=ROUND_DOWN)):
                    return float(c)
        except (InvalidOperation, ValueError):
            pass
    return 1.0 / ft


# ---------------------------------------------------------------------------- the MOTION rows
def _read_rows(path: str, data: bytes, h: _Head, use_kernel: bool | None = None):
    """(frames, width) values of the MOTION rows and the warnings (see the module doc)."""
    width = sum(len(c) for c in h.channels)
    warnings: list[ParseWarning] = []
    data = _without_unended_row(path, data, h, width, warnings)
    kernel = _jit.use_kernels("bvh", h.frames) if use_kernel is None else use_kernel
    plain = None if kernel else _plain_rows(data[h.start:], width)
    if plain is not None:
        return _finish_rows(path, h, plain, len(plain), width, warnings)
    out = np.empty((max(min(h.frames, len(data) // (2 * width) + 1), 1), width))  # grown when Frames: is short
    buf = np.frombuffer(data, dtype=np.uint8)
    split = bytes.split if b"\x0b" not in data and b"\x0c" not in data else _BLANKS.findall  # (not blanks here)
    r, pos, no = 0, h.start, h.first_line
    while pos < len(data):
        if r == len(out):
            out = np.concatenate([out, np.empty_like(out)])
        if kernel:
            try:
                from . import _bvh_jit
                r, stop = _bvh_jit.rows(buf, pos, out, r)
            except Exception:  # numba missing or broken: the exact reader does it all
                _jit.broken("bvh")
                kernel = False
                continue
            if stop >= len(data):
                break
            no += data.count(b"\n", pos, stop)
            pos = stop
            if r == len(out):
                continue
        end = data.find(b"\n", pos)
        end = len(data) if end < 0 else end
        toks = split(data[pos:end])
        if toks:
            text = _float(toks[0].decode("latin-1")) is None  # a line of words, not of numbers
            rest_blank = not data[end + 1:].strip(b" \t\n")
            if text and (r >= h.frames or rest_blank):  # after the frames Frames: counts, or at the end
                warnings.append(ParseWarning(path, no, f"text after the last frame, ignored: "
                                             f"{quote(b' '.join(toks))}" + (" and the lines after it" if not rest_blank else "")))
                break
            if len(toks) < width and rest_blank:
                warnings.append(ParseWarning(path, no, f"last frame cut: {len(toks)} of {width} values, dropped"))
                break
            if len(toks) != width:
                raise ParseError(path, no, f"frame {r} (0-based): expected {width} values (the channels of "
                                           f"{len(h.names)} joints), found {len(toks)}")
            out[r] = [_value(path, no, r, t) for t in toks]
            r += 1
        pos, no = end + 1, no + 1
    if kernel and r and np.abs(out[:r]).max() > MAX_VALUE:  # the exact reader names the line
        return _read_rows(path, data, h, use_kernel=False)
    return _finish_rows(path, h, out, r, width, warnings)


_PLAIN = np.zeros(256, bool)
_PLAIN[list(b"0123456789.eE+- \t\r\n")] = True  # the bytes of rows of decimal numbers


def _plain_rows(rows: bytes, width: int) -> np.ndarray | None:
    """The MOTION rows of a plain file -- lines of ``width`` decimal numbers within the limits,
    and blank lines -- read a line at a time with one float() a value (the exact reader's
    conversion: of these bytes float() takes what it does), or None for anything else, which
    the exact reader then reads and says what is wrong.  A per-value loop of the exact
    reader's checks took most of a long BVH's load where the compiled reader is not worth
    loading (a one-off command)."""
    if not _PLAIN[np.frombuffer(rows, np.uint8)].all():
        return None
    lines = [t for t in (line.split() for line in rows.split(b"\n")) if t]
    if not lines or any(len(t) != width for t in lines):
        return None
    try:
        out = np.array([float(v) for t in lines for v in t], dtype=np.float64).reshape(len(lines), width)
    except ValueError:
        return None
    return out if np.isfinite(out).all() and np.abs(out).max() <= MAX_VALUE else None


def _without_unended_row(path: str, data: bytes, h: _Head, width: int, warnings: list) -> bytes:
    """``data`` without a last row of ``width`` values that has no line end (nor a blank) after
    it: a file that ends inside a row may have its last number cut short ("0.18" of "0.1871"),
    which would read as a number (dropped with a warning; a shorter row is said as cut below, a
    longer one is an error) -- unless ``Frames:`` counts that row (kept, with a warning: many
    writers end the file with no line end).  The only row so cut is an error: nothing complete is left."""
    nl = unended_start(data)
    if nl is None or nl < h.start or len(data[nl:].split()) != width:
        return data
    no = h.first_line + data.count(b"\n", h.start, nl)
    if _rows_before(data, h.start, nl) + 1 == h.frames:  # Frames: counts it: a writer that ends with no line end
        warnings.append(ParseWarning(path, no, "no line end after the last row: kept, as Frames: counts it "
                                               "(were the file cut there, its last number would be short)"))
        return data
    if not data[h.start:nl].strip():
        raise ParseError(path, no, "the file ends inside its only row, with no line end after it: its last "
                                   "number may be short (end the file with a line end if it is whole)")
    warnings.append(ParseWarning(path, no, "last frame cut: the file ends inside this row, with no line "
                                           "end after it (its last number may be short), dropped"))
    return data[:nl]


_BLANK_LINE = re.compile(rb"^[ \t\r]*\n", re.M)


def _rows_before(data: bytes, start: int, nl: int) -> int:
    """The rows (lines that are not blank) of ``data[start:nl]``, counted in C (no Python loop
    over the rows of a long file)."""
    return data.count(b"\n", start, nl) - len(_BLANK_LINE.findall(data, start, nl))


def _value(path: str, no: int, r: int, tok: bytes) -> float:
    v = _float(tok.decode("latin-1"))
    if v is None:
        within = f" within ±{MAX_VALUE:g}" if _float(tok.decode("latin-1"), limit=False) is not None else ""
        raise ParseError(path, no, f"frame {r} (0-based): expected a finite number{within}, found {quote(tok)}")
    return v


def _finish_rows(path, h: _Head, out, r, width, warnings):
    if r == 0:
        raise ParseError(path, h.frames_line, f"no frames (expected Frames: N and N rows of {width} values)")
    if r != h.frames:
        warnings.append(ParseWarning(path, h.frames_line, f"Frames: {h.frames}, but {r} complete frames found: "
                                                          f"the {r} are kept"))
    return (out if r == len(out) else out[:r].copy()), warnings


# ---------------------------------------------------------------------------- the model
@dataclasses.dataclass(frozen=True)
class BVHLayout:
    """What a BVH-born skeleton keeps to write its file back (see ``format_bvh``)."""
    names: tuple
    parents: tuple
    offsets: np.ndarray  # (J, 3) the OFFSETs as read
    channels: tuple  # per joint, the channel spellings in file order
    end_sites: dict
    frame_time: float
    fps: float
    model_col: np.ndarray  # per BVH column: the model channel holding it, -1 when constant
    const: np.ndarray  # per BVH column: its value when constant (folded into the geometry)
    source: np.ndarray  # per model channel: the BVH column holding it, -1 for none
    extra_col: np.ndarray  # model channels no BVH column holds (the root's padding)
    extra_val: np.ndarray  # and their values
    points: dict  # BVH joint name -> model joint whose END point is that joint's position
    end_points: dict = dataclasses.field(default_factory=dict)  # BVH joint index -> model joint ending at its End Site


def bvh_layout(skel: Skeleton) -> BVHLayout | None:
    """The layout of a BVH-born skeleton, None for any other."""
    return getattr(skel, "bvh_layout", None)


def joint_points(skel: Skeleton) -> list[tuple[str, int]]:
    """(name, model joint whose END point it is) of each BVH joint's own position, in the
    file's order, then of each End Site as ``JOINT_end``: the points BVH tools (Blender,
    MotionBuilder) call by those names (a model joint's name is its bone, whose end is the
    next joint).  Only for a BVH-born skeleton."""
    lay = bvh_layout(skel)
    out = [(n, lay.points[n]) for n in lay.names]
    used = set(lay.names)
    for j, k in lay.end_points.items():
        key, n = f"{lay.names[j]}_end", 2
        while key in used:  # (a joint of the file may be called so)
            key, n = f"{lay.names[j]}_end_{n}", n + 1
        used.add(key)
        out.append((key, k))
    return out


def _folded(bvh: BVH):
    """Effective offsets, which joints move (varying position channels) and the constant columns."""
    offsets = bvh.offsets.copy()
    moving = np.zeros(len(bvh.names), bool)
    const = {}
    col0 = bvh.column_offsets()
    for j, chans in enumerate(bvh.channels):
        cols = [(int(col0[j]) + k, "XYZ".index(c[0])) for k, c in enumerate(chans) if c in POSITION_CHANNELS]
        if j == 0 or not cols:
            continue
        d = bvh.data
        if all(np.array_equal(d[:, c], np.broadcast_to(d[0, c], d.shape[0])) for c, _ in cols):
            for c, ax in cols:
                offsets[j, ax] = d[0, c]
                const[c] = d[0, c]
        else:
            moving[j] = True
    return offsets, moving, const


def _targets(bvh: BVH, j: int, kids, offsets) -> list:
    """Offsets of joint j's targets: its child joints, then its End Site."""
    return [offsets[k] for k in kids[j]] + ([bvh.end_sites[j]] if j in bvh.end_sites else [])


def _split(bvh: BVH, j: int, kids, offsets, moving) -> bool:
    """Whether joint j's bone has length 0 (its targets do not share one offset)."""
    targets = _targets(bvh, j, kids, offsets)
    if j == 0 or moving[j] or not targets or any(moving[k] for k in kids[j]):
        return True
    return not all(np.array_equal(t, targets[0]) for t in targets)


def _bone_dofs(bvh: BVH, j: int, moving: bool, col0: int, offset):
    """(dofs, BVH column of each dof or -1, value of the dofs without a column) of joint j's
    bone: tx ty tz when it moves, then the rotation channels reversed (first applied first);
    the root always gets all six.  A position without a channel keeps the OFFSET's value."""
    chans = bvh.channels[j]
    col = {CHANNELS[c.lower()][1]: col0 + k for k, c in enumerate(chans)}
    rot = [CHANNELS[c.lower()][1] for c in reversed(chans) if c.endswith("rotation")]
    if j == 0:
        rot += [d for d in ("rx", "ry", "rz") if d not in rot]
    dofs = (["tx", "ty", "tz"] if moving or j == 0 else []) + rot
    vals = [float(offset["xyz".index(d[1])]) if d[0] == "t" else 0.0 for d in dofs]
    return dofs, [col.get(d, -1) for d in dofs], vals


class _Builder:
    """Model joints in topological order, with where each channel comes from."""

    def __init__(self, used):
        self.joints: list[Joint] = []
        self.src: list[int] = []  # per model channel: BVH column or -1
        self.val: list[float] = []  # its value when -1
        self.used = set(used)

    def add(self, name, parent, vector, dofs=(), cols=(), vals=()) -> int:
        length = float(np.linalg.norm(vector))
        d = np.asarray(vector, float) / length if length > 0 else np.zeros(3)
        self.joints.append(Joint(name=name, parent=parent, dofs=tuple(dofs), direction=d, length=length,
                                 axis=np.zeros(3), axis_order="XYZ", limits=np.zeros((0, 2))))
        # (no direction_file: an ASF written from it gets unit directions, as ASF readers
        # that take direction x length expect; a BVH offset is no ASF direction)
        self.src += list(cols)
        self.val += list(vals)
        return len(self.joints) - 1

    def connector(self, base, parent, vector) -> int:
        name, k = base, 2
        while name in self.used:
            name, k = f"{base}_{k}", k + 1
        self.used.add(name)
        return self.add(name, parent, vector)


def skeleton_from_bvh(bvh: BVH) -> Skeleton:
    """The model skeleton of a BVH (see the module doc), with its ``bvh_layout``."""
    offsets, moving, const = _folded(bvh)
    col0 = bvh.column_offsets()
    kids = [[] for _ in bvh.names]
    for k, p in enumerate(bvh.parents[1:], start=1):
        kids[p].append(k)
    split = [_split(bvh, j, kids, offsets, moving) for j in range(len(bvh.names))]
    b = _Builder(bvh.names)
    bone, point, ends = {}, {}, {}
    for j, name in enumerate(bvh.names):
        p = int(bvh.parents[j])
        attach = -1 if p < 0 else bone[p]
        if p >= 0 and not moving[j] and split[p] and np.any(offsets[j]):
            attach = b.connector(f"{name}_offset", bone[p], offsets[j])
        vector = np.zeros(3) if split[j] else _targets(bvh, j, kids, offsets)[0]
        bone[j] = b.add(name, attach, vector, *_bone_dofs(bvh, j, moving[j], int(col0[j]), offsets[j]))
        point[name] = bone[j] if (j == 0 or moving[j]) else attach
        ends[j] = bone[j]  # (an End Site is the end of the joint's own bone, or of a connector)
        if split[j] and j in bvh.end_sites and np.any(bvh.end_sites[j]):
            ends[j] = b.connector(f"{name}_end", bone[j], bvh.end_sites[j])
    root = b.joints[0]
    root.axis_order = "".join(d[1] for d in root.dofs if d[0] == "r").upper()
    skel = Skeleton(b.joints, name=Path(bvh.path).stem, source=bvh.path or None)
    skel.bvh_layout = _layout(bvh, b, const, point, {j: ends[j] for j in bvh.end_sites})
    return skel.with_metres_per_unit(guess_metres_per_unit(skel))


def _layout(bvh: BVH, b: _Builder, const: dict, point: dict, end_points: dict) -> BVHLayout:
    W = bvh.width
    model_col = np.full(W, -1, dtype=np.int64)
    src = np.array(b.src, dtype=np.int64)
    model_col[src[src >= 0]] = np.flatnonzero(src >= 0)
    cvals = np.zeros(W)
    for c, v in const.items():
        cvals[c] = v
    extra = np.flatnonzero(src < 0)
    return BVHLayout(tuple(bvh.names), tuple(int(p) for p in bvh.parents), bvh.offsets.copy(),
                     tuple(tuple(c) for c in bvh.channels), {k: np.array(v, float) for k, v in bvh.end_sites.items()},
                     bvh.frame_time, bvh.fps, model_col, cvals, src, extra, np.array(b.val, float)[extra], point,
                     end_points)


def skeleton_for_asf(skel: Skeleton) -> Skeleton:
    """The skeleton as an ASF can state it (for BVH -> ASF/AMC): the root named ``root``, ASF's
    fixed name; the channels keep their layout.  ValueError when a joint name has a blank or
    another joint is called ``root``."""
    bad = next((j.name for j in skel.joints if not j.name or any(c.isspace() for c in j.name)), None)
    if bad is not None:
        raise ValueError(f"joint {quote(bad)}: an ASF bone name cannot contain blanks")
    for j in skel.joints[1:]:  # what the ASF and AMC readers would take for something else
        why = ("'#' starts a comment in an ASF" if "#" in j.name else
               "an AMC line starting with a digit is a frame number" if j.name[0].isdigit() else
               "ASF and AMC files are read as Latin-1: only ASCII names read back the same" if not j.name.isascii()
               else None)
        if why:
            raise ValueError(f"joint {quote(j.name)}: not an ASF bone name ({why}); rename it, or save as BVH")
    if any(j.name == "root" for j in skel.joints[1:]):
        raise ValueError("a joint other than the root is named 'root', the ASF root's name")
    joints = [dataclasses.replace(skel.joints[0], name="root")] + list(skel.joints[1:])
    out = Skeleton(joints, name=skel.name, units=skel.units, version=skel.version, documentation=skel.documentation,
                   root_position=skel.root_position, root_orientation=skel.root_orientation, source=skel.source,
                   angle_unit=skel.angle_unit)
    return out.with_metres_per_unit(skel.metres_per_unit)


def bvh_channels(bvh: BVH, skel: Skeleton) -> np.ndarray:
    """The (frames, n_channels) channel array of ``skel`` (from ``skeleton_from_bvh(bvh)``)."""
    lay = bvh_layout(skel)
    out = np.take(bvh.data, np.maximum(lay.source, 0), axis=1)  # one gather
    out[:, lay.extra_col] = lay.extra_val
    return out


# ---------------------------------------------------------------------------- writing
def format_bvh(motion: Motion, scale: float = 1.0, rotation_order: str | None = None) -> str:
    """BVH text of a motion: in its own layout when it was read from a BVH and can still be
    written in it, else one BVH joint per skeleton joint (see the module doc)."""
    if rotation_order is not None and rotation_order.upper() not in ROTATION_ORDERS:
        raise ValueError(f"rotation order {quote(rotation_order)}: expected one of {', '.join(ROTATION_ORDERS)}")
    lay = bvh_layout(motion.skeleton)
    if rotation_order is None and lay is not None and _fits_layout(motion, lay):
        return _format_layout(motion, lay, scale)
    return _format_generic(motion, scale, rotation_order)


def unit_note(motion: Motion) -> str | None:
    """What to say where a motion written as BVH will not read back in its unit (a BVH states
    none: its reader guesses it, and ``set_units`` made this one another), or None."""
    from ..core.units import UNITS, guess_metres_per_unit, unit_name
    mpu = float(motion.skeleton.metres_per_unit or 1.0)
    guess = guess_metres_per_unit(motion.skeleton)
    if abs(guess - mpu) <= 1e-9 * max(mpu, guess):
        return None
    now, then = unit_name(motion.skeleton), unit_name(motion.skeleton.with_metres_per_unit(guess))
    return (f"a BVH states no unit: read back, this one will be taken in {then} (guessed), not {now}: "
            f"set_units NAME {now if now in UNITS else f'{mpu:g}'} after loading it")


def write_bvh(motion: Motion, path, *, scale: float = 1.0, rotation_order: str | None = None,
              protect: tuple = (), overwrite_source: bool = False) -> Path:
    return atomic_write_text(path, format_bvh(motion, scale, rotation_order), protect=protect,
                             overwrite_source=overwrite_source)


def _fits_layout(motion: Motion, lay: BVHLayout) -> bool:
    """The layout can carry the channels: the model-only ones still hold their constants."""
    ch = motion.channels
    return bool(np.array_equal(ch[:, lay.extra_col], np.broadcast_to(lay.extra_val, (ch.shape[0], lay.extra_col.size))))


def _fmt(v) -> str:
    return repr(float(v))


def _frame_time(motion: Motion, lay: BVHLayout | None = None) -> str:
    return _fmt(lay.frame_time) if lay is not None and motion.fps == lay.fps else f"{1.0 / motion.fps:.10f}"


def _rows_text(data: np.ndarray) -> list[str]:
    """Every value with its shortest round-trip repr (reading it back gives the same float64)."""
    return [" ".join(map(repr, row)) for row in data.tolist()]


def _layout_hierarchy(lay: BVHLayout, scale: float) -> list[str]:
    lines = ["HIERARCHY"]
    kids = [[] for _ in lay.names]
    for k, p in enumerate(lay.parents[1:], start=1):
        kids[p].append(k)

    def vec(v):
        return " ".join(_fmt(x * scale) for x in v)

    def opening(j, depth):
        ind = "\t" * depth
        lines.extend([f"{ind}{'ROOT' if j == 0 else 'JOINT'} {lay.names[j]}", f"{ind}{{", f"{ind}\tOFFSET {vec(lay.offsets[j])}"])
        if lay.channels[j]:
            lines.append(f"{ind}\tCHANNELS {len(lay.channels[j])} {' '.join(lay.channels[j])}")

    def closing(j, depth):
        ind = "\t" * depth
        if j in lay.end_sites:
            lines.extend([f"{ind}\tEnd Site", f"{ind}\t{{", f"{ind}\t\tOFFSET {vec(lay.end_sites[j])}", f"{ind}\t}}"])
        lines.append(f"{ind}}}")

    _walk(kids, opening, closing)
    return lines


def _walk(kids, opening, closing) -> None:
    """Depth first from joint 0: ``opening(j, depth)`` before j's children, ``closing(j, depth)``
    after them.  Iterative: a chain of any length (no recursion limit)."""
    stack = [(0, 0, False)]
    while stack:
        j, depth, done = stack.pop()
        if done:
            closing(j, depth)
            continue
        opening(j, depth)
        stack.append((j, depth, True))
        stack.extend((k, depth + 1, False) for k in reversed(kids[j]))


def _format_layout(motion: Motion, lay: BVHLayout, scale: float) -> str:
    F = motion.n_frames
    held = lay.model_col >= 0
    data = np.empty((F, held.size))
    data[:, held] = motion.channels[:, lay.model_col[held]]
    data[:, ~held] = lay.const[~held]
    if scale != 1.0:
        pos = np.array([c in POSITION_CHANNELS for chans in lay.channels for c in chans], dtype=bool)
        data[:, pos] *= scale
    lines = _layout_hierarchy(lay, scale) + ["MOTION", f"Frames: {F}", f"Frame Time: {_frame_time(motion, lay)}"]
    return "\n".join(lines + _rows_text(data)) + "\n"


def _euler_from_matrices(order: str, R: np.ndarray) -> np.ndarray:
    """Extrinsic Euler angles (degrees) in ``order`` (first applied first) from matrices.  At a
    gimbal lock any split of the locked angles gives the same matrix: scipy's warning is noise."""
    with _warnings.catch_warnings():
        _warnings.filterwarnings("ignore", message="Gimbal lock detected")
        return _rotation().from_matrix(R).as_euler(order, degrees=True)


def _generic_orders(sk: Skeleton, rotation_order: str | None) -> list[str]:
    """Per joint, the Euler order (lowercase, first applied first) its three rotation channels
    are written in.  Every joint gets three: fewer would be lossy, because the local BVH rotation
    C M C^-1 turns about the joint's own axes in world axes (CMU's knee: about its tilted x)."""
    if rotation_order is not None:
        return [rotation_order.lower()[::-1]] * sk.n_joints
    return [j.rotation_order + "".join(c for c in "xyz" if c not in j.rotation_order) for j in sk.joints]


def _generic_hierarchy(sk: Skeleton, orders, varying, scale):
    """The HIERARCHY lines and the (joint, kind) of each channel group in file order."""
    lines, spec = ["HIERARCHY"], []

    def vec(v):
        return " ".join(_fmt(x * scale) for x in v)

    def opening(i, depth):
        j, ind = sk.joints[i], "  " * depth
        lines.append(f"{ind}{'ROOT' if i == 0 else 'JOINT'} {j.name}")
        lines.append(f"{ind}{{")
        # the vector from the parent's start to this joint's start = the parent's bone vector,
        # in world axes: the BVH rest pose is the skeleton's (a standing ASF stays standing)
        p = j.parent
        off = sk.offsets[p] if p > 0 else np.zeros(3)
        lines.append(f"{ind}  OFFSET {vec(off)}")
        names = []
        if i == 0 or i in varying:
            names += ["Xposition", "Yposition", "Zposition"]
            spec.append((i, "pos" if i == 0 else "offset"))
        # BVH channels are listed outermost first: the product R_first_listed ... ; our order
        # applies its first letter first (rightmost), so list it reversed.
        names += [f"{c.upper()}rotation" for c in reversed(orders[i])]
        spec.append((i, "rot"))
        lines.append(f"{ind}  CHANNELS {len(names)} {' '.join(names)}")

    def closing(i, depth):
        ind = "  " * depth
        if not kids[i]:
            end = sk.offsets[i] if i > 0 else np.zeros(3)
            lines.extend([f"{ind}  End Site", f"{ind}  {{", f"{ind}    OFFSET {vec(end)}", f"{ind}  }}"])
        lines.append(f"{ind}}}")

    kids = [[] for _ in sk.joints]
    for i, j in enumerate(sk.joints[1:], start=1):
        kids[j.parent].append(i)
    _walk(kids, opening, closing)
    return lines, spec


def _format_generic(motion: Motion, scale: float, rotation_order: str | None) -> str:
    sk = motion.skeleton
    fk = motion.fk()
    G = fk.rotations
    orders = _generic_orders(sk, rotation_order)
    # joints whose place relative to their parent changes per frame (a translation dof, or an
    # `l` dof lengthening the parent bone) get position channels; the others a fixed OFFSET
    varying = {i for i, j in enumerate(sk.joints) if i > 0 and (
        any(d in j.dofs for d in ("tx", "ty", "tz")) or "l" in sk.joints[j.parent].dofs)}
    lines, spec = _generic_hierarchy(sk, orders, varying, scale)
    cols = []
    for i, kind in spec:
        p = sk.joints[i].parent
        if kind == "pos":
            cols.append(fk.positions[:, 0] * scale)
        elif kind == "offset":
            # where this joint sits, in its parent's BVH frame (world-aligned at rest: B_p = G_p)
            rel = fk.starts[:, i] - fk.starts[:, p]
            cols.append(np.einsum("fji,fj->fi", G[:, p], rel) * scale)
        else:
            # local BVH rotations: G_p^-1 * G  ==  C M C^-1 (the ASF rotation in world axes)
            local = G[:, 0] if i == 0 else np.swapaxes(G[:, p], 1, 2) @ G[:, i]
            cols.append(_euler_from_matrices(orders[i], local)[:, ::-1])  # listed reversed, as in CHANNELS
    data = np.concatenate(cols, axis=1) if cols else np.zeros((motion.n_frames, 0))
    lines += ["MOTION", f"Frames: {motion.n_frames}", f"Frame Time: {_frame_time(motion)}"]
    return "\n".join(lines + _rows_text(data)) + "\n"
