"""Property tests for the BVH reader: mutated files either load or raise ParseError naming the
file and a line; nothing else escapes, nothing hangs; what loads is well-formed, goes through
the model, and writes back the numbers it read."""
from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import mocapviewer as mv
from mocapviewer.io.bvh import format_bvh, load_bvh, read_bvh

from conftest import DATA
from test_bvh import HAND, same_file
from test_fuzz import _check_error, mutated

MIXAMO = b"\n".join((DATA / "bvh" / "mixamo.bvh").read_bytes().split(b"\n")[:-8]) + b"\n"  # 3 frames
SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


def _load_or_error(p):
    try:
        m = load_bvh(p)
    except mv.ParseError as e:
        _check_error(e, p)
        return
    b = read_bvh(p)
    assert m.n_frames == b.data.shape[0] >= 1 and np.isfinite(m.channels).all() and m.fps > 0
    assert np.isfinite(m.global_positions()).all()
    out = p.with_name("back.bvh")
    out.write_text(format_bvh(m))
    same_file(b, read_bvh(out))


@settings(max_examples=150, **SETTINGS)
@given(data=mutated(HAND.encode()))
def test_mutated_hand_file(tmp_path, data):
    p = tmp_path / "m.bvh"
    p.write_bytes(data)
    _load_or_error(p)


@settings(max_examples=100, **SETTINGS)
@given(data=mutated(MIXAMO))
def test_mutated_mixamo_file(tmp_path, data):
    p = tmp_path / "m.bvh"
    p.write_bytes(data)
    _load_or_error(p)


HEAD, ROWS = MIXAMO.split(b"Frame Time: 0.0333333\n")


@settings(max_examples=100, **SETTINGS)
@given(data=mutated(ROWS))
def test_mutated_rows(tmp_path, data):
    """Mutations of the MOTION rows only (the header intact): the kernel and the exact reader."""
    p = tmp_path / "m.bvh"
    p.write_bytes(HEAD + b"Frame Time: 0.0333333\n" + data)
    _load_or_error(p)


@settings(max_examples=60, **SETTINGS)
@given(text=st.text(max_size=300))
def test_random_text(tmp_path, text):
    p = tmp_path / "r.bvh"
    p.write_text(text, encoding="utf-8")
    try:
        load_bvh(p)
    except mv.ParseError as e:
        _check_error(e, p)


def _read_both(p):
    """(channels, warnings) or the error's text, by the reader as it is and with its plain-rows
    path switched off (the exact reader alone)."""
    from mocapviewer.io import bvh
    out = []
    for plain in (bvh._plain_rows, lambda rows, width: None):
        keep, bvh._plain_rows = bvh._plain_rows, plain
        try:
            m = load_bvh(p)
            out.append((m.channels, [str(w) for w in m.warnings]))
        except mv.ParseError as e:
            out.append(str(e))
        finally:
            bvh._plain_rows = keep
    return out


@settings(max_examples=200, **SETTINGS)
@given(data=mutated(HAND.encode()))
def test_the_plain_rows_read_as_the_exact_reader_reads_them(tmp_path, data):
    """Mutated MOTION rows: the plain-rows path (whole lines, one float() a value) gives the
    exact reader's values and warnings, or leaves the file to it (its errors unchanged)."""
    p = tmp_path / "m.bvh"
    p.write_bytes(HEAD + b"Frame Time: 0.0333333\n" + data)
    fast, exact = _read_both(p)
    if isinstance(exact, str) or isinstance(fast, str):
        assert fast == exact
    else:
        assert np.array_equal(fast[0], exact[0]) and fast[1] == exact[1]
