"""Property tests: mutated real files either load or raise ParseError naming the file and a
line; nothing else escapes, nothing hangs, and what loads is well-formed."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import mocapviewer as mv
from mocapviewer.io.amc import read_amc
from mocapviewer.console.registry import ALIASES, COMMANDS
from mocapviewer.io.asf import parse_asf, read_asf

from conftest import ASSETS

SKEL, _ = read_asf(ASSETS / "07.asf")
AMC_BYTES = b"\n".join((ASSETS / "07_01.amc").read_bytes().split(b"\n")[:3 + 30 * 12]) + b"\n"  # 12 frames
ASF_BYTES = (ASSETS / "07.asf").read_bytes()
COMMAND_NAMES = sorted(COMMANDS) + sorted(ALIASES)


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


def _outcome(path, skel):
    try:
        ch, w = read_amc(path, skel)
        return ch.tobytes(), [(x.line, x.message) for x in w]
    except mv.ParseError as e:
        return e.line, e.message


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(data=mutated(AMC_BYTES), nl=st.sampled_from([b"\r\n", b"\r"]))
def test_line_ends_never_change_what_an_amc_says(tmp_path, data, nl):
    """One line model: \n, \r\n or \r, the same channels, warnings and error lines."""
    from hypothesis import assume
    assume(b"\r" not in data)
    a, b = tmp_path / "lf.amc", tmp_path / "other.amc"
    a.write_bytes(data)
    b.write_bytes(data.replace(b"\n", nl))
    assert _outcome(a, SKEL) == _outcome(b, SKEL)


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


# ------------------------------------------------------------------ the console runner
def test_line_splitting_matches_shlex():
    """io/cmdline.py splits as shlex.split(posix=True) does, in linear time."""
    import shlex
    from mocapviewer.io.cmdline import LineError, split_words, strip_comment

    @settings(max_examples=400, deadline=None)
    @given(st.text(alphabet=st.sampled_from(list(" \t\r\n'\"\\#ab\u00e9\x85")), max_size=16))
    def check(line):
        try:
            want = shlex.split(strip_comment(line), comments=False, posix=True)
        except ValueError as exc:
            with pytest.raises(LineError, match=str(exc)):
                split_words(line)
            return
        assert split_words(line) == want
    check()


_SLOW = {"graph_walk", "graph_follow_path", "build_graph"}  # seconds of synthesis per call: not for fuzzing
_WORDS = ["07_01.amc", "m", "root", "lfemur", "lfemur.rx", "rx", "ALL", "all", "left_leg", "left_heel", "on", "off",
          "auto", "knee", "threshold", "fft", "autocorr", "duration", "speed", "follow", "carry", "overwrite", "as",
          "seed", "cm", "inch", "x.amc", "x.bvh", "x.avg", "x.mvproj", "0-3", "6-8", "1,2", "1-99999999999",
          "\udc80", "a\nb", "", "'", "\"", "\\", "#", "\x85", "\u2028", "\x0b", "1_0", "\u0663", "0x10", "1e5"]
_NUMBERS = st.one_of(st.integers(-10**12, 10**12).map(str),
                     st.floats(allow_nan=True, allow_infinity=True).map(repr),
                     st.sampled_from(["0", "1", "-1", "2", "5", "0.5", "1e308", "-1e308", "1e-320", "10000", "0.1"]))
EXAMPLES = sorted({tuple("m" if w.endswith(".amc") else w for w in c.example.split())
                   for c in COMMANDS.values() if c.example and c.name not in _SLOW and len(c.example.split()) > 1})
_ARG = st.one_of(st.sampled_from(_WORDS), _NUMBERS, _NUMBERS, st.text(max_size=12))


@pytest.fixture(scope="module")
def fuzz_ctx(tmp_path_factory):
    from mocapviewer.console import Context
    from mocapviewer.store import MotionStore
    d = tmp_path_factory.mktemp("console_fuzz")
    (d / "m.amc").write_bytes(b"\n".join((ASSETS / "07_01.amc").read_bytes().split(b"\n")[:3 + 30 * 90]) + b"\n")
    ctx = Context(MotionStore(), cwd=str(d))
    return ctx, f"load {ASSETS / '07.asf'} {d / 'm.amc'} as m"


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.function_scoped_fixture])
@given(name=st.one_of(st.sampled_from(sorted(set(COMMAND_NAMES) - _SLOW)), st.text(max_size=8)),
       first=st.one_of(st.just("m"), _ARG), args=st.lists(_ARG, max_size=4), typed=st.booleans(),
       raw=st.text(max_size=40), example=st.sampled_from(EXAMPLES), at=st.integers(1, 7), repl=_ARG)
def test_console_answers_every_line_with_ok_or_a_one_line_error(fuzz_ctx, name, first, args, typed, raw, example,
                                                               at, repl):
    """Random command lines (typed text, argument lists, noise): each answer is an ``ok``
    object or an error of one line (then at most a ``usage:`` line), never an internal error,
    and its JSON has no Infinity or NaN."""
    import json
    import shlex
    from mocapviewer.console import run_line
    from mocapviewer.console.registry import run_argv
    ctx, load = fuzz_ctx
    if "m" not in ctx.store.motions:
        assert run_line(ctx, load)["ok"]
    args = [first, *args]
    words = [w for w in example if w]
    if at < len(words):
        words[at] = repl  # a command's own example with one word changed (or as it is)
    answers = [run_argv(ctx, [name, *args]), run_line(ctx, raw), run_argv(ctx, words)]
    if typed:
        answers.append(run_line(ctx, shlex.join([name, *args]).replace("\udc80", "x")))
    for res in answers:
        assert set(res) >= {"command", "ok"} and "\n" not in res["command"]
        if res["ok"]:
            assert "result" in res and isinstance(res["text"], str)
            res["text"].encode("utf-8")
        else:
            first, *rest = res["error"].split("\n")
            assert first and "internal error" not in first, res
            assert len(rest) <= 1 and all(r.startswith("usage: ") for r in rest), res
            assert len(first) <= 700
        json.dumps(res, allow_nan=False)
