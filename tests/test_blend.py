"""Blending an averaged style into a motion (thesis 4.2): exactness, body parts, the root's
heading, tilt and travel, seams, foot skate; transitions."""
from __future__ import annotations

import importlib.util

import numpy as np
import pytest

import mocapviewer as mv
from mocapviewer.core import rotations as R
from mocapviewer.core.bodyparts import body_part_joints, leg_length
from mocapviewer.editing import averaging as A
from mocapviewer.editing import blend as B

from conftest import ASSETS, DATA

# Strike frames (first frames of the stances), read off the foot speeds (ends of the swings).
S7 = {"left": [63, 195], "right": [129, 259]}
S16 = {"left": [376, 512, 621, 702, 799, 927, 1109, 1264],
       "right": [328, 442, 575, 663, 748, 854, 1007, 1194, 1363]}
S33 = {"left": [275, 370, 467, 562, 659, 758, 865, 958, 1052, 1149, 1265, 1393, 1494, 1589, 1694, 1797, 1893,
                1978, 2076, 2164, 2264, 2364, 2467, 2574, 2685, 2791],
       "right": [315, 418, 513, 611, 705, 809, 910, 999, 1112, 1211, 1338, 1444, 1546, 1630, 1748, 1845, 1934,
                 2311, 2414, 2513, 2623, 2733]}


@pytest.fixture(scope="module")
def walk():
    return mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc")


@pytest.fixture(scope="module")
def styles():
    d = mv.load(ASSETS / "137.asf", ASSETS / "137_16.amc")
    o = mv.load(ASSETS / "137.asf", DATA / "137_33.amc")
    return {"drunk": (d, A.average_motion(d, S16, name="drunk")),
            "old": (o, A.average_motion(o, S33, name="old"))}


def _cols(skel, joints):
    return [int(skel.channel_offset[j] + k) for j in joints for k in range(skel.channel_count[j])]


def max_step(m):
    """(J,) largest frame-to-frame rotation (degrees) of each joint's local rotation."""
    q = A.local_quats(m)
    return np.degrees(R.quat_angle(q[1:], q[:-1])).max(axis=0)


def root_tilt(m):
    return np.degrees(R.tilt_angle(m.global_rotations()[:, 0]))


def heading(m, cycle=132):
    g = A.gait_frames(m, cycle)
    return np.degrees(g.heading), np.degrees(g.yaw)


@pytest.mark.parametrize("part", ["ALL", "LOWER", "UPPER", "LEFT_ARM", "HEAD"])
def test_ratio_zero_returns_the_motion(walk, styles, part):
    for _, avg in styles.values():
        out = B.blend(walk, avg, part, 0.0, S7).motion
        assert np.abs(out.channels - walk.channels).max() < 1e-9


@pytest.mark.parametrize("part", ["UPPER", "LOWER", "LEFT_LEG", "RIGHT_ARM", "SPINE", "HEAD"])
def test_joints_outside_the_part_are_exact(walk, styles, part):
    skel = walk.skeleton
    inside = set(body_part_joints(skel, part))
    outside = [j for j in range(skel.n_joints) if j not in inside]
    out = B.blend(walk, styles["drunk"][1], part, 1.0, S7).motion
    cols = _cols(skel, outside)
    assert np.array_equal(out.channels[:, cols], walk.channels[:, cols])
    inside_cols = _cols(skel, sorted(inside))
    assert np.abs(out.channels[:, inside_cols] - walk.channels[:, inside_cols]).max() > 1.0  # it did change


def test_upper_at_one_keeps_every_lower_channel(walk, styles):
    skel = walk.skeleton
    lower = _cols(skel, body_part_joints(skel, "LOWER"))
    for _, avg in styles.values():
        out = B.blend(walk, avg, "UPPER", 1.0, S7).motion
        assert np.array_equal(out.channels[:, lower], walk.channels[:, lower])


