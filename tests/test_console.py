"""Console commands through the headless runner: results, errors that leave the store
unchanged, and exact undo/redo."""
from __future__ import annotations

import io
import json

import numpy as np
import pytest

from mocapviewer.console import Context, run_line, run_script
from mocapviewer.console.registry import COMMANDS
from mocapviewer.store import MotionStore

from conftest import ASSETS, DATA

A07, M0701, M0702 = ASSETS / "07.asf", ASSETS / "07_01.amc", ASSETS / "07_02.amc"


@pytest.fixture
def ctx():
    c = Context(MotionStore())
    assert run_line(c, f"load {A07} {M0701}")["ok"]
    assert run_line(c, f"load {A07} {M0702}")["ok"]
    return c


def state(store):
    """Everything the document holds, comparable with ==."""
    return json.dumps({
        "motions": {n: {"ch": e.motion.channels.tolist(), "orig": e.original.channels.tolist(), "fps": e.motion.fps,
                        "fp": e.effective_footplants(), "ov": e.footplant_overrides, "disp": repr(e.display),
                        "edits": repr(e.edits), "stances": repr(e.stances)} for n, e in store.motions.items()},
        "averaged": {i: (a.name, a.source) for i, a in store.averaged.items()},
        "selected": store.selected,
    }, sort_keys=True, default=str)


def test_load_names_and_duplicate_suffix(ctx):
    r = run_line(ctx, f"load {A07} {M0701}")
    assert r["ok"] and r["result"]["name"] == "07_01(2).amc"
    r = run_line(ctx, f"load {M0701} as walk")
    assert r["ok"] and r["result"]["name"] == "walk"  # the ASF beside it (07.asf) is found
    assert [x["name"] for x in run_line(ctx, "list")["result"]] == ["07_01.amc", "07_02.amc", "07_01(2).amc", "walk"]


def test_an_averaged_motion_named_with_as_is_another_or_refused(ctx):
    """``average_motion M as NEW`` makes another averaged motion (it renamed M's first one,
    and a script's next lines naming that one failed); the name of one made from another
    motion is refused; without ``as`` the motion's own is made again."""
    assert run_line(ctx, f"load {ASSETS / '137.asf'} {ASSETS / '137_16.amc'}")["ok"]
    assert run_line(ctx, "average_motion 137_16.amc as drunk")["ok"]
    assert run_line(ctx, "average_motion 137_16.amc as drunk60")["ok"]
    assert sorted(a.name for a in ctx.store.averaged.values()) == ["drunk", "drunk60"]
    assert run_line(ctx, "average_motion 137_16.amc as drunk")["result"]["id"] == ctx.store.get_averaged("drunk").id
    assert len(ctx.store.averaged) == 2
    before = state(ctx.store)
    r = run_line(ctx, "average_motion 07_01.amc as drunk")
    assert not r["ok"] and "already named 'drunk' (made from 137_16.amc)" in r["error"], r
    r = run_line(ctx, "average_motion 07_01.amc as 2")  # (numbers are ids: get_averaged 2 is another)
    assert not r["ok"] and "plain number" in r["error"], r
    assert state(ctx.store) == before
    # one made without a name keeps its name too (a script's next line names it)
    assert run_line(ctx, "average_motion 07_01.amc")["ok"]
    assert run_line(ctx, "average_motion 07_01.amc as walk_avg")["ok"]
    assert sorted(a.name for a in ctx.store.averaged.values()) == ["07_01", "drunk", "drunk60", "walk_avg"]


@pytest.mark.parametrize("line,why", [("load {tmp}/nope.amc", "nope.amc': no such file"),
                                      ("load {tmp}", "is a folder, not an AMC file"),
                                      (f"load {A07} {{tmp}}/x.bvh", "x.bvh' is a BVH file: load it alone"),
                                      (f"load {M0701} {A07}", "expected ASF AMC, the skeleton first")])
