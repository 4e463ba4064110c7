"""ASF/AMC reading and writing on real files, their quirks, and bad input."""
from __future__ import annotations

import numpy as np
import pytest

import mocapviewer as mv
from mocapviewer.io.amc import format_amc, read_amc, write_amc
from mocapviewer.io.asf import format_asf, parse_asf, read_asf
from mocapviewer.io.atomic import OverwriteError

from conftest import ASSETS, DATA, HAVE_SHARED, SHARED, needs_shared, shared_pairs

LOCAL = [(ASSETS / "07.asf", ASSETS / "07_01.amc"), (ASSETS / "07.asf", ASSETS / "07_02.amc"),
         (ASSETS / "09.asf", ASSETS / "09_01.amc"), (ASSETS / "137.asf", ASSETS / "137_16.amc"),
         (ASSETS / "07.asf", DATA / "07_12.amc"), (DATA / "HDM_mm.asf", DATA / "HDM_mm_sneak2StepsLStart_011_120.amc"),
         (DATA / "endorphin" / "skeleton.asf", DATA / "endorphin" / "walking.amc"),
         (ASSETS / "07.asf", DATA / "odd" / "07_02_missing_bones.amc"), (ASSETS / "07.asf", DATA / "odd" / "zeros.amc")]


def _same_skeleton(a, b):
    assert a.joint_names == b.joint_names
    assert list(a.parents) == list(b.parents)
    for ja, jb in zip(a.joints, b.joints):
        assert ja.dofs == jb.dofs
        assert ja.axis_order == jb.axis_order
        np.testing.assert_array_equal(ja.direction, jb.direction)
        assert ja.length == jb.length
        np.testing.assert_array_equal(ja.axis, jb.axis)
        np.testing.assert_array_equal(ja.limits, jb.limits)
    assert a.units == b.units


def _round_trip(asf, amc, tmp_path):
    m = mv.load(asf, amc)
    asf2, amc2 = tmp_path / "rt.asf", tmp_path / "rt.amc"
    asf2.write_text(format_asf(m.skeleton))
    write_amc(m.skeleton, m.channels, amc2)
    m2 = mv.load(asf2, amc2)
    _same_skeleton(m.skeleton, m2.skeleton)
    np.testing.assert_array_equal(m2.channels, m.channels)  # bit-exact: shortest repr round-trips
    np.testing.assert_allclose(m2.global_positions(), m.global_positions(), atol=1e-12)


@pytest.mark.parametrize("asf,amc", LOCAL, ids=lambda p: p.name)
def test_round_trip_local(asf, amc, tmp_path):
    _round_trip(asf, amc, tmp_path)


@needs_shared
@pytest.mark.parametrize("asf,amc", shared_pairs(), ids=lambda p: p.name)
def test_every_shared_file_loads_and_round_trips(asf, amc, tmp_path):
    m = mv.load(asf, amc)
    assert m.n_frames > 0 and np.isfinite(m.channels).all()
    _round_trip(asf, amc, tmp_path)


@needs_shared
def test_every_shared_asf_loads():
    for asf in SHARED.rglob("*.asf"):
        sk, _ = read_asf(asf)
        assert sk.n_joints >= 2


def test_frame_counts_and_quirks():
    assert mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc").n_frames == 316
    m = mv.load(ASSETS / "07.asf", DATA / "07_12.amc")  # last frame lacks ltoes
    assert m.n_frames == 245
    c = m.skeleton.channel_index("ltoes", "rx")
    assert m.channels[-1, c] == m.channels[-2, c]
    assert any("frame 244" in str(w) and "ltoes" in str(w) for w in m.warnings)
    m = mv.load(ASSETS / "07.asf", DATA / "odd" / "07_02_missing_bones.amc")
    assert any("lfingers" in str(w) for w in m.warnings)
    m = mv.load(DATA / "HDM_mm.asf", DATA / "HDM_mm_sneak2StepsLStart_011_120.amc")  # mixed CRLF/LF
    assert m.n_frames == 219 and not m.warnings
    m = mv.load(DATA / "endorphin" / "skeleton.asf", DATA / "endorphin" / "walking.amc")  # alphabetical bones
    assert m.n_frames == 1741 and m.skeleton.n_joints == 34
    assert abs(m.skeleton.metres_per_unit - 1.0) < 1e-12  # endorphin writes metres