def test_ratio_one_follows_the_style_track(walk, styles):
    """At ratio 1 a non-root joint's rotation is the averaged one at the mapped phase (up to
    the projection of 1- and 2-dof joints and the seam smoothing)."""
    avg = styles["old"][1]
    plan = B.BlendPlan(walk, avg, "LEFT_LEG", S7, seam=0)
    out = plan.motion_at(1.0)
    q_out = A.local_quats(out)
    femur = walk.skeleton.index("lfemur")
    k = list(plan.mj).index(femur)
    assert np.degrees(R.quat_angle(q_out[:, femur], plan.T[:, k])).max() < 1e-6
    # and the track at frame s + u*(e-s) of a step is the averaged sample u*N
    s, e = S7["left"][0], S7["right"][0]
    f = s + (e - s) // 2
    u = (f - s) / (e - s)
    ref = R.sample_quats(avg.left.quats, np.array([u * avg.left.n]))[0, avg.joint_names.index("lfemur")]
    assert np.degrees(R.quat_angle(plan.T[f, k], ref)) < 1e-6


@pytest.mark.parametrize("ratio", [0.1, 0.37, 0.5, 0.83])
def test_ratio_is_the_fraction_of_the_way_to_the_style(walk, styles, ratio):
    """For a 3-dof joint the result lies on the slerp arc: its angle to MOTION is RATIO times
    the angle between MOTION and the style track, and the rest of the way remains."""
    plan = B.BlendPlan(walk, styles["drunk"][1], "ALL", S7)
    out = plan.motion_at(ratio)
    q_out = A.local_quats(out)
    for name in ("lfemur", "lhumerus", "thorax"):
        j = walk.skeleton.index(name)
        k = list(plan.mj).index(j)
        full = R.quat_angle(plan.q_m[:, k], plan.T[:, k])
        assert np.allclose(R.quat_angle(plan.q_m[:, k], q_out[:, j]), ratio * full, atol=1e-7)
        assert np.allclose(R.quat_angle(q_out[:, j], plan.T[:, k]), (1 - ratio) * full, atol=1e-7)


@pytest.mark.parametrize("part", ["ALL", "UPPER", "LOWER", "HEAD"])
def test_preview_matches_the_applied_result(walk, styles, part):
    """The slider's preview (FK from the blended rotations) is the applied blend's FK up to
    the projection of 1- and 2-dof bones: within 3 mm; exact at ratio 0."""
    plan = B.BlendPlan(walk, styles["drunk"][1], part, S7)
    mpu = walk.skeleton.metres_per_unit
    for r in (0.0, 0.5, 1.0):
        pos, starts = plan.preview(r)
        fk = plan.motion_at(r).fk()
        tol = 1e-9 if r == 0 else 0.003
        assert np.abs(pos - fk.positions).max() * mpu <= tol
        assert np.abs(starts - fk.starts).max() * mpu <= tol


ACCEPT = [(s, p, r) for s in ("drunk", "old") for p in ("ALL", "LOWER") for r in (0.5, 1.0)]


@pytest.fixture(scope="module")
def detected(walk, styles):
    """The same inputs with every stance from the foot-plant detection instead of given frames."""
    from mocapviewer.analysis.footplants import detect_footplants, stances
    det = lambda m: A.strikes_from_stances(stances(detect_footplants(m)))  # noqa: E731
    return {"walk": det(walk), **{k: (src, A.average_motion(src, det(src), name=k)) for k, (src, _) in styles.items()}}


