"""What a hostile or unlucky input does (issue #19), kept as regression tests: every case the
fuzzing found, and the limits that now hold (the GUI's cases are in test_hostile_gui.py)."""
from __future__ import annotations

import io
import json
import os
import selectors
import shutil
import socket
import threading
import time

import numpy as np
import pytest

import mocapviewer as mv
from mocapviewer import cli
from mocapviewer.console import Context, run_line, run_script
from mocapviewer.console.registry import COMMANDS, command, jsonable, run_argv
from mocapviewer.io.amc import read_amc
from mocapviewer.io.asf import parse_asf, read_asf
from mocapviewer.io.bvh import format_bvh, read_bvh
from mocapviewer.io.errors import ParseError
from mocapviewer.store import MotionStore

from conftest import ASSETS

A07, M0701 = str(ASSETS / "07.asf"), str(ASSETS / "07_01.amc")
SKEL, _ = read_asf(A07)
AMC_LINES = (ASSETS / "07_01.amc").read_bytes().split(b"\n")[:3 + 30 * 6]  # the header and 6 frames
AMC6 = b"\n".join(AMC_LINES) + b"\n"
FAST = 1.0  # seconds: "bounded" work answers within this


@pytest.fixture
def ctx():
    c = Context(MotionStore())
    assert run_line(c, f"load {A07} {M0701}")["ok"]
    return c


def one_line_error(res) -> str:
    """The answer's error: one line, then at most a ``usage: ...`` line."""
    assert not res["ok"], res
    first, *rest = res["error"].split("\n")
    assert first and len(rest) <= 1 and all(r.startswith("usage: ") for r in rest), res["error"]
    return first


def write(tmp_path, name, data: bytes):
    p = tmp_path / name
    p.write_bytes(data)
    return p


# ------------------------------------------------------------------ one line model
@pytest.mark.parametrize("nl", [b"\n", b"\r\n", b"\r"], ids=["LF", "CRLF", "CR"])
def test_every_reader_counts_lines_the_same(tmp_path, nl):
    """\\n, \\r\\n and a lone \\r end a line, with the same line numbers in the ASF, AMC and BVH
    readers (a CR-only AMC was refused, "no frames", although a CR-only ASF loaded)."""
    amc = write(tmp_path, "m.amc", AMC6.replace(b"\n", nl))
    ch, _ = read_amc(amc, SKEL)
    assert ch.shape == (6, SKEL.n_channels)
    lines = list(AMC_LINES)
    lines[40] = b"lfemur 1 2"  # a bone line short of a value, in the middle
    with pytest.raises(ParseError) as e:
        read_amc(write(tmp_path, "bad.amc", nl.join(lines) + nl), SKEL)
    assert e.value.line == 41
    asf = (ASSETS / "07.asf").read_bytes().replace(b"\r\n", b"\n")  # (the file has CRLF line ends)
    sk, _ = read_asf(write(tmp_path, "s.asf", asf.replace(b"\n", nl)))
    assert sk.n_joints == SKEL.n_joints
    bad_asf = asf.replace(b"length 2.68184", b"length x", 1).replace(b"\n", nl)
    with pytest.raises(ParseError) as e:
        read_asf(write(tmp_path, "bad.asf", bad_asf))
    assert e.value.line == asf[:asf.index(b"length 2.68184")].count(b"\n") + 1
    bvh = format_bvh(mv.load(A07, M0701)).encode().replace(b"\n", nl)
    assert read_bvh(write(tmp_path, "m.bvh", bvh)).data.shape[0] == 316
    rows = bvh.split(nl)
    rows[-5] = b"1 2 x"
    with pytest.raises(ParseError) as e:
        read_bvh(write(tmp_path, "bad.bvh", nl.join(rows)))
    assert e.value.line == len(rows) - 4