def test_fast_and_slow_paths_agree(tmp_path):
    """Shuffling bone lines forces the exact line-by-line reader; it must give the same array."""
    skel, _ = read_asf(ASSETS / "07.asf")
    fast, _ = read_amc(ASSETS / "07_01.amc", skel)
    lines = (ASSETS / "07_01.amc").read_text().splitlines()
    out, block = [], []
    rng = np.random.default_rng(0)
    for ln in lines:
        if ln.strip().isdigit():
            rng.shuffle(block); out += block; block = []
            out.append(ln)
        elif ln[:1].isalpha():
            block.append(ln)
        else:
            out.append(ln)
    rng.shuffle(block); out += block
    p = tmp_path / "shuffled.amc"
    p.write_text("\r\n".join(out) + "\r\n")
    slow, _ = read_amc(p, skel)
    np.testing.assert_array_equal(slow, fast)


@pytest.mark.parametrize("split", [False, True], ids=["whole", "pieces"])
@pytest.mark.parametrize("asf,amc", LOCAL, ids=lambda p: p.name)
def test_compiled_numpy_and_exact_readers_agree(asf, amc, split, monkeypatch):
    """The three AMC readers give bit-identical channels (the compiled one also when it cuts
    the body into pieces at frame lines, as it does for long files on several cores)."""
    from mocapviewer.core import _jit
    from mocapviewer.io import amc as amc_mod
    from mocapviewer.io.errors import read_text
    if split:
        monkeypatch.setattr(_jit, "MIN_SPLIT", 7)
        monkeypatch.setattr(_jit, "cores", lambda: 3)
    skel, _ = read_asf(asf)
    data, text = read_text(amc)
    start, hl, rad, w = amc_mod._header(str(amc), text, skel)
    exact, _ = amc_mod._slow(str(amc), text, hl, skel, rad, list(w))
    for fn in (amc_mod._fast_jit, amc_mod._fast):
        got = fn(data, start, skel, rad)
        if got is not None:  # irregular files are left to the exact reader
            np.testing.assert_array_equal(got, exact)
    assert amc_mod._fast_jit(data, start, skel, rad) is not None or amc.name in (
        "07_12.amc", "07_02_missing_bones.amc", "walking.amc")


@pytest.mark.parametrize("jit", ["0", "1"])
def test_a_frame_number_is_whole_digits_whichever_reader_runs(tmp_path, jit, monkeypatch):
    """'1.0' as a frame number loaded with the numpy reader (it parsed the line as a number)
    and failed with the compiled and exact ones: refused by all, the same line named."""
    monkeypatch.setenv("MOCAPVIEWER_JIT", jit)
    p = tmp_path / "f.amc"
    p.write_text((ASSETS / "07_01.amc").read_text().replace("\n1\n", "\n1.0\n", 1))
    with pytest.raises(mv.ParseError, match="found '1.0'") as ei:
        mv.load(ASSETS / "07.asf", p)
    assert ei.value.line == 4