def test_load_says_what_is_wrong_with_its_files(ctx, tmp_path, line, why):
    """A missing AMC was "no ASF beside it", a folder the same, a BVH given as the AMC got the
    AMC reader's "expected a frame number ... found 'HIERARCHY'"."""
    r = run_line(ctx, line.format(tmp=tmp_path))
    assert not r["ok"] and why in r["error"] and "ASF beside" not in r["error"], r


@pytest.mark.parametrize("line", [f"load {A07} {M0702} as walk", "load {M0702} as 07_01.amc",
                                  "blend_motion 07_01.amc drunk ALL 0.5 as walk",
                                  "transition 07_01.amc 07_02.amc 150 40 as walk"])
def test_a_name_given_with_as_is_kept_or_refused(ctx, line):
    """``as NAME`` with a name a motion has already is refused, nothing made: the commands of a
    script after it name that motion (a load quietly named walk(2) left band_gain walk editing
    the other one); a name not given still gets its suffix."""
    assert run_line(ctx, f"load {A07} {M0701} as walk")["ok"]
    assert run_line(ctx, f"load {ASSETS / '137.asf'} {ASSETS / '137_16.amc'}")["ok"]
    assert run_line(ctx, "average_motion 137_16.amc as drunk")["ok"]
    before = state(ctx.store)
    r = run_line(ctx, line.format(M0702=M0702))
    assert not r["ok"] and "is the name of a motion already" in r["error"] and "\n" not in r["error"], r
    assert state(ctx.store) == before


def test_strikes_set_print_and_undo(ctx):
    before = state(ctx.store)
    r = run_line(ctx, "left_heel_strikes 07_01.amc 0 30 105 135")
    assert r["ok"] and r["result"]["intervals"] == [[0, 30], [105, 135]]
    r = run_line(ctx, "left_heel_strike 07_01.amc")  # singular spelling, print form
    assert r["result"]["intervals"] == [[0, 30], [105, 135]] and r["result"]["source"] == "user"
    n_undo = len(ctx.store.history())
    assert run_line(ctx, "right_toe_strikes 07_01.amc")["ok"] and len(ctx.store.history()) == n_undo  # a query is not a step
    assert run_line(ctx, "undo")["ok"]
    assert state(ctx.store) == before
    assert run_line(ctx, "redo")["ok"]
    assert ctx.store.get("07_01.amc").footplant_overrides["left_heel"] == [[0, 30], [105, 135]]


@pytest.mark.parametrize("line,words", [
    ("left_heel_strikes 07_01.amc 0 30 105", "odd number"),
    ("left_heel_strikes 07_01.amc 30 0", "reversed"),
    ("left_heel_strikes 07_01.amc 0 30 20 40", "overlap"),
    ("left_heel_strikes 07_01.amc 0 316", "outside"),
    ("left_heel_strikes 07_01.amc 0 x", "whole number"),
    ("left_heel_strikes nosuch.amc 0 3", "unknown motion"),
    ("blend_motion 07_01.amc 1 ALL 0.5", "unknown averaged"),
    ("frame 999", "outside"),
    ("lef_heel_strikes 07_01.amc", "did you mean 'left_heel_strikes'"),
    ("speed 9", "outside"),
    ("load /nonexistent.asf /nonexistent.amc", "cannot open"),
    ("play now", "no arguments"),
    ("set_name 1 x", "unknown averaged"),
    (f"load {A07} {M0701} as ''", "empty"),
])
def test_errors_leave_store_unchanged(ctx, line, words):
    run_line(ctx, "left_toe_strikes 07_01.amc 1 5")
    before, hist = state(ctx.store), ctx.store.history()
    r = run_line(ctx, line)
    assert not r["ok"] and words in r["error"], r
    assert "\n" not in r["error"].split("\nusage:")[0]  # one line, then the usage
    assert state(ctx.store) == before and ctx.store.history() == hist


