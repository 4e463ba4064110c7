"""The command line: info, positions, convert, run, and one-line errors with status 2."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import mocapviewer as mv

from conftest import ASSETS, DATA

A07, M0701 = str(ASSETS / "07.asf"), str(ASSETS / "07_01.amc")


def cli(*args, stdin=None):
    r = subprocess.run([sys.executable, "-m", "mocapviewer.cli", *args], capture_output=True, text=True,
                       input=stdin, timeout=120)
    return r.returncode, r.stdout, r.stderr


def test_info_json():
    rc, out, err = cli("info", A07, M0701, "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["frames"] == 316 and d["fps"] == 120 and d["bones"] == 30 and d["channels"] == 62
    assert d["units"]["length"] == 0.45 and d["units"]["angle"] == "deg" and d["units"]["guessed"] is False
    rc, out, err = cli("info", str(DATA / "bvh" / "mixamo.bvh"), "--json")  # a BVH states no unit
    assert rc == 0 and json.loads(out)["units"]["guessed"] is True, err
    rc, out, err = cli("info", str(DATA / "bvh" / "mixamo.bvh"))
    assert rc == 0 and "units: cm (0.01 m per unit), guessed (a BVH states none" in out, out
    assert abs(d["duration"] - 316 / 120) < 1e-12


def test_info_reports_warnings():
    rc, out, _ = cli("info", A07, str(DATA / "07_12.amc"), "--json")
    assert rc == 0 and any("ltoes" in w for w in json.loads(out)["warnings"])


def test_every_subcommand_says_what_the_reader_repaired(tmp_path):
    """A truncated last frame (07_12's ``ltoes`` line is missing) is said on stderr by every
    command that loads a motion (convert and positions said nothing: a damaged file converted
    silently), as ``info`` says it; stdout stays the answer."""
    out_bvh = str(tmp_path / "o.bvh")
    for args in (("footplants", A07, str(DATA / "07_12.amc"), "--json"), ("period", A07, str(DATA / "07_12.amc")),
                 ("convert", A07, str(DATA / "07_12.amc"), out_bvh), ("positions", A07, str(DATA / "07_12.amc"), "--frame", "3")):
        rc, out, err = cli(*args)
        assert rc == 0, err
        assert "warning:" in err and "07_12.amc" in err and "ltoes" in err, err
        assert "warning" not in out
    json.loads(cli("footplants", A07, str(DATA / "07_12.amc"), "--json")[1])
    assert cli("footplants", A07, M0701)[2] == ""  # a clean file: nothing said


def test_positions_json_matches_api():
    rc, out, err = cli("positions", A07, M0701, "--frame", "10", "--json")
    assert rc == 0, err
    d = json.loads(out)
    m = mv.load(A07, M0701)
    assert d["frame"] == 10 and list(d["joints"]) == m.joint_names
    np.testing.assert_allclose(np.array(list(d["joints"].values())), m.global_positions()[10], atol=1e-12)
    rc, out, _ = cli("positions", A07, M0701, "--frame", "10", "--metres", "--json")
    np.testing.assert_allclose(json.loads(out)["joints"]["root"], m.global_positions(metres=True)[10, 0])


def test_positions_frame_out_of_range():
    rc, out, err = cli("positions", A07, M0701, "--frame", "316", "--json")
    assert rc == 2 and err.startswith("error: ") and "Traceback" not in err and "0..315" in err


def test_parse_error_is_one_line(tmp_path):
    bad = tmp_path / "bad.amc"
    bad.write_text(":FULLY-SPECIFIED\n:DEGREES\n1\nroot 1 2 3 4 5 6\nlfemur 1 2\n")
    rc, out, err = cli("info", A07, str(bad))
    assert rc == 2
    assert err.strip() == f"error: {bad}:5: bone lfemur: expected 3 values (rx ry rz), found 2"


def test_convert_amc_and_bvh(tmp_path):
    from mocapviewer.io.bvh import read_bvh
    rc, _, err = cli("convert", A07, M0701, str(tmp_path / "o.amc"))
    assert rc == 0, err
    m, m2 = mv.load(A07, M0701), mv.load(tmp_path / "o.asf", tmp_path / "o.amc")
    np.testing.assert_array_equal(m.channels, m2.channels)
    rc, _, err = cli("convert", A07, M0701, str(tmp_path / "o.bvh"))
    assert rc == 0, err
    assert read_bvh(tmp_path / "o.bvh").data.shape[0] == 316


def test_convert_writes_the_asf_beside_and_says_what_amc_cannot_hold(tmp_path):
    """OUT.amc gets OUT.asf beside it, as the help says, also from an ASF/AMC source (07_01
    played on 137.asf: the skeleton is not the one beside the source), so ``info OUT.amc``
    finds it; a motion at another rate than 120 fps gets a warning line (AMC states none);
    too few arguments are one line."""
    out = tmp_path / "on137.amc"
    rc, msg, err = cli("convert", str(ASSETS / "137.asf"), M0701, str(out))
    assert rc == 0 and (tmp_path / "on137.asf").is_file() and "on137.asf" in msg and not err, err
    rc, msg, _ = cli("info", str(out))
    assert rc == 0 and "316 frames" in msg
    want = mv.load(ASSETS / "137.asf", M0701).global_positions()
    np.testing.assert_allclose(mv.load(tmp_path / "on137.asf", out).global_positions(), want, atol=1e-9)
    rc, _, err = cli("convert", str(DATA / "bvh" / "bandai.bvh"), str(tmp_path / "b.amc"))
    assert rc == 0 and err.count("\n") == 1 and "warning: " in err and "30 fps" in err and "--fps 30" in err
    rc, _, err = cli("convert", M0701)
    assert rc == 2 and err.count("\n") == 1 and "OUT.amc or OUT.bvh" in err
    script = f"load {DATA / 'bvh' / 'bandai.bvh'}\nsave bandai.bvh {tmp_path / 'x.bvh'}\n"
    rc, msg, err = cli("run", "-", stdin=script)
    assert rc == 0 and "warning" not in msg + err  # (a BVH states its rate)
    script = f"load {A07} {M0701}\nset_fps 07_01.amc 30\nsave 07_01.amc {tmp_path / 'slow.amc'}\n"
    rc, msg, err = cli("run", "-", stdin=script)
    assert rc == 0 and "warning: AMC states no frame rate" in msg + err and "--fps 30" in msg + err


def test_convert_refuses_to_overwrite_source(tmp_path):
    src = tmp_path / "07_01.amc"
    src.write_bytes((ASSETS / "07_01.amc").read_bytes())
    rc, _, err = cli("convert", A07, str(src), str(src))
    assert rc == 2 and "refusing to overwrite" in err
    assert src.read_bytes() == (ASSETS / "07_01.amc").read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["07_01.amc"]  # and nothing written beside it
    # OUT.asf that is the source's own ASF is the skeleton read: kept, not written over
    asf = tmp_path / "07.asf"
    asf.write_bytes((ASSETS / "07.asf").read_bytes())
    rc, msg, err = cli("convert", str(asf), M0701, str(tmp_path / "07.amc"))
    assert rc == 0 and "already there" in msg, err
    assert asf.read_bytes() == (ASSETS / "07.asf").read_bytes()


def test_convert_keeps_an_asf_that_holds_another_skeleton(tmp_path):
    """``convert X OUT.amc`` writes OUT.asf: where one is there already with another skeleton
    (the ASF other AMCs of that subject use), nothing is written unless ``--overwrite``; the
    same skeleton again is fine.  An AMC given alone then finds OUT.asf by its own name first."""
    other = tmp_path / "07.asf"
    other.write_bytes((DATA / "16.asf").read_bytes())
    out = tmp_path / "07.amc"
    rc, _, err = cli("convert", A07, M0701, str(out))
    assert rc == 2 and err.count("\n") == 1 and "07.asf: exists and holds another skeleton" in err, err
    assert "ask to overwrite" in err and not out.exists() and other.read_bytes() == (DATA / "16.asf").read_bytes()
    rc, msg, err = cli("convert", A07, M0701, str(tmp_path / "mine.amc"))
    assert rc == 0, err
    mine = (tmp_path / "mine.asf").stat().st_mtime_ns
    rc, msg, err = cli("convert", A07, M0701, str(tmp_path / "mine.amc"), "--overwrite")  # the same skeleton again
    assert rc == 0 and "already there" in msg and (tmp_path / "mine.asf").stat().st_mtime_ns == mine, err
    rc, msg, err = cli("convert", A07, M0701, str(out), "--overwrite")
    assert rc == 0 and out.exists() and other.read_bytes() != (DATA / "16.asf").read_bytes(), err
    # 07_walk.amc alone, beside 07.asf (its subject's name, another skeleton) and 07_walk.asf
    # (its own, which convert wrote): its own
    (tmp_path / "07.asf").write_bytes((DATA / "16.asf").read_bytes())
    rc, msg, err = cli("convert", A07, M0701, str(tmp_path / "07_walk.amc"))
    assert rc == 0, err
    rc, msg, err = cli("positions", str(tmp_path / "07_walk.amc"), "--frame", "9", "--json")
    rc0, ref, _ = cli("positions", A07, M0701, "--frame", "9", "--json")
    assert rc == 0 and rc0 == 0 and json.loads(msg) == json.loads(ref), err  # on 07's skeleton, not 16's
    (tmp_path / "mine.asf").unlink()
    rc, _, err = cli("info", str(tmp_path / "mine.amc"))
    assert rc == 2 and "2 ASFs beside it and none named mine.asf (give ASF AMC)" in err, err


def test_convert_refuses_a_read_only_output(tmp_path):
    ro = tmp_path / "ro.bvh"
    ro.write_text("kept\n")
    ro.chmod(0o444)
    rc, _, err = cli("convert", A07, M0701, str(ro))
    assert rc == 2 and "read-only" in err and ro.read_text() == "kept\n", err
    rc, _, err = cli("convert", A07, M0701, str(ro), "--overwrite")
    assert rc == 0 and ro.read_text().startswith("HIERARCHY"), err


def test_writes_never_create_folders(tmp_path):
    """A typo in a folder name is an error, not a new folder (convert, save, save_project)."""
    out = tmp_path / "no" / "such" / "o.amc"
    rc, _, err = cli("convert", A07, M0701, str(out))
    assert rc == 2 and err.count("\n") == 1 and "does not exist" in err and str(out) in err
    script = f"load {A07} {M0701}\nsave 07_01.amc {out}\nsave_project {tmp_path / 'nope' / 'p.mvproj'}\n"
    rc, _, err = cli("run", "-", "--keep-going", stdin=script)
    assert rc == 2 and err.count("does not exist") == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.parametrize("motion", [(A07, M0701), (str(DATA / "endorphin" / "skeleton.asf"),
                                                     str(DATA / "endorphin" / "walking.amc"))])
def test_bvh_export_reproduces_joint_positions(tmp_path, motion):
    from mocapviewer.io.bvh import read_bvh
    m = mv.load(*motion)
    from mocapviewer.io.bvh import write_bvh
    write_bvh(m, tmp_path / "x.bvh")
    b = read_bvh(tmp_path / "x.bvh")
    assert b.names == m.joint_names
    assert abs(b.frame_time - 1 / m.fps) < 1e-9
    P, _ = b.fk()
    ours = m.fk()
    # a BVH joint sits at the start of its bone: our bone start points
    np.testing.assert_allclose(P, ours.starts, atol=1e-9 * m.skeleton.size())
    # end sites close the leaves at our end points
    for i, off in b.end_sites.items():
        _, G = b.fk()
        end = P[:, i] + G[:, i] @ np.array(off)
        np.testing.assert_allclose(end, ours.positions[:, i], atol=1e-9 * m.skeleton.size())


def test_run_script_json_and_exit_status(tmp_path):
    script = tmp_path / "s.txt"
    script.write_text(f"# a comment\n\nload {A07} {M0701}\nlist\nselect nosuch.amc\nlist\n")
    rc, out, err = cli("run", str(script), "--json")
    objs = [json.loads(x) for x in out.splitlines()]
    assert rc == 2 and len(objs) == 3  # stops at the first error
    assert objs[0]["ok"] and objs[0]["result"]["name"] == "07_01.amc"
    assert objs[2] == {"command": "select nosuch.amc", "ok": False, "error": objs[2]["error"]}
    assert objs[2]["error"].startswith(f"{script}:5: unknown motion")
    rc, out, err = cli("run", str(script), "--json", "--keep-going")
    assert rc == 2 and len(out.splitlines()) == 4
    rc, out, err = cli("run", str(script))
    assert rc == 2 and f"{script}:5:" in err


def test_run_from_stdin():
    rc, out, err = cli("run", "-", stdin=f"load {A07} {M0701}\nframe 10\n")
    assert rc == 0 and "frame 10" in out, err


def test_no_traceback_on_missing_file():
    rc, out, err = cli("info", A07, "/nonexistent/x.amc")
    assert rc == 2 and err.startswith("error: /nonexistent/x.amc") and "Traceback" not in err


def test_bvh_export_keeps_translation_and_length_dofs(tmp_path):
    """Bones with tx ty tz or l dofs (a stretched leg after footskate clean-up) survive BVH export."""
    from mocapviewer.io.bvh import read_bvh
    from mocapviewer.io.asf import parse_asf
    from mocapviewer.io.amc import read_amc
    from mocapviewer.io.bvh import write_bvh
    blocks = (ASSETS / "07.asf").read_text().split("  begin")
    for k, blk in enumerate(blocks):
        if "name ltibia" in blk:
            blk = blk.replace("dof rx", "dof rx l").replace("(-10.0 170.0)", "(-10.0 170.0) (-inf inf)")
        if "name lfemur" in blk:
            blk = blk.replace("dof rx ry rz", "dof rx ry rz tx ty tz").replace("(-60.0 70.0)", "(-60.0 70.0) (-inf inf) (-inf inf) (-inf inf)")
        blocks[k] = blk
    text = "  begin".join(blocks)
    assert "dof rx l" in text and "dof rx ry rz tx ty tz" in text
    sk, _ = parse_asf(text, "l.asf")
    lines = []
    for ln in M0701_TEXT.splitlines()[:3 + 30 * 20]:
        if ln.startswith("ltibia "):
            ln += " 0.5"
        if ln.startswith("lfemur "):
            ln += " 0.1 -0.2 0.3"
        lines.append(ln)
    p = tmp_path / "l.amc"
    p.write_text("\n".join(lines) + "\n")
    m = mv.Motion(sk, read_amc(p, sk)[0])
    write_bvh(m, tmp_path / "l.bvh")
    b = read_bvh(tmp_path / "l.bvh")
    P, _ = b.fk()
    np.testing.assert_allclose(P, m.fk().starts, atol=1e-9 * sk.size())


M0701_TEXT = (ASSETS / "07_01.amc").read_text()


def test_a_reader_that_goes_away_is_no_error():
    """``mocapviewer ... | head``: the pipe closed early ends the command quietly, status 0
    (it said ``error: [Errno 32] Broken pipe``, status 2)."""
    p = subprocess.Popen([sys.executable, "-m", "mocapviewer.cli", "run", "-"], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdin.write(b"help\n" * 100)  # far more than a pipe holds
    p.stdin.close()
    p.stdout.read(10)
    p.stdout.close()
    err = p.stderr.read()
    assert p.wait(timeout=120) == 0 and err == b"", err


def test_a_subcommand_error_names_the_file():
    rc, _, err = cli("period", A07, M0701, "--joint", "nosuch", "--dof", "rx")
    assert rc == 2 and err.count("\n") == 1 and err.startswith(f"error: {M0701}: unknown joint 'nosuch'"), err


def test_a_binary_file_is_no_script():
    rc, _, err = cli("run", sys.executable)
    assert rc == 2 and err.count("\n") == 1 and "binary data (NUL byte) where text was expected" in err, err


def test_the_footplants_example_in_the_docs_is_what_it_prints():
    """docs/footplants.md shows ``footplants assets/07.asf assets/07_01.amc``'s table: the same
    lines as it prints today (the example had drifted from the detector)."""
    from conftest import ROOT
    doc = (ROOT / "docs" / "footplants.md").read_text().split("\n")
    start = doc.index("    07_01.amc: 316 frames, method threshold")
    shown = []
    for line in doc[start:]:
        if not line.startswith("    "):
            break
        shown.append(line[4:])
    rc, out, err = cli("footplants", A07, M0701)
    assert rc == 0 and out.rstrip("\n").split("\n") == shown, err


def test_convert_pairs_its_amc_with_its_own_asf_whatever_is_beside_it(tmp_path):
    """OUT.ASF (another case, another skeleton) beside: OUT.asf is written and read back; a
    folder named OUT.asf or a link to nowhere: an error, and no AMC left without its skeleton;
    OUT.amc a symbolic link: its skeleton beside the file it points to."""
    ref = cli("positions", A07, M0701, "--frame", "5", "--json")[1]
    (tmp_path / "walk.ASF").write_bytes((ASSETS / "09.asf").read_bytes())
    rc, _, err = cli("convert", A07, M0701, str(tmp_path / "walk.amc"))
    assert rc == 0 and (tmp_path / "walk.asf").exists(), err
    assert cli("positions", str(tmp_path / "walk.amc"), "--frame", "5", "--json")[1] == ref
    (tmp_path / "d.asf").mkdir()
    rc, _, err = cli("convert", A07, M0701, str(tmp_path / "d.amc"), "--overwrite")
    assert rc == 2 and "d.asf: cannot write: it is a directory" in err and not (tmp_path / "d.amc").exists(), err
    (tmp_path / "gone.asf").symlink_to(tmp_path / "no" / "such" / "x.asf")
    rc, _, err = cli("convert", A07, M0701, str(tmp_path / "gone.amc"))
    assert rc == 2 and "does not exist" in err and not (tmp_path / "gone.amc").exists(), err
    real, link = tmp_path / "real", tmp_path / "link"
    real.mkdir()
    link.mkdir()
    (real / "09.asf").write_bytes((ASSETS / "09.asf").read_bytes())
    (real / "09_walk.amc").write_text("placeholder\n")
    (link / "09_walk.amc").symlink_to(real / "09_walk.amc")
    rc, _, err = cli("convert", A07, M0701, str(link / "09_walk.amc"), "--overwrite")
    assert rc == 0 and (real / "09_walk.asf").exists() and not (link / "09_walk.asf").exists(), err
    assert cli("positions", str(real / "09_walk.amc"), "--frame", "5", "--json")[1] == ref


def test_every_subcommand_reading_a_motion_takes_its_frame_rate(tmp_path):
    """An AMC states no frame rate: the warning on writing one says to read it with --fps, so
    every subcommand that reads a motion takes it."""
    import json
    rc, out, _ = cli("period", A07, M0701, "--fps", "60", "--json")
    rc0, out0, _ = cli("period", A07, M0701, "--json")
    p, p0 = json.loads(out), json.loads(out0)
    assert rc == rc0 == 0 and abs(p["period_seconds"] / (p["period_frames"] / 60.0) - 1) < 1e-9
    assert p["period_seconds"] > 1.8 * p0["period_seconds"]
    assert cli("positions", A07, M0701, "--frame", "3", "--fps", "60", "--json")[0] == 0
    rc, out, _ = cli("footplants", A07, M0701, "--fps", "60", "--json")
    assert rc == 0 and "left_heel" in json.loads(out)
    rc, _, err = cli("convert", A07, M0701, str(tmp_path / "o.amc"), "--fps", "60")
    assert rc == 0 and "60 fps" in err  # the AMC written says it is not at 120
    rc, _, err = cli("footplants", A07, M0701, "--fps", "0")
    assert rc == 2 and "--fps" in err


def test_convert_never_replaces_an_existing_out_unless_asked(tmp_path):
    """An OUT that exists is another file (07_01.bvh converted back to 07_01.amc replaced the
    capture it came from): refused in one line naming --overwrite, which replaces it."""
    import shutil
    shutil.copy(ASSETS / "07.asf", tmp_path / "07.asf")
    shutil.copy(M0701, tmp_path / "07_01.amc")
    rc, _, err = cli("convert", str(tmp_path / "07.asf"), str(tmp_path / "07_01.amc"), str(tmp_path / "07_01.bvh"))
    assert rc == 0, err
    (tmp_path / "other.bvh").write_text("precious")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    for out in ("07_01.amc", "other.bvh"):
        rc, _, err = cli("convert", str(tmp_path / "07_01.bvh"), str(tmp_path / out))
        assert rc == 2 and err.count("\n") == 1 and "exists" in err and "--overwrite" in err, err
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    rc, _, err = cli("convert", str(tmp_path / "07_01.bvh"), str(tmp_path / "other.bvh"), "--overwrite")
    assert rc == 0 and (tmp_path / "other.bvh").read_bytes() != b"precious", err


def test_a_mistyped_subcommand_is_said_so_and_usage_lines_say_one_motion():
    """``inf FILE`` was taken as a file to view ("expected .asf, .amc, .bvh or .mvproj
    files"): an unknown command, with the nearest; ``help`` and ``--version`` answer; the
    usage lines promised several motions (``MOTION [MOTION ...]``), where one is read."""
    rc, _, err = cli("inf", M0701)
    assert rc == 2 and err == "error: unknown command 'inf' (did you mean 'info'?)\n", err
    rc, _, err = cli("07_01")  # a file typed without its suffix: the files' message
    assert rc == 2 and "unknown command" not in err and "07_01" in err, err
    rc, out, _ = cli("help")
    assert rc == 0 and "mocapviewer info MOTION" in out
    rc, out, _ = cli("--version")
    assert rc == 0 and out.startswith("mocapviewer ")
    for sub in ("info", "positions", "footplants", "period", "convert"):
        rc, out, _ = cli(sub, "--help")
        first = out.splitlines()[0]
        assert rc == 0 and first.startswith(f"usage: mocapviewer {sub} MOTION ") and "[MOTION" not in out, out


def test_an_amc_written_at_another_rate_says_it_and_is_read_back_at_it(tmp_path):
    """BVH at 30 fps -> AMC -> BVH played 4x fast (an AMC states no rate; the second step said
    nothing): the AMC says its rate in a comment other readers skip, read back; --fps wins;
    a CMU AMC (no such comment) stays 120."""
    bvh = DATA / "bvh" / "lafan1.bvh"
    rc, _, err = cli("convert", str(bvh), str(tmp_path / "l.amc"))
    assert rc == 0 and "30 fps" in err, err
    text = (tmp_path / "l.amc").read_text().splitlines()
    assert text[1] == "# frame rate: 30 fps (other readers take 120)", text[:3]
    rc, out, err = cli("info", str(tmp_path / "l.amc"), "--json")
    assert rc == 0 and json.loads(out)["fps"] == 30, err
    rc, _, err = cli("convert", str(tmp_path / "l.amc"), str(tmp_path / "l.bvh"))
    assert rc == 0 and "Frame Time: 0.0333333333" in (tmp_path / "l.bvh").read_text() and not err, err
    rc, out, _ = cli("info", str(tmp_path / "l.amc"), "--fps", "120", "--json")
    assert json.loads(out)["fps"] == 120
    rc, out, _ = cli("info", A07, M0701, "--json")
    assert json.loads(out)["fps"] == 120