@pytest.mark.parametrize("stances", ["given", "detected"])
@pytest.mark.parametrize("style,part,ratio", ACCEPT)
def test_acceptance_on_07_01(walk, styles, detected, style, part, ratio, stances):
    if stances == "given":
        src, avg = styles[style]
        strikes = S7
    else:
        src, avg = detected[style]
        strikes = detected["walk"]
    out = B.blend(walk, avg, part, ratio, strikes, cleanup=False).motion
    # tilt within the range of the two inputs
    t_in = np.concatenate([root_tilt(walk), root_tilt(src)])
    t_out = root_tilt(out)
    assert t_in.min() - 1e-6 <= t_out.min() and t_out.max() <= t_in.max() + 1e-6
    # heading (the facing angle over a gait cycle) follows 07_01's within 5 degrees ...
    h_out, _ = heading(out)
    h_in, _ = heading(walk)
    assert np.abs(h_out - h_in).max() < 5.0
    # ... and 07_01's path: the direction of travel, over a cycle
    p_in, p_out = walk.global_positions()[:, 0], out.global_positions()[:, 0]

    def travel_dir(p):
        v = A.smooth(np.gradient(p[:, [0, 2]], axis=0), 132)
        return np.degrees(np.arctan2(v[:, 0], v[:, 1]))

    assert np.abs(travel_dir(p_out) - travel_dir(p_in)).max() < 5.0
    assert np.abs(h_out - travel_dir(p_in))[66:-66].max() < 5.0
    # no pops: no joint turns between two frames by more than 1.5x the inputs' largest
    bound = np.maximum(max_step(walk), max_step(src))
    assert np.all(max_step(out) <= 1.5 * bound + 1e-9)
    # the root's speed stays bounded too
    sp = lambda m: np.linalg.norm(np.diff(m.global_positions()[:, 0], axis=0), axis=1).max()  # noqa: E731
    k = leg_length(walk.skeleton) / leg_length(src.skeleton)
    assert sp(out) <= 1.5 * max(sp(walk), k * sp(src))


@pytest.mark.parametrize("style", ["drunk", "old"])
def test_frame_heading_mode_pins_the_facing_on_every_frame(walk, styles, style):
    src, avg = styles[style]
    out = B.blend(walk, avg, "ALL", 1.0, S7, cleanup=False, heading="frame").motion
    _, yaw_out = heading(out)
    _, yaw_in = heading(walk)
    assert np.abs(yaw_out - yaw_in).max() < 1e-6
    t_in = np.concatenate([root_tilt(walk), root_tilt(src)])
    assert root_tilt(out).max() <= t_in.max() + 1e-6
    # the default mode keeps the style's swing: the facing differs within the cycle
    _, yaw_c = heading(B.blend(walk, avg, "ALL", 1.0, S7, cleanup=False).motion)
    assert np.abs(yaw_c - yaw_in).max() > 1.0
    with pytest.raises(B.BlendError):
        B.BlendPlan(walk, avg, "ALL", S7, heading="sideways")


def test_travel_per_step_follows_the_step_length_ratio(walk, styles):
    for _, avg in styles.values():
        k = leg_length(walk.skeleton) / avg.leg_length
        out = B.blend(walk, avg, "LOWER", 1.0, S7, cleanup=False).motion
        p = out.global_positions()[:, 0]
        # the step from the left strike at 63 to the right strike at 129
        chord = np.linalg.norm((p[129] - p[63])[[0, 2]])
        assert chord == pytest.approx(k * avg.left.step_length, rel=0.05)
        half = B.blend(walk, avg, "LOWER", 0.5, S7, cleanup=False).motion
        ph = half.global_positions()[:, 0]
        p0 = walk.global_positions()[:, 0]
        c0 = np.linalg.norm((p0[129] - p0[63])[[0, 2]])
        assert np.linalg.norm((ph[129] - ph[63])[[0, 2]]) == pytest.approx(0.5 * (c0 + chord), rel=0.05)