def test_command_failing_midway_does_not_half_apply(ctx):
    from mocapviewer.console.registry import CommandError, command

    @command("_test_half", "_test_half", "test", mutates=True)
    def half(c, args):
        c.store.get("07_01.amc").footplant_overrides["left_heel"] = [[1, 2]]
        c.store.remove_motion("07_02.amc")
        raise CommandError("boom")
    try:
        before = state(ctx.store)
        assert not run_line(ctx, "_test_half")["ok"]
        assert state(ctx.store) == before
    finally:
        COMMANDS.pop("_test_half")


def test_undo_round_trips_for_every_state_change(ctx):
    lines = ["close 07_02.amc", "set_fps 07_01.amc 60", "show 07_01.amc off", "offset 07_01.amc 1 2", "color 07_01.amc 1 0 0",
             "left_toe_strikes 07_01.amc 3 9", "clear_strikes 07_01.amc", f"load {A07} {M0701} as third"]
    snaps = [state(ctx.store)]
    for ln in lines:
        r = run_line(ctx, ln)
        assert r["ok"], r
        snaps.append(state(ctx.store))
    for k in range(len(lines), 0, -1):
        assert run_line(ctx, "undo")["ok"]
        assert state(ctx.store) == snaps[k - 1]
    for k in range(1, len(lines) + 1):
        assert run_line(ctx, "redo")["ok"]
        assert state(ctx.store) == snaps[k]
    assert not run_line(ctx, "redo")["ok"]  # nothing left to redo


def test_clear_strikes_names_the_lanes_it_cleared(ctx):
    assert run_line(ctx, "clear_strikes 07_01.amc")["result"] == "07_01.amc: no overrides of any lane to clear"
    assert run_line(ctx, "left_toe_strikes 07_01.amc 3 9")["ok"] and run_line(ctx, "right_heel_strikes 07_01.amc 5 9")["ok"]
    assert run_line(ctx, "clear_strikes 07_01.amc left_heel")["result"] == "07_01.amc: no overrides of left_heel to clear"
    assert run_line(ctx, "clear_strikes 07_01.amc left_toe")["result"] == "07_01.amc: overrides of left_toe cleared"
    assert run_line(ctx, "clear_strikes 07_01.amc")["result"] == "07_01.amc: overrides of right_heel cleared"
    assert not ctx.store.get("07_01.amc").plants.overrides


def test_channel_arrays_equal_after_undo(ctx):
    e = ctx.store.get("07_01.amc")
    orig = e.motion.channels.copy()
    assert run_line(ctx, "band_gain 07_01.amc lfemur.rx 2 3")["ok"]
    assert not np.array_equal(ctx.store.get("07_01.amc").motion.channels, orig)
    run_line(ctx, "undo")
    np.testing.assert_array_equal(ctx.store.get("07_01.amc").motion.channels, orig)
    run_line(ctx, "set_fps 07_01.amc 30")
    e = ctx.store.get("07_01.amc")
    # a rate is an edit (a layer; what a save writes), marked as one; the curves are compared
    # with the source at that rate (``original``), which it does not change
    assert e.edited and e.original.fps == 30 and np.array_equal(e.original.channels, orig)
    run_line(ctx, "undo")
    assert ctx.store.get("07_01.amc").motion.fps == 120


def test_help_lists_and_describes_commands(ctx):
    r = run_line(ctx, "help")
    for name in ("load", "close", "list", "select", "save", "export_bvh", "undo", "redo", "frame", "play",
                 "pause", "left_heel_strikes", "left_stances", "set_name", "print_averaged_motions",
                 "blend_motion", "root_path", "display_root_path"):
        assert name in r["result"], name
    r = run_line(ctx, "help blend_motion")
    assert "usage: blend_motion MOTION AVERAGED BODY_PART RATIO" in r["text"] and "example:" in r["text"]


def test_save_and_export(ctx, tmp_path):
    assert run_line(ctx, f"save 07_01.amc {tmp_path / 'a.amc'}")["ok"]
    assert run_line(ctx, f"export_bvh 07_01.amc {tmp_path / 'a.bvh'}")["ok"]
    r = run_line(ctx, f"save 07_01.amc {M0701}")
    assert not r["ok"] and "refusing" in r["error"]