@pytest.mark.parametrize("nl", [b"\n", b"\r\n", b"\r"], ids=["LF", "CRLF", "CR"])
def test_a_bvh_that_ends_inside_its_last_row_drops_it(tmp_path, nl):
    """A last row with all its values but no line end after it may have its last number cut
    ("0.18" of "0.1871"): dropped, with a warning naming its line, where ``Frames:`` counts more
    rows (the file was cut); ended, it is kept.  Where ``Frames:`` counts it, it is the last
    row of a file a writer ended with no line end: kept, with a warning (it lost that frame)."""
    text = format_bvh(mv.load(A07, M0701)).encode()
    rows = text.rstrip(b"\n").split(b"\n")
    whole = b"\n".join(rows).replace(b"\n", nl)
    b = read_bvh(write(tmp_path, "unended.bvh", whole))
    assert b.data.shape[0] == 316 and np.array_equal(b.data, read_bvh(write(tmp_path, "e.bvh", whole + nl)).data)
    assert any("no line end after the last row: kept" in str(w) and w.line == len(rows) for w in b.warnings)
    rows = rows[:-10]  # the file cut inside the last number of a row, Frames: 316
    cut = b" ".join(rows[-1].split()[:-1] + [rows[-1].split()[-1][:3]])
    data = b"\n".join(rows[:-1] + [cut]).replace(b"\n", nl)
    b = read_bvh(write(tmp_path, "cut.bvh", data))
    assert b.data.shape[0] == 305
    assert any("no line end after it" in str(w) and w.line == len(rows) for w in b.warnings), b.warnings
    assert read_bvh(write(tmp_path, "ended.bvh", data + nl)).data.shape[0] == 306
    assert read_bvh(write(tmp_path, "blank.bvh", data + b" ")).data.shape[0] == 306  # a blank ends the number
    long = b"\n".join(rows[:-1] + [rows[-1] + b" 1 2"]).replace(b"\n", nl)  # too many values: an error still
    with pytest.raises(ParseError, match="expected .* values"):
        read_bvh(write(tmp_path, "long.bvh", long))
    head = text[:text.index(b"Frames:")] + b"Frames: 2\nFrame Time: 0.0083333\n"
    with pytest.raises(ParseError, match="ends inside its only row"):  # nothing complete: an error
        read_bvh(write(tmp_path, "one.bvh", (head + cut).replace(b"\n", nl)))
    head = head.replace(b"Frames: 2", b"Frames: 1")  # ... unless Frames: counts it
    assert read_bvh(write(tmp_path, "one_counted.bvh", (head + cut).replace(b"\n", nl))).data.shape[0] == 1
    assert read_bvh(write(tmp_path, "one_ended.bvh", (head + cut + b"\n").replace(b"\n", nl))).data.shape[0] == 1


def test_a_byte_order_mark_is_no_text(tmp_path):
    """A UTF-8 byte-order mark at the start (a Windows editor's save) is skipped by the ASF and
    AMC readers as by the BVH one, with the same line numbers after it."""
    bom = b"\xef\xbb\xbf"
    asf = (ASSETS / "07.asf").read_bytes()
    sk, _ = read_asf(write(tmp_path, "s.asf", bom + asf))
    assert sk.n_joints == SKEL.n_joints
    ch, _ = read_amc(write(tmp_path, "m.amc", bom + AMC6), SKEL)
    assert ch.shape == (6, SKEL.n_channels)
    lines = list(AMC_LINES)
    lines[40] = b"lfemur 1 2"
    with pytest.raises(ParseError) as e:
        read_amc(write(tmp_path, "bad.amc", bom + b"\n".join(lines) + b"\n"), SKEL)
    assert e.value.line == 41
    m = mv.load(write(tmp_path, "b.asf", bom + asf), write(tmp_path, "b.amc", bom + (ASSETS / "07_01.amc").read_bytes()))
    assert np.array_equal(m.channels, mv.load(A07, M0701).channels)


def test_cr_cr_lf_and_other_separators(tmp_path):
    """CR-CR-LF is two line ends (a blank line between); \\x85, \\u2028, \\x0b, \\x0c are
    ordinary characters: in a comment they are ignored, between numbers they are not blanks
    (str.splitlines() split on them and shifted every line number after them)."""
    lines = list(AMC_LINES)
    lines[20] = b"lfemur 1 2"
    with pytest.raises(ParseError) as e:
        read_amc(write(tmp_path, "crcrlf.amc", b"\r\r\n".join(lines) + b"\r\r\n"), SKEL)
    assert e.value.line == 2 * 20 + 1 and "expected 3 values" in e.value.message
    odd = list(AMC_LINES)
    odd.insert(4, "# note \x85 \u2028 \x0b \x0c \x1c end".encode("utf-8"))
    odd.insert(2, b"# header comment \x85 and \x0c")
    ch, w = read_amc(write(tmp_path, "comments.amc", b"\n".join(odd) + b"\n"), SKEL)
    assert ch.shape[0] == 6 and not w
    vt = list(AMC_LINES)
    vt[5] = vt[5].replace(b" ", b"\x0b", 1)  # "bone\x0bvalue": one word, not two
    with pytest.raises(ParseError) as e:
        read_amc(write(tmp_path, "vt.amc", b"\n".join(vt) + b"\n"), SKEL)
    assert e.value.line == 6
    sk, _ = parse_asf((ASSETS / "07.asf").read_text().replace("# AST/ASF", "# AST\x85/ASF\u2028x"))
    assert sk.n_joints == SKEL.n_joints