@pytest.mark.parametrize("style", ["drunk", "old"])
def test_feet_stay_on_the_floor_and_the_root_height_follows_the_style(walk, styles, style):
    """The blend's lowest point (a foot on the floor) follows 07_01's within a couple of
    centimetres (it sank or floated by up to 6 cm without the ground fix), and the root goes
    to the style's height: the old man walks lower, the drunk a little higher."""
    src, avg = styles[style]
    mpu = walk.skeleton.metres_per_unit
    low = lambda m: m.global_positions()[:, :, 1].min(axis=1)  # noqa: E731
    g_in = A.gait_frames(walk, 132)
    h = {}
    for r in (0.0, 0.5, 1.0):
        out = B.blend(walk, avg, "LOWER", r, S7, cleanup=False).motion
        d = np.abs(low(out) - low(walk)) * mpu
        assert d.max() < 0.025 and np.percentile(d, 95) < 0.015
        h[r] = float(np.mean(out.global_positions()[:, 0, 1] - g_in.ground))
    k = leg_length(walk.skeleton) / avg.leg_length
    style_h = k * 0.5 * (avg.left.height.mean() + avg.right.height.mean())
    assert abs(h[1.0] - style_h) < abs(h[0.0] - style_h)  # closer to the style's height
    assert min(h[0.0], h[1.0]) <= h[0.5] <= max(h[0.0], h[1.0])
    if style == "old":
        assert h[1.0] < h[0.0] - 0.5  # at least 0.5 units (2.8 cm) lower


def test_seams_are_smoothed():
    """A synthetic averaged motion whose left end and right start differ by 20 degrees: the
    track spreads that jump over the seam window."""
    from scipy.spatial.transform import Rotation
    J = 2
    n = 40
    ang = np.linspace(0, 0.3, n + 1)
    ql = np.zeros((n + 1, J, 4))
    ql[:, :, 0] = np.sin(ang / 2)[:, None]
    ql[:, :, 3] = np.cos(ang / 2)[:, None]
    qr = ql.copy()
    jump = Rotation.from_euler("z", 20, degrees=True).as_quat()
    qr = R.quat_mul(qr, jump[None, None])
    h = np.full(n + 1, 10.0)
    cyc = lambda q: A.SideCycle(q, h, 3, float(n), 10.0, 0.0)  # noqa: E731
    avg = A.AveragedMotion(["root", "x"], cyc(ql), cyc(qr), fps=120, leg_length=10, metres_per_unit=1,
                           lateral=[1, 0, 0])
    ph = B.step_phase({"left": [0, 80, 160], "right": [40, 120]}, 200)
    q0, _ = B.style_track(avg, ph, seam=0)
    q6, _ = B.style_track(avg, ph, seam=6)
    d0 = np.degrees(R.quat_angle(q0[1:], q0[:-1])).max()
    d6 = np.degrees(R.quat_angle(q6[1:], q6[:-1])).max()
    assert d0 > 19.0
    assert d6 < 20.0 / 5
    # away from the seams the track is untouched
    assert R.quat_angle(q0[15:25], q6[15:25]).max() < 1e-12


def test_step_phase_covers_every_frame():
    # the right strike at 200 was missed (two left strikes in a row)
    ph = B.step_phase({"left": [50, 150, 250, 350], "right": [100, 300]}, 400)
    assert np.all((ph.u >= 0) & (ph.u < 1))
    assert ph.side[60] == 0 and ph.side[120] == 1 and ph.side[160] == 0 and ph.side[210] == 1
    assert ph.side[260] == 0 and ph.side[360] == 0 and ph.u[399] == pytest.approx(49 / 50)
    assert ph.side[10] == 1  # before the first strike: the end of a right step
    assert not ph.real[list(ph.strikes).index(200.0)]  # the inserted midpoint strike
    assert ph.u[175] == pytest.approx(0.5)
    # a whole missed cycle (left 250 and right 200 missing): two strikes inserted
    ph = B.step_phase({"left": [50, 150, 350], "right": [100, 300]}, 400)
    assert list(ph.strikes[(ph.strikes > 0) & (ph.strikes < 400)]) == [50, 100, 150, 200, 250, 300, 350]
    assert ph.side[210] == 1 and ph.side[260] == 0
    with pytest.raises(B.BlendError):
        B.step_phase({"left": [], "right": []}, 100)


def test_errors(walk, styles):
    avg = styles["drunk"][1]
    with pytest.raises(B.BlendError):
        B.blend(walk, avg, "TAIL", 0.5, S7)
    with pytest.raises(B.BlendError):
        B.blend(walk, avg, "ALL", 1.5, S7)