def test_frame_play_pause(ctx):
    assert run_line(ctx, "frame 60 07_01.amc")["result"]["frame"] == 60
    assert ctx.store.frame_of("07_01.amc") == 60
    run_line(ctx, "play")
    assert ctx.store.transport["playing"]
    run_line(ctx, "pause")
    assert not ctx.store.transport["playing"]


def test_runner_json_is_one_object_per_command():
    out = io.StringIO()
    rc = run_script([f"load {A07} {M0701}", "# comment", "", "list", "nosuch", "list"], json_out=True,
                    keep_going=True, out=out)
    objs = [json.loads(x) for x in out.getvalue().splitlines()]
    assert rc == 2 and len(objs) == 4
    assert [o["ok"] for o in objs] == [True, True, False, True]
    assert set(objs[0]) == {"command", "ok", "result"}
    assert set(objs[2]) == {"command", "ok", "error"} and objs[2]["error"].startswith("<script>:5: unknown command")


def test_notifications(ctx):
    seen = []
    ctx.store.subscribe(lambda kind, name: seen.append((kind, name)))
    run_line(ctx, "left_heel_strikes 07_01.amc 0 3")
    assert ("footplants", "07_01.amc") in seen and ("changed", None) in seen


def test_hash_starts_a_comment_only_at_a_word(ctx):
    r = run_line(ctx, f"load {A07} {M0701} as take#2  # a comment")
    assert r["ok"] and r["result"]["name"] == "take#2"
    assert not run_line(ctx, "frame 3#x")["ok"]


def test_save_never_replaces_another_motions_source(ctx, tmp_path):
    import shutil
    for f in (A07, M0701, M0702):
        shutil.copy(f, tmp_path / f.name)
    c = Context(MotionStore())
    run_line(c, f"load {tmp_path / '07.asf'} {tmp_path / '07_01.amc'}")
    run_line(c, f"load {tmp_path / '07.asf'} {tmp_path / '07_02.amc'}")
    before = (tmp_path / "07_01.amc").read_bytes()
    r = run_line(c, f"save 07_02.amc {tmp_path / '07_01.amc'}")
    assert not r["ok"] and "refusing" in r["error"]
    assert (tmp_path / "07_01.amc").read_bytes() == before
    assert run_line(c, f"save 07_02.amc {tmp_path / '07_01.amc'} overwrite")["ok"]  # when asked


def test_a_saved_amc_opens_again_alone_on_its_own_skeleton(tmp_path):
    """``save M OUT.amc`` writes OUT.asf beside it where the ASF an AMC alone would load with is
    not its skeleton (none there; units set by hand), and nothing more where it is; ``load
    OUT.amc`` then reads what was saved: the units too (they were lost: the AMC paired with the
    source's ASF)."""
    import shutil
    c = Context(MotionStore())
    assert run_line(c, f"load {A07} {M0701}")["ok"]
    r = run_line(c, f"save 07_01.amc {tmp_path / 'walk.amc'}")
    assert r["ok"] and "its skeleton to" in r["result"] and (tmp_path / "walk.asf").exists(), r
    shutil.copy(A07, tmp_path / "07.asf")
    r = run_line(c, f"save 07_01.amc {tmp_path / '07_01b.amc'}")  # 07.asf there: the same skeleton
    assert r["ok"] and "skeleton" not in r["result"] and not (tmp_path / "07_01b.asf").exists(), r
    assert run_line(c, "set_units 07_01.amc cm")["ok"]
    r = run_line(c, f"save 07_01.amc {tmp_path / '07_01c.amc'}")  # 07.asf there, in other units
    assert r["ok"] and (tmp_path / "07_01c.asf").exists(), r
    assert (tmp_path / "07.asf").read_bytes() == A07.read_bytes()
    r = run_line(c, f"load {tmp_path / '07_01c.amc'} as again")
    assert r["ok"], r
    again, orig = c.entry("again").motion, c.entry("07_01.amc").motion
    assert again.skeleton.metres_per_unit == orig.skeleton.metres_per_unit == 0.01
    np.testing.assert_array_equal(again.channels, orig.channels)
    # a PATH.asf that holds another skeleton is kept, and nothing written
    (tmp_path / "other.asf").write_bytes((ASSETS / "09.asf").read_bytes())
    r = run_line(c, f"save 07_01.amc {tmp_path / 'other.amc'}")
    assert not r["ok"] and "holds another skeleton" in r["error"] and not (tmp_path / "other.amc").exists()
    assert (tmp_path / "other.asf").read_bytes() == (ASSETS / "09.asf").read_bytes()
    assert run_line(c, f"save 07_01.amc {tmp_path / 'other.amc'} overwrite")["ok"]