@pytest.mark.parametrize("split", [False, True], ids=["whole", "pieces"])
def test_crlf_bytes_are_read_as_they_are(tmp_path, split, monkeypatch):
    """A \\r\\n take is parsed without a normalised copy (6 ms on 135_06) by every reader, with
    the channels of its \\n twin; a lone \\r still ends a line, in the header too."""
    from mocapviewer.core import _jit
    from mocapviewer.io import amc as amc_mod
    from mocapviewer.io.errors import ParseError, breaks_in_place, read_text
    if split:
        monkeypatch.setattr(_jit, "MIN_SPLIT", 7)
        monkeypatch.setattr(_jit, "cores", lambda: 3)
    skel, _ = read_asf(ASSETS / "07.asf")
    lf, _ = read_amc(ASSETS / "07_01.amc", skel)
    raw = (ASSETS / "07_01.amc").read_bytes().replace(b"\r\n", b"\n").replace(b"\n", b"\r\n")
    p = tmp_path / "crlf.amc"
    p.write_bytes(raw)
    data, _ = read_text(p, decode=False, normalize=False)
    assert data == raw and len(breaks_in_place(raw)) == len(raw)
    start, hl, rad, w = amc_mod._header(str(p), breaks_in_place(data).decode("latin-1"), skel)
    assert not w and data[start:start + 3] == b"1\r\n"
    exact, _ = amc_mod._slow(str(p), data.decode("latin-1"), hl, skel, rad, [])
    for got in (amc_mod._fast_jit(data, start, skel, rad), amc_mod._fast(data, start, skel, rad), exact,
                read_amc(p, skel)[0]):
        np.testing.assert_array_equal(got, lf)
    # lone \r: one splitting a bone line in two (the numpy reader must not read it as a blank),
    # and the header's line ends (":RADIANS" on its own line)
    body = raw[raw.index(b"\r\n1\r\n") + 2:]
    lone = b":FULLY-SPECIFIED\r:RADIANS\r" + body.replace(b"\r\nlfemur", b"\rlfemur", 1)
    assert amc_mod._fast(lone, 0, skel, False) is None
    q = tmp_path / "lone.amc"
    q.write_bytes(lone)
    got, w = read_amc(q, skel)
    assert not w
    rot = [i for i, (_, dof) in enumerate(skel.channel_names) if dof.startswith("r")]
    move = [i for i in range(skel.n_channels) if i not in rot]
    np.testing.assert_allclose(got[:, rot], np.degrees(lf[:, rot]))
    np.testing.assert_array_equal(got[:, move], lf[:, move])
    p.write_bytes(raw.replace(b"\r\nlfemur", b"\r\nlfemur x", 1))
    line = raw[:raw.index(b"lfemur")].count(b"\n") + 1
    with pytest.raises(ParseError) as err:
        read_amc(p, skel)
    assert f":{line}:" in str(err.value) and "\r" not in str(err.value)


def test_cmu_units():
    sk, _ = read_asf(ASSETS / "07.asf")
    assert sk.metres_per_unit == pytest.approx(0.0254 / 0.45)
    m = mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    h = m.global_positions(metres=True)[0, :, 1]
    assert 1.4 < h.max() - h.min() < 2.0  # a person, in metres


# ------------------------------------------------------------------ bad input
ASF_TEXT = (ASSETS / "07.asf").read_text()
AMC_HEAD = ":FULLY-SPECIFIED\n:DEGREES\n"


def _frame(root="root 1 2 3 4 5 6", extra=()):
    return "\n".join(["1", root] + list(extra)) + "\n"


@pytest.mark.parametrize("body,line,words", [
    (_frame(extra=["nosuchbone 1 2"]), 5, "unknown bone"),
    (_frame(extra=["lfemur 1 2"]), 5, "expected 3 values"),
    (_frame(extra=["lfemur 1 x 2"]), 5, "expected a number"),
    (_frame(extra=["lfemur 1 nan 2"]), 5, "finite"),
    (_frame(extra=["lfemur 1 inf 2"]), 5, "finite"),
    ("1\nroot 1 2 3 4 5 6\n3\nroot 1 2 3 4 5 6\n", 5, "expected frame number 2"),
    ("lfemur 1 2 3\n", 3, "frame number"),
    ("", 2, "no frames"),
    ("\u00b2\nroot 1 2 3 4 5 6\n", 3, "frame number"),  # a superscript two is not a frame number
    (_frame(extra=["lfemur 1 2_5 3"]), 5, "expected a number"),  # float() would take 2_5
    (_frame(extra=["abc", "root 1 2 3 4 5 6"]), 5, "or frame number 2"),  # a garbled frame number
])
def test_amc_errors_name_file_line_and_expectation(tmp_path, body, line, words):
    skel, _ = parse_asf(ASF_TEXT, "07.asf")
    p = tmp_path / "bad.amc"
    p.write_text(AMC_HEAD + body, encoding="latin-1")
    with pytest.raises(mv.ParseError) as ei:
        read_amc(p, skel)
    e = ei.value
    assert e.path == str(p) and e.line == line and words in e.message, str(e)