HAVE_FOOTSKATE = importlib.util.find_spec("mocapviewer.editing.footskate") is not None


@pytest.mark.skipif(not HAVE_FOOTSKATE, reason="mocapviewer.editing.footskate is not there yet")
@pytest.mark.parametrize("style,part,ratio", ACCEPT)
def test_planted_feet_slide_at_most_2mm_after_cleanup(walk, styles, style, part, ratio):
    from mocapviewer.analysis.footplants import detect_footplants
    fp = detect_footplants(walk)
    res = B.blend(walk, styles[style][1], part, ratio, S7, footplants=fp)
    assert any("applied" in m for m in res.messages), res.messages
    from mocapviewer.editing.footskate import foot_slides
    out = res.motion
    slides = foot_slides(out, fp)
    worst = max(max(v) for v in slides.values() if v)
    assert worst <= 0.002, slides
    before = foot_slides(B.blend(walk, styles[style][1], part, ratio, S7, cleanup=False).motion, fp)
    assert max(max(v) for v in before.values() if v) > worst  # the clean-up did something
    # and it adds no pops
    bound = np.maximum(max_step(walk), max_step(styles[style][0]))
    assert np.all(max_step(out) <= 1.5 * bound + 1e-9)


# ------------------------------------------------------------------ transitions


@pytest.fixture(scope="module")
def walk2():
    return mv.load(ASSETS / "07.asf", ASSETS / "07_02.amc")


def _strikes(m):
    from mocapviewer.analysis.footplants import detect_footplants, stances
    return A.strikes_from_stances(stances(detect_footplants(m)))


@pytest.mark.parametrize("frame_a,length", [(150, 40), (100, 20), (80, 60)])
def test_transition_has_no_jump(walk, walk2, frame_a, length):
    sb = _strikes(walk2)
    out, info = B.transition(walk, walk2, frame_a, length, S7, sb)
    # A exactly until frame_a
    assert np.array_equal(out.channels[:frame_a], walk.channels[:frame_a])
    # same foot: A's step at frame_a and B's aligned step are of the same side
    ph = B.step_phase(S7, walk.n_frames)
    assert info["side"] == ("left", "right")[ph.side[frame_a]]
    phb = B.step_phase(sb, walk2.n_frames)
    s_b, e_b = info["b_step"]
    assert s_b <= info["frame_b"] < e_b
    assert ("left", "right")[phb.side[int(np.ceil(s_b))]] == info["side"]
    # at the same phase of that step as A is in its step at frame_a
    assert (info["frame_b"] - s_b) / (e_b - s_b) == pytest.approx(ph.u[frame_a], abs=1e-4)
    # bounded frame-to-frame rotations and root speed
    bound = np.maximum(max_step(walk), max_step(walk2))
    assert np.all(max_step(out) <= 1.5 * bound + 1e-9)
    sp = lambda m: np.linalg.norm(np.diff(m.global_positions()[:, 0], axis=0), axis=1)  # noqa: E731
    assert sp(out).max() <= 1.5 * max(sp(walk).max(), sp(walk2).max())
    # after the window, B's joint rotations (all but the root) are played as they are
    tail0 = frame_a + length
    qo = A.local_quats(out)[tail0 + 5:tail0 + 15, 1:]
    t = info["window_end_b"] + np.arange(5, 15)  # (output frame frame_a + length plays B's window_end_b)
    qb = R.sample_quats(A.local_quats(walk2)[:, 1:], t)
    assert np.degrees(R.quat_angle(qo, qb)).max() < 1e-6
    # heading continues: the result faces where A faced at frame_a
    h, _ = heading(out)
    ha, _ = heading(walk)
    assert abs(h[frame_a] - ha[frame_a]) < 5.0