def test_a_save_leaves_the_folder_s_other_amcs_their_asf(tmp_path):
    """A folder with one ASF (skeleton.asf) and an AMC that finds it as the only one: a save of
    another skeleton there writes walk07.asf beside walk07.amc, which is that AMC's own, so the
    folder's other AMCs (its source, an edit saved before) still find skeleton.asf."""
    import shutil
    for f in ("skeleton.asf", "walking.amc"):
        shutil.copy(DATA / "endorphin" / f, tmp_path / f)
    c = Context(MotionStore())
    assert run_line(c, f"load {tmp_path / 'walking.amc'}")["ok"]
    r = run_line(c, f"save walking.amc {tmp_path / 'walking_edit.amc'}")
    assert r["ok"] and not (tmp_path / "walking_edit.asf").exists(), r  # skeleton.asf holds it
    assert run_line(c, f"load {A07} {M0701}")["ok"]
    assert run_line(c, f"save 07_01.amc {tmp_path / 'walk07.amc'}")["ok"]
    assert (tmp_path / "walk07.asf").exists()
    for amc in ("walking.amc", "walking_edit.amc", "walk07.amc"):
        r = run_line(c, f"load {tmp_path / amc} as again_{amc}")
        assert r["ok"], r
    assert c.entry("again_walking_edit.amc").motion.skeleton.n_joints == c.entry("walking.amc").motion.skeleton.n_joints
    np.testing.assert_array_equal(c.entry("again_walk07.amc").motion.channels, c.entry("07_01.amc").motion.channels)


def test_script_errors_are_one_line_with_the_usage_in_it():
    out, err = io.StringIO(), io.StringIO()
    rc = run_script(["reset_signal"], out=out, err=err, source="s.txt")
    assert rc == 2 and err.getvalue().count("\n") == 1
    assert err.getvalue().startswith("error: s.txt:1: ") and "(usage: reset_signal MOTION [SCOPE])" in err.getvalue()


def test_band_gains_set_back_to_one_say_so(ctx):
    assert run_line(ctx, "band_gain 07_01.amc lowerback.ry 2 3")["text"].endswith("1 channel(s) edited")
    assert run_line(ctx, "band_gain 07_01.amc lowerback.ry 3 2")["ok"]
    r = run_line(ctx, "band_gain 07_01.amc lowerback.ry 2 1")  # band 3 still at 2: an edit
    assert r["ok"] and r["text"] == "07_01.amc: 1 channel(s) edited", r
    r = run_line(ctx, "band_gain 07_01.amc lowerback.ry all 1")  # the Signal panel's "reset bands"
    assert r["ok"] and r["text"] == "07_01.amc: band gains set back to 1 on 1 channel(s)", r


def test_list_marks_the_selected_motion_as_the_panel_does_not_mark_edits(ctx):
    """``list`` marks the selected motion with ">" (the Motions panel's "*" means edited)."""
    run_line(ctx, "band_gain 07_01.amc lowerback.ry 2 3")
    lines = run_line(ctx, "list")["text"].splitlines()
    assert lines[0].startswith("  07_01.amc") and lines[0].endswith("(edited)")
    assert lines[1].startswith("> 07_02.amc") and "*" not in "".join(lines)


def test_loop_says_its_state_and_sets_it(ctx):
    assert run_line(ctx, "loop")["text"] == "loop on"
    assert run_line(ctx, "loop off")["ok"] and run_line(ctx, "loop")["result"] == {"loop": False}
    assert not run_line(ctx, "loop maybe")["ok"]