def test_console_scripts_use_the_same_line_model(ctx):
    """\\x85 and \\u2028 inside a script line no longer split it; \\r ends a line as in the readers."""
    out, err = io.StringIO(), io.StringIO()
    rc = run_script("frame 10\nselect a\x85b\u2028c\n", store=ctx.store, out=out, err=err, keep_going=True)
    assert rc == 2 and err.getvalue().count("error:") == 1 and ":2: unknown motion" in err.getvalue()
    out, err = io.StringIO(), io.StringIO()
    assert run_script("frame 10\rframe 11\r\nframe 12", store=ctx.store, out=out, err=err) == 0
    assert [ln.split()[1] for ln in out.getvalue().splitlines()] == ["10", "11", "12"]
    out, err = io.StringIO(), io.StringIO()
    run_script("\r\n\rframe x", store=ctx.store, out=out, err=err)
    assert ":3: expected a whole number" in err.getvalue()


# ------------------------------------------------------------------ names are data
NAMES = ["07_marché.amc", "07 space.amc", "07_'quo\"te.amc", "07_new\nline.amc", os.fsdecode(b"07_\xe9t\xe9.amc")]


@pytest.mark.parametrize("name", NAMES, ids=["accent", "space", "quotes", "newline", "latin1-bytes"])
def test_cli_footplants_and_period_take_any_name(tmp_path, name, capsys):
    """``mocapviewer footplants 07.asf 07_marché.amc`` said "unknown motion '07_march\\u00e9.amc'"
    (json.dumps used as shell quoting); names with newlines failed too."""
    folder = os.fsencode(str(tmp_path))
    amc = os.fsdecode(os.path.join(folder, os.fsencode(name)))
    shutil.copy(M0701, amc)
    shutil.copy(A07, tmp_path / "07.asf")
    assert cli.main(["footplants", str(tmp_path / "07.asf"), amc, "--json"]) == 0
    plants = json.loads(capsys.readouterr().out)
    assert plants["frames"] == 316 and plants["left_heel"]
    assert cli.main(["period", amc, "--json"]) == 0  # the AMC alone: its subject's ASF beside it
    assert json.loads(capsys.readouterr().out)["period_frames"] > 0


@pytest.mark.parametrize("name", NAMES, ids=["accent", "space", "quotes", "newline", "latin1-bytes"])
def test_console_and_send_take_any_name(tmp_path, name):
    folder = os.fsencode(str(tmp_path))
    amc = os.fsdecode(os.path.join(folder, os.fsencode(name)))
    shutil.copy(M0701, amc)
    c = Context(MotionStore())
    r = run_argv(c, ["load", A07, amc])
    assert r["ok"], r
    shown = r["result"]["name"]
    assert shown.encode("utf-8")  # displayable: undecodable bytes became their Latin-1 characters
    assert run_argv(c, ["select", shown])["ok"] and run_argv(c, ["frame", "3", shown])["ok"]
    from mocapviewer.console.registry import split_line
    assert split_line(cli._send_line(["load", A07, amc])) == ["load", A07, amc]


def test_batch_takes_any_name_and_reports_odd_entries(tmp_path):
    """Entries named .amc that are folders, FIFOs or broken links are rows, not silence."""
    from mocapviewer import batch
    shutil.copy(A07, tmp_path / "07.asf")
    for name in NAMES[:2] + NAMES[4:]:
        shutil.copy(M0701, os.path.join(os.fsencode(str(tmp_path)), os.fsencode(name)))
    (tmp_path / "07_dir.amc").mkdir()
    os.mkfifo(tmp_path / "07_fifo.amc")
    os.symlink(tmp_path / "gone.amc", tmp_path / "07_link.amc")
    res = batch.run_batch(str(tmp_path), "info", str(tmp_path / "out.csv"), scheduler="sync", progress=False)
    rows = {os.path.basename(r["file"]): r for r in res["rows"]}
    assert all(rows[n]["ok"] for n in NAMES[:2] + NAMES[4:])
    for n, why in (("07_dir.amc", "a folder"), ("07_fifo.amc", "a FIFO"), ("07_link.amc", "a broken link")):
        assert not rows[n]["ok"] and why in rows[n]["error"], rows[n]
    text = (tmp_path / "out.csv").read_bytes()
    assert b"07_\xe9t\xe9.amc" in text and "07_marché".encode() in text  # file names as on disk
    res = batch.run_batch(str(tmp_path), "footplants", None, scheduler="sync", progress=False)
    rows = {os.path.basename(r["file"]): r for r in res["rows"]}
    assert all(rows[n]["ok"] and rows[n]["left_heel"] > 0 for n in NAMES[:2] + NAMES[4:]), rows