@pytest.mark.parametrize("frame_a,length", [(150, 40), (100, 30), (200, 60)])
def test_transition_into_another_subject_on_a_curved_path(walk, styles, frame_a, length):
    """07_01 (walking along +z) into the drunk walk (another subject, turning): B is picked
    at a step between two observed strikes, turned to A's heading, with no jump."""
    drunk = styles["drunk"][0]
    out, info = B.transition(walk, drunk, frame_a, length, S7, S16)
    s_b, e_b = info["b_step"]
    assert s_b in S16[info["side"]] and (e_b in S16["left"] + S16["right"])
    bound = np.maximum(max_step(walk), max_step(drunk))
    assert np.all(max_step(out) <= 1.5 * bound + 1e-9)
    sp = lambda m: np.linalg.norm(np.diff(m.global_positions()[:, 0], axis=0), axis=1)  # noqa: E731
    assert sp(out).max() <= 1.5 * max(sp(walk).max(), sp(drunk).max())
    h, _ = heading(out)
    ha, _ = heading(walk)
    assert abs(h[frame_a] - ha[frame_a]) < 5.0
    # the tail is the drunk walk turned by the reported angle: its heading differs by it
    _, yb = heading(drunk, 120)
    _, yo = heading(out)
    t = int(info["window_end_b"]) + 100  # output frame frame_a + length plays B frame window_end_b
    k = frame_a + length + 100
    dyaw = (yo[k] - yb[t] - info["yaw_deg"] + 180.0) % 360.0 - 180.0
    assert abs(dyaw) < 0.01


@pytest.mark.parametrize("frame_a,length", [(150, 40), (200, 30)])
def test_a_transition_plays_every_frame_of_b_on_the_floor(walk, frame_a, length):
    """Into another subject (07_01 into 16_11: the same joints, other bones): the tail plays B
    from the frame the window ends on (one frame of B was dropped at the seam: the swinging
    foot jumped 49 mm where it moves 28), and B's root is raised or lowered so its poses reach
    the floor on A's bones as on B's own (the feet walked 4.3 cm up; 35_01 after 07_01, 9 cm)."""
    b = mv.load(DATA / "16.asf", DATA / "16_11.amc")
    out, info = B.transition(walk, b, frame_a, length, S7, _strikes(b))
    sk = out.skeleton
    p = out.global_positions(metres=True)
    seam = frame_a + length - 1  # the window's last frame -> the tail's first
    for j in ("lfoot", "rfoot", "ltoes", "rtoes"):
        d = np.linalg.norm(np.diff(p[:, sk.index(j)], axis=0), axis=1)
        around = np.r_[d[seam - 3:seam], d[seam + 1:seam + 4]]
        assert d[seam] <= 1.3 * around.max() + 2e-3, (j, d[seam - 3:seam + 4])
    feet = [sk.index(j) for j in ("ltoes", "rtoes", "lfoot", "rfoot")]
    low = p[frame_a + length + 5:][:, feet, 1].min(axis=1)
    f0 = int(info["window_end_b"]) + 5
    own = b.global_positions(metres=True)[f0:f0 + len(low)][:, feet, 1].min(axis=1)
    for q in (2, 10):  # the stances: where the feet meet the floor
        assert abs(np.percentile(low, q) - np.percentile(own, q)) < 0.005, (q, np.percentile(low, q), np.percentile(own, q))


def test_a_transition_plays_b_at_its_own_speed_whatever_its_frame_rate(walk, walk2):
    """B at 60 fps (07_02, every second frame) after A at 120: the result, at A's rate, lasts
    as long and moves as the same transition into B at 120 fps (taken frame for frame, the 60
    fps B played at twice its speed, 2.14 s for a 2.87 s take)."""
    sb = _strikes(walk2)
    half = walk2.with_channels(walk2.channels[::2]).with_fps(60.0)
    ref, ri = B.transition(walk, walk2, 150, 40, S7, sb)
    out, oi = B.transition(walk, half, 150, 40, S7, {k: [f / 2.0 for f in v] for k, v in sb.items()})
    assert out.fps == 120.0 and abs(out.n_frames - ref.n_frames) <= 2, (out.n_frames, ref.n_frames)
    assert oi["frame_b"] == pytest.approx(ri["frame_b"] / 2.0, abs=0.5)  # in B's own (60 fps) frames
    n = min(out.n_frames, ref.n_frames)
    d = np.linalg.norm(out.global_positions(metres=True)[:n] - ref.global_positions(metres=True)[:n], axis=2)
    assert d.max() < 0.03, d.max()  # 3 cm: the 60 fps B is interpolated between its frames