def test_load_of_a_link_loop_and_a_project_source_that_is_a_folder_say_so(ctx, tmp_path):
    (tmp_path / "a.amc").symlink_to(tmp_path / "b.amc")
    (tmp_path / "b.amc").symlink_to(tmp_path / "a.amc")
    r = run_line(ctx, f"load {tmp_path / 'a.amc'}")
    assert not r["ok"] and "a broken link or a loop of links" in r["error"], r
    from mocapviewer.store.project import ProjectError, _source_path
    (tmp_path / "d.amc").mkdir()
    with pytest.raises(ProjectError, match="is a folder"):
        _source_path({"path": "d.amc"}, str(tmp_path), "AMC", "p.mvproj: motion 0")


def test_plants_that_could_not_be_detected_are_said_so_by_the_console_as_by_the_panel(ctx, tmp_path):
    """A motion without legs: print_footplants said "detected (auto)", the panel "not detected"."""
    p = tmp_path / "nolegs.bvh"
    p.write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation "
                 "Xrotation Yrotation\n JOINT Chest\n {\n  OFFSET 0 10 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
                 "  End Site\n  {\n   OFFSET 0 5 0\n  }\n }\n}\nMOTION\nFrames: 3\nFrame Time: 0.01\n"
                 + "0 0 0 0 0 0 0 0 0\n" * 3)
    assert run_line(ctx, f"load {p}")["ok"]
    r = run_line(ctx, "print_footplants nolegs.bvh")
    from mocapviewer.app import panel_footplants as pf
    assert r["ok"] and r["result"]["source"] == "not detected" == pf.plant_source(ctx.store.get("nolegs.bvh"))


def test_frame_without_a_number_says_the_selected_motion_s_frame():
    """``frame`` alone said "expected N [MOTION]": it says where the clock is, on the selected motion."""
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    ctx = Context(MotionStore())
    assert not run_line(ctx, "frame")["ok"]  # nothing loaded
    assert run_line(ctx, f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}")["ok"]
    assert run_line(ctx, "frame 120")["ok"]
    r = run_line(ctx, "frame")
    assert r["ok"] and r["result"]["frame"] == 120 and r["text"] == "07_01.amc: frame 120 of 0..315 (1.000 s)", r


def test_the_thesis_spelling_left_stance_is_the_stances_command():
    """The thesis writes ``left_stance 137_16.amc 378 517 623`` (section 4.1): refused as unknown."""
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    ctx = Context(MotionStore())
    assert run_line(ctx, f"load {ASSETS / '137.asf'} {ASSETS / '137_16.amc'}")["ok"]
    for side, frames in (("left", "378 517 623"), ("right", "446 570 680")):
        r = run_line(ctx, f"{side}_stance 137_16.amc {frames}")
        assert r["ok"], r
    assert ctx.store.get("137_16.amc").stances == ((378, 517, 623), (446, 570, 680))


def test_info_in_a_script_says_the_current_motion_as_the_command_line_does():
    """``info`` was a command-line subcommand only (a script got "unknown command 'info'"): the
    console's says the current motion (its frame-rate layer applied), as ``mocapviewer info``."""
    import subprocess
    import sys
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    ctx = Context(MotionStore())
    assert run_line(ctx, f"load {A07} {M0701}")["ok"]
    r = run_line(ctx, "info 07_01.amc")
    cli = subprocess.run([sys.executable, "-m", "mocapviewer", "info", str(A07), str(M0701)], capture_output=True,
                         text=True, timeout=120)
    assert r["ok"] and r["text"] == cli.stdout.rstrip("\n"), (r["text"], cli.stdout)
    assert run_line(ctx, "set_fps 07_01.amc 60")["ok"]
    r = run_line(ctx, "info 07_01.amc")
    assert r["result"]["fps"] == 60 and r["result"]["edit_layers"] == 1 and "at 60 fps" in r["text"]
