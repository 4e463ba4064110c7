"""Footskate clean-up (issue 7): bent paths of 07_01, 35_01, 16_11; measured on the SAVED AMC."""
from __future__ import annotations

import numpy as np
import pytest

import mocapviewer
from mocapviewer.analysis.footplants import detect_footplants, foot_points, holds
from mocapviewer.core.kinematics import local_rotations
from mocapviewer.core.intervals import intervals_to_mask
from mocapviewer.editing import ik
from mocapviewer.editing import path as P
from mocapviewer.editing.footskate import (blend_values, foot_slides, footskate_cleanup, min_norm_in_balls,
                                           slide)
from mocapviewer.io.amc import write_amc

from conftest import ASSETS, DATA, shared_file

CASES = {
    "07_01": (ASSETS / "07.asf", ASSETS / "07_01.amc"),
    "35_01": (DATA / "35.asf", DATA / "35_01.amc"),
    "16_11": (DATA / "16.asf", DATA / "16_11.amc"),
}
_CACHE = {}


def setup(name):
    if name not in _CACHE:
        asf, amc = map(str, CASES[name])
        m = mocapviewer.load(asf, amc)
        _CACHE[name] = (asf, m, detect_footplants(m))
    return _CACHE[name]


def sideways(curve, index, metres, mpu):
    d = curve(curve.control_frames()[index:index + 1], 1)[0]
    n = np.array([d[1], -d[0]]) / np.linalg.norm(d)
    return curve.moved(index, curve.ctrl[index] + n * metres / mpu)


def saved(tmp_path, asf, motion):
    p = tmp_path / "out.amc"
    write_amc(motion.skeleton, motion.channels, p)
    return mocapviewer.load(asf, str(p))


def max_angle_steps(m):
    """Per joint, the largest frame-to-frame change of its local rotation (degrees)."""
    L = local_rotations(m.skeleton, m.channels)
    R = np.einsum("fjik,fjil->fjkl", L[:-1], L[1:])
    c = np.clip((np.trace(R, axis1=2, axis2=3) - 1) / 2, -1, 1)
    return np.degrees(np.arccos(c)).max(axis=0)


def bone_lengths(m):
    fk = m.fk()
    return np.linalg.norm(fk.positions - fk.starts, axis=2)  # (F, J)


_RESULTS = {}