def test_transition_errors(walk, walk2):
    with pytest.raises(B.BlendError):
        B.transition(walk, walk2, 400, 20, S7, S7)
    with pytest.raises(B.BlendError):
        B.transition(walk, walk2, 100, 0, S7, S7)


@pytest.mark.parametrize("part,ratio", [("ALL", 1.0), ("LOWER", 0.5)])
def test_curved_target_path_is_kept(styles, part, ratio):
    """137_29 (normal walk, ../shared/data) walks a curve (root angles past 360 degrees): the
    blend keeps its turning heading and its path, within the same bounds."""
    from conftest import shared_file
    from mocapviewer.analysis.footplants import detect_footplants, stances
    asf, amc = shared_file("cmu/137/137.asf"), shared_file("cmu/137/137_29.amc")
    walk = mv.load(asf, amc)
    strikes = A.strikes_from_stances(stances(detect_footplants(walk)))
    src, avg = styles["old"]
    out = B.blend(walk, avg, part, ratio, strikes, cleanup=False).motion
    cyc = B.BlendPlan(walk, avg, part, strikes).cycle
    h_in, _ = heading(walk, cyc)
    h_out, _ = heading(out, cyc)
    assert np.ptp(h_in) > 90.0  # it really turns
    assert np.abs(h_out - h_in).max() < 5.0
    t_in = np.concatenate([root_tilt(walk), root_tilt(src)])
    assert root_tilt(out).max() <= t_in.max() + 1e-6
    bound = np.maximum(max_step(walk), max_step(src))
    assert np.all(max_step(out) <= 1.5 * bound + 1e-9)
    # the root's path has the same direction of travel at every frame
    v_in = np.diff(walk.global_positions()[:, 0][:, [0, 2]], axis=0)
    v_out = np.diff(out.global_positions()[:, 0][:, [0, 2]], axis=0)
    moving = np.linalg.norm(v_in, axis=1) > 1e-3
    norms = np.linalg.norm(v_in, axis=1) * np.linalg.norm(v_out, axis=1)
    cosang = np.sum(v_in * v_out, axis=1)[moving] / norms[moving]
    assert cosang.min() > np.cos(np.radians(0.01))


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 599), min_size=1, max_size=20, unique=True), st.integers(0, 2 ** 20),
       st.integers(50, 600))
def test_step_phase_properties(frames, seed, n):
    """Any strike list: every frame gets a phase in [0, 1), steps alternate feet, the given
    strikes inside the motion are kept, and a step never starts between a strike and its frame."""
    rng = np.random.default_rng(seed)
    frames = sorted(frames)
    sides = rng.integers(0, 2, len(frames))
    strikes = {"left": [f for f, s in zip(frames, sides) if s == 0], "right": [f for f, s in zip(frames, sides) if s]}
    inside = [f for f in frames if f < n]
    if not inside:
        with pytest.raises(B.BlendError):
            B.step_phase(strikes, n)
        return
    ph = B.step_phase(strikes, n)
    assert np.all((ph.u >= 0) & (ph.u < 1)) and len(ph.u) == n
    assert np.all(np.diff(ph.strikes) > 0)
    assert np.all(ph.sides[1:] != ph.sides[:-1])
    real = ph.strikes[ph.real]
    assert sorted(real.astype(int).tolist()) == inside
    for f in inside:
        side = 0 if f in strikes["left"] else 1
        assert ph.side[f] == side and ph.u[f] == 0.0