# ------------------------------------------------------------------ bounded work
def _quick(fn, *args):
    t = time.perf_counter()
    out = fn(*args)
    assert time.perf_counter() - t < FAST
    return out


def test_devices_fifos_and_folders_are_refused_at_once(tmp_path, ctx):
    """``load_averaged /dev/zero`` grew to 23.5 GB; ``info /dev/zero X`` died of MemoryError;
    an AMC that is a FIFO blocked forever."""
    fifo = tmp_path / "f.amc"
    os.mkfifo(fifo)
    zero = tmp_path / "zero.asf"
    os.symlink("/dev/zero", zero)
    got = {}

    def read_all():
        for key, fn in (("fifo", lambda: read_amc(fifo, SKEL)), ("zero", lambda: read_asf(zero)),
                        ("dir", lambda: read_asf(tmp_path))):
            try:
                fn()
            except ParseError as exc:
                got[key] = str(exc)
    th = threading.Thread(target=read_all, daemon=True)
    th.start()
    th.join(5)
    assert not th.is_alive(), "a reader blocked"
    assert "not a regular file (a FIFO" in got["fifo"]
    assert "a character device" in got["zero"] and "a directory" in got["dir"]
    msg = one_line_error(_quick(run_line, ctx, "load_averaged /dev/zero"))
    assert "not a regular file" in msg
    assert cli.main(["info", str(zero), str(fifo)]) == 2


def test_a_file_too_large_is_refused_before_reading(tmp_path):
    big = tmp_path / "big.amc"
    with open(big, "wb") as fh:  # sparse: nothing is written
        fh.truncate((1 << 30) + 1)
    with pytest.raises(ParseError, match=r"1 GiB is more than the 1 GiB a file may have|more than the 1 GiB"):
        _quick(read_amc, big, SKEL)


def test_ranges_suggestions_and_quotes_are_bounded(ctx):
    """band_gain's range was built before it was checked (MemoryError); an unknown command of
    1M characters took 18 s (difflib) and was echoed whole; ASF errors echoed 12 MB lines."""
    for line in ("band_gain 07_01.amc ALL 1-99999999999 2", "band_gain 07_01.amc ALL 1-30000000 2"):
        assert "outside" in one_line_error(_quick(run_line, ctx, line))
    res = _quick(run_line, ctx, "x" * 1_000_000)
    assert len(one_line_error(res)) < 200 and "1000000 characters" in res["error"] and len(res["command"]) < 300
    res = _quick(run_argv, ctx, ["select", "n" * 100_000])
    assert len(one_line_error(res)) < 300
    junk = (ASSETS / "07.asf").read_text().replace(":bonedata", ":bonedata\n" + "w" * 12_000_000, 1)
    with pytest.raises(ParseError) as e:
        parse_asf(junk, "junk.asf")
    assert len(str(e.value)) < 300 and "12000000 characters" in str(e.value)


def test_long_hierarchies_are_walked_without_recursion(tmp_path):
    """BVH export of a 1,200-bone chain hit RecursionError; the ASF's cycle check was quadratic."""
    def chain(n):
        bones = "\n".join(f"begin\nid {i}\nname b{i}\ndirection 0 1 0\nlength 1\naxis 0 0 0 XYZ\ndof rx\nend"
                          for i in range(1, n + 1))
        hier = "\n".join(["root b1"] + [f"b{i} b{i + 1}" for i in range(1, n)])
        return (":version 1.10\n:name chain\n:units\nlength 1\nangle deg\n:root\norder TX TY TZ RX RY RZ\naxis XYZ\n"
                f"position 0 0 0\norientation 0 0 0\n:bonedata\n{bones}\n:hierarchy\nbegin\n{hier}\nend\n")
    sk, _ = parse_asf(chain(1200))
    m = mv.Motion(sk, np.zeros((2, sk.n_channels)))
    for order in (None, "ZXY"):
        p = tmp_path / f"chain_{order}.bvh"
        p.write_text(format_bvh(m, rotation_order=order))
        assert len(read_bvh(p).names) >= 1200
    t = time.perf_counter()
    parse_asf(chain(20000))
    assert time.perf_counter() - t < 10


