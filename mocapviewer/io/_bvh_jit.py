"""Compiled reader of a BVH file's MOTION rows (numba), used by ``io/bvh.py`` when it pays off
(``core/_jit.py``): one pass over the bytes with the AMC kernel's exact number parser
(``io/_amc_jit.py``), inlined into the row loop (20 % faster than calling it).  Any row that is
not exactly ``width`` numbers stops the kernel there; the exact reader takes over.
"""
from __future__ import annotations

import numba

from ..core import _jit
from ..core._jit import njit
from ._amc_jit import P10, _parse_number as _amc_parse_number

# compiled again to be inlined (not cached on its own: it shares its source file and name)
_parse_number = numba.njit(inline="always", nogil=True)(_amc_parse_number.py_func)


@njit
def _rows_kernel(buf, pos, out, r, p10):
    """Parse rows of ``out.shape[1]`` numbers, one row per line (blank lines skipped), into
    ``out[r:]`` from byte ``pos``.  Returns (rows filled, offset of the first line that is not
    exactly such a row, or len(buf))."""
    n = buf.shape[0]
    width = out.shape[1]
    while pos < n:
        start = pos
        while pos < n and (buf[pos] == 32 or buf[pos] == 9 or buf[pos] == 13):
            pos += 1
        if pos >= n:
            return r, n
        if buf[pos] == 10:
            pos += 1
            continue
        if r >= out.shape[0]:
            return r, start
        for c in range(width):
            if c > 0:
                if pos >= n or not (buf[pos] == 32 or buf[pos] == 9):
                    return r, start
                while pos < n and (buf[pos] == 32 or buf[pos] == 9):
                    pos += 1
            v, pos, ok = _parse_number(buf, pos, n, p10)
            if not ok:
                return r, start
            out[r, c] = v
        while pos < n and (buf[pos] == 32 or buf[pos] == 9 or buf[pos] == 13):
            pos += 1
        if pos < n:
            if buf[pos] != 10:
                return r, start
            pos += 1
        r += 1
    return r, n


def rows(buf, pos, out, r):
    """``_rows_kernel`` with the powers of ten; marks the kernel as loaded."""
    got = _rows_kernel(buf, pos, out, r, P10)
    _jit.loaded("bvh")
    return got
