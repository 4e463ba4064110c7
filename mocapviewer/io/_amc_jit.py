"""Compiled AMC body parser (numba), used by ``io/amc.py`` for regular files when it pays off
(``core/_jit.py``); a long file is split at frame lines and parsed on all cores.

Why hand-written: numpy has no parser for this line format (``np.fromstring`` alone costs
20 ms on a 2.6 MB file and needs several structure-checking passes around it); the kernel
checks the structure and converts the numbers in one pass over the bytes.

Number parsing is exact: a decimal with at most 19 significant digits and |exponent| <= 22
whose mantissa fits in 2^53 is converted with one correctly rounded multiplication or
division of two exactly representable doubles (Clinger's fast path), which is what strtod
returns; anything else makes the kernel give up, and the caller falls back to Python's float().
"""
from __future__ import annotations

import numpy as np

from ..core import _jit
from ..core._jit import njit

P10 = np.array([10.0 ** k for k in range(23)])


@njit
def _parse_number(buf, pos, end, p10):
    """Parse one decimal at buf[pos]; returns (value, new_pos, ok)."""
    n = end
    neg = False
    if pos < n and (buf[pos] == 45 or buf[pos] == 43):  # - +
        neg = buf[pos] == 45
        pos += 1
    m = 0
    nd = 0
    sig = 0
    scale = 0
    any_digit = False
    while pos < n and 48 <= buf[pos] <= 57:
        d = buf[pos] - 48
        if sig > 0 or d != 0:
            sig += 1
        if sig > 18:
            return 0.0, pos, False
        m = m * 10 + d
        any_digit = True
        pos += 1
        nd += 1
    if pos < n and buf[pos] == 46:  # .
        pos += 1
        while pos < n and 48 <= buf[pos] <= 57:
            d = buf[pos] - 48
            if sig > 0 or d != 0:
                sig += 1
            if sig > 18:
                return 0.0, pos, False
            m = m * 10 + d
            scale -= 1
            any_digit = True
            pos += 1
    if not any_digit:
        return 0.0, pos, False
    if pos < n and (buf[pos] == 101 or buf[pos] == 69):  # e E
        pos += 1
        eneg = False
        if pos < n and (buf[pos] == 45 or buf[pos] == 43):
            eneg = buf[pos] == 45
            pos += 1
        e = 0
        ed = 0
        while pos < n and 48 <= buf[pos] <= 57:
            e = e * 10 + (buf[pos] - 48)
            ed += 1
            pos += 1
            if ed > 4:
                return 0.0, pos, False
        if ed == 0:
            return 0.0, pos, False
        scale += -e if eneg else e
    if m >= 9007199254740992:  # 2^53
        return 0.0, pos, False
    v = float(m)
    if m == 0:
        v = 0.0
    elif scale >= 0:
        if scale > 22:
            return 0.0, pos, False
        v = v * p10[scale]
    else:
        if -scale > 22:
            return 0.0, pos, False
        v = v / p10[-scale]
    if neg:
        v = -v
    return v, pos, True