# ------------------------------------------------------------------ values at the door
@pytest.mark.parametrize("fps", ["0.1", "0", "-5", "1e12", "1e308", "1e-320", "10000.5"])
def test_frame_rates_outside_the_limits_are_refused_everywhere(ctx, fps, capsys):
    """``set_fps 0.1`` then broke period and graph_walk; 1e12 made detect_footplants allocate
    497 GiB; ``info --fps 1e-320 --json`` printed ``"duration": Infinity`` with exit 0."""
    msg = one_line_error(run_line(ctx, f"set_fps 07_01.amc {fps}"))
    assert "1..10000 fps" in msg
    assert cli.main(["info", A07, M0701, "--fps", fps, "--json"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "1..10000 fps" in err


def test_numbers_are_strict_ascii(ctx):
    """The console took ``frame 1_0`` as 10 and ``frame ٣`` as 3 (the readers refuse both)."""
    for tok in ("1_0", "٣", "3.0", " 3", "0x3", "1e1", "+-3", "99999999999999999999999"):
        assert "expected a whole number" in one_line_error(run_argv(ctx, ["frame", tok])), tok
    for tok in ("1_0.5", "١.٥", "inf", "nan", "0x1p3", "1e999"):
        assert "number" in one_line_error(run_argv(ctx, ["speed", tok])), tok
    assert run_argv(ctx, ["frame", "10"])["ok"] and run_argv(ctx, ["speed", "+0.5"])["ok"]


def test_command_line_numbers_are_strict_ascii(capsys):
    assert cli.main(["positions", A07, M0701, "--frame", "\u0663", "--json"]) == 2
    assert cli.main(["info", A07, M0701, "--fps", "6_0"]) == 2
    err = capsys.readouterr().err
    assert "expected a whole number, found" in err and "expected a finite number, found '6_0'" in err
    assert cli.main(["positions", A07, M0701, "--frame", "3", "--json"]) == 0


def test_huge_file_values_are_refused_by_every_reader_path(tmp_path):
    """ASF lengths of 1e308 loaded and gave -Infinity in JSON; an AMC value of 1e308 too."""
    asf = (ASSETS / "07.asf").read_text().replace("length 2.68184", "length 1e308", 1)
    with pytest.raises(ParseError, match=r"within ±1e\+09, found '1e308'"):
        parse_asf(asf, "big.asf")
    lines = list(AMC_LINES)
    lines[4] = lines[4].split(b" ")[0] + b" 1e300" + b"".join(b" " + t for t in lines[4].split(b" ")[2:])
    p = write(tmp_path, "big.amc", b"\n".join(lines) + b"\n")
    with pytest.raises(ParseError, match=r":5: .*within ±1e\+09"):
        read_amc(p, SKEL)


def test_no_non_finite_number_is_ever_written_as_json(ctx):
    @command("_test_inf", "_test_inf", "returns an infinite duration (test)")
    def _inf(c, args):
        return {"duration": float("inf"), "frames": np.array([1.0, np.nan])}
    try:
        res = run_line(ctx, "_test_inf")
        assert "not a finite number" in one_line_error(res) and "result.duration" in res["error"]
        out = io.StringIO()
        run_script("_test_inf\n", store=ctx.store, json_out=True, out=out, err=io.StringIO())
        assert not json.loads(out.getvalue())["ok"]  # valid JSON, saying why
    finally:
        COMMANDS.pop("_test_inf")
    with pytest.raises(ValueError, match="result.a.b is inf"):
        jsonable({"a": {"b": float("inf")}})
    from mocapviewer.io.limits import finite_json
    with pytest.raises(ValueError, match=r"result\.x\[1\] is nan"):
        finite_json({"x": [1.0, float("nan")]})


# ------------------------------------------------------------------ the smaller points
def test_load_of_an_asf_alone_is_refused(ctx):
    msg = one_line_error(run_line(ctx, f"load {A07}"))
    assert "is a skeleton (ASF)" in msg and list(ctx.store.motions) == ["07_01.amc"]


def test_save_errors_name_the_file_asked_for(ctx, tmp_path):
    (tmp_path / "taken.amc").mkdir()
    ro = tmp_path / "ro"
    ro.mkdir()
    os.chmod(ro, 0o500)
    try:
        for target in (tmp_path / "taken.amc", ro / "x.amc", ro / "x.bvh"):
            if os.geteuid() == 0 and target.parent == ro:
                continue  # root writes anywhere
            msg = one_line_error(run_argv(ctx, ["save", "07_01.amc", str(target)]))
            assert str(target) in msg and ".tmp" not in msg, msg
    finally:
        os.chmod(ro, 0o700)


def test_load_averaged_never_quotes_the_file(ctx, tmp_path):
    """``load_averaged /etc/shadow`` echoed the file's first line."""
    p = tmp_path / "secret.avg"
    p.write_text("root:$6$SECRET-HASH:19000:0:99999:7:::\nmore\n")
    msg = one_line_error(run_line(ctx, f"load_averaged {p}"))
    assert "SECRET" not in msg and "not a mocapviewer-averaged file" in msg


def test_errors_are_one_line_and_send_prints_one(ctx, tmp_path, monkeypatch, capsys):
    """The usage comes on its own line in answers and scripts; ``send`` prints one line."""
    first = one_line_error(run_line(ctx, "frame x"))
    assert "expected a whole number" in first and run_line(ctx, "frame x")["error"].endswith("usage: frame [N [MOTION]]")
    from mocapviewer.remote import RemoteServer
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(tmp_path))
    srv = RemoteServer(lambda line, cwd=None: run_line(ctx, line), threaded=True)
    try:
        assert cli.main(["send", "frame", "x"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("error: ") and "(usage: frame [N [MOTION]])" in err
    finally:
        srv.close()


# ------------------------------------------------------------------ the AMC cut in its last frame (#18)
def test_amc_cut_in_its_last_line_loads_its_complete_frames(tmp_path):
    """As the BVH reader does (``last frame cut``): the complete frames, a warning saying so; a
    cut in the middle stays an error."""
    full, _ = read_amc(write(tmp_path, "full.amc", AMC6), SKEL)
    body = AMC6.rstrip(b"\n")
    lfoot = body.rindex(b"lfoot")
    for cut, why in ((lfoot + len(b"lfoot 4.57347"), "expected 2 values"), (lfoot + 3, "unknown bone"),
                     (body.rindex(b"ltoes") + len(b"ltoes -"), "expected a number")):
        data = body[:cut] + b"\n" * (why == "unknown bone")
        ch, w = read_amc(write(tmp_path, "cut.amc", data), SKEL)
        assert ch.shape[0] == 5 and np.array_equal(ch, full[:5]), (cut, data[-20:])
        assert any("last frame cut" in str(x) and why in str(x) and "frame 5 (file frame 6) dropped" in str(x)
                   and "5 complete frames" in str(x) for x in w), w
    # cut inside the last number of a bone line, with all its values there ("9" of "90.2918"):
    # the file ends with no line end, so that number may be short; the frame is dropped (with
    # every line end: a complete file ends its last line)
    for nl in (b"\n", b"\r\n", b"\r"):
        last = body.rindex(b"ltoes")
        data = (body[:last] + b"ltoes -2").replace(b"\n", nl)
        ch, w = read_amc(write(tmp_path, "unended.amc", data), SKEL)
        assert ch.shape[0] == 5 and np.array_equal(ch, full[:5]), nl
        assert any("no line end after it" in str(x) and "file frame 6" in str(x) and x.line == body.count(b"\n") + 1
                   for x in w), w
        ch, w = read_amc(write(tmp_path, "ended.amc", data + nl), SKEL)  # ended: kept as written
        assert ch.shape[0] == 6 and not any("cut" in str(x) for x in w), w
        for blank in (b" ", b"\t"):  # a blank after the last number ends it: whole, kept
            ch, w = read_amc(write(tmp_path, "blank.amc", data + blank), SKEL)
            assert ch.shape[0] == 6 and not any("cut" in str(x) for x in w), w
    number_cut = AMC6 + b"1"  # the 7th frame's number, cut ("1" of "7" cannot be: only a prefix)
    with pytest.raises(ParseError, match="expected frame number 7"):
        read_amc(write(tmp_path, "num.amc", number_cut), SKEL)
    lines = list(AMC_LINES)
    lines[40] = b"lfemur 1 2"  # a cut in the middle
    with pytest.raises(ParseError) as e:
        read_amc(write(tmp_path, "mid.amc", b"\n".join(lines) + b"\n"), SKEL)
    assert e.value.line == 41 and "expected 3 values" in e.value.message
    only = b"\n".join(AMC_LINES[:3 + 10]) + b"\nlfemur 1"  # the only frame cut: nothing complete
    with pytest.raises(ParseError):
        read_amc(write(tmp_path, "only.amc", only), SKEL)
    bvh = format_bvh(mv.load(A07, M0701)).rstrip("\n")
    b = read_bvh(write(tmp_path, "cut.bvh", bvh[:bvh.rindex(" ", 0, bvh.rindex(" "))].encode()))  # 2 values short
    assert b.data.shape[0] == 315 and any("last frame cut" in str(x) for x in b.warnings)


def test_amc_cut_after_a_frame_number_drops_that_empty_frame(tmp_path):
    """A file that ends after a frame's number, before any of its bone lines (cut there), had
    that frame made up from the one before ("bones missing, previous values kept" for every
    bone); it holds no value, so it is dropped and said as a cut last frame, at its line."""
    full, _ = read_amc(write(tmp_path, "full.amc", AMC6), SKEL)
    for tail in (b"7\n", b"7", b"7\n\n# the end\n"):
        ch, w = read_amc(write(tmp_path, "cut.amc", AMC6 + tail), SKEL)
        assert ch.shape[0] == 6 and np.array_equal(ch, full), tail
        cut = [x for x in w if "last frame cut" in str(x)]
        assert len(cut) == 1 and "ends after its frame number" in str(cut[0]) and "file frame 7" in str(cut[0]), w
        assert cut[0].line == AMC6.count(b"\n") + 1 and not any("missing" in str(x) for x in w), w
    # a frame with no bone line inside the file is no cut: its bones keep the previous values, said
    k = AMC_LINES.index(b"3")  # frame 3's number; its 29 bone lines follow
    mid = b"\n".join(AMC_LINES[:k + 1] + AMC_LINES[k + 30:]) + b"\n"
    ch, w = read_amc(write(tmp_path, "mid.amc", mid), SKEL)
    assert ch.shape[0] == 6 and np.array_equal(ch[2], ch[1]) and any("bones missing" in str(x) for x in w), w


# ------------------------------------------------------------------ remote
@pytest.fixture
def remote_server(tmp_path, monkeypatch):
    from mocapviewer import remote
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(tmp_path))
    c = Context(MotionStore())
    srv = remote.RemoteServer(lambda line, cwd=None: run_line(c, line), threaded=True)
    yield srv
    srv.close()


def _exchange(port, payload: bytes, timeout=10.0) -> dict:
    with socket.create_connection(("127.0.0.1", port), timeout=timeout) as s:
        s.sendall(payload)
        return json.loads(s.makefile("rb").readline())


def test_every_malformed_message_gets_an_answer(remote_server):
    """A lone-surrogate token or ``[`` x 200000 got no reply and a traceback in the log."""
    srv = remote_server
    tok = srv.token
    cases = [b'{"token": "\\udc80", "line": "list"}\n', b"[" * 200000 + b"\n", b"\xff\xfe\n", b"42\n",
             b'{"token": 5}\n', json.dumps({"token": tok, "line": 5}).encode() + b"\n",
             b"x" * ((1 << 20) + 10) + b"\n", b'{"token": "' + tok.encode() + b'", "line": "frame \\udc80"}\n']
    for payload in cases:
        ans = _exchange(srv.port, payload)
        assert ans["ok"] is False and ans["error"] and "\n" not in ans["error"].split("\nusage:")[0], payload[:40]
    assert _exchange(srv.port, json.dumps({"token": tok, "line": "list"}).encode() + b"\n")["ok"]


def _lines_within(socks, seconds: float) -> list[bytes]:
    """The first line each socket receives within ``seconds`` (sockets that stay silent give none)."""
    sel = selectors.DefaultSelector()
    bufs = {}
    for s in socks:
        s.setblocking(False)
        sel.register(s, selectors.EVENT_READ)
        bufs[s] = b""
    end = time.perf_counter() + seconds
    lines = []
    while bufs and time.perf_counter() < end:
        for key, _ in sel.select(end - time.perf_counter()):
            s = key.fileobj
            chunk = s.recv(4096)
            bufs[s] += chunk
            if b"\n" in bufs[s] or not chunk:
                lines.append(bufs.pop(s).split(b"\n")[0])
                sel.unregister(s)
    for s in bufs:
        sel.unregister(s)
        s.setblocking(True)
    return lines


def test_idle_connections_time_out_and_handlers_are_bounded(remote_server, monkeypatch):
    """Idle connections never timed out (600 connections = 606 threads); the listen backlog of 5
    made 15 % of connects wait ~1 s under load."""
    from mocapviewer import remote
    assert remote._Handler.timeout == 5.0 and remote._TCP.request_queue_size >= 128
    srv = remote_server
    monkeypatch.setattr(remote._Handler, "timeout", 4.0)
    threads = threading.active_count()
    t = time.perf_counter()
    idle = [socket.create_connection(("127.0.0.1", srv.port), timeout=10) for _ in range(80)]
    assert time.perf_counter() - t < 2.0  # connects do not wait for the kernel's queue
    assert threading.active_count() <= threads + 1  # no thread per connection
    # Beyond the pool's room (HANDLERS reading, WAITING queued) a connection is refused at once;
    # which ones, and whether every handler thread has taken its first job by then, depends on
    # when the threads run: so count the answers, between "all handlers busy" and "none yet".
    answers = _lines_within(idle[1:], 2.0)
    assert len(idle) - (remote.HANDLERS + remote.WAITING) <= len(answers) <= len(idle) - remote.WAITING
    assert all("busy" in json.loads(a)["error"] for a in answers)
    first = json.loads(idle[0].makefile("rb").readline())  # a silent connection is closed after its timeout
    assert "no request within 4 s" in first["error"] and time.perf_counter() - t < 8
    for s in idle:
        s.close()
    t = time.perf_counter()
    assert _exchange(srv.port, json.dumps({"token": srv.token, "line": "list"}).encode() + b"\n", timeout=30)["ok"]
    assert time.perf_counter() - t < 15


def test_render_frames_are_strict_ascii():
    from mocapviewer.app.render import RenderError, parse_frames
    assert parse_frames("3:10", 100) == (3, 10) and parse_frames(":", 100) == (0, 99)
    for bad in ("1_0:20", "\u0663:9", "a:b", "1:2:3"):
        with pytest.raises(RenderError):
            parse_frames(bad, 100)


def test_undecodable_paths_are_shown_readably():
    from mocapviewer.app.ui_project import window_title
    from mocapviewer.store import MotionStore
    s = MotionStore()
    s.project_path = "/tmp/caf\udce9.mvproj"  # os.fsdecode of b"caf\xe9"
    assert window_title(s) == "caf\u00e9.mvproj - mocapviewer"
    window_title(s).encode("utf-8")


def test_a_save_into_a_symlink_loop_or_under_a_file_is_one_line(tmp_path):
    """A symbolic-link loop as the path (Python 3.11's resolve raises RuntimeError: it was an
    internal error) and a path under a file ("the folder does not exist") are said as they are."""
    from mocapviewer.io.atomic import WriteError, atomic_write_text
    (tmp_path / "a.amc").symlink_to(tmp_path / "b.amc")
    (tmp_path / "b.amc").symlink_to(tmp_path / "a.amc")
    with pytest.raises(WriteError, match="a loop of symbolic links"):
        atomic_write_text(tmp_path / "a.amc", "x", protect=(str(tmp_path / "b.amc"),))
    (tmp_path / "f").write_text("x")
    with pytest.raises(WriteError, match="is a file, not a folder"):
        atomic_write_text(tmp_path / "f" / "x.amc", "x")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.amc", "b.amc", "f"]


def test_text_after_a_bvh_s_last_frame_is_said_as_text_not_a_cut_frame(tmp_path):
    """A word after the rows (``END``, a comment) was "last frame cut: 1 of 96 values"."""
    text = format_bvh(mv.load(A07, M0701)).encode()
    for extra, said in ((b"END\n", "text after the last frame, ignored: 'END'"),
                        (b"# made by hand\n", "text after the last frame, ignored: '# made by hand'"),
                        (b"END\n# by hand\n", "ignored: 'END' and the lines after it"),
                        (b"# " + b"w " * 120 + b"\n", "text after the last frame, ignored: '# w w"),
                        (b"1 2 3\n", "last frame cut: 3 of"), (b"1.5 2 -\n", "last frame cut: 3 of")):
        b = read_bvh(write(tmp_path, "t.bvh", text + extra))
        assert b.data.shape[0] == 316 and any(said in str(w) for w in b.warnings), (extra, b.warnings)


def test_an_asf_bone_name_past_ascii_is_said_when_read(tmp_path):
    """A UTF-8 bone name (``ltibia_ü``) loaded silently as Latin-1 ('ltibia_Ã¼'), written so to
    a BVH whose ASF was then refused: said at the read, with the name as UTF-8; the motion
    loads (its AMC's lines match the same bytes)."""
    import re
    text = re.sub(r"\bltibia\b", "ltibia_ü", (ASSETS / "07.asf").read_text(encoding="latin-1"))
    amc = re.sub(r"^ltibia ", "ltibia_ü ", (ASSETS / "07_01.amc").read_text(encoding="latin-1"), flags=re.M)
    (tmp_path / "u.asf").write_bytes(text.encode("utf-8"))
    (tmp_path / "u.amc").write_bytes(amc.encode("utf-8"))
    m = mv.load(tmp_path / "u.asf", tmp_path / "u.amc")
    said = [str(w) for w in m.warnings if "not ASCII" in str(w)]
    assert m.n_frames == 316 and len(said) == 1 and "(as UTF-8: 'ltibia_ü')" in said[0], said