def test_empty_and_binary_files(tmp_path):
    skel, _ = parse_asf(ASF_TEXT, "07.asf")
    (tmp_path / "empty.amc").write_bytes(b"")
    (tmp_path / "bin.amc").write_bytes(b":DEGREES\n1\nroot \x00\x01\x02\n")
    for name, words in (("empty.amc", "empty"), ("bin.amc", "binary")):
        with pytest.raises(mv.ParseError, match=words):
            read_amc(tmp_path / name, skel)
    with pytest.raises(mv.ParseError, match="empty"):
        read_asf(tmp_path / "empty.amc")


def _asf_with(old, new):
    assert old in ASF_TEXT
    return ASF_TEXT.replace(old, new, 1)


@pytest.mark.parametrize("text,words", [
    (_asf_with(":hierarchy", ":nothing"), "missing section :hierarchy"),
    (ASF_TEXT.split(":bonedata")[0], "missing section :bonedata"),
    (_asf_with("    lfemur ltibia", "    lfemur ltibia\n    ltibia lfemur"), "two parents"),
    (_asf_with("    root lhipjoint rhipjoint lowerback", "    root rhipjoint lowerback\n    ltibia lhipjoint"), "cycle"),
    (_asf_with("    lfemur ltibia", "    lfemur ltibiaX"), "unknown bone"),
    (_asf_with("length 6.92462", "length six"), "expected a number"),
    (_asf_with("dof rx ry rz", "dof rx ry qq"), "expected dofs"),
    (_asf_with("limits (-160.0 20.0)", "limits (-160.0 20.0 3)"), "limit pair"),
    (_asf_with("direction 0.34202 -0.939693 0", "direction 0.34202 -0.939693"), "expected 3 numbers"),
    # a field twice (the last one took the first's place silently; a second dof line left
    # three limits on one dof, and band_gain failed inside), a limit pair past the dofs
    (_asf_with("           (-60.0 70.0)\n  end", "           (-60.0 70.0)\n    dof rz\n  end"), "a second 'dof' line"),
    (_asf_with("length 6.92462", "length 6.92462\n     length 7"), "a second 'length' line"),
    (_asf_with("           (-60.0 70.0)\n  end", "           (-60.0 70.0)\n           (-1 1)\n  end"),
     "more limits than dofs"),
])
def test_asf_errors(text, words):
    with pytest.raises(mv.ParseError) as ei:
        parse_asf(text, "x.asf")
    assert words in str(ei.value) and ei.value.path == "x.asf"


def test_asf_limits_inf_and_several_children():
    sk, _ = read_asf(DATA / "endorphin" / "skeleton.asf")
    assert np.isinf(sk.limits_array()).any()
    assert len(sk.children(0)) == 3


def test_asf_sections_in_any_order():
    head, rest = ASF_TEXT.split(":root", 1)
    root, rest2 = rest.split(":bonedata", 1)
    bones, hier = rest2.split(":hierarchy", 1)
    text = head + ":hierarchy" + hier + ":bonedata" + bones + ":root" + root
    a, _ = parse_asf(text, "reordered.asf")
    b, _ = parse_asf(ASF_TEXT, "07.asf")
    _same_skeleton(a, b)


def test_root_order_any_permutation(tmp_path):
    text = _asf_with("order TX TY TZ RX RY RZ", "order RZ TX RY TY RX TZ")
    sk, _ = parse_asf(text, "perm.asf")
    ref_sk, _ = parse_asf(ASF_TEXT, "07.asf")
    ref, _ = read_amc(ASSETS / "07_01.amc", ref_sk)
    # rewrite the root lines in the permuted order
    perm = [5, 0, 4, 1, 3, 2]  # rz tx ry ty rx tz taken from tx ty tz rx ry rz
    lines = []
    for ln in (ASSETS / "07_01.amc").read_text().splitlines():
        if ln.startswith("root "):
            v = ln.split()[1:]
            ln = "root " + " ".join(v[k] for k in perm)
        lines.append(ln)
    p = tmp_path / "perm.amc"
    p.write_text("\n".join(lines) + "\n")
    m = mv.Motion(sk, read_amc(p, sk)[0])
    m_ref = mv.Motion(ref_sk, ref)
    np.testing.assert_allclose(m.global_positions(), m_ref.global_positions(), atol=1e-12)


