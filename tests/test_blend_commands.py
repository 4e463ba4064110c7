"""Console commands of motion blending: stances, averaged motions, blend_motion, save/load,
blend_averaged, transition; undo; errors leave the store unchanged."""
from __future__ import annotations

import numpy as np
import pytest

from mocapviewer.console import Context, run_line
from mocapviewer.core import rotations as R
from mocapviewer.editing import averaging as A
from mocapviewer.store import MotionStore

from conftest import ASSETS

L16 = "376 512 621 702 799 927 1109 1264"
R16 = "328 442 575 663 748 854 1007 1194 1363"


def ok(ctx, line):
    r = run_line(ctx, line)
    assert r["ok"], r
    return r


def bad(ctx, line, *words):
    r = run_line(ctx, line)
    assert not r["ok"], r
    for w in words:
        assert w in r["error"], r["error"]
    return r


@pytest.fixture()
def ctx():
    c = Context(MotionStore())
    ok(c, f"load {ASSETS / '137.asf'} {ASSETS / '137_16.amc'}")
    ok(c, f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'}")
    return c


def test_stances_create_then_update_one_averaged_motion(ctx):
    r = ok(ctx, f"left_stances 137_16.amc {L16}")
    aid = r["result"]["id"]
    assert r["result"]["strikes"]["left"] == "given"
    r2 = ok(ctx, f"right_stances 137_16.amc {R16}")
    assert r2["result"]["id"] == aid and r2["result"]["strikes"] == {"left": "given", "right": "given"}
    assert len(ctx.store.averaged) == 1
    data = ctx.store.averaged[aid].data
    ref = A.average_motion(ctx.store.get("137_16.amc").motion, {"left": list(map(int, L16.split())),
                                                               "right": list(map(int, R16.split()))})
    assert R.quat_angle(data.left.quats, ref.left.quats).max() < 1e-12
    ok(ctx, f"set_name {aid} drunk")
    rows = ok(ctx, "print_averaged_motions")["result"]
    assert rows[0]["name"] == "drunk" and rows[0]["source"] == "137_16.amc"
    assert rows[0]["left"]["length"] == data.left.n and rows[0]["right"]["length"] == data.right.n
    # undo goes back step by step
    ctx.store.undo()
    assert ctx.store.get_averaged(aid).name != "drunk"
    ctx.store.undo()
    ctx.store.undo()
    assert not ctx.store.averaged


def test_blend_motion_makes_a_new_motion(ctx):
    ok(ctx, f"left_stances 137_16.amc {L16}")
    ok(ctx, f"right_stances 137_16.amc {R16}")
    ok(ctx, "set_name 1 drunk")
    ok(ctx, "left_stances 07_01.amc 63 195")
    ok(ctx, "right_stances 07_01.amc 129 259")
    before = ctx.store.get("07_01.amc").motion
    r = ok(ctx, "blend_motion 07_01.amc drunk ALL 0.5")
    assert r["result"]["name"] == "07_01+drunk"
    new = ctx.store.get("07_01+drunk").motion
    assert ctx.store.get("07_01.amc").motion is before  # original untouched
    assert new.n_frames == before.n_frames and np.abs(new.channels - before.channels).max() > 1.0
    r = ok(ctx, "blend_motion 07_01.amc 1 UPPER 0 as same")
    assert np.abs(ctx.store.get("same").motion.channels - before.channels).max() < 1e-9
    # the default name does not clash
    assert ok(ctx, "blend_motion 07_01.amc drunk LOWER 1")["result"]["name"] == "07_01+drunk(2)"
    ctx.store.undo()
    assert "07_01+drunk(2)" not in ctx.store.motions


def test_average_motion_from_detected_footplants(ctx):
    r = ok(ctx, "average_motion 137_16.amc as auto_drunk")
    assert r["result"]["name"] == "auto_drunk"
    assert r["result"]["strikes"] == {"left": "foot plants", "right": "foot plants"}
    assert r["result"]["left"]["steps"] >= 2 and r["result"]["right"]["steps"] >= 2
    r = ok(ctx, "blend_motion 07_01.amc auto_drunk LOWER 0.7")  # 07_01's stances detected too
    assert r["result"]["strikes"] == {"left": "foot plants", "right": "foot plants"}
    # its inputs named as a person names them (the averaged motion by its name, not its id)
    aid = next(iter(ctx.store.averaged))
    made = ok(ctx, f"edits {r['result']['name']}")["text"].splitlines()[0]
    assert made.endswith(f": blend of 07_01.amc, auto_drunk (averaged {aid}): part LOWER, ratio 0.7"), made


def test_save_load_and_blend_averaged(ctx, tmp_path):
    ok(ctx, f"left_stances 137_16.amc {L16}")
    ok(ctx, f"right_stances 137_16.amc {R16}")
    ok(ctx, "set_name 1 drunk")
    p = tmp_path / "drunk.avg"
    ok(ctx, f"save_averaged drunk {p}")
    r = ok(ctx, f"load_averaged {p}")
    assert r["result"]["name"] == "drunk_2" and r["result"]["id"] == 2
    a, b = ctx.store.get_averaged(1).data, ctx.store.get_averaged(2).data
    assert np.abs(a.left.quats - b.left.quats).max() < 1e-10
    r = ok(ctx, "blend_averaged drunk drunk_2 0.25 mix")
    m = ctx.store.get_averaged("mix").data
    assert R.quat_angle(m.left.quats, a.left.quats).max() < 1e-7  # same style twice
    bad(ctx, "blend_averaged drunk drunk_2 0.25 mix", "already")
    bad(ctx, f"load_averaged {tmp_path / 'nope.avg'}", "nope.avg")
    (tmp_path / "junk.avg").write_text("hello\n")
    bad(ctx, f"load_averaged {tmp_path / 'junk.avg'}", "not a mocapviewer-averaged file")


def test_transition_command(ctx):
    ok(ctx, f"load {ASSETS / '07.asf'} {ASSETS / '07_02.amc'}")
    ok(ctx, "left_stances 07_01.amc 63 195")
    ok(ctx, "right_stances 07_01.amc 129 259")
    r = ok(ctx, "transition 07_01.amc 07_02.amc 150 40 as t")
    assert r["result"]["name"] == "t" and r["result"]["side"] == "right"
    m = ctx.store.get("t").motion
    assert np.array_equal(m.channels[:150], ctx.store.get("07_01.amc").motion.channels[:150])
    bad(ctx, "transition 07_01.amc 07_02.amc 150 0", "LENGTH")
    bad(ctx, "transition 07_01.amc 07_02.amc 999 10", "outside")


def test_errors_leave_the_store_unchanged(ctx):
    n_hist = len(ctx.store.history())
    bad(ctx, "left_stances 137_16.amc 500 400", "increasing")
    bad(ctx, "left_stances 137_16.amc 99999", "outside")
    bad(ctx, "blend_motion 07_01.amc nothing ALL 0.5", "unknown averaged")
    ok(ctx, f"left_stances 137_16.amc {L16}")
    ok(ctx, f"right_stances 137_16.amc {R16}")
    bad(ctx, "right_stances 137_16.amc 376", "other foot")
    bad(ctx, "blend_motion 07_01.amc 1 TAIL 0.5", "body part")
    bad(ctx, "blend_motion 07_01.amc 1 ALL 2", "ratio")
    bad(ctx, "set_name 1 7", "number")
    bad(ctx, "save_averaged 9 /tmp/x.avg", "unknown averaged")
    assert len(ctx.store.history()) == n_hist + 2
    assert set(ctx.store.motions) == {"137_16.amc", "07_01.amc"}


def test_one_foot_only_estimates_the_other_at_midpoints(ctx):
    from mocapviewer.store.recipes import strikes_of
    for part in ("left_heel", "left_toe", "right_heel", "right_toe"):  # no plants at all
        ok(ctx, f"set_footplants 137_16.amc {part}")
    r = ok(ctx, f"left_stances 137_16.amc {L16}")
    assert r["result"]["strikes"] == {"left": "given", "right": "estimated (midpoints)"}
    strikes, how = strikes_of(ctx.store.get("137_16.amc"))
    left = list(map(int, L16.split()))
    assert strikes["right"] == [int(round(0.5 * (a + b))) for a, b in zip(left[:-1], left[1:])]
    # with a single strike there is nothing to estimate from: a clear error, store unchanged
    ok(ctx, "load " + str(ASSETS / "07.asf") + " " + str(ASSETS / "07_02.amc"))
    for part in ("left_heel", "left_toe", "right_heel", "right_toe"):
        ok(ctx, f"set_footplants 07_02.amc {part}")
    n = len(ctx.store.history())
    bad(ctx, "left_stances 07_02.amc 100", "no complete")
    assert len(ctx.store.history()) == n


def test_a_recipe_in_words_names_its_inputs_and_parameters():
    import types
    from mocapviewer.store.entry import Recipe
    from mocapviewer.store.recipes import recipe_text
    store = types.SimpleNamespace(averaged={})
    walk = Recipe("graph_follow", (("motion", "07_01.amc"), ("motion", "07_02.amc"), ("motion", "07_01.amc")),
                  (("threshold", 0.06), ("name", "along")))
    assert recipe_text(store, walk) == ("motion-graph path walk of 07_01.amc, 07_02.amc, along the path of "
                                        "07_01.amc: threshold 0.06")
    gone = Recipe("blend", (("motion", "07_01.amc"), ("averaged", 4)), (("part", "UPPER"), ("ratio", 0.5)))
    assert recipe_text(store, gone) == "blend of 07_01.amc, averaged motion 4 (gone): part UPPER, ratio 0.5"
