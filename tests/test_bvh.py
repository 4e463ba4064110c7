"""BVH reading into the shared model, writing back, naming schemes, units."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import mocapviewer as mv
from mocapviewer.core.bodyparts import BODY_PARTS, CMU, body_part_joints, leg_points, naming_scheme
from mocapviewer.core.units import set_units, unit_metres, unit_name
from mocapviewer.io import bvh as B
from mocapviewer.io.asf import parse_asf, format_asf
from mocapviewer.io.amc import write_amc
from mocapviewer.io.asf import write_asf
from mocapviewer.io.bvh import (ROTATION_ORDERS, bvh_layout, format_bvh, load_bvh, read_bvh, skeleton_for_asf,
                                skeleton_from_bvh, write_bvh)
from mocapviewer.io.errors import ParseError, read_text

from bvh_rigs import FIXTURE_FRAMES, RIGS, rig_text, rig_truth
from conftest import ASSETS, DATA, SHARED, needs_shared, shared_file, shared_pairs

FIX = DATA / "bvh"
WALK = mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc")


def write(tmp_path, text, name="t.bvh", newline="\n"):
    p = tmp_path / name
    p.write_bytes(text.replace("\n", newline).encode())
    return p


def rot(axis, deg):
    return Rotation.from_euler(axis, deg, degrees=True).as_matrix()


def positions(m):
    """{BVH joint name: (F, 3) position} of a BVH-born motion."""
    P = m.global_positions()
    return {n: P[:, k] for n, k in bvh_layout(m.skeleton).points.items()}


# --------------------------------------------------------------------------- the model
HAND = """HIERARCHY
ROOT Hips
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Chest
\t{
\t\tOFFSET 0 10 0
\t\tCHANNELS 3 Xrotation Yrotation Zrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 5 0
\t\t}
\t}
\tJOINT Leg
\t{
\t\tOFFSET 3 -2 0.5
\t\tCHANNELS 3 Yrotation Zrotation Xrotation
\t\tJOINT Shin
\t\t{
\t\t\tOFFSET 0 -8 1
\t\t\tCHANNELS 5 Zrotation Xposition Yposition Zposition Xrotation
\t\t\tEnd Site
\t\t\t{
\t\t\t\tOFFSET 0 -7 0
\t\t\t}
\t\t}
\t\tJOINT Toe
\t\t{
\t\t\tOFFSET 0 -8 2
\t\t\tCHANNELS 1 Yrotation
\t\t}
\t}
}
MOTION
Frames: 2
Frame Time: 0.04
1 2 3 30 40 50 10 20 30 5 -60 25 15 0.5 -7.5 1.5 45 70
-1 0.5 2e1 -90 10 170 0 0 0 0 0 0 -30 0 -9 0 10 0
"""


def hand_fk(row):
    """The HAND file's joint positions by explicit matrix products (BVH: R = R_first_listed ...)."""
    t, r = np.array(row[0:3]), row[3:6]
    Rh = rot("z", r[0]) @ rot("x", r[1]) @ rot("y", r[2])
    Rc = Rh @ rot("x", row[6]) @ rot("y", row[7]) @ rot("z", row[8])
    Rl = Rh @ rot("y", row[9]) @ rot("z", row[10]) @ rot("x", row[11])
    xl = t + Rh @ [3, -2, 0.5]
    Rs = Rl @ rot("z", row[12]) @ rot("x", row[16])
    xs = xl + Rl @ np.array(row[13:16])  # position channels replace Shin's OFFSET
    xt = xl + Rl @ [0, -8, 2]
    return {"Hips": t, "Chest": t + Rh @ [0, 10, 0], "Chest_end": t + Rh @ [0, 10, 0] + Rc @ [0, 5, 0],
            "Leg": xl, "Shin": xs, "Shin_end": xs + Rs @ [0, -7, 0], "Toe": xt, "_Rs": Rs, "_Rt": Rl @ rot("y", row[17])}


def test_hand_computed_fk(tmp_path):
    m = load_bvh(write(tmp_path, HAND))
    sk = m.skeleton
    rows = read_bvh(write(tmp_path, HAND)).data
    P, G = m.global_positions(), m.global_rotations()
    pts = positions(m)
    for f, row in enumerate(rows):
        want = hand_fk(list(row))
        for n in ("Hips", "Chest", "Leg", "Shin", "Toe"):
            np.testing.assert_allclose(pts[n][f], want[n], atol=1e-12, err_msg=n)
        np.testing.assert_allclose(P[f, sk.index("Chest")], want["Chest_end"], atol=1e-12)  # single target: the bone
        np.testing.assert_allclose(P[f, sk.index("Shin_end")], want["Shin_end"], atol=1e-12)  # Shin moves: a connector
        np.testing.assert_allclose(G[f, sk.index("Shin")], want["_Rs"], atol=1e-12)
        np.testing.assert_allclose(G[f, sk.index("Toe")], want["_Rt"], atol=1e-12)
    # the file's own reference FK agrees
    Pb, _ = read_bvh(write(tmp_path, HAND)).fk()
    for k, n in enumerate(read_bvh(write(tmp_path, HAND)).names):
        np.testing.assert_allclose(Pb[:, k], pts[n], atol=1e-12)