def test_writes_are_atomic_and_never_replace_sources(tmp_path):
    m = mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    src = tmp_path / "src.amc"
    src.write_bytes((ASSETS / "07_01.amc").read_bytes())
    before = src.read_bytes()
    with pytest.raises(OverwriteError):
        write_amc(m.skeleton, m.channels, src, protect=(str(src),))
    assert src.read_bytes() == before
    write_amc(m.skeleton, m.channels, src, protect=(str(src),), overwrite_source=True)
    assert src.read_bytes() != before
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_a_read_only_file_is_not_replaced_unless_asked(tmp_path):
    """The rename of an atomic write would replace a read-only file (as root too): refused, the
    file kept, unless asked; a writable file is replaced as before."""
    m = mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    ro = tmp_path / "ro.amc"
    ro.write_text("kept\n")
    ro.chmod(0o444)
    with pytest.raises(OverwriteError, match="read-only"):
        write_amc(m.skeleton, m.channels, ro)
    assert ro.read_text() == "kept\n" and oct(ro.stat().st_mode & 0o777) == "0o444"
    write_amc(m.skeleton, m.channels, ro, overwrite_source=True)  # asked: replaced, still read-only
    assert ro.read_text() != "kept\n" and oct(ro.stat().st_mode & 0o777) == "0o444"
    rw = tmp_path / "rw.amc"
    rw.write_text("old\n")
    write_amc(m.skeleton, m.channels, rw)
    assert rw.read_text() != "old\n"
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_format_amc_prints_enough_digits():
    m = mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    ch = m.channels + np.pi * 1e-7  # values with many significant digits
    text = format_amc(m.skeleton, ch)
    assert repr(float(ch[0, 0])) in text


def test_bones_in_any_order():
    """Bones listed children-first in :bonedata give the same skeleton (joints sorted topologically)."""
    head, rest = ASF_TEXT.split(":bonedata", 1)
    bones, hier = rest.split(":hierarchy", 1)
    blocks = ["  begin" + b for b in bones.split("  begin")[1:]]
    text = head + ":bonedata\n" + "".join(reversed(blocks)) + ":hierarchy" + hier
    a, _ = parse_asf(text, "reversed.asf")
    b, _ = parse_asf(ASF_TEXT, "07.asf")
    assert all(0 <= j.parent < i for i, j in enumerate(a.joints) if i)
    assert sorted(a.joint_names) == sorted(b.joint_names)
    ma = mv.Motion(a, read_amc(ASSETS / "07_01.amc", a)[0])
    mb = mv.Motion(b, read_amc(ASSETS / "07_01.amc", b)[0])
    pa, pb = ma.global_positions(), mb.global_positions()
    for n in b.joint_names:
        np.testing.assert_allclose(pa[:, a.index(n)], pb[:, b.index(n)], atol=1e-12)


def test_written_files_get_ordinary_permissions(tmp_path):
    import os
    m = mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    out = tmp_path / "o.amc"
    write_amc(m.skeleton, m.channels, out)
    umask = os.umask(0)
    os.umask(umask)
    assert os.stat(out).st_mode & 0o777 == 0o666 & ~umask
    os.chmod(out, 0o640)
    write_amc(m.skeleton, m.channels, out)
    assert os.stat(out).st_mode & 0o777 == 0o640


