"""Property tests: mutated real files either load or raise ParseError naming the file and a
line; nothing else escapes, nothing hangs, and what loads is well-formed."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import mocapviewer as mv
from mocapviewer.io.amc import read_amc
from mocapviewer.io.asf import parse_asf, read_asf

from conftest import ASSETS

SKEL, _ = read_asf(ASSETS / "07.asf")
AMC_BYTES = b"\n".join((ASSETS / "07_01.amc").read_bytes().split(b"\n")[:3 + 30 * 12]) + b"\n"  # 12 frames
ASF_BYTES = (ASSETS / "07.asf").read_bytes()


@st.composite
def mutated(draw, data: bytes):
    lines = data.split(b"\n")
    ops = draw(st.lists(st.sampled_from(["truncate", "delete", "duplicate", "flip", "junk", "swap"]), min_size=1, max_size=4))
    for op in ops:
        if not lines:
            break
        i = draw(st.integers(0, len(lines) - 1))
        if op == "truncate":
            blob = b"\n".join(lines)
            cut = draw(st.integers(0, len(blob)))
            lines = blob[:cut].split(b"\n")
        elif op == "delete":
            del lines[i]
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "flip":
            ln = bytearray(lines[i])
            if ln:
                k = draw(st.integers(0, len(ln) - 1))
                ln[k] = draw(st.integers(0, 255))
                lines[i] = bytes(ln)
        elif op == "junk":
            lines.insert(i, draw(st.binary(min_size=1, max_size=20)))
        elif op == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
    return b"\n".join(lines)


def _check_error(e: mv.ParseError, path):
    assert e.path == str(path)
    assert e.message
    assert e.line is None or e.line >= 1


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(data=mutated(AMC_BYTES))
def test_mutated_amc(tmp_path, data):
    p = tmp_path / "m.amc"
    p.write_bytes(data)
    try:
        ch, warnings = read_amc(p, SKEL)
    except mv.ParseError as e:
        _check_error(e, p)
        return
    assert ch.ndim == 2 and ch.shape[1] == SKEL.n_channels and ch.shape[0] >= 1
    assert np.isfinite(ch).all()


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(data=mutated(ASF_BYTES))
def test_mutated_asf(tmp_path, data):
    p = tmp_path / "m.asf"
    p.write_bytes(data)
    try:
        sk, _ = read_asf(p)
    except mv.ParseError as e:
        _check_error(e, p)
        return
    assert sk.n_joints >= 1
    assert all(0 <= j.parent < i for i, j in enumerate(sk.joints) if i)


@settings(max_examples=60, deadline=None)
@given(text=st.text(max_size=300))
def test_random_text_asf(text):
    try:
        parse_asf(text, "r.asf")
    except mv.ParseError as e:
        assert e.path == "r.asf"


def test_loaded_mutation_keeps_values():
    """A deleted bone line is filled from the previous frame (with a warning), not zeroed."""
    lines = AMC_BYTES.split(b"\n")
    k = next(i for i, ln in enumerate(lines) if ln.startswith(b"lfemur") and i > 40)
    del lines[k]
    import tempfile, os
    with tempfile.TemporaryDirectory() as d:
        p = os.path.join(d, "x.amc")
        open(p, "wb").write(b"\n".join(lines))
        ch, w = read_amc(p, SKEL)
        full, _ = read_amc(ASSETS / "07_01.amc", SKEL)
    c = SKEL.channel_index("lfemur", "rx")
    f = next(i for i in range(1, 12) if ch[i, c] != full[i, c])
    assert ch[f, c] == ch[f - 1, c] and w