def edited(name, metres):
    key = (name, metres)
    if key not in _RESULTS:
        asf, m, fp = setup(name)
        c = P.fit_path(m)
        new = sideways(c, c.n_ctrl // 2, metres, m.skeleton.metres_per_unit)
        e = P.edit_path(m, c, new)
        r = footskate_cleanup(e.motion, fp)
        _RESULTS[key] = (e, r, new)
    return _RESULTS[key]


@pytest.mark.parametrize("metres", [0.5, 1.0])
@pytest.mark.parametrize("name", list(CASES))
def test_bent_path_cleanup(name, metres, tmp_path):
    asf, m, fp = setup(name)
    e, r, new = edited(name, metres)
    mpu = m.skeleton.metres_per_unit
    # without the clean-up the planted feet slide (from the saved AMC too)
    before = foot_slides(saved(tmp_path, asf, e.motion), fp)
    worst_before = max(max(v) for v in before.values() if v)
    assert worst_before > 0.02, before
    back = saved(tmp_path, asf, r.motion)
    after = foot_slides(back, fp)
    for part, v in after.items():
        assert max(v) <= 0.002, (part, v)
    # bones keep their lengths (3 %)
    L0, L1 = bone_lengths(m), bone_lengths(back)
    ok = L0 > 1e-9
    assert np.all(np.abs(L1[ok] - L0[ok]) <= 0.03 * L0[ok])
    # the root stays near the edited path: the path refitted to the cleaned root (same knots,
    # each frame at its parameter on the new path) is the edited path within 2 cm
    from scipy.interpolate import make_lsq_spline
    sp = make_lsq_spline(e.path_u, P.root_xz(back), new.knots, 3)
    u = np.linspace(0, new.u_max, 800)
    assert np.linalg.norm(sp(u) - new(u), axis=1).max() * mpu < 0.02
    assert np.linalg.norm(r.root_offset[:, [0, 2]], axis=1).max() * mpu < 0.05
    # nothing pops: no joint turns faster than 1.5 x its fastest in the original
    s0, s1 = max_angle_steps(m), max_angle_steps(back)
    bad = [(m.skeleton.joint_names[j], round(s1[j], 2), round(s0[j], 2)) for j in range(len(s0))
           if s1[j] > 1.5 * s0[j] + 1e-6]
    assert not bad, bad


def still_core(xz: np.ndarray, s: int, e: int, tol: float) -> list:
    """The longest run of frames in [s, e] over which a point's horizontal bounding box stays
    under ``tol`` (its slide is then under ``tol`` too)."""
    best = (s, s)
    for a in range(s, e + 1):
        b = a
        while b < e and np.hypot(*np.ptp(xz[a:b + 2], axis=0)) <= tol:
            b += 1
        if b - a > best[1] - best[0]:
            best = (a, b)
    return list(best)


@pytest.mark.parametrize("name", list(CASES))
def test_unchanged_path_on_holding_plants_is_identity(name):
    """Issue 7: "with the path unchanged, path editing plus clean-up returns the motion
    unchanged (up to 1e-6) for a clean walk".  A clean walk that owes nothing to the clean-up:
    the raw capture with each detected plant cut down to the frames where its point really
    holds (moves less than 1.2 mm): nothing to pin, so nothing may change: no root
    translation, no knee or hip change, for every plant of the walk."""
    from mocapviewer.editing.footskate import repair_glitches
    asf, m, fp = setup(name)
    m, _ = repair_glitches(m, fp)  # one-frame capture glitches near plants are repaired first
    pts = foot_points(m)
    mpu = m.skeleton.metres_per_unit
    core = {p: [still_core(pts[p][:, [0, 2]] * mpu, s, e, 0.0012) for s, e in fp[p]] for p in pts}
    assert sum(e - s + 1 for v in core.values() for s, e in v) > 40  # real plants, not empty
    assert max(max(v) for v in foot_slides(m, core).values()) < 0.0015
    c = P.fit_path(m)
    e = P.edit_path(m, c, c)
    assert np.abs(e.motion.channels - m.channels).max() < 1e-6  # the path edit alone
    r = footskate_cleanup(e.motion, core)
    assert np.abs(r.motion.channels - m.channels).max() < 1e-6


@pytest.mark.parametrize("name", list(CASES))
def test_cleanup_is_idempotent(name, tmp_path):
    """A walk the clean-up made clean (checked from the saved AMC: every plant holds within
    2 mm) is a fixed point of path editing with the path unchanged plus clean-up."""
    asf, m, fp = setup(name)
    clean = footskate_cleanup(m, fp).motion
    assert max(max(v) for v in foot_slides(saved(tmp_path, asf, clean), fp).values()) <= 0.002
    c = P.fit_path(clean)
    e = P.edit_path(clean, c, c)
    r = footskate_cleanup(e.motion, fp)
    assert np.abs(r.motion.channels - clean.channels).max() < 1e-6


@pytest.mark.parametrize("subj,trial", [("05", "05_13"), ("135", "135_06")])
def test_cleanup_of_turning_feet_is_a_fixed_point(subj, trial):
    """A dance and a kata whose feet turn on a planted heel with the ball lifted (05_13's left
    foot at 74-116, 135_06's): the clean-up holds the ball with the heel there, and cleaning
    the cleaned take changes nothing (the hand-over is read from the plants, not from heights
    the clean-up moves: 05_13 was 0.8 degrees off, 135_06 3)."""
    from mocapviewer.analysis.footplants import detect_footplants
    m = mocapviewer.load(shared_file(f"cmu/{subj}/{subj}.asf"), shared_file(f"cmu/{subj}/{trial}.amc"))
    d = detect_footplants(m)
    plants = {k: [list(map(int, iv)) for iv in d[k]] for k in ("left_heel", "left_toe", "right_heel", "right_toe")}
    c = footskate_cleanup(m, plants)
    again = footskate_cleanup(c.motion, plants, repair=False)
    assert np.abs(again.motion.channels - c.motion.channels).max() < 1e-6


def test_cleanup_of_raw_capture_pins_plants(tmp_path):
    asf, m, fp = setup("07_01")
    raw = max(max(v) for v in foot_slides(m, fp).values())
    r = footskate_cleanup(m, fp)
    after = foot_slides(saved(tmp_path, asf, r.motion), fp)
    assert raw > 0.005  # the capture itself slides a little within the detected plants
    assert max(max(v) for v in after.values()) <= 0.002
    assert r.report["stretch_stored"] is False
    # frames farther than the blend window from every plant of a leg keep that leg's angles
    sk = m.skeleton
    W = r.report["legs"]["right"]["blend_frames"]
    from scipy import ndimage
    near = np.zeros(m.n_frames, bool)
    for p in ("right_heel", "right_toe"):
        for s_, e_ in fp[p]:
            near[s_:e_ + 1] = True
    far = ~ndimage.binary_dilation(near, iterations=W + 1)
    assert far.sum() > 10
    cols = [sk.channel_index(j, d) for j in ("rfemur", "rtibia", "rfoot") for d in sk.joints[sk.index(j)].dofs]
    assert np.array_equal(r.motion.channels[np.ix_(far, cols)], m.channels[np.ix_(far, cols)])


def test_heel_and_toe_points_match_footplants():
    asf, m, fp = setup("35_01")
    chains = ik.leg_chains(m)
    pts = foot_points(m)
    fk = m.fk()
    for c in chains:
        G = fk.rotations[:, c.foot]
        A = fk.positions[:, c.tibia]
        assert np.allclose(A + G @ c.heel_offset, pts[f"{c.side}_heel"], atol=1e-9)
        assert np.allclose(A + G @ c.toe_offset, pts[f"{c.side}_toe"], atol=1e-9)


def test_foot_points_rigid_by_the_skeleton_or_read_per_frame():
    """CMU feet are rigid by construction: one offset per point, read off the rest pose.  A
    foot bone that stretches is read on each motion: the rest pose's offsets while its length
    channel stays put, one per frame once it moves, each putting the point where
    footplants.foot_points has it.  07_01 with its left foot bone breathing by 1.5 mm is
    cleaned (a hinge knee and a 2-dof foot, whose compiled solver takes one offset: the
    numpy one takes the leg) like the plain walk."""
    from mocapviewer.core.motion import Motion
    from mocapviewer.io.asf import parse_asf
    m = mocapviewer.load(str(ASSETS / "07.asf"), str(ASSETS / "07_01.amc"))
    assert ik._rigid_by_construction(m.skeleton, ik.leg_chains(m))
    assert not any(c.per_frame for c in ik.leg_chains(m))
    text = (ASSETS / "07.asf").read_text().replace(
        "dof rx rz\n    limits (-45.0 90.0)\n           (-70.0 20.0)",
        "dof rx rz l\n    limits (-45.0 90.0)\n           (-70.0 20.0)\n           (-inf inf)", 1)
    sk, _ = parse_asf(text)
    assert "l" in sk.joints[sk.index("lfoot")].dofs
    ch = np.zeros((30, sk.n_channels))
    ch[:, sk.channel_index("lfoot", "rx")] = np.linspace(0.0, 30.0, 30)
    still = Motion(sk, ch)
    chains = ik.leg_chains(still)
    assert not ik._rigid_by_construction(sk, chains)
    assert not any(c.per_frame for c in chains)
    ch = ch.copy()
    ch[:, sk.channel_index("lfoot", "l")] = np.linspace(0.0, 0.5, 30)
    moving = Motion(sk, ch)
    left, right = ik.leg_chains(moving)
    assert left.per_frame and not right.per_frame and left.toe_offset.shape == (30, 3)
    assert np.ptp(np.linalg.norm(left.toe_offset, axis=1)) > 0.1  # the ball moves on the foot
    pts, fk = foot_points(moving, tips=True), moving.fk()
    G, A = fk.rotations[:, left.foot], fk.positions[:, left.tibia]
    for what, off in (("heel", left.heel_offset), ("toe", left.toe_offset), ("tip", left.tip_offset)):
        assert np.allclose(A + np.einsum("fij,fj->fi", G, off), pts[f"left_{what}"], atol=1e-9)
    ch = np.zeros((m.n_frames, sk.n_channels))
    for j, name in enumerate(m.skeleton.channel_names):
        ch[:, sk.channel_names.index(name)] = m.channels[:, j]
    ch[:, sk.channel_index("lfoot", "l")] = 0.03 * np.sin(np.arange(m.n_frames) / 20.0)
    walk = Motion(sk, ch, fps=m.fps)
    assert ik.leg_chains(walk)[0].per_frame
    fp = detect_footplants(walk)
    clean = {jit: footskate_cleanup(walk, fp, jit=jit) for jit in (True, False)}
    assert np.abs(clean[True].motion.channels - clean[False].motion.channels).max() < 1e-8
    assert not clean[True].report["skipped_plants"]
    assert max(max(v) for v in foot_slides(clean[True].motion, fp).values()) <= 0.002


def test_a_jointed_midfoot_is_cleaned_holding_its_plants(tmp_path):
    """The NaturalMotion rig's ball is the end of a midfoot bone with rotation channels of its
    own (the clean-up refused it until its foot points were read per frame).  From the console,
    as a user runs it: every plant holds within 2 mm on the saved AMC (the raw capture's slide
    up to 42 mm), the midfoot and toes are left as they were, nothing pops (no joint turns
    faster than 1.5 x its fastest in the input) and the cleaned walk is a fixed point."""
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    asf = DATA / "endorphin" / "skeleton.asf"
    c = Context(MotionStore())
    assert run_line(c, f"load {asf} {DATA / 'endorphin' / 'walking.amc'}")["ok"]
    r = run_line(c, "footskate_cleanup walking.amc")
    assert r["ok"], r
    e = c.store.get("walking.amc")
    m, clean = e.original, e.motion
    fp = detect_footplants(m)
    assert max(max(v) for v in foot_slides(m, fp).values()) > 0.02
    assert max(v["after_mm"] for v in r["result"]["slides"].values()) <= 2.0
    back = saved(tmp_path, str(asf), clean)
    assert max(max(v) for v in foot_slides(back, fp).values()) <= 0.002
    sk = m.skeleton
    feet = [sk.channel_index(j, d) for j in ("LeftMidFootJoint", "LeftToesJoint", "RightMidFootJoint",
                                             "RightToesJoint") for d in ("rx", "ry", "rz")]
    assert np.array_equal(clean.channels[:, feet], m.channels[:, feet])
    s0, s1 = max_angle_steps(m), max_angle_steps(clean)
    assert np.all(s1 <= 1.5 * s0 + 1e-6), [(sk.joint_names[j], s1[j], s0[j]) for j in np.flatnonzero(s1 > 1.5 * s0 + 1e-6)]
    assert np.abs(footskate_cleanup(clean, fp).motion.channels - clean.channels).max() < 1e-6


# --------------------------------------------------------------------------- units
def test_solve_leg_reaches_targets_and_keeps_swivel():
    asf, m, fp = setup("16_11")
    sk = m.skeleton
    fk = m.fk()
    c = ik.leg_chains(m)[0]
    rng = np.random.default_rng(1)
    F = m.n_frames
    H = fk.starts[:, c.femur]
    A = fk.positions[:, c.tibia]
    T = A + rng.normal(scale=1.0, size=(F, 3))  # ~6 cm moves, file units
    hipR = fk.rotations[:, c.hip]
    Lf = np.matmul(np.transpose(hipR, (0, 2, 1)), fk.rotations[:, c.femur])
    knee = m.channels[:, c.knee_col]
    sol = ik.solve_leg(sk, c, hipR, H, Lf, knee, T, 0.0)
    Dmax = ik.reach(sk, c, knee)
    reachable = np.linalg.norm(T - H, axis=1) < Dmax * 0.999
    assert reachable.mean() > 0.5
    assert np.abs(sol.ankle - T)[reachable].max() < 1e-9
    # the same through FK of the written channels
    ch = np.array(m.channels)
    ch[:, c.knee_col] = sol.knee
    from mocapviewer.core.kinematics import channels_from_local_rotations
    L = np.empty((F, sk.n_joints, 3, 3))
    L[:, c.femur] = sol.L_femur
    ch = channels_from_local_rotations(sk, L, ch, joints=[c.femur])
    A2 = m.with_channels(ch).global_positions()[:, c.tibia]
    assert np.abs(A2 - T)[reachable].max() < 1e-8
    # swivel: the knee stays on the same side of the hip-ankle axis as before
    K0 = fk.positions[:, c.femur]
    K1 = m.with_channels(ch).global_positions()[:, c.femur]
    ax0, ax1 = ik.unit(A - H), ik.unit(T - H)
    s0 = ik.unit((K0 - H) - np.sum((K0 - H) * ax0, axis=1)[:, None] * ax0)
    s1 = ik.unit((K1 - H) - np.sum((K1 - H) * ax1, axis=1)[:, None] * ax1)
    assert np.sum(s0 * s1, axis=1)[reachable].min() > 0.95
    # an unchanged target leaves the leg as it was
    same = ik.solve_leg(sk, c, hipR, H, Lf, knee, A, 0.0)
    assert np.abs(same.knee - knee).max() < 1e-9
    assert np.abs(same.L_femur - Lf).max() < 1e-9


def test_point_two_axis_cmu_foot():
    asf, m, fp = setup("07_01")
    sk = m.skeleton
    c = ik.leg_chains(m)[1]
    d = sk.Cinv[c.foot] @ ik.unit(c.toe_offset[None])[0]
    rng = np.random.default_rng(3)
    ang = rng.uniform(-40, 40, size=(200, 2))
    from mocapviewer.core.rotations import euler_matrices
    v = euler_matrices(c.foot_order, ang) @ d
    got = ik.point_two_axis(c.foot_order, d, v, ang + rng.normal(scale=2.0, size=ang.shape))
    assert np.allclose(euler_matrices(c.foot_order, got) @ d, v, atol=1e-9)
    assert np.allclose(got, ang, atol=1e-6)


def test_min_norm_in_balls_against_brute_force():
    rng = np.random.default_rng(7)
    n = 300
    c1, c2 = rng.normal(size=(n, 3)) * 2, rng.normal(size=(n, 3)) * 2
    r1, r2 = rng.uniform(0.5, 2.5, n), rng.uniform(0.5, 2.5, n)
    a1 = np.ones(n, bool)
    a2 = rng.uniform(size=n) < 0.7
    d = min_norm_in_balls(c1, r1, a1, c2, r2, a2)
    # brute force on a random cloud of feasible points
    for i in range(0, n, 7):
        pts = c1[i] + ik.unit(rng.normal(size=(4000, 3))) * (rng.uniform(size=(4000, 1)) ** (1 / 3)) * r1[i]
        feas = pts if not a2[i] else pts[np.linalg.norm(pts - c2[i], axis=1) <= r2[i]]
        if len(feas) == 0:
            continue
        assert np.linalg.norm(d[i] - c1[i]) <= r1[i] + 1e-7
        if a2[i]:
            assert np.linalg.norm(d[i] - c2[i]) <= r2[i] + 1e-7
        assert np.linalg.norm(d[i]) <= np.linalg.norm(feas, axis=1).min() + 1e-7


def test_blend_eases_out_smoothly():
    F = 100
    mask = np.zeros(F, bool)
    mask[40:60] = True
    v = np.zeros(F)
    v[40:60] = 1.0
    b = blend_values(v, mask, 10)
    assert np.all(b[40:60] == 1.0)
    assert b[29] == 0.0 and b[71] == 0.0
    assert 0 < b[35] < 1 and 0 < b[65] < 1
    assert np.abs(np.diff(b)).max() < 0.2


def test_slide_metric():
    p = np.zeros((10, 3))
    p[:, 0] = np.linspace(0, 1, 10)
    p[:, 1] = 5.0  # vertical motion does not count
    assert slide(p, [(0, 9)], 2.0) == [pytest.approx(2.0)]
    assert slide(p, [(3, 3)]) == [0.0]


def test_bad_input():
    asf, m, fp = setup("07_01")
    from mocapviewer.editing.footskate import FootskateError
    with pytest.raises(FootskateError):
        footskate_cleanup(m, fp, max_stretch=0.5)
    r = footskate_cleanup(m, {})  # no plants: nothing to do
    assert np.array_equal(r.motion.channels, m.channels)


def test_compiled_and_numpy_solvers_agree():
    asf, m, fp = setup("16_11")
    e, r, new = edited("16_11", 1.0)
    if not ik.HAVE_JIT:
        pytest.skip("numba is not available: only the numpy solver runs")
    slow = footskate_cleanup(e.motion, fp, jit=False)
    assert np.abs(slow.motion.channels - r.motion.channels).max() < 1e-8


def _with_length_dofs(tmp_path):
    """07.asf with an ``l`` dof on both thighs and shins, and 07_01 in that layout (l = 0)."""
    import re
    txt = (ASSETS / "07.asf").read_text()
    for bone in ("lfemur", "ltibia", "rfemur", "rtibia"):
        pat = re.compile(r"(name %s\n.*?dof [^\n]*)(\n\s*limits [^\n]*(?:\n\s*\([^\n]*\))*)" % bone, re.S)
        txt = pat.sub(lambda m: m.group(1) + " l" + m.group(2) + "\n           (-10.0 10.0)", txt, count=1)
    asf = tmp_path / "07l.asf"
    asf.write_text(txt)
    from mocapviewer.io.asf import read_asf
    sk, _ = read_asf(asf)
    _, m, fp = setup("07_01")
    ch = np.zeros((m.n_frames, sk.n_channels))
    src = {name: i for i, name in enumerate(m.skeleton.channel_names)}
    for k, name in enumerate(sk.channel_names):
        if name in src:
            ch[:, k] = m.channels[:, src[name]]
    from mocapviewer.core.motion import Motion
    return str(asf), Motion(sk, ch, name="07_01l"), fp


def test_stretch_is_stored_in_l_channels_and_saved(tmp_path):
    asf, m, fp = _with_length_dofs(tmp_path)
    sk = m.skeleton
    # the l channels change nothing but the stretch: without stretch the clean-up is the plain
    # skeleton's (with it, a leg may stretch 0.2 % where the plain one moves the root instead)
    plain = footskate_cleanup(setup("07_01")[1], fp).motion
    same = footskate_cleanup(m, fp, max_stretch=0.0).motion
    cols = [k for k, n in enumerate(sk.channel_names) if n[1] != "l"]
    assert np.abs(same.channels[:, cols] - plain.channels).max() < 1e-6
    # two heel plants held at once but two metres apart: the legs cannot both reach
    plants = {"left_heel": [[0, 20]], "right_heel": [[20, 315]], "left_toe": [], "right_toe": []}
    r = footskate_cleanup(m, plants, max_stretch=0.03, max_slide=10.0)
    assert r.report["stretch_stored"] is True
    used = max(v["stretch_used_max"] for v in r.report["legs"].values())
    assert 1.0 < used <= 1.03 + 1e-12
    back = saved(tmp_path, asf, r.motion)
    lcols = [k for k, n in enumerate(sk.channel_names) if n[1] == "l"]
    assert np.abs(back.channels[:, lcols]).max() > 0  # the file keeps the stretch
    L0 = np.array([j.length for j in sk.joints])
    L1 = bone_lengths(back)
    ok = L0 > 0
    assert np.all(L1[:, ok] <= L0[ok] * 1.03 + 1e-9) and L1[:, ok].max(axis=0).max() > 0
    grew = (L1[:, ok] / L0[ok]).max()
    assert 1.0 < grew <= 1.03 + 1e-9
    # without the l dofs nothing can stretch
    r0 = footskate_cleanup(setup("07_01")[1], plants, max_stretch=0.03, max_slide=10.0)
    assert r0.report["stretch_stored"] is False
    assert max(v["stretch_used_max"] for v in r0.report["legs"].values()) == 1.0


def test_unchanged_path_on_raw_capture_keeps_the_motion():
    """Issue 7: with the path unchanged, path editing plus clean-up on the RAW 07_01 (through
    the console, as a user would) keeps the motion: it only pins what the capture lets slide
    within its plants, so no joint angle changes much, the root is hardly lowered, the
    planted points hold and nothing pops.  (Before the fix: 38 degrees on ltibia.rx and the
    root 5 cm lower: the reach was capped at 98 % of the straight leg, which a walk's stance
    leg exceeds, and the targets pulled the rising heel and the rolling toe back.)"""
    from mocapviewer.console import cmd_core, cmd_footplants, cmd_path  # noqa: F401
    from mocapviewer.console.registry import Context, run_line
    from mocapviewer.store import MotionStore
    ctx = Context(MotionStore())
    asf, amc = map(str, CASES["07_01"])
    assert run_line(ctx, f'load "{asf}" "{amc}" as w')["ok"]
    r = run_line(ctx, "root_path w")
    assert r["ok"], r
    x, z = r["result"]["control_points"][2]
    r = run_line(ctx, f"move_control_point w 2 {x!r} {z!r}")
    assert r["ok"], r
    e = ctx.store.get("w")
    raw, out = e.original, e.motion
    assert out is not raw and out.n_frames == raw.n_frames
    sk = raw.skeleton
    from mocapviewer.editing.footskate import repair_glitches
    fixed = repair_glitches(raw, e.effective_footplants())[0]  # the raw capture with its one-frame glitches repaired
    rot = [k for k, (_, d) in enumerate(sk.channel_names) if d in ("rx", "ry", "rz")]
    change = np.abs(out.channels[:, rot] - fixed.channels[:, rot]).max()
    # was 38 degrees; what is left is at one toe-off where the knee is straight: the capture's
    # toe slides 4 cm within its plant there, and pinning it at a straight leg costs ~20
    # degrees of knee for a few frames (median change below)
    assert change < 25.0, change
    ty = sk.channel_index(sk.joints[0].name, "ty")
    drop = (fixed.channels[:, ty] - out.channels[:, ty]).max() * sk.metres_per_unit
    assert drop < 0.025, drop  # was 5 cm (1.4-2.0 cm since the plant ends are read like a person: see above)
    xz = [sk.channel_index(sk.joints[0].name, d) for d in ("tx", "tz")]
    assert np.abs(out.channels[:, xz] - fixed.channels[:, xz]).max() * sk.metres_per_unit < 1e-6
    plants = e.effective_footplants()
    slides = foot_slides(out, plants)
    assert max(max(v) for v in slides.values() if v) <= 0.002, slides
    s0, s1 = max_angle_steps(raw), max_angle_steps(out)
    bad = [(sk.joint_names[j], round(s1[j], 2), round(s0[j], 2)) for j in range(len(s0)) if s1[j] > 1.5 * s0[j] + 1e-6]
    assert not bad, bad
    # most frames change by little: the median change of the leg angles is a degree or so
    legs = [sk.channel_index(j, d) for j in ("lfemur", "ltibia", "lfoot", "rfemur", "rtibia", "rfoot")
            for d in sk.joints[sk.index(j)].dofs]
    assert np.median(np.abs(out.channels[:, legs] - fixed.channels[:, legs])) < 1.5


def test_short_break_in_a_plant_does_not_lift_the_foot(tmp_path):
    """A detector's break of a few frames inside a heel plant (seen in a motion-graph walk:
    heel [3394, 3445] then [3450, 3452]) once gave the heel two targets a few mm apart; the
    heel-toe distance then forced the heel 5 cm up and the knee jumped 14 degrees in a frame.
    Such breaks are closed (the heel holds through them), a real re-plant is not."""
    from mocapviewer.editing.footskate import bridge_gaps
    asf, m, fp = setup("07_01")
    e, _, _ = edited("07_01", 1.0)
    plants = {p: [list(iv) for iv in v] for p, v in fp.items() if p in ("left_heel", "left_toe",
                                                                     "right_heel", "right_toe")}
    s, t = plants["right_heel"][1]
    cut = s + (t - s) * 2 // 3
    plants["right_heel"][1:2] = [[s, cut], [cut + 4, t]]
    r = footskate_cleanup(e.motion, plants)
    back = saved(tmp_path, asf, r.motion)
    mpu = m.skeleton.metres_per_unit
    h_in = foot_points(e.motion)["right_heel"][s:t + 1, 1] * mpu
    h_out = foot_points(back)["right_heel"][s:t + 1, 1] * mpu
    assert np.abs(h_out - h_in).max() < 0.01
    assert max(foot_slides(back, {"right_heel": [[s, t]]})["right_heel"]) <= 0.002
    s0, s1 = max_angle_steps(m), max_angle_steps(back)
    assert np.all(s1 <= 1.5 * s0 + 1e-6)
    # the rule itself: close in time and place -> merged; far in place -> kept apart
    pts = np.zeros((40, 3))
    pts[17:, 0] = 1.0  # the point moves 1 (file unit) between frames 16 and 17
    assert bridge_gaps([(0, 5), (9, 12)], pts, 6, 0.02) == [(0, 12)]
    assert bridge_gaps([(0, 15), (19, 30)], pts, 6, 0.02) == [(0, 15), (19, 30)]
    assert bridge_gaps([(0, 5), (20, 30)], pts, 6, 0.02) == [(0, 5), (20, 30)]


@pytest.mark.parametrize("trial", ["05_10", "05_13"])
@pytest.mark.parametrize("metres", [0.5, 1.0])
def test_bent_dance_cleanup_does_not_pop(trial, metres, tmp_path):
    """A dance (../shared) carried along a bent path and cleaned up: every joint turns at most
    1.5x its fastest in the original (before: a knee jumped 19 degrees in one frame where a
    heel lifted off under a held toe; a heel was forced 10 cm up between two heel plants that
    slid apart under one toe plant; and a toe target placed from a heel target 24 cm behind
    its sliding heel turned the foot round).  Plants that cannot be held are reported."""
    from conftest import shared_file
    from mocapviewer.editing.footskate import repair_glitches
    asf = str(shared_file("cmu/05/05.asf"))
    m = mocapviewer.load(asf, str(shared_file(f"cmu/05/{trial}.amc")))
    fp = detect_footplants(m)
    base, _ = repair_glitches(m, fp)
    c = P.fit_path(base)
    e = P.edit_path(base, c, sideways(c, c.n_ctrl // 2, metres, m.skeleton.metres_per_unit))
    plants = e.map_footplants(fp)
    r = footskate_cleanup(e.motion, plants, repair=False)
    back = saved(tmp_path, asf, r.motion)
    # against the original, or the edited motion where the path edit itself turns faster
    # (05_13's root, turned with its bent path: 1.50x the original)
    s0 = np.maximum(max_angle_steps(m), max_angle_steps(e.motion))
    s1 = max_angle_steps(back)
    bad = [(m.skeleton.joint_names[j], round(s1[j], 2), round(s0[j], 2)) for j in range(len(s0))
           if s1[j] > 1.5 * s0[j] + 1e-6]
    assert not bad, bad
    assert max_angle_steps(e.motion)[0] <= 1.6 * max_angle_steps(m)[0]  # and the edit's turn stays moderate
    skipped = {(p, tuple(iv)) for p, iv in r.report["skipped_plants"]}
    held = {p: [iv for iv in v if (p, tuple(iv)) not in skipped] for p, v in holds(plants).items()}
    assert sum(len(v) for v in held.values()) >= 4
    assert max(max(v) for v in foot_slides(back, held).values() if v) <= 0.002


def test_heel_plants_a_toe_spans_are_placed_from_its_target(tmp_path):
    """05_10 (../shared) bent 1 m, with the lenient (unrefined) plants: a toe plant [73, 159]
    spans two heel plants that slid apart in the edited dance.  The toe target is placed from
    the first heel plant's; the second, shorter one ([135, 141]) is then placed from the toe
    target at the foot's own length, so the toe keeps one place, the foot its length, and
    nothing pops.  (The rule for targets the foot cannot join, LIFT_M, is tested on its own in
    test_footskate_stages.py.)"""
    from conftest import shared_file
    from mocapviewer.analysis import footplants as fpm
    from mocapviewer.editing import footskate as fs
    asf = str(shared_file("cmu/05/05.asf"))
    m = mocapviewer.load(asf, str(shared_file("cmu/05/05_10.amc")))
    plants = fpm.detect_footplants(m, params=fpm.Params(refine=False))
    base, _ = fs.repair_glitches(m, plants)
    c = P.fit_path(base)
    e = P.edit_path(base, c, sideways(c, c.n_ctrl // 2, 1.0, m.skeleton.metres_per_unit))
    mp = e.map_footplants(plants)
    assert [135, 141] in mp["left_heel"] and [73, 159] in mp["left_toe"]
    s0 = max_angle_steps(m)
    r = footskate_cleanup(e.motion, mp, repair=False)
    assert not [p for p, iv in r.report["skipped_plants"] if p.startswith("left")], r.report["skipped_plants"]
    back = saved(tmp_path, asf, r.motion)
    assert np.all(max_angle_steps(back) <= 1.5 * s0 + 1e-6)
    # both held where they are placed: the toe at one place through both heel plants
    sl = foot_slides(back, {"left_heel": [[135, 141]], "left_toe": [[73, 159]]})
    assert sl["left_heel"][0] <= 0.002 and sl["left_toe"][0] <= 0.002, sl


@pytest.mark.parametrize("jit", [True, False])
def test_out_of_reach_target_does_not_pull_the_root_down_by_the_solver_drift(jit):
    """A toe plant held to a straight-knee toe-off of the raw 07_01 (left heel [60, 112], toe
    [67, 115]: its ball slides 4 cm in the plant) puts the ankle target a few mm out of the
    leg's reach.  The solver's steps then kept adding the same miss to the ankle target, and
    the next pass lowered the root by 12 misses: 3.3 cm and 32 degrees of knee.  It now
    returns the place the ankle needs (the last solved ankle plus its miss), the root moves by
    what is missing, and the compiled and numpy solvers agree on it."""
    if jit and not ik.HAVE_JIT:
        pytest.skip("numba is not available")
    asf, m, _ = setup("07_01")
    plants = {"left_heel": [[60, 112], [194, 234]], "left_toe": [[0, 5], [67, 115], [199, 244]],
              "right_heel": [[0, 15], [126, 150], [256, 273]], "right_toe": [[3, 54], [133, 183], [262, 315]]}
    r = footskate_cleanup(m, plants, jit=jit)
    sk = m.skeleton
    knee = sk.channel_index("ltibia", "rx")
    assert np.abs(r.motion.channels[:, knee] - m.channels[:, knee]).max() < 20.0
    assert r.report["root_offset_max_m"] < 0.02
    assert r.report["legs"]["left"]["max_error_m"] < 1e-6  # and the targets are met
    assert max(max(v) for v in foot_slides(r.motion, plants).values()) <= 0.002
    if jit:
        slow = footskate_cleanup(m, plants, jit=False)
        assert np.abs(slow.motion.channels - r.motion.channels).max() < 1e-8


def test_plain_walk_cleanup_leaves_the_knees_nearly_alone():
    """The raw 07_01 cleaned with its detected plants (no path edit): the root and knees move
    only where the capture's plants need it.  A second pass (the left toe-off is out of
    reach) once smoothed the whole root translation again and lowered the root where no
    pass needed it: the mean knee change went from 1.9 / 1.7 degrees to 2.9 / 3.2."""
    asf, m, fp = setup("07_01")
    r = footskate_cleanup(m, fp)
    sk = m.skeleton
    for j in ("ltibia", "rtibia"):
        k = sk.channel_index(j, "rx")
        assert np.abs(r.motion.channels[:, k] - m.channels[:, k]).mean() < 2.2, j
    moved = np.abs(r.root_offset).sum(axis=1) > 1e-9
    assert moved.sum() < 0.85 * m.n_frames


def test_pivot_about_the_toe_is_smooth_near_a_straight_leg():
    """_pivot_ankle: the ankle on the toe's sphere at the input's hip distance, nearest its
    rigid place.  Exactly so (soft 0) it swings round the toe like the square root of the
    slack near a straight leg and foot (a dancer on the ball: 17 mm in one frame); the
    default keeps it smooth there and is the exact meeting point elsewhere."""
    from mocapviewer.editing.footskate import _pivot_ankle
    T = np.zeros((1, 3))
    H = np.array([[0.0, 0.9, 0.0]])
    r1 = 0.12
    A = np.array([[0.05, np.sqrt(r1 ** 2 - 0.05 ** 2), 0.0]])  # rigid place on the toe's sphere
    # away from the straight leg: the exact point of the two spheres' circle nearest A
    r2 = np.array([0.80])
    P = _pivot_ankle(T, r1, H, r2, A)
    P0 = _pivot_ankle(T, r1, H, r2, A, soft=0.0, floor=0.0)
    assert abs(np.linalg.norm(P0 - T) - r1) < 1e-12 and abs(np.linalg.norm(P0 - H) - 0.80) < 1e-12
    assert np.linalg.norm(P - P0) < 5e-4 and abs(np.linalg.norm(P - T) - r1) < 1e-12
    # where A already is at the hip distance it stays where it is
    ra = np.linalg.norm(A - H, axis=1)
    assert np.abs(_pivot_ankle(T, r1, H, ra, A) - A).max() < 1e-12
    # a sweep of the hip distance through the straight line (|H - T| = r1 + r2): steps of
    # 0.05 mm in r2
    r2s = np.linspace(0.9 - r1 - 0.004, 0.9 - r1 + 0.004, 161)
    n = r2s.size
    Ts, Hs, As = np.repeat(T, n, 0), np.repeat(H, n, 0), np.repeat(A, n, 0)
    exact = _pivot_ankle(Ts, r1, Hs, r2s, As, soft=0.0, floor=0.0)
    soft = _pivot_ankle(Ts, r1, Hs, r2s, As)
    step_exact = np.linalg.norm(np.diff(exact, axis=0), axis=1).max()
    step_soft = np.linalg.norm(np.diff(soft, axis=0), axis=1).max()
    assert step_exact > 2e-3  # 2 mm for 0.05 mm of distance
    assert step_soft < 0.5e-3, step_soft
    assert np.allclose(np.linalg.norm(soft - Ts, axis=1), r1, atol=1e-12)  # the foot keeps its length


def test_pivot_search_compiled_agrees_with_numpy():
    """_pivot_ankle's compiled angle search gives the numpy reference's ankles, over random
    toe-hip geometries (straight legs, targets out of reach, a rigid place on the line)."""
    from mocapviewer.editing.footskate import _pivot_ankle
    if not ik.HAVE_JIT:
        pytest.skip("numba not installed")
    rng = np.random.default_rng(7)
    n = 500
    T = rng.normal(size=(n, 3)) * 0.05
    H = T + np.array([0.0, 0.85, 0.0]) + rng.normal(size=(n, 3)) * 0.05
    r1 = 0.12
    d = rng.normal(size=(n, 3))
    A = T + r1 * d / np.linalg.norm(d, axis=1, keepdims=True)
    A[:5] = T[:5] + r1 * (H[:5] - T[:5]) / np.linalg.norm(H[:5] - T[:5], axis=1, keepdims=True)
    r2 = np.linalg.norm(A - H, axis=1) + rng.normal(size=n) * 0.02
    for soft, rmax in ((None, None), (0.0, None), (None, r2 + 0.005)):
        fast = _pivot_ankle(T, r1, H, r2, A, soft=soft, rmax=rmax)
        slow = _pivot_ankle(T, r1, H, r2, A, soft=soft, rmax=rmax, jit=False)
        assert np.abs(fast - slow).max() < 1e-12


def test_one_frame_heel_plant_under_a_toe_plant_does_not_slide_the_toe():
    """A one-frame heel plant inside a toe plant placed from another heel plant (seen in a
    motion-graph walk): it always "holds" (a single frame does not travel), and left where it
    was the foot's length split the mismatch between it and the toe, which slid 5.7 mm; it is
    placed from the toe target like any shorter heel plant, and cleaning the result again
    changes nothing."""
    asf, m, fp = setup("07_01")
    plants = {p: [list(iv) for iv in fp[p]] for p in ("right_heel", "right_toe")}
    plants["left_heel"] = [[60, 80], [100, 100]]
    plants["left_toe"] = [[67, 112]]
    r = footskate_cleanup(m, plants)
    sl = foot_slides(r.motion, plants)
    assert sl["left_toe"][0] <= 0.0005 and sl["left_heel"][1] <= 0.0005, sl  # was 1.6 mm
    again = footskate_cleanup(r.motion, plants, repair=False)
    assert np.abs(again.motion.channels - r.motion.channels).max() < 1e-6


def test_bridge_gaps_keeps_two_held_plants_apart():
    """Two plants of a point close in time and place merge (a detector's break), except when
    each already holds: then they are two places (a cleaned heel pinned 7 mm apart at two
    plants, merged on a second clean-up, was placed anew: not a fixed point)."""
    from mocapviewer.editing.footskate import bridge_gaps
    pts = np.zeros((40, 3))
    pts[20:, 0] = 0.007  # the second plant 7 mm from the first, each still
    assert bridge_gaps([(0, 15), (20, 30)], pts, 6, 0.02) == [(0, 30)]
    assert bridge_gaps([(0, 15), (20, 30)], pts, 6, 0.02, hold=0.0015) == [(0, 15), (20, 30)]
    pts[10:16, 0] = np.linspace(0.0, 0.007, 6)  # the first one slides into the second's place
    assert bridge_gaps([(0, 15), (20, 30)], pts, 6, 0.02, hold=0.0015) == [(0, 30)]
    # a short still plant broken by the detector, the point where it was: still one plant
    pts = np.zeros((40, 3))
    pts[:, 0] = 0.0001 * np.arange(40)  # creeping 0.1 mm a frame
    assert bridge_gaps([(0, 7), (14, 15)], pts, 6, 0.02, hold=0.0015) == [(0, 15)]


def test_foot_spinning_on_its_heel_is_let_go_and_cleanup_is_a_fixed_point(tmp_path):
    """137_04 (../shared) bent 1 m: the left foot spins 114 degrees on its heel through a long
    heel plant [919, 1153] under a toe plant [916, 1196] (the gait detector's).  Heel and toe
    cannot both be held; the toe, which travels round the heel, is let go (reported), on the
    first clean-up and on a second one (pinning the heel brings the toe's slide under
    max_slide, so the slide alone would not let it go there)."""
    from conftest import shared_file
    asf = str(shared_file("cmu/137/137.asf"))
    m = mocapviewer.load(asf, str(shared_file("cmu/137/137_04.amc")))
    fp = detect_footplants(m)
    from mocapviewer.editing.footskate import repair_glitches
    base, _ = repair_glitches(m, fp)
    c = P.fit_path(base)
    e = P.edit_path(base, c, sideways(c, c.n_ctrl // 2, 1.0, m.skeleton.metres_per_unit))
    plants = e.map_footplants(fp)
    assert [919, 1153] in plants["left_heel"] and [916, 1196] in plants["left_toe"]
    r = footskate_cleanup(e.motion, plants)
    assert ["left_toe", [916, 1196]] in r.report["skipped_plants"]
    again = footskate_cleanup(r.motion, plants, repair=False)
    assert ["left_toe", [916, 1196]] in again.report["skipped_plants"]
    assert np.abs(again.motion.channels - r.motion.channels).max() < 1e-6
    assert foot_slides(r.motion, {"left_heel": [[919, 1153]]})["left_heel"][0] <= 0.002


def _held_and_fixed(m, plants):
    r = footskate_cleanup(m, plants)
    skipped = {(p, tuple(iv)) for p, iv in r.report["skipped_plants"]}
    held = {p: [iv for iv in v if (p, tuple(iv)) not in skipped] for p, v in plants.items()}
    sl = foot_slides(r.motion, held)
    again = footskate_cleanup(r.motion, plants, repair=False)
    return r, max(max(v) for v in sl.values() if v), np.abs(again.motion.channels - r.motion.channels).max()


@pytest.mark.parametrize("case", ["reversed", "held toe", "dropped heel"])
def test_chain_placement_backwards_with_a_held_toe_and_after_a_drop(case):
    """131_04 (../shared) variants of the rocking foot's chain: played backwards (the toe's
    heel comes after it, and the earlier one is longer: 4.7 mm and 3.2 degrees on a second
    clean-up); a toe plant cut to its still core, so it already holds next to a moved heel
    (2.2 mm); and the first heel plant lengthened so that the foot spins on it and it is let
    go (the plants placed from it were pinned 11 cm from the capture, 41 degrees on a second
    clean-up).  Every held plant holds and a second clean-up changes nothing.  (The gait
    detector's intervals: toe [255, 322] cut to [297, 302], heel [200, 215] lengthened to
    [200, 232] beside the toe plant it overlaps, [216, 219] lengthened to [216, 234].)"""
    from conftest import shared_file
    from mocapviewer.core.motion import Motion
    m = mocapviewer.load(str(shared_file("cmu/131/131.asf")), str(shared_file("cmu/131/131_04.amc")))
    parts = ("left_heel", "left_toe", "right_heel", "right_toe")
    if case == "reversed":
        m = Motion(m.skeleton, np.ascontiguousarray(m.channels[::-1]), fps=m.fps, name="rev")
    fp = detect_footplants(m)
    plants = {p: [list(map(int, iv)) for iv in holds(fp)[p]] for p in parts}  # what a clean-up pins
    if case == "held toe":
        assert [255, 322] in plants["left_toe"]
        plants["left_toe"] = [iv if iv != [255, 322] else [297, 302] for iv in plants["left_toe"]]
    if case == "dropped heel":
        assert [200, 215] in plants["left_heel"] and [216, 219] in plants["left_toe"]
        plants["left_heel"] = [iv if iv != [200, 215] else [200, 232] for iv in plants["left_heel"]]
        plants["left_toe"] = [iv if iv != [216, 219] else [216, 234] for iv in plants["left_toe"]]
    r, worst, second = _held_and_fixed(m, plants)
    assert worst <= 0.002, worst
    assert second < 1e-6, second
    if case == "dropped heel":
        assert ["left_heel", [200, 232]] in r.report["skipped_plants"]
        why = dict(zip(map(str, r.report["skipped_plants"]), r.report["skipped_why"]))
        assert why[str(["left_heel", [200, 232]])] == "the foot spins on it"


def test_plants_let_go_say_why():
    """The report names why each plant it lets go was let go; the clean-up layer's summary
    and its one line carry it (here every plant sliding more than a 1 cm max_slide)."""
    from mocapviewer.store import evaluate as ev
    asf, m, fp = setup("07_01")
    r = footskate_cleanup(m, fp, max_slide=0.01)
    gone, why = r.report["skipped_plants"], r.report["skipped_why"]
    assert gone and len(why) == len(gone) and set(why) == {"it slides more than 1 cm"}
    summary = ev.cleanup_summary(r)
    assert summary["let_go"] == [[p, s, e, w] for (p, (s, e)), w in zip(gone, why)]
    p, (s, e) = gone[0]
    assert f"{p.replace('_', ' ')} {s}-{e} (it slides more than 1 cm)" in ev.let_go_text(summary)
    assert ev.let_go_text(ev.cleanup_summary(footskate_cleanup(m, fp))) is None


def test_chained_plants_of_a_rocking_foot_are_placed_along_the_chain():
    """131_04 (../shared), the raw capture cleaned with its detected plants: the left foot
    hands over heel [200, 215] -> toe [216, 219], then heel [240, 327] -> toe [255, 322] (the
    gait detector's).  Each plant is placed from the one it overlaps, so the foot keeps its
    length at every hand-over: every plant holds (the heel and the toe slid 8 mm, each at its
    own still place with the mismatch split between them), and a second clean-up changes
    nothing."""
    from conftest import shared_file
    m = mocapviewer.load(str(shared_file("cmu/131/131.asf")), str(shared_file("cmu/131/131_04.amc")))
    fp = detect_footplants(m)
    plants = holds(fp)  # what a clean-up pins (without the drags)
    assert [240, 327] in plants["left_heel"] and [216, 219] in plants["left_toe"] and [255, 322] in plants["left_toe"]
    r = footskate_cleanup(m, plants)
    assert not r.report["skipped_plants"]
    sl = foot_slides(r.motion, plants)
    assert max(max(v) for v in sl.values() if v) <= 0.002, sl
    again = footskate_cleanup(r.motion, plants, repair=False)
    assert np.abs(again.motion.channels - r.motion.channels).max() < 1e-6


def test_warm_up_compiles_what_a_path_drag_runs():
    """tools/setup.sh and the viewer's background warm-up run footskate.warm_up: afterwards a
    path edit with its clean-up (a drag step) needs no kernel compiled for it."""
    from mocapviewer.core import _jit
    if not _jit.have_numba():
        pytest.skip("numba is not installed")
    import numba
    from mocapviewer.console import Context, run_line
    from mocapviewer.editing import footskate as fs
    from mocapviewer.store import MotionStore
    assert fs.warm_up()

    def signatures():
        return {(m.__name__, k): len(v.signatures) for m in (fs, ik) for k, v in vars(m).items()
                if isinstance(v, numba.core.registry.CPUDispatcher)}
    before = signatures()
    assert before[("mocapviewer.editing.footskate", "_pivot_ankle_kernel")] >= 1
    assert before[("mocapviewer.editing.ik", "fixed_point_kernel")] >= 1
    ctx = Context(MotionStore())
    assert run_line(ctx, f"load {ASSETS / '07.asf'} {ASSETS / '07_02.amc'} as w")["ok"]
    cps = run_line(ctx, "root_path w")["result"]["control_points"]
    r = run_line(ctx, f"move_control_point w 2 {cps[2][0] + 0.3} {cps[2][1]}")
    assert r["ok"], r
    assert signatures() == before


def test_lru_shared_by_threads_keeps_its_accounting():
    """The edit stack's caches are read by the UI thread while the warm-up's clean-up runs in
    another: no lost or doubled entries in the byte count, no KeyError."""
    import threading
    from mocapviewer.core.cache import LRU
    lru = LRU(max_bytes=10 * 800, max_items=12)
    errors = []

    def work(seed):
        rng = np.random.default_rng(seed)
        try:
            for k in rng.integers(0, 40, 4000):
                v = lru.get(int(k), lambda: np.zeros(100))
                assert v.shape == (100,)
        except Exception as exc:  # noqa: BLE001 - reported below
            errors.append(exc)
    import sys
    threads = [threading.Thread(target=work, args=(s,)) for s in range(4)]
    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # threads switch often: an unlocked cache fails most runs
    try:
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(old)
    assert not errors, errors
    assert lru.bytes == 800 * len(lru) and len(lru) <= 10


def test_a_long_plant_on_a_bent_path_hands_over_without_a_jump(tmp_path):
    """HDM05's sneak (a 2-dof foot, one plant 1 s long) bent 0.5 m: the ankle jumped 10 mm in
    the frame its heel was let go under the held ball (with both held, the solve rolls a
    2-dof foot about the heel-ball line as it can, not as wanted; the ball alone now goes on
    from that foot), and on the toe tip the foot turned into the line of the leg as the hip
    drew away, 11.4 degrees in one frame against 2.7 at most in the capture (it is now held
    10 degrees off that line and the knee extends).  Measured on the saved AMC."""
    asf = str(DATA / "HDM_mm.asf")
    m = mocapviewer.load(asf, str(DATA / "HDM_mm_sneak2StepsLStart_011_120.amc"))
    fp = detect_footplants(m)
    c = P.fit_path(m)
    e = P.edit_path(m, c, sideways(c, c.n_ctrl // 2, 0.5, m.skeleton.metres_per_unit))
    plants = e.map_footplants(fp)
    r = footskate_cleanup(e.motion, plants)
    back = saved(tmp_path, asf, r.motion)
    assert max(max(v) for v in foot_slides(back, plants).values()) <= 0.002
    sk, mpu = m.skeleton, m.skeleton.metres_per_unit
    for side in ("left", "right"):
        A = back.global_positions()[:, sk.index(f"{side[0]}tibia")] * mpu
        acc = np.linalg.norm(np.diff(A, 2, axis=0), axis=1)  # acc[k]: the velocity change at frame k + 1
        toe = intervals_to_mask(plants[f"{side}_toe"], m.n_frames)
        for s, end in plants[f"{side}_heel"]:
            if end + 1 < m.n_frames and toe[end + 1]:  # the ball holds on after the heel is let go
                assert acc[end - 1:end + 2].max() < 0.003, (side, end, acc[end - 1:end + 2])
    s0, s1 = max_angle_steps(e.motion), max_angle_steps(back)
    foot = [sk.index("lfoot"), sk.index("rfoot")]
    assert (s1[foot] <= 3.0 * s0[foot]).all(), (s1[foot], s0[foot])


@pytest.mark.parametrize("trial,joint", [("137_33", "rfoot")])
def test_the_pivot_after_heel_and_ball_turns_as_the_input(trial, joint, tmp_path):
    """137_33 (an old man's walk, ../shared) bent 0.5 m: its right toe tip pivots on after its
    heel and ball were held together.  The pivot went on from the foot solved there turning
    as the wanted foot did, which eases the heel-to-ball swing out over the blend window: the
    foot turned 5.5 degrees a frame (the capture 1.5).  It turns as the input's foot now."""
    asf = str(shared_file("cmu/137/137.asf"))
    m = mocapviewer.load(asf, str(shared_file(f"cmu/137/{trial}.amc")))
    m = m.with_channels(m.channels[:2500])
    fp = detect_footplants(m)
    c = P.fit_path(m)
    e = P.edit_path(m, c, sideways(c, c.n_ctrl // 2, 0.5, m.skeleton.metres_per_unit))
    plants = e.map_footplants(fp)
    back = saved(tmp_path, asf, footskate_cleanup(e.motion, plants).motion)
    j = m.skeleton.index(joint)
    assert max_angle_steps(back)[j] <= 1.5 * max(max_angle_steps(m)[j], max_angle_steps(e.motion)[j])