def test_asf_limits_that_run_high_to_low_are_read_the_right_way_round_with_a_warning():
    """A hand-edited ``limits (20 -160)``: read as (-160 20), with a warning naming the line
    of that pair."""
    from mocapviewer.io.asf import parse_asf
    text = (ASSETS / "07.asf").read_text()
    old = "limits (-160.0 20.0)"
    i = text.index(old)
    sk, warns = parse_asf(text[:i] + "limits (20.0 -160.0)" + text[i + len(old):], "x.asf")
    j = sk.joints[sk.index("lfemur")]
    assert list(j.limits[0]) == [-160, 20]
    assert any("x.asf:32:" in str(w) and "lfemur rx" in str(w) and "high to low" in str(w) for w in warns), warns
    # a pair on a continuation line is named at its own line
    old = "(-70.0 70.0)"
    k = text.index(old, i)  # lfemur's ry pair, on the next line
    sk, warns = parse_asf(text[:k] + "(70.0 -70.0)" + text[k + len(old):], "x.asf")
    line = text[:k].count("\n") + 1
    assert any(f"x.asf:{line}:" in str(w) and "lfemur ry" in str(w) for w in warns), (line, warns)


@pytest.mark.parametrize("asf_there", ["no", "yes", "read-only", "a link to nothing"])
def test_a_failed_amc_write_leaves_the_asf_beside_it_as_it_was(tmp_path, monkeypatch, asf_there):
    """A pair write whose AMC fails (a full disk) puts back the ASF it replaced (a read-only
    one too, replaced as asked), or takes away the one it made (through a link to nothing, the
    link stays): the old AMC loaded silently on the new skeleton (07_01 on 09.asf)."""
    import os
    import shutil
    import stat
    from mocapviewer.io import loader
    out_amc = tmp_path / "out.amc"
    if asf_there in ("yes", "read-only"):
        shutil.copy(ASSETS / "07.asf", tmp_path / "out.asf")
        shutil.copy(ASSETS / "07_01.amc", out_amc)
        if asf_there == "read-only":
            (tmp_path / "out.asf").chmod(0o444)
    elif asf_there == "a link to nothing":
        os.symlink(tmp_path / "elsewhere.asf", tmp_path / "out.asf")
    before = {p.name: (p.read_bytes() if p.exists() else os.readlink(p), stat.S_IMODE(os.lstat(p).st_mode))
              for p in tmp_path.iterdir()}
    m = mv.load(ASSETS / "09.asf", ASSETS / "09_01.amc")

    def full(*a, **k):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(loader, "write_amc", full)
    with pytest.raises(OSError, match="No space left"):
        loader.write_asf_amc(m.skeleton, m.channels, str(out_amc), overwrite=True)
    assert {p.name: (p.read_bytes() if p.exists() else os.readlink(p), stat.S_IMODE(os.lstat(p).st_mode))
            for p in tmp_path.iterdir()} == before


def test_an_amc_read_on_another_subject_s_asf_found_beside_it_says_so(tmp_path):
    """02_01.amc with only 12.asf beside it loads (the folder's one ASF) but says that the
    skeleton is another subject's by its name (its joints 12 cm off, silently); its own
    subject's ASF, an ASF named otherwise (a user's folder) or one given among several say
    nothing."""
    import shutil
    from mocapviewer.io.loader import asf_beside, load
    one = tmp_path / "one"
    one.mkdir()
    shutil.copy(ASSETS / "07.asf", one / "12.asf")
    shutil.copy(ASSETS / "07_01.amc", one / "02_01.amc")
    m = load(asf_beside(str(one / "02_01.amc"))[0], one / "02_01.amc")
    said = [str(w) for w in m.warnings if "another subject" in str(w)]
    assert len(said) == 1 and "12.asf" in said[0] and "02.asf" in said[0], m.warnings
    mine = tmp_path / "mine"
    mine.mkdir()
    shutil.copy(ASSETS / "07.asf", mine / "actor.asf")
    shutil.copy(ASSETS / "07_01.amc", mine / "walk_01.amc")
    assert not load(asf_beside(str(mine / "walk_01.amc"))[0], mine / "walk_01.amc").warnings
    assert not load(ASSETS / "07.asf", ASSETS / "07_01.amc").warnings
    assert not [w for w in load(ASSETS / "137.asf", ASSETS / "07_01.amc").warnings if "another subject" in str(w)]