def test_positions_of_a_bvh_are_keyed_by_its_joints_at_their_own_points(tmp_path, capsys):
    """``mocapviewer positions`` on a BVH names each joint's own position (what Blender and
    MotionBuilder call by that name) and each End Site as JOINT_end, against the HAND file's
    explicit matrix products."""
    import json
    from mocapviewer import cli
    path = write(tmp_path, HAND)
    assert cli.main(["positions", str(path), "--frame", "1", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)["joints"]
    want = hand_fk(list(read_bvh(path).data[1]))
    assert list(got) == ["Hips", "Chest", "Leg", "Shin", "Toe", "Chest_end", "Shin_end"]
    for n, v in got.items():
        np.testing.assert_allclose(v, want[n], atol=1e-9, err_msg=n)


def test_an_end_site_keeps_its_point_when_a_joint_has_its_name(tmp_path, capsys):
    """A joint of the file called ``Shin_end`` beside Shin's own End Site: each keeps its own
    point (the End Site under a name of its own), none is read twice."""
    import json
    from mocapviewer import cli
    toe = "\t\tJOINT Toe\n\t\t{\n\t\t\tOFFSET 0 -8 2\n\t\t\tCHANNELS 1 Yrotation\n\t\t}\n"
    extra = ("\t\tJOINT Shin_end\n\t\t{\n\t\t\tOFFSET 1 -8 2\n\t\t\tCHANNELS 1 Yrotation\n"
             "\t\t\tEnd Site\n\t\t\t{\n\t\t\t\tOFFSET 0 -1 0\n\t\t\t}\n\t\t}\n")
    head, rows = HAND.split("MOTION")
    rows = rows.replace(" 45 70\n", " 45 70 0\n").replace(" 10 0\n", " 10 0 0\n")
    path = write(tmp_path, head.replace(toe, toe + extra) + "MOTION" + rows)
    assert cli.main(["positions", str(path), "--frame", "1", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)["joints"]
    want = hand_fk(list(read_bvh(path).data[1])[:18])
    np.testing.assert_allclose(got["Shin_end_2"], want["Shin_end"], atol=1e-9)  # Shin's End Site
    row = list(read_bvh(path).data[1])
    Rl = rot("z", row[3]) @ rot("x", row[4]) @ rot("y", row[5]) @ rot("y", row[9]) @ rot("z", row[10]) @ rot("x", row[11])
    np.testing.assert_allclose(got["Shin_end"], np.array(want["Leg"]) + Rl @ [1, -8, 2], atol=1e-9)  # the joint itself
    assert "Shin_end_end" in got and len(got) == 9  # six joints, three End Sites


def test_model_of_the_hand_file(tmp_path):
    sk = load_bvh(write(tmp_path, HAND)).skeleton
    j = {x.name: x for x in sk.joints}
    assert sk.joints[0].name == "Hips" and sk.joints[0].dofs == ("tx", "ty", "tz", "ry", "rx", "rz")
    assert sk.joints[0].rotation_order == "yxz"  # Zrotation Xrotation Yrotation: Y applied first
    assert j["Chest"].dofs == ("rz", "ry", "rx") and j["Chest"].length == 5.0
    # Leg's targets do not share an offset, and Shin moves: Leg has length 0, Toe hangs from a connector
    assert j["Leg"].length == 0 and j["Leg"].dofs == ("rx", "rz", "ry")
    assert j["Toe_offset"].parent == sk.index("Leg") and j["Toe_offset"].dofs == ()
    assert j["Shin"].parent == sk.index("Leg") and j["Shin"].dofs == ("tx", "ty", "tz", "rx", "rz")
    assert j["Shin"].length == 0 and j["Shin_end"].length == 7.0
    assert j["Toe"].length == 0 and j["Toe"].dofs == ("ry",)  # no End Site: a zero-length leaf
    assert j["Leg_offset"].parent == 0 and np.allclose(j["Leg_offset"].direction * j["Leg_offset"].length, [3, -2, 0.5])


def test_constant_positions_fold_into_offsets(tmp_path):
    text = HAND.replace("5 -60 25 15 0.5 -7.5 1.5", "5 -60 25 15 0.5 -7.5 1.5").replace(
        "-30 0 -9 0 10 0", "-30 0.5 -7.5 1.5 10 0")
    m = load_bvh(write(tmp_path, text))
    j = m.skeleton.joints[m.skeleton.index("Shin")]
    assert j.dofs == ("rx", "rz")  # the constant positions are geometry now
    assert "Shin_end" not in m.joint_names and j.length == 7.0  # Shin's bone is its End Site's offset
    assert "Shin_offset" in m.joint_names  # Leg still has two targets
    for f, row in enumerate(read_bvh(write(tmp_path, text)).data):
        np.testing.assert_allclose(positions(m)["Shin"][f], hand_fk(list(row))["Shin"], atol=1e-12)
    assert read_bvh(write(tmp_path, format_bvh(m), "o.bvh")).data.tolist() == read_bvh(write(tmp_path, text)).data.tolist()


def test_rotation_order_convention(tmp_path):
    """Channels "Zrotation Xrotation Yrotation" mean R = Rz Rx Ry on column vectors, for every order."""
    for order in ROTATION_ORDERS:
        ch = " ".join(f"{c}rotation" for c in order)
        text = (f"HIERARCHY\nROOT r\n{{\nOFFSET 0 0 0\nCHANNELS 3 {ch}\nJOINT a\n{{\nOFFSET 1 0 0\nCHANNELS 3 {ch}\n"
                f"End Site\n{{\nOFFSET 0 1 0\n}}\n}}\n}}\nMOTION\nFrames: 1\nFrame Time: 0.1\n10 20 30 40 50 60\n")
        m = load_bvh(write(tmp_path, text))
        Rr = rot(order[0].lower(), 10) @ rot(order[1].lower(), 20) @ rot(order[2].lower(), 30)
        Ra = Rr @ rot(order[0].lower(), 40) @ rot(order[1].lower(), 50) @ rot(order[2].lower(), 60)
        np.testing.assert_allclose(m.global_rotations()[0, 0], Rr, atol=1e-12)
        np.testing.assert_allclose(m.global_positions()[0, m.skeleton.index("a")], Rr @ [1, 0, 0] + Ra @ [0, 1, 0],
                                   atol=1e-12)


@pytest.mark.parametrize("rig", sorted(RIGS))
def test_rig_positions_equal_the_amc_walk(tmp_path, rig):
    """A CMU walk on each rig (tests/bvh_rigs.py: other names, prefixes, connector bones, six
    channels per joint, rest frames along +x, a ground root) reads back at the AMC's positions."""
    m = load_bvh(write(tmp_path, rig_text(WALK, RIGS[rig])))
    pts = positions(m)
    for n, want in rig_truth(WALK, RIGS[rig]).items():
        np.testing.assert_allclose(pts[n], want, atol=1e-9 * m.skeleton.size(), err_msg=n)


@pytest.mark.parametrize("rig", sorted(RIGS))
def test_stored_fixtures_are_the_rigs(rig):
    """The small fixtures are what tests/bvh_rigs.py makes (5 decimals)."""
    m = load_bvh(FIX / f"{rig}.bvh")
    assert m.n_frames == 10 and m.fps == 30.0
    pts = positions(m)
    for n, want in rig_truth(WALK, RIGS[rig], FIXTURE_FRAMES).items():
        np.testing.assert_allclose(pts[n], want, atol=1e-4 + 1e-5 * m.skeleton.size(), err_msg=n)


# --------------------------------------------------------------------------- writing back
ROUND_TRIP = [FIX / f"{r}.bvh" for r in sorted(RIGS)] + [FIX / "cgspeed_02_01_first10.bvh"]


def same_file(a: B.BVH, b: B.BVH):
    assert a.names == b.names and a.channels == b.channels and a.parents.tolist() == b.parents.tolist()
    assert a.offsets.tolist() == b.offsets.tolist() and a.frame_time == b.frame_time
    assert {k: list(v) for k, v in a.end_sites.items()} == {k: list(v) for k, v in b.end_sites.items()}
    assert a.data.shape == b.data.shape and a.data.tobytes() == b.data.tobytes()  # the same float64 bits


@pytest.mark.parametrize("path", ROUND_TRIP, ids=lambda p: p.name)
def test_round_trip_writes_the_numbers_it_read(tmp_path, path):
    m = load_bvh(path)
    out = write_bvh(m, tmp_path / "o.bvh")
    same_file(read_bvh(path), read_bvh(out))
    # and again after a unit change: the numbers stay, only what they mean changes
    same_file(read_bvh(path), read_bvh(write_bvh(set_units(m, "m"), tmp_path / "u.bvh")))


@needs_shared
@pytest.mark.parametrize("trial", ["01/01_01", "02/02_01", "05/05_13", "49/49_08"])
def test_round_trip_of_the_shared_bvh(tmp_path, trial):
    p = shared_file(f"cmu-bvh-cgspeed/{trial}.bvh")
    same_file(read_bvh(p), read_bvh(write_bvh(load_bvh(p), tmp_path / "o.bvh")))


@pytest.mark.parametrize("asf,amc", [("assets/07.asf", "assets/07_01.amc"),
                                     ("tests/data/HDM_mm.asf", "tests/data/HDM_mm_sneak2StepsLStart_011_120.amc")])
def test_a_bvh_written_from_an_amc_reads_back_in_its_unit(tmp_path, asf, amc):
    """A CMU or HDM05 AMC written as BVH keeps its joint names and its numbers (the CMU unit,
    0.0564 m): read back, the unit guess takes that unit, not inches, and the rest pose is the
    ASF's, so positions in metres and the foot plants are the AMC's."""
    from mocapviewer.analysis.footplants import FOOT_PARTS, detect_footplants
    root = Path(__file__).resolve().parents[1]
    m = mv.load(root / asf, root / amc)
    b = load_bvh(write_bvh(m, tmp_path / "o.bvh"))
    assert b.skeleton.metres_per_unit == pytest.approx(m.skeleton.metres_per_unit)
    np.testing.assert_allclose(b.global_positions(metres=True), m.global_positions(metres=True), atol=1e-9)
    # its rest pose is the skeleton's (world axes), so the heel point read off it is the same
    np.testing.assert_allclose(b.skeleton.rest_positions(), m.skeleton.rest_positions(), atol=1e-9)
    da, db = detect_footplants(m), detect_footplants(b)
    assert {p: db[p] for p in FOOT_PARTS} == {p: da[p] for p in FOOT_PARTS}


def test_round_trip_of_the_hand_file(tmp_path):
    p = write(tmp_path, HAND)
    same_file(read_bvh(p), read_bvh(write_bvh(load_bvh(p), tmp_path / "o.bvh")))


def test_an_edit_the_layout_cannot_carry_is_exported_generically(tmp_path):
    """The HAND root has all rotations; a root without Xposition whose x is edited is written with
    one BVH joint per skeleton joint (the same positions)."""
    text = HAND.replace("CHANNELS 6 Xposition Yposition Zposition", "CHANNELS 5 Yposition Zposition").replace(
        "1 2 3 30", "2 3 30").replace("-1 0.5 2e1 -90", "0.5 2e1 -90")
    m = load_bvh(write(tmp_path, text))
    assert m.skeleton.joints[0].dofs[:3] == ("tx", "ty", "tz")
    ch = np.array(m.channels)
    ch[:, 0] += 1.0
    e = m.with_channels(ch)
    b = read_bvh(write_bvh(e, tmp_path / "o.bvh"))
    assert "Toe_offset" in b.names  # the generic export
    P, _ = b.fk()
    np.testing.assert_allclose(P, e.fk().starts, atol=1e-9)


@pytest.mark.parametrize("path", ROUND_TRIP, ids=lambda p: p.name)
def test_bvh_to_asf_amc_gives_the_same_fk(tmp_path, path):
    m = load_bvh(path)
    sk = skeleton_for_asf(m.skeleton)
    write_asf(sk, tmp_path / "x.asf")
    write_amc(sk, m.channels, tmp_path / "x.amc")
    a = mv.load(tmp_path / "x.asf", tmp_path / "x.amc")
    assert a.joint_names == ["root"] + m.joint_names[1:] and a.channels.tobytes() == m.channels.tobytes()
    assert a.skeleton.metres_per_unit == pytest.approx(m.skeleton.metres_per_unit)
    np.testing.assert_allclose(a.global_positions(), m.global_positions(), atol=1e-9 * m.skeleton.size())
    # as other ASF readers take it (direction x length, no normalising): unit directions, and
    # their product is the BVH offset (the raw offset was written as the direction: 5.6 m off)
    lines = [ln.split() for ln in (tmp_path / "x.asf").read_text().split(":bonedata")[1].splitlines()]
    dirs = [np.array(ln[1:4], float) for ln in lines if ln[:1] == ["direction"]]
    lengths = [float(ln[1]) for ln in lines if ln[:1] == ["length"]]
    offsets = [j.direction * j.length for j in m.skeleton.joints[1:]]
    assert len(dirs) == len(lengths) == len(offsets)
    for d, n, off in zip(dirs, lengths, offsets):
        assert np.linalg.norm(d) == pytest.approx(1.0, abs=1e-6) or n == 0.0
        np.testing.assert_allclose(d * n, off, atol=1e-6 * m.skeleton.size())
    with pytest.raises(ValueError, match="cannot contain blanks"):
        skeleton_for_asf(load_bvh(write(tmp_path, HAND.replace("Leg", "Left Leg"))).skeleton)
    # names the ASF and AMC readers take for something else (written, then unreadable or renamed)
    for name, why in (("He#ad", "comment"), ("1Leg", "frame number"), ("Lëg", "Latin-1")):
        with pytest.raises(ValueError, match=why):
            skeleton_for_asf(load_bvh(write(tmp_path, HAND.replace("JOINT Leg", f"JOINT {name}"))).skeleton)


def _fk_equal(m, back, tol):
    sk = back.skeleton
    assert [j.name for j in m.skeleton.joints] == [j.name for j in sk.joints]
    np.testing.assert_allclose(back.global_positions(), m.global_positions(), atol=tol)


@pytest.mark.parametrize("order", (None,) + ROTATION_ORDERS)
def test_amc_to_bvh_and_back_gives_its_fk(tmp_path, order):
    for asf, amc in [(ASSETS / "07.asf", ASSETS / "07_01.amc"), (DATA / "endorphin" / "skeleton.asf",
                                                               DATA / "endorphin" / "walking.amc")]:
        m = mv.load(asf, amc)
        m = m.with_channels(m.channels[:200])
        back = load_bvh(write_bvh(m, tmp_path / "o.bvh", rotation_order=order))
        _fk_equal(m, back, 1e-6)
        assert back.fps == m.fps


@needs_shared
@pytest.mark.parametrize("pair", shared_pairs(), ids=lambda p: p[1].name)
def test_every_shared_amc_exported_and_read_back(tmp_path, pair):
    """The whole take with the default channel order; the first 100 frames with each order."""
    m = mv.load(*pair)
    _fk_equal(m, load_bvh(write_bvh(m, tmp_path / "o.bvh")), 1e-6)
    short = m.with_channels(m.channels[:100])
    for order in ROTATION_ORDERS:
        _fk_equal(short, load_bvh(write_bvh(short, tmp_path / "o.bvh", rotation_order=order)), 1e-6)


# --------------------------------------------------------------------------- the cgspeed twins
# cgspeed's BVH joint -> the CMU ASF bone whose END point it is, once the two bones cgspeed leaves
# out are put back: the thorax (its neck and clavicles start at the thorax's start) and the
# wrists (its hand bones start at the wrist's start).
CGSPEED_TWIN = {
    "Hips": "root", "LHipJoint": "lhipjoint", "LeftUpLeg": "lfemur", "LeftLeg": "ltibia", "LeftFoot": "lfoot",
    "LeftToeBase": "ltoes", "RHipJoint": "rhipjoint", "RightUpLeg": "rfemur", "RightLeg": "rtibia",
    "RightFoot": "rfoot", "RightToeBase": "rtoes", "LowerBack": "lowerback", "Spine": "upperback",
    "Neck": "lowerneck", "Neck1": "upperneck", "Head": "head", "LeftShoulder": "lclavicle", "LeftArm": "lhumerus",
    "LeftForeArm": "lradius", "LeftFingerBase": "lhand", "LThumb": "lthumb", "RightShoulder": "rclavicle",
    "RightArm": "rhumerus", "RightForeArm": "rradius", "RightFingerBase": "rhand", "RThumb": "rthumb",
}
CGSPEED_DROPPED = [(("Neck", "LeftShoulder", "RightShoulder"), "Spine1", "thorax"),
                   (("LeftFingerBase", "LThumb"), "LeftHand", "lwrist"),
                   (("RightFingerBase", "RThumb"), "RightHand", "rwrist")]
CGSPEED_TOL = 2e-4  # file units (CMU units, 0.0254 / 0.45 m): 11 micrometres; the files print 4 decimals


@needs_shared
@pytest.mark.parametrize("trial", ["01/01_01", "02/02_01", "05/05_13", "49/49_08"])
def test_cgspeed_bvh_gives_the_amc_twin_positions(trial):
    subj, name = trial.split("/")
    b = load_bvh(SHARED / "cmu-bvh-cgspeed" / subj / f"{name}.bvh")
    a = mv.load(SHARED / "cmu" / subj / f"{subj}.asf", SHARED / "cmu" / subj / f"{name}.amc")
    assert b.n_frames == a.n_frames + 1 and b.fps == 120.0 and unit_name(b.skeleton) == "cmu"
    bs, asx = b.skeleton, a.skeleton
    fk = b.fk()
    P, G = fk.positions[1:].copy(), fk.rotations[1:]  # frame 0 is cgspeed's added T-pose
    for tops, by, bone in CGSPEED_DROPPED:
        shift = G[:, bs.index(by)] @ asx.offsets[asx.index(bone)]
        for top in tops:
            P[:, bs.subtree(bs.index(top))] += shift[:, None]
    names = {j.name for j in bs.joints}
    fingers = ("LFingers", "RFingers") if "LFingers" in names else ("LeftHandIndex1", "RightHandIndex1")  # 2008, 2010
    twin = {**CGSPEED_TWIN, fingers[0]: "lfingers", fingers[1]: "rfingers"}
    Q = a.global_positions()
    for bn, an in twin.items():
        err = np.abs(P[:, bs.index(bn)] - Q[:, asx.index(an)]).max()
        assert err < CGSPEED_TOL, f"{trial} {bn}/{an}: {err:.2e}"


# --------------------------------------------------------------------------- the reader
def test_kernel_and_exact_reader_agree(tmp_path):
    files = ROUND_TRIP + [write(tmp_path, HAND)]
    odd = HAND.replace("1 2 3 30", "1.00000000000000000001 +2 3e0 .3e2").replace("-1 0.5 2e1", "-1. 5E-1 2e1")
    odd = odd.replace(" 15 0.5 ", " 15 0.50000000000000000000000000000001 ").replace("45 70", "4.5e+1 7e-300")
    files.append(write(tmp_path, odd, "odd.bvh"))
    for p in files:
        data, _ = read_text(p, decode=False)
        head = B._parse_head(str(p), data)
        fast, w1 = B._read_rows(str(p), data, head, use_kernel=True)
        exact, w2 = B._read_rows(str(p), data, head, use_kernel=False)
        assert fast.tobytes() == exact.tobytes() and [str(w) for w in w1] == [str(w) for w in w2]
    vals = read_bvh(files[-1]).data[0]
    assert vals[0] == float("1.00000000000000000001") and vals[3] == 30.0 and vals[17] == 7e-300


@needs_shared
def test_kernel_and_exact_reader_agree_on_shared():
    for p in sorted((SHARED / "cmu-bvh-cgspeed").rglob("*.bvh"))[:2]:
        data, _ = read_text(p, decode=False)
        head = B._parse_head(str(p), data)
        assert B._read_rows(str(p), data, head, True)[0].tobytes() == B._read_rows(str(p), data, head, False)[0].tobytes()


def test_layout_variants(tmp_path):
    """Tabs, CRLF, blank lines, braces on the name's line, keywords in other cases, names with spaces."""
    base = read_bvh(write(tmp_path, HAND))
    odd = HAND.replace("JOINT Chest\n\t{", "JOINT Chest {").replace("End Site\n\t\t\t{", "end site {").replace(
        "MOTION\n", "\n\nmotion\n\n").replace("Frames: 2", "Frames:\t2").replace("Frame Time: 0.04", "Frame Time :  0.04")
    odd = odd.replace("Leg", "Left Leg").replace("\n-1 0.5", "\n\n  \t-1 0.5").replace("70\n", "70 \t\n\n")
    for nl in ("\n", "\r\n"):
        b = read_bvh(write(tmp_path, odd, newline=nl))
        assert b.data.tobytes() == base.data.tobytes() and b.channels == base.channels
        assert "Left Leg" in b.names and not b.warnings
    one_line = " ".join(HAND.split("MOTION")[0].split()) + " MOTION\nFrames: 2\nFrame Time: 0.04\n" + \
        "\n".join(HAND.strip().splitlines()[-2:]) + "\n"
    assert read_bvh(write(tmp_path, one_line)).data.tobytes() == base.data.tobytes()


@pytest.mark.parametrize("text,fps", [(".0083333", 120.0), ("0.0083333333", 120.0), ("0.033333", 30.0),
                                      ("0.01666667", 60.0), ("0.04", 25.0), ("4e-2", 25.0), ("0.03", 1 / 0.03),
                                      ("0.0333667", 1 / 0.0333667), ("1", 1.0), ("0.0001", 10000.0),
                                      # a common rate's period cut short or rounded at few digits
                                      ("0.00833", 120.0), ("0.0166", 60.0), ("0.0167", 60.0), ("0.0333", 30.0),
                                      ("0.00417", 240.0), ("0.00834", 1 / 0.00834), ("0.0042", 1 / 0.0042),
                                      ("0.033", 1 / 0.033)])
def test_fps_from_frame_time(tmp_path, text, fps):
    b = read_bvh(write(tmp_path, HAND.replace("Frame Time: 0.04", f"Frame Time: {text}")))
    assert b.fps == fps and b.frame_time == float(text)


@pytest.mark.parametrize("text", ["2", "0.00001", "1e-320"])
def test_frame_time_outside_the_frame_rates_is_refused(tmp_path, text):
    """The same 1..10000 fps as set_fps and --fps (io/limits.py)."""
    with pytest.raises(ParseError, match=r":\d+: expected a positive frame time .* 1 to 10000 fps"):
        read_bvh(write(tmp_path, HAND.replace("Frame Time: 0.04", f"Frame Time: {text}")))


def test_short_and_missing_last_frames(tmp_path):
    full = read_bvh(write(tmp_path, HAND)).data
    cut = HAND[:HAND.rindex(" 0 10 0")]  # the last row cut after 14 of 18 values
    b = read_bvh(write(tmp_path, cut))
    assert b.data.tolist() == full[:1].tolist()
    assert [str(w).split(": ", 1)[1] for w in b.warnings] == [
        "last frame cut: 15 of 18 values, dropped", "Frames: 2, but 1 complete frames found: the 1 are kept"]
    assert b.warnings[0].line == 39
    b = read_bvh(write(tmp_path, HAND.replace("Frames: 2", "Frames: 3")))  # a missing last frame
    assert b.data.shape == (2, 18) and "Frames: 3, but 2 complete frames found" in str(b.warnings[0])
    b = read_bvh(write(tmp_path, HAND.replace("Frames: 2", "Frames: 1")))  # more rows than said: all kept
    assert b.data.shape == (2, 18) and len(b.warnings) == 1


BAD = [
    (lambda t: t.replace("\n-1 0.5 2e1", "\n-1 0.5") + "1 2 3 30 40 50 10 20 30 5 -60 25 15 0.5 -7.5 1.5 45 70\n", 39, "frame 1 (0-based): expected 18 values (the channels of 5 joints), found 17"),
    (lambda t: t.replace("45 70\n", "45\n"), 38, "frame 0 (0-based): expected 18 values (the channels of 5 joints), found 17"),
    (lambda t: t.replace("45 70\n", "45 70 1\n"), 38, "found 19"),
    (lambda t: t.replace("30 40 50", "30 4O 50"), 38, "frame 0 (0-based): expected a finite number, found '4O'"),
    (lambda t: t.replace("30 40 50", "30 nan 50"), 38, "expected a finite number, found 'nan'"),
    (lambda t: t.replace("30 40 50", "30 1e999 50"), 38, "expected a finite number"),
    (lambda t: t.replace("Frame Time: 0.04", "Frame Time: 0"), 37, "expected a positive frame time in seconds"),
    (lambda t: t.replace("Frame Time: 0.04", "Frame Time: -0.04"), 37, "expected a positive frame time"),
    (lambda t: t.replace("Frame Time: 0.04", "Frame Time: inf"), 37, "expected a positive frame time"),
    (lambda t: t.replace("Frame Time: 0.04", "Frame Time: nan"), 37, "expected a positive frame time"),
    (lambda t: t.replace("Frame Time: 0.04", "Frame Time: 1e-320"), 37, "expected a positive frame time"),
    (lambda t: t.replace("Frames: 2", "Frames: two"), 36, "expected a whole number of frames after Frames:"),
    (lambda t: t.replace("Yrotation\n\t\t}\n\t}\n}", "Yrotation\n\t\t}\n\t}\n}\nROOT Other\n{\n}"), 35,
     "a second ROOT: one character per file is read (the first, 'Hips', is at line 2"),
    (lambda t: t.replace("CHANNELS 1 Yrotation", "CHANNELS 1 Wrotation"), 31, "expected a channel name"),
    (lambda t: t.replace("CHANNELS 1 Yrotation", "CHANNELS 2 Yrotation Yrotation"), 31, "channel Yrotation listed twice"),
    (lambda t: t.replace("CHANNELS 1 Yrotation", "CHANNELS 7 Yrotation"), 31, "expected a channel count (0 to 6)"),
    (lambda t: t.replace("JOINT Toe", "JOINT Chest"), 28, "joint name 'Chest' is used twice (first at line 6)"),
    (lambda t: t.replace("OFFSET 0 -8 2", "OFFSET 0 -8"), 31, "expected 3 numbers after OFFSET of joint 'Toe'"),
    (lambda t: t.replace("OFFSET 0 -8 2", "OFFSET 0 -8 x"), 30, "expected 3 numbers after OFFSET of joint 'Toe', found 'x'"),
    (lambda t: t.replace("HIERARCHY", "HIERARCHIE"), 1, "expected HIERARCHY, found 'HIERARCHIE'"),
    (lambda t: t.split("MOTION")[0].rsplit("}", 2)[0], 33, "unexpected end of file (expected OFFSET, CHANNELS"),
    (lambda t: t.replace("MOTION", "MOTOR"), 35, "expected MOTION after the hierarchy, found 'MOTOR'"),
    (lambda t: t.split("Frame Time")[0], 36, "unexpected end of file (expected Frame Time: after Frames:)"),
    (lambda t: t.replace("Frames: 2", "Frames: 0").split("Frame Time: 0.04")[0] + "Frame Time: 0.04\n", 36,
     "no frames (expected Frames: N and N rows of 18 values)"),
    (lambda t: t.replace("\t\tOFFSET 0 -8 2\n", ""), 31, "joint 'Toe' (line 28) has no OFFSET"),
    (lambda t: t.replace("End Site\n\t\t\t{\n\t\t\t\tOFFSET 0 -7 0", "End Site\n\t\t\t{\n\t\t\t\tCHANNELS 0"), 25,
     "expected OFFSET in the End Site of joint 'Shin', found 'CHANNELS'"),
]


@pytest.mark.parametrize("edit,line,message", BAD)
def test_errors_name_file_line_and_what_was_expected(tmp_path, edit, line, message):
    p = write(tmp_path, edit(HAND))
    with pytest.raises(mv.ParseError) as e:
        load_bvh(p)
    assert e.value.path == str(p) and e.value.line == line and message in e.value.message, str(e.value)
    assert "\n" not in str(e.value) and str(e.value).startswith(f"{p}:{line}: ")


def test_odd_but_valid_files(tmp_path):
    """A byte-order mark, a latin-1 name, a joint with CHANNELS 0, a root that is only an End Site."""
    base = read_bvh(write(tmp_path, HAND))
    for data in (b"\xef\xbb\xbf" + HAND.replace("Chest", "Brust\xfc").encode("utf-8"),
                 HAND.replace("Chest", "Brust\xfc").encode("latin-1")):
        p = tmp_path / "bom.bvh"
        p.write_bytes(data)
        b = read_bvh(p)
        assert b.names[1] == "Brust\xfc" and b.data.tobytes() == base.data.tobytes()
        same_file(b, read_bvh(write_bvh(load_bvh(p), tmp_path / "o.bvh")))
    text = HAND.replace("CHANNELS 1 Yrotation", "CHANNELS 0").replace(" 45 70\n", " 45\n").replace("-9 0 10 0\n", "-9 0 10\n")
    m = load_bvh(write(tmp_path, text))
    assert m.skeleton.joints[m.skeleton.index("Toe")].dofs == ()
    lone = "HIERARCHY\nROOT r\n{\nOFFSET 1 2 3\nCHANNELS 1 Yrotation\nEnd Site\n{\nOFFSET 0 0 1\n}\n}\nMOTION\nFrames: 1\n" \
           "Frame Time: 0.5\n90\n"
    m = load_bvh(write(tmp_path, lone))
    assert m.joint_names == ["r", "r_end"] and m.fps == 2.0
    np.testing.assert_allclose(m.global_positions()[0], [[1, 2, 3], [2, 2, 3]], atol=1e-12)  # the OFFSET places the root


def test_scaled_round_trip(tmp_path):
    m = load_bvh(FIX / "mixamo.bvh")
    b2 = read_bvh(write_bvh(m, tmp_path / "s.bvh", scale=2.0))
    b = read_bvh(FIX / "mixamo.bvh")
    np.testing.assert_allclose(b2.fk()[0], 2 * b.fk()[0], atol=1e-9)
    assert b2.names == b.names and b2.channels == b.channels


def test_a_header_longer_than_the_first_block(tmp_path):
    """The header is parsed from the first 64 KB, then from the whole file when it goes on."""
    chain = "".join(f"JOINT j{i}\n{{\nOFFSET 0 1 0\nCHANNELS 1 Zrotation\n" for i in range(3000))
    text = ("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n" + chain
            + "End Site\n{\nOFFSET 0 1 0\n}\n" + "}\n" * 3001 + "MOTION\nFrames: 2\nFrame Time: 0.1\n"
            + ("1 2 3 " + "1 " * 3000 + "\n") * 2)
    m = load_bvh(write(tmp_path, text))
    assert m.n_frames == 2 and m.skeleton.n_joints == 3001 + 1


# --------------------------------------------------------------------------- names, parts, units
SCHEME = {"mixamo": "mixamo", "lafan1": "lafan1", "bandai": "bandai-namco", "ue4": "hierarchy",
          "cgspeed_02_01_first10": "cmu-bvh"}
LEFT_LEG = {
    "mixamo": ("mixamorig:LeftUpLeg_offset", "mixamorig:LeftUpLeg", "mixamorig:LeftLeg", "mixamorig:LeftFoot",
               "mixamorig:LeftToeBase", "mixamorig:LeftFoot"),
    "lafan1": ("LeftUpLeg_offset", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToe", "LeftFoot"),
    "bandai": ("UpperLeg_L_offset", "UpperLeg_L", "LowerLeg_L", "Foot_L", "Toes_L", "Foot_L"),
    "cgspeed_02_01_first10": ("LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "LeftFoot"),
}


@pytest.mark.parametrize("fixture", sorted(SCHEME))
def test_naming_schemes_and_leg_points(fixture):
    sk = load_bvh(FIX / f"{fixture}.bvh").skeleton
    assert naming_scheme(sk) == SCHEME[fixture]
    pts = leg_points(sk)
    if fixture not in LEFT_LEG:
        assert pts is None
        return
    got = tuple(sk.joints[pts["left"][k]].name for k in ("hip", "knee", "ankle", "ball", "toe", "foot"))
    assert got == LEFT_LEG[fixture]
    right = tuple(sk.joints[pts["right"][k]].name for k in ("hip", "knee", "ankle", "ball", "toe", "foot"))
    assert right == tuple(n.replace("Left", "Right").replace("_L", "_R").replace("LHip", "RHip") for n in got)


@pytest.mark.parametrize("fixture", sorted(SCHEME))
def test_body_parts_of_every_scheme(fixture):
    m = load_bvh(FIX / f"{fixture}.bvh")
    sk = m.skeleton
    parts = {p: {sk.joints[i].name for i in body_part_joints(sk, p)} for p in BODY_PARTS}
    lay = bvh_layout(sk)
    tail = {"mixamo": "mixamorig:", "cgspeed_02_01_first10": ""}.get(fixture, "")
    legs = {"bandai": ("UpperLeg_L", "Toes_L", "UpperLeg_R"), "ue4": ("thigh_l", "ball_l", "thigh_r")}.get(
        fixture, (tail + "LeftUpLeg", tail + ("LeftToe" if fixture == "lafan1" else "LeftToeBase"), tail + "RightUpLeg"))
    assert {legs[0], legs[1]} <= parts["LEFT_LEG"] and legs[2] in parts["RIGHT_LEG"]
    assert not parts["LEFT_LEG"] & parts["RIGHT_LEG"] and sk.joints[0].name in parts["LOWER"]
    arms = {"bandai": ("Hand_L", "Hand_R"), "ue4": ("hand_l", "hand_r")}.get(fixture, (tail + "LeftHand", tail + "RightHand"))
    assert arms[0] in parts["LEFT_ARM"] and arms[1] in parts["RIGHT_ARM"]
    heads = {"ue4": "head"}.get(fixture, tail + "Head")
    assert heads in parts["HEAD"] and not parts["HEAD"] & parts["SPINE"] and parts["SPINE"]
    assert parts["UPPER"] | parts["LOWER"] == parts["ALL"] and not parts["UPPER"] & parts["LOWER"]
    assert len(lay.points) == len(read_bvh(FIX / f"{fixture}.bvh").names)


def test_cmu_parts_unchanged():
    sk = WALK.skeleton
    assert naming_scheme(sk) == "cmu"
    for part, names in CMU.items():
        assert [sk.joints[i].name for i in body_part_joints(sk, part)] == names
    assert [sk.joints[i].name for i in body_part_joints(sk, "LOWER")] == ["root"] + CMU["LEFT_LEG"] + CMU["RIGHT_LEG"]
    pts = leg_points(sk)["right"]
    assert [sk.joints[pts[k]].name for k in ("hip", "knee", "ankle", "ball", "toe", "foot")] == [
        "rhipjoint", "rfemur", "rtibia", "rfoot", "rtoes", "rfoot"]


@pytest.mark.parametrize("fixture,unit", [("mixamo", "cm"), ("lafan1", "cm"), ("bandai", "cm"), ("ue4", "m"),
                                          ("cgspeed_02_01_first10", "cmu")])
def test_units_guessed_from_the_rest_size(fixture, unit):
    m = load_bvh(FIX / f"{fixture}.bvh")
    assert unit_name(m.skeleton) == unit
    assert 1.0 < m.skeleton.size() * m.skeleton.metres_per_unit < 2.2


def test_units_of_scaled_files(tmp_path):
    for scale, unit in ((1.0, "cmu"), (100 * WALK.skeleton.metres_per_unit, "cm"), (WALK.skeleton.metres_per_unit, "m"),
                        (1000 * WALK.skeleton.metres_per_unit, "mm"), (WALK.skeleton.metres_per_unit / 0.0254, "inch")):
        text = format_bvh(WALK.with_channels(WALK.channels[:2]), scale=scale)
        sk = load_bvh(write(tmp_path, text)).skeleton
        assert unit_name(sk) == unit  # the CMU unit too: the names are the CMU ASF's


def test_set_units():
    m = load_bvh(FIX / "mixamo.bvh")
    u = set_units(m, "inch")
    assert u.skeleton.metres_per_unit == 0.0254 and u.channels.tobytes() == m.channels.tobytes()
    assert m.skeleton.metres_per_unit == 0.01 and unit_name(u.skeleton) == "inch"
    assert np.allclose(u.global_positions(metres=True), m.global_positions(metres=True) * 2.54)
    assert set_units(m, 0.001).skeleton.metres_per_unit == 0.001 and unit_metres("MM") == 0.001
    for bad in ("parsec", "-1", 0, float("nan"), 1e300, 1e-300):  # (beyond a micrometre..a kilometre: squares overflow)
        with pytest.raises(ValueError):
            set_units(m, bad)
    # an ASF written from it reads back in the same unit
    sk, _ = parse_asf(format_asf(set_units(WALK, "cm").skeleton), "x.asf")
    assert math.isclose(sk.metres_per_unit, 0.01)


# --------------------------------------------------------------------------- the features on a BVH walk
def test_foot_plants_and_cleanup_on_bvh_walks(tmp_path):
    from mocapviewer.analysis.footplants import detect_footplants
    from mocapviewer.editing.footskate import footskate_cleanup
    ref = detect_footplants(WALK)
    for rig in ("mixamo", "bandai", "ue4"):  # (LAFAN1: test_foot_plants_on_a_lafan1_walk)
        m = load_bvh(write(tmp_path, rig_text(WALK, RIGS[rig])))
        plants = detect_footplants(m)
        if rig == "mixamo":  # the same points and the same size: the same plants
            assert plants == ref
        for part in ("left_heel", "left_toe", "right_heel", "right_toe"):
            assert len(plants[part]) == len(ref[part])
            assert all(abs(a[0] - b[0]) <= 2 and abs(a[1] - b[1]) <= 2 for a, b in zip(plants[part], ref[part]))
        res = footskate_cleanup(m, plants)
        assert res.motion.skeleton is m.skeleton and res.motion.n_frames == m.n_frames
        assert np.isfinite(res.motion.channels).all()
        same_file(read_bvh(write_bvh(m, tmp_path / "a.bvh")), read_bvh(write(tmp_path, rig_text(WALK, RIGS[rig]), "r.bvh")))
        edited = read_bvh(write_bvh(res.motion, tmp_path / "c.bvh"))  # the cleaned walk still writes in its layout
        assert edited.names == read_bvh(tmp_path / "r.bvh").names


def test_foot_plants_on_a_lafan1_walk(tmp_path):
    """LAFAN1 names (``LeftLeg``, ``LeftFoot``, ``LeftToe``) with every bone along its own +x in
    the zero pose: the legs come from the naming scheme (core/bodyparts.leg_points), not from a
    mostly vertical shin in the rest pose (there is none: the leg was not recognised), so the
    ball is the CMU walk's own point, the plants are found lane by lane and the clean-up holds
    them.  (The heel and the rigid toe tip are read from the rest pose, which here is not a
    standing one: they lie 1-3 cm from the CMU walk's, so only the toe lanes' bounds are
    compared.)"""
    from mocapviewer.analysis.footplants import detect_footplants, foot_points, leg_joints
    from mocapviewer.editing.footskate import foot_slides, footskate_cleanup
    m = load_bvh(write(tmp_path, rig_text(WALK, RIGS["lafan1"])))
    sk = m.skeleton
    legs = leg_joints(sk)
    assert {s: (sk.joints[v["shin"]].name, [sk.joints[j].name for j in v["foot"]]) for s, v in legs.items()} == {
        "left": ("LeftLeg", ["LeftFoot", "LeftToe"]), "right": ("RightLeg", ["RightFoot", "RightToe"])}
    a, b = foot_points(WALK), foot_points(m)
    for side in ("left", "right"):
        ball_a = a[f"{side}_toe"] * WALK.skeleton.metres_per_unit
        assert np.abs(b[f"{side}_toe"] * sk.metres_per_unit - ball_a).max() < 1e-6
    ref, plants = detect_footplants(WALK), detect_footplants(m)
    for part in ("left_heel", "left_toe", "right_heel", "right_toe"):
        assert len(plants[part]) == len(ref[part]), part
    for part in ("left_toe", "right_toe"):
        assert all(abs(x - y) <= 2 for p, q in zip(plants[part], ref[part]) for x, y in zip(p, q)), part
    res = footskate_cleanup(m, plants)
    assert not res.report["skipped_plants"]
    assert max(max(v) for v in foot_slides(res.motion, plants).values() if v) <= 0.002


@needs_shared
def test_foot_plants_on_the_cgspeed_walk():
    from mocapviewer.analysis.footplants import detect_footplants
    b = detect_footplants(load_bvh(SHARED / "cmu-bvh-cgspeed" / "02" / "02_01.bvh"))
    a = detect_footplants(mv.load(SHARED / "cmu" / "02" / "02.asf", SHARED / "cmu" / "02" / "02_01.amc"))
    # BVH frame k + 1 is AMC frame k; the plants differ by a few frames: cgspeed's skeleton lacks the
    # thorax and wrist bones, so it is smaller and the size-scaled thresholds differ (and frame 0 is a T-pose)
    for part in ("left_heel", "left_toe", "right_heel", "right_toe"):
        shifted = [[s - 1, e - 1] for s, e in b[part]]
        assert len(a[part]) == len(shifted)
        assert all(abs(x - y) <= 4 for p, q in zip(a[part], shifted) for x, y in zip(p, q)), (part, a[part], shifted)


def test_skeleton_from_bvh_keeps_the_raw_file_untouched(tmp_path):
    b = read_bvh(write(tmp_path, HAND))
    before = b.data.copy()
    skeleton_from_bvh(b)
    assert b.data.tobytes() == before.tobytes()


def test_console_features_on_bvh_motions(tmp_path):
    """Foot plants, stances and averaging, blending, paths and clean-up, signal edits, periods,
    transitions, motion graphs and export run on BVH-born motions (two walks on one rig)."""
    from mocapviewer.console.registry import Context, run_line
    from mocapviewer.store import MotionStore
    walk2 = mv.load(ASSETS / "07.asf", ASSETS / "07_02.amc")
    store = MotionStore()
    for name, m in (("a", WALK), ("b", walk2)):
        store.add_motion(load_bvh(write(tmp_path, rig_text(m, RIGS["mixamo"]), f"{name}.bvh")), name)
    script = f"""detect_footplants a
        left_stances a 60 194
        right_stances a 126 256
        average_motion a as avg
        blend_motion b 1 LOWER 0.5 as blended
        root_path a
        move_control_point a 2 0.0 0.0
        footskate_cleanup a
        fft_filter b LEFT_LEG 0.2
        band_gain b mixamorig:Spine.ry 6-8 2
        period a mixamorig:LeftLeg rx
        transition a b 100 30 as tr
        build_graph a b
        graph_walk 2 as gw
        export_bvh gw {tmp_path / 'gw.bvh'}
        export_bvh a {tmp_path / 'a_out.bvh'}"""
    for line in script.splitlines():
        res = run_line(Context(store), line.strip())
        assert res["ok"], (line, res.get("error"))
    src = read_bvh(tmp_path / "a.bvh")
    for out in ("gw", "a_out"):  # written in the layout they were read in
        b = read_bvh(tmp_path / f"{out}.bvh")
        assert b.names == src.names and b.channels == src.channels and b.offsets.tolist() == src.offsets.tolist()


def test_a_style_from_another_naming_scheme_is_refused(tmp_path):
    """A walk averaged on a Mixamo rig blended into a CMU motion matched no joint: it reported
    success and changed nothing."""
    from mocapviewer.console.registry import Context, run_line
    from mocapviewer.store import MotionStore
    store = MotionStore()
    store.add_motion(load_bvh(write(tmp_path, rig_text(WALK, RIGS["mixamo"]), "a.bvh")), "a")
    store.add_motion(WALK, "cmu")
    c = Context(store)
    for line in ("detect_footplants a", "left_stances a 60 194", "right_stances a 126 256", "average_motion a as avg"):
        assert run_line(c, line)["ok"], line
    res = run_line(c, "blend_motion cmu avg UPPER 0.5 as mix")
    assert not res["ok"] and "none of UPPER's joints" in res["error"] and "\n" not in res["error"]
    assert "mix" not in store.motions


def test_a_unit_guess_that_makes_an_odd_sized_skeleton_is_said(tmp_path):
    """One joint of a cgspeed BVH renamed ("Left Üp Leg") hides its CMU naming, and the unit
    guessed became the inch: the character 0.66 m tall, said only as "guessed".  A guess that
    makes the skeleton shorter than 1 m or taller than 2.5 m is now a warning naming the
    height and set_units; the rigs of tests/data measure 1.15-1.66 m and get none."""
    src = Path(__file__).parent / "data" / "bvh"
    for f in sorted(src.glob("*.bvh")):
        assert not any("makes the skeleton" in str(w) for w in B.load_bvh(f).warnings), f
    text = (src / "cgspeed_02_01_first10.bvh").read_text()
    assert "JOINT LeftUpLeg" in text
    odd = tmp_path / "renamed.bvh"
    odd.write_text(text.replace("JOINT LeftUpLeg", "JOINT Left Üp Leg"), encoding="utf-8")
    m = B.load_bvh(odd)
    said = [str(w) for w in m.warnings if "makes the skeleton" in str(w)]
    assert len(said) == 1 and "inch" in said[0] and "0.66 m across at rest" in said[0] and "set_units" in said[0], m.warnings


def test_frames_and_frame_time_with_no_blank_after_the_colon():
    """``Frames:11`` and ``Frame Time:.0083333`` were refused ("expected Frames:, found
    'Frames:11'"): the same header as with a blank."""
    import tempfile
    text = (DATA / "bvh" / "cgspeed_02_01_first10.bvh").read_text()
    want = read_bvh(str(DATA / "bvh" / "cgspeed_02_01_first10.bvh"))
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "tight.bvh"
        p.write_text(text.replace("Frames: ", "Frames:").replace("Frame Time: ", "Frame Time:"))
        got = read_bvh(str(p))
    assert np.array_equal(got.data, want.data) and got.frame_time == want.frame_time
