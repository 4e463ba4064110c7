"""The thesis' walkthrough (examples/thesis_walkthrough.txt) run end to end, headless, on the
shared data, through `mocapviewer run --json`."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

import mocapviewer as mv

from conftest import ROOT, needs_shared


@needs_shared
def test_thesis_walkthrough_end_to_end(tmp_path):
    script = (ROOT / "examples" / "thesis_walkthrough.txt").read_text()
    script = script.replace("/tmp/mocapviewer_walkthrough", str(tmp_path / "out"))
    r = subprocess.run([sys.executable, "-m", "mocapviewer.cli", "run", "-", "--json"], input=script,
                       capture_output=True, text=True, cwd=ROOT, timeout=600)
    objs = [json.loads(x) for x in r.stdout.splitlines()]
    bad = [o for o in objs if not o["ok"]]
    assert r.returncode == 0 and not bad, bad or r.stderr
    n_commands = sum(1 for ln in script.splitlines() if ln.strip() and not ln.strip().startswith("#"))
    assert len(objs) == n_commands
    by = {}
    for o in objs:
        by.setdefault(o["command"].split()[0], []).append(o["result"])
    # foot plants were found on load and can be corrected, then the correction undone
    assert by["print_footplants"][0]["frames"] == 316 and by["print_footplants"][0]["left_heel"]
    assert by["left_heel_strikes"][1]["intervals"] == [[12, 30], [86, 104]]
    assert by["left_heel_strikes"][2]["source"] == "user"
    # one averaged motion, renamed, blended into new motions; the original is untouched
    assert [a["name"] for a in by["print_averaged_motions"][0]] == ["drunk"]
    assert by["blend_motion"][0]["name"] == "07_01+drunk" and by["blend_motion"][1]["name"] == "walk_drunk_legs"
    names = [m["name"] for m in by["list"][0]]
    assert {"07_01.amc", "07_01+drunk", "walk_drunk_legs"} <= set(names)
    # the path has control points, and moving one moved it
    cps = by["path_control_points"][0]
    assert len(cps) >= 4 and by["move_control_point"][0]["control_points"][2] == [0.0, 0.0]
    # the period of the walk is a gait cycle (about 1.07 s for 07_01)
    assert 120 < by["period"][0]["period_frames"] < 140
    # the saved blend and the exported BVH read back
    blend = mv.load(ROOT / ".." / "shared" / "data" / "cmu" / "07" / "07.asf", tmp_path / "out_blend.amc")
    assert blend.n_frames == 316 and np.isfinite(blend.channels).all()
    from mocapviewer.io.bvh import read_bvh
    assert read_bvh(tmp_path / "out_legs.bvh").data.shape[0] == 316
