"""BVH files through the console: load, edit, save back as BVH (its own hierarchy), units,
and a project that reopens a BVH-born motion exactly."""
from __future__ import annotations

import numpy as np
import pytest

from mocapviewer.console import Context, run_line
from mocapviewer.io.bvh import load_bvh
from mocapviewer.store import MotionStore

from conftest import DATA, ok

BVH = DATA / "bvh" / "mixamo.bvh"


def test_load_edit_save_units_and_project(tmp_path):
    c = Context(MotionStore(), cwd=str(tmp_path))
    r = ok(c, f"load {BVH} as walk")
    assert r["name"] == "walk" and r["frames"] == load_bvh(BVH).n_frames
    e = c.store.get("walk")
    assert e.bvh_path == str(BVH) and e.asf_path is None
    ok(c, "band_gain walk ALL 1 2")
    ok(c, "save walk out.bvh")
    back = load_bvh(tmp_path / "out.bvh")
    assert np.abs(back.channels - c.store.get("walk").motion.channels).max() < 1e-4  # printed digits
    assert back.skeleton.joint_names == e.source.skeleton.joint_names  # its own hierarchy
    r = ok(c, "save walk out.amc")  # an edited BVH-born motion as ASF and AMC, edits and all
    import mocapviewer
    amc = mocapviewer.load(tmp_path / "out.asf", tmp_path / "out.amc")
    cur = c.store.get("walk").motion
    assert np.abs(amc.global_positions() - cur.global_positions()).max() < 1e-3 * np.ptp(cur.global_positions())
    r = run_line(c, f"save walk {BVH}")
    assert not r["ok"] and "refusing to overwrite" in r["error"]
    mpu = e.source.skeleton.metres_per_unit
    u = ok(c, "set_units walk mm")
    assert u["unit"] == "mm" and c.store.get("walk").source.skeleton.metres_per_unit == 0.001
    assert not run_line(c, "set_units walk furlongs")["ok"]
    ok(c, "undo")
    assert c.store.get("walk").source.skeleton.metres_per_unit == mpu
    ok(c, "set_units walk 0.02")
    want = c.store.get("walk").motion.channels.copy()
    ok(c, "save_project p.mvproj")
    c2 = Context(MotionStore())
    assert not ok(c2, f"open_project {tmp_path / 'p.mvproj'}")["errors"]
    e2 = c2.store.get("walk")
    assert e2.source.skeleton.metres_per_unit == 0.02 and np.array_equal(e2.motion.channels, want)


def test_a_bad_bvh_is_a_one_line_error(tmp_path):
    p = tmp_path / "bad.bvh"
    p.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    r = run_line(Context(MotionStore()), f"load {p}")
    assert not r["ok"] and "bad.bvh:4" in r["error"] and "\n" not in r["error"], r


def _cli(*args, cwd=None):
    import subprocess
    import sys
    return subprocess.run([sys.executable, "-m", "mocapviewer.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd)


def test_cli_takes_a_bvh_everywhere_a_motion_is_taken(tmp_path):
    import json
    r = _cli("info", BVH, "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["frames"] == load_bvh(BVH).n_frames, r.stderr
    r = _cli("positions", BVH, "--frame", 1, "--json")
    assert r.returncode == 0 and "mixamorig:Hips" in json.loads(r.stdout)["joints"]
    r = _cli("footplants", BVH, "--json")
    assert r.returncode == 0 and "left_heel" in json.loads(r.stdout)
    r = _cli("period", BVH, "--json")
    assert r.returncode == 0, r.stderr
    r = _cli("convert", BVH, tmp_path / "back.bvh")
    assert r.returncode == 0 and np.array_equal(load_bvh(tmp_path / "back.bvh").channels, load_bvh(BVH).channels)
    r = _cli("convert", BVH, tmp_path / "w.amc")
    assert r.returncode == 0 and (tmp_path / "w.asf").exists(), r.stderr
    import mocapviewer
    a, b = load_bvh(BVH), mocapviewer.load(tmp_path / "w.asf", tmp_path / "w.amc")
    assert np.abs(a.global_positions() - b.global_positions()).max() < 1e-9
    r = _cli("info", "a.bvh", "b.bvh")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "expected ASF AMC" in r.stderr


def test_batch_picks_up_bvh_files_beside_asf_amc_pairs(tmp_path):
    import shutil
    from mocapviewer import batch
    from conftest import ASSETS
    shutil.copy(BVH, tmp_path / "walk.bvh")
    shutil.copy(ASSETS / "07.asf", tmp_path)
    shutil.copy(ASSETS / "07_01.amc", tmp_path)
    res = batch.run_batch(tmp_path, "info", scheduler="sync", progress=False)
    rows = {r["file"]: r for r in res["rows"]}
    assert set(rows) == {"07_01.amc", "walk.bvh"} and all(r["ok"] for r in rows.values()), rows
    assert rows["walk.bvh"]["frames"] == load_bvh(BVH).n_frames


def test_start_commands_open_every_kind_of_file(tmp_path):
    from conftest import ASSETS
    from mocapviewer.io.loader import PairError, start_commands
    a, m = str(ASSETS / "07.asf"), str(ASSETS / "07_01.amc")
    assert start_commands([a, m, str(BVH), "p.mvproj", m]) == [
        ["load", a, m], ["load", str(BVH)], ["open_project", "p.mvproj"], ["load", a, m]]
    with pytest.raises(PairError):
        start_commands(["notes.txt"])


def test_a_unit_a_bvh_will_not_read_back_in_is_said_at_the_save(tmp_path):
    """A BVH states no unit: a motion whose unit was set by hand to one its reader will not
    guess is saved with a warning naming the unit it will read back in and the command that
    sets it again (it was lost without a word); one in the unit guessed is saved quietly."""
    from mocapviewer.console import run_argv
    c = Context(MotionStore(), cwd=str(tmp_path))
    ok(c, f"load {BVH} as walk")
    guessed = c.store.get("walk").source.skeleton.metres_per_unit
    r = run_argv(c, ["save", "walk", "same.bvh"])
    assert r["ok"] and "warning" not in r["text"], r
    ok(c, "set_units walk 0.02")
    r = run_argv(c, ["save", "walk", "other.bvh"])
    assert r["ok"] and "states no unit" in r["text"] and "set_units NAME 0.02" in r["text"], r
    back = load_bvh(tmp_path / "other.bvh")
    assert back.skeleton.metres_per_unit == pytest.approx(guessed)  # as the warning says
    r = run_argv(c, ["export_bvh", "walk", str(tmp_path / "x.bvh")])
    assert r["ok"] and "states no unit" in r["text"], r
