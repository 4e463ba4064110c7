"""The labelling tools of tests/data/labels/ (contact sheets drawn with the viewer's renderer,
and the evaluation that prints docs/footplants.md's tables) run and draw what they claim."""
from __future__ import annotations

import importlib.util
import subprocess
import sys

import numpy as np
import pytest

from conftest import ASSETS, ROOT

LABELS = ROOT / "tests" / "data" / "labels"


def _module(name):
    sys.path.insert(0, str(LABELS))
    try:
        spec = importlib.util.spec_from_file_location(name, LABELS / f"{name}.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        return mod
    finally:
        sys.path.remove(str(LABELS))


def _tiles(img, cols, rows, w, h):
    a = np.asarray(img.convert("RGB")).astype(int)
    return [a[r * (h + 2):r * (h + 2) + h, c * (w + 2):c * (w + 2) + w] for r in range(rows) for c in range(cols)]


def _red(tile):
    return (tile[..., 0] > 200) & (tile[..., 1] < 90) & (tile[..., 2] < 90)


def test_heel_contact_sheet_draws_the_heel_point_on_every_tile(tmp_path):
    """viewer_strips_b.py: one sheet of 12 frames of 07_01's left heel plant, the camera on the
    heel point, which every tile draws as a red dot; the planted heel keeps its height from
    tile to tile (the sheets are what the labels were read from)."""
    pytest.importorskip("moderngl")
    from PIL import Image
    # as a person runs it, in its own process: a thread that has used EGL cannot make a GLX
    # context current any more, and the GUI tests run later in this process
    r = subprocess.run([sys.executable, str(LABELS / "viewer_strips_b.py"), str(ASSETS / "07.asf"),
                        str(ASSETS / "07_01.amc"), "--side", "left", "--frames", "64:75", "--cols", "4",
                        "--rows", "3", "--tile", "160x120", "--focus", "heel", "--out", str(tmp_path)],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr
    pngs = sorted(tmp_path.rglob("*.png"))
    assert [p.name for p in pngs] == ["left_heel_1.25mm_hb_0064-0075.png"]
    img = Image.open(pngs[0])
    assert img.size == (4 * 162, 3 * 122)
    centres = []
    for t in _tiles(img, 4, 3, 160, 120):
        red = _red(t)
        assert red.sum() >= 10  # the dot (7 px) and the ankle-heel line
        ys, xs = np.nonzero(red)
        # the dot: the lowest red pixels (the line runs up to the ankle)
        low = ys >= ys.max() - 4
        centres.append((xs[low].mean(), ys[low].mean()))
        assert t.std() > 10  # a drawn scene, not an empty tile
    c = np.array(centres)
    # the left heel is planted over 64-75 (labels: [59, 113]): at 1.25 mm a pixel its height
    # stays within a few pixels (the camera follows it along the walk in steps, so only the
    # height is fixed on the sheet)
    assert np.ptp(c[:, 1]) < 5, c


def test_evaluate_prints_the_tables_of_the_docs(capsys):
    """evaluate.py prints the per-method table of docs/footplants.md from the labels, for the
    files present (07_01's rows at least, which are in the repository)."""
    mod = _module("evaluate")
    assert mod.main([]) == 0
    out = capsys.readouterr().out
    rows = [l for l in out.splitlines() if l.startswith("| 07_01 (walk) |")]
    assert len(rows) == 3  # threshold, knee, auto
    docs = (ROOT / "docs" / "footplants.md").read_text()
    for r in rows:
        assert r in docs, r


def test_consensus_of_three_labellers():
    """evaluate.consensus: three labellers of 07_01 who agree on everything but the heel offs,
    read 0, 2 and 4 frames after the first labeller's: each labeller is 2 frames from the
    other two on average (3, 0 and 3), 0 on the other kinds, and the detector is scored
    against their median (the middle reading) and against each pair's mean."""
    import copy
    import json
    import mocapviewer
    from mocapviewer.analysis import footplants as fp
    ev = _module("gait/evaluate")
    L1 = json.loads((LABELS / "gait" / "07_01.json").read_text())
    Ls = []
    for shift, who in ((0, "x"), (2, "y"), (4, "z")):
        L = copy.deepcopy(L1)
        L["labeller"] = who
        for st in L["events"]["left"] + L["events"]["right"]:
            if st["heel_off"] is not None:
                st["heel_off"] += shift
        Ls.append(L)
    m = mocapviewer.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    r = ev.consensus(Ls, m)
    assert r["heel_off"]["labellers"] == pytest.approx(2.0) and r["heel_off"]["n"] >= 4
    assert r["heel_strike"]["labellers"] == 0.0 and r["toe_off"]["labellers"] == 0.0
    from mocapviewer.analysis import gait
    d = fp.detect_footplants(m, "threshold")
    want = []  # the median is the middle reading, the first labeller's + 2
    for s in ("left", "right"):
        for i, j in gait.match_steps(L1["events"][s], d["steps"][s], m.n_frames):
            a, b = L1["events"][s][i]["heel_off"], d["steps"][s][j]["heel_off"]
            if a is not None and b is not None:
                want.append(abs(b - (a + 2)))
    assert r["heel_off"]["detector"] == pytest.approx(np.mean(want)) and len(want) == r["heel_off"]["n"]