@njit
def parse_regular(buf, start, end, first, names, name_start, counts, col_of, out, f0):
    """Parse the frames of a regular AMC body in buf[start:end]: every frame is a frame-number
    line (``first``, first + 1, ...) followed by the bone lines ``names[k]`` in the same
    order, each with ``counts[k]`` numbers.

    The m-th number of the i-th frame (in file order) goes straight to ``out[f0 + i,
    col_of[m]]``.  Returns (frames parsed, ok); ``ok`` is False at the first deviation (the
    caller then uses the exact line-by-line reader, which names the problem)."""
    n = end
    k = counts.shape[0]
    p10 = P10
    pos = start
    f = 0
    while True:
        # skip blank trailing lines at the very end only
        q = pos
        while q < n and (buf[q] == 32 or buf[q] == 9 or buf[q] == 13 or buf[q] == 10):
            q += 1
        if q >= n:
            break
        if f0 + f >= out.shape[0]:
            return f, False
        # frame number line
        num = 0
        nd = 0
        while pos < n and 48 <= buf[pos] <= 57:
            num = num * 10 + (buf[pos] - 48)
            nd += 1
            pos += 1
        if nd == 0 or nd > 9 or num != first + f:
            return f, False
        while pos < n and (buf[pos] == 32 or buf[pos] == 9 or buf[pos] == 13):
            pos += 1
        if pos >= n or buf[pos] != 10:
            return f, False
        pos += 1
        col = 0
        for b in range(k):
            s = name_start[b]
            e = name_start[b + 1]
            L = e - s
            if pos + L >= n:
                return f, False
            for c in range(L):
                if buf[pos + c] != names[s + c]:
                    return f, False
            pos += L
            for c in range(counts[b]):
                # at least one blank before each number
                if pos >= n or not (buf[pos] == 32 or buf[pos] == 9):
                    return f, False
                while pos < n and (buf[pos] == 32 or buf[pos] == 9):
                    pos += 1
                v, pos, ok = _parse_number(buf, pos, n, p10)
                if not ok:
                    return f, False
                out[f0 + f, col_of[col]] = v
                col += 1
            while pos < n and (buf[pos] == 32 or buf[pos] == 9 or buf[pos] == 13):
                pos += 1
            if pos < n:
                if buf[pos] != 10:
                    return f, False
                pos += 1
            elif b != k - 1:
                return f, False
        f += 1
    return f, True


def ensure_loaded() -> None:
    """Compile or load the kernel now (on an empty body), once per process."""
    if "amc" in _jit._loaded:
        return
    _jit.announce_compile(parse_regular)
    i1 = np.zeros(1, dtype=np.int64)
    ro = np.frombuffer(b"\0", dtype=np.uint8)  # the file's bytes and the names are read-only views
    parse_regular(ro, 0, 0, 1, ro, np.zeros(2, dtype=np.int64), i1, i1, np.zeros((1, 1)), 0)
    _jit.loaded("amc")


def _frame_line_at(data: bytes, pos: int, limit: int):
    """(offset, number) of the first frame-number line starting after ``pos`` within
    ``limit`` lines, or None."""
    for _ in range(limit):
        pos = data.find(b"\n", pos) + 1
        if pos <= 0:
            return None
        end = data.find(b"\n", pos)
        line = data[pos:end if end >= 0 else len(data)].rstrip(b" \t\r")
        if line.isdigit() and len(line) <= 9:
            return pos, int(line)
    return None


def chunks(data: bytes, start: int, lines_per_frame: int, n_frames: int):
    """(start, end, first frame number) of pieces of the body that begin at frame lines, as
    ``_jit.split`` cuts the frames (one piece when no frame line is found near a cut)."""
    ranges = _jit.split(n_frames)
    cuts = [(start, 1)]
    for a, _ in ranges[1:]:
        at = _frame_line_at(data, start + (len(data) - start) * a // n_frames, lines_per_frame + 1)
        if at is None or at[0] <= cuts[-1][0]:
            return [(start, len(data), 1)]
        cuts.append(at)
    ends = [c[0] for c in cuts[1:]] + [len(data)]
    return [(s, e, num) for (s, num), e in zip(cuts, ends)]


def parse(buf, data: bytes, start: int, per: int, max_frames: int, names, name_start, counts, col_of,
          n_channels: int):
    """(channels (max_frames, n_channels), frames, ok) of a regular body, on all cores."""
    ensure_loaded()
    out = np.zeros((max_frames, n_channels))
    pieces = chunks(data, start, per, max_frames)

    def one(i, _):
        s, e, first = pieces[i]
        return parse_regular(buf, s, e, first, names, name_start, counts, col_of, out, first - 1)

    got = _jit.run_split(one, [(i, None) for i in range(len(pieces))])
    # every piece must end where the next one begins: its frame count is the next one's offset
    for (n, ok), (_, _, first), nxt in zip(got, pieces, pieces[1:] + [None]):
        if not ok or (nxt is not None and first - 1 + n != nxt[2] - 1):
            return out, 0, False
    return out, pieces[-1][2] - 1 + got[-1][0], True
