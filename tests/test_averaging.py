"""Averaged stance cycles: averaging, step statistics, text format (the quaternion maths: test_rotations.py)."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import mocapviewer as mv
from mocapviewer.core.kinematics import channels_from_local_rotations, local_rotations
from mocapviewer.core import rotations as R
from mocapviewer.editing import averaging as A

from conftest import ASSETS, DATA

# Strike frames (first frames of the stances) read off the foot speeds (end of each swing).
S16 = {"left": [376, 512, 621, 702, 799, 927, 1109, 1264],
       "right": [328, 442, 575, 663, 748, 854, 1007, 1194, 1363]}
S7 = {"left": [63, 195], "right": [129, 259]}


@pytest.fixture(scope="module")
def walk():
    return mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc")


@pytest.fixture(scope="module")
def drunk():
    return mv.load(ASSETS / "137.asf", ASSETS / "137_16.amc")


def _tiled_walk(walk, reps=4):
    """07_01's cycle [63, 195) (a left step of 66 frames, a right step of 66) repeated."""
    sk = walk.skeleton
    cyc = np.array(walk.channels[63:195])
    tx, tz = sk.channel_index("root", "tx"), sk.channel_index("root", "tz")
    adv = walk.channels[195, [tx, tz]] - walk.channels[63, [tx, tz]]
    parts = []
    for r in range(reps):
        c = cyc.copy()
        c[:, [tx, tz]] += r * adv
        parts.append(c)
    m = walk.with_channels(np.concatenate(parts), name="tiled")
    strikes = {"left": [132 * r for r in range(reps)], "right": [66 + 132 * r for r in range(reps)]}
    return m, strikes, adv


def test_identical_steps_average_to_themselves(walk):
    from scipy.spatial.transform import Rotation
    m, strikes, adv = _tiled_walk(walk)
    avg = A.average_motion(m, strikes)
    q = A.local_quats(m)
    assert avg.left.n == 66 and avg.right.n == 66
    # every joint but the root (root: relative to the heading frame) equals the source pose
    ang_l = R.quat_angle(avg.left.quats[:, 1:], q[0:67, 1:])
    ang_r = R.quat_angle(avg.right.quats[:, 1:], q[66:133, 1:])
    assert ang_l.max() < 1e-6 and ang_r.max() < 1e-6
    # the root keeps its tilt (heading removal is a turn about the vertical only)
    tl_avg = R.tilt_angle(Rotation.from_quat(avg.left.quats[:, 0]).as_matrix())
    tl_src = R.tilt_angle(local_rotations(m.skeleton, m.channels)[0:67, 0])
    assert np.abs(tl_avg - tl_src).max() < 1e-6
    # step statistics
    assert avg.left.n_steps == 4 and avg.right.n_steps == 3  # the last right step has no end strike
    assert avg.left.duration == pytest.approx(66.0)
    p = m.global_positions()[:, 0]
    chord = np.linalg.norm((p[66] - p[0])[[0, 2]])
    assert avg.left.step_length == pytest.approx(chord, rel=1e-9)
    assert abs(avg.left.yaw_change) < 1.0


def test_heading_removed_turning_the_style_changes_nothing(drunk):
    """Averages are invariant to a turn of the whole motion about the vertical."""
    from scipy.spatial.transform import Rotation
    sk = drunk.skeleton
    L = local_rotations(sk, drunk.channels)
    ang = np.radians(73.0)
    Ry = Rotation.from_euler("y", ang).as_matrix()
    L2 = L.copy()
    L2[:, 0] = Ry @ L[:, 0]
    ch = channels_from_local_rotations(sk, L2, drunk.channels, joints=[0])
    cols = [sk.channel_index("root", d) for d in ("tx", "ty", "tz")]
    ch[:, cols] = drunk.channels[:, cols] @ Ry.T
    turned = drunk.with_channels(ch)
    a = A.average_motion(drunk, S16)
    b = A.average_motion(turned, S16)
    for s in A.SIDES:
        ca, cb = a.side(s), b.side(s)
        assert ca.n == cb.n
        assert R.quat_angle(ca.quats, cb.quats).max() < 1e-6
        assert np.allclose(ca.height, cb.height, atol=1e-9)
        assert cb.step_length == pytest.approx(ca.step_length, rel=1e-9)
        assert cb.yaw_change == pytest.approx(ca.yaw_change, abs=1e-6)


def test_real_style_average_is_sane(drunk):
    a = A.average_motion(drunk, S16, name="drunk")
    steps = A.valid_steps(S16, drunk.n_frames)
    for side, c in ((0, a.left), (1, a.right)):
        durs = [s.end - s.start for s in steps if s.side == side]
        assert c.n == round(float(np.median(durs)))
        assert np.allclose(np.linalg.norm(c.quats, axis=-1), 1.0)
        assert np.all(np.sum(c.quats[1:] * c.quats[:-1], axis=-1) > 0)  # hemisphere-continuous
        y = drunk.channels[:, drunk.skeleton.channel_index("root", "ty")]
        assert 0.5 * y.min() < c.height.mean() < 1.2 * y.max()
    # the end of the averaged left step is (close to) the start of the averaged right step
    assert np.degrees(R.quat_angle(a.left.quats[-1], a.right.quats[0])).max() < 10


def test_mean_lies_between_the_steps(drunk):
    """The averaged pose at mid-step is no further from any step's pose than the steps are
    from one another (a proper mean, not an Euler average that can leave the set)."""
    a = A.average_motion(drunk, S16)
    steps = [s for s in A.valid_steps(S16, drunk.n_frames) if s.side == 0]
    q = A.local_quats(drunk)
    mids = np.array([s.start + 0.5 * (s.end - s.start) for s in steps])
    samp = R.sample_quats(q, mids)  # (K, J, 4)
    m = a.left.quats[a.left.n // 2]
    to_mean = R.quat_angle(samp[:, 1:], m[None, 1:]).max(axis=0)
    spread = np.max([R.quat_angle(samp[i, 1:], samp[j, 1:]) for i in range(len(samp)) for j in range(len(samp))],
                    axis=0)
    assert np.all(to_mean <= spread + 1e-9)


def test_strike_helpers():
    assert A.strikes_from_stances({"left": [[0, 30], [70, 100]], "right": [[40, 80]]}) == \
        {"left": [70], "right": [40]}
    assert A.complete_strikes({"left": [10, 110, 210]}) == {"left": [10, 110, 210], "right": [60, 160]}
    # a missed right strike makes a double-length step: dropped; a duplicate frame is an error
    st = A.valid_steps({"left": [0, 100, 300], "right": [50, 150]}, 400)
    assert [(s.side, s.start, s.end) for s in st] == [(0, 0, 50), (1, 50, 100), (0, 100, 150)]
    with pytest.raises(A.AveragingError, match="both feet strike at frame 5"):
        A.merge_strikes({"left": [5], "right": [5]})
    with pytest.raises(A.AveragingError):
        A.average_motion(mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc"), {"left": [63, 195], "right": []})


def test_text_roundtrip_and_errors(drunk, tmp_path):
    a = A.average_motion(drunk, S16, name="drunk")
    p = tmp_path / "drunk.avg"
    a.save(p)
    b = A.AveragedMotion.load(p)
    assert b.name == "drunk" and b.source == "137_16.amc" and b.joint_names == a.joint_names
    for s in A.SIDES:
        assert np.abs(b.side(s).quats - a.side(s).quats).max() < 1e-10
        assert np.abs(b.side(s).height - a.side(s).height).max() < 1e-9
        assert b.side(s).step_length == a.side(s).step_length
    text = p.read_text()
    with pytest.raises(A.AveragingError, match="version 7"):
        A.AveragedMotion.from_text(text.replace("mocapviewer-averaged 1", "mocapviewer-averaged 7", 1))
    with pytest.raises(A.AveragingError, match="sample lines|end"):
        A.AveragedMotion.from_text(text[: len(text) // 2].rsplit("\n", 1)[0])
    with pytest.raises(A.AveragingError, match="not a"):
        A.AveragedMotion.from_text("hello\n")
    bad = text.split("\n")
    i = next(k for k, ln in enumerate(bad) if ln.startswith("samples")) + 1
    bad[i] = bad[i].replace(bad[i].split()[3], "abc", 1)
    with pytest.raises(A.AveragingError, match="number"):
        A.AveragedMotion.from_text("\n".join(bad))
    # values no averaged motion has (they were taken, and later commands failed inside:
    # a division by fps 0 or leg_length 0; a negative rate blended)
    import re
    for key, value, words in (("fps", "0", "fps must be more than 0"), ("fps", "-120", "more than 0"),
                              ("leg_length", "0", "more than 0"), ("metres_per_unit", "0", "more than 0"),
                              ("duration", "-5", "duration must be more than 0"), ("steps", "-3", "more than 0"),
                              ("steps", "2.5", "whole number"), ("lateral", "0 0 0", "not 0 0 0")):
        t = re.sub(rf"(?m)^{key} .*$", f"{key} {value}", text, count=1)
        assert t != text, key
        with pytest.raises(A.AveragingError, match=words):
            A.AveragedMotion.from_text(t, "x.avg")


def test_blend_averaged_endpoints(drunk):
    old = mv.load(ASSETS / "137.asf", DATA / "137_33.amc")
    s33 = {"left": [275, 370, 467, 562, 659, 758, 865, 958, 1052, 1149], "right": [315, 418, 513, 611, 705, 809,
                                                                                   910, 999, 1112]}
    a = A.average_motion(drunk, S16, name="drunk")
    b = A.average_motion(old, s33, name="old")
    m0 = A.blend_averaged(a, b, 0.0, "m0")
    m1 = A.blend_averaged(a, b, 1.0, "m1")
    mh = A.blend_averaged(a, b, 0.5, "mh")
    for s in A.SIDES:
        assert m0.side(s).n == a.side(s).n and R.quat_angle(m0.side(s).quats, a.side(s).quats).max() < 1e-7
        assert m1.side(s).n == b.side(s).n and R.quat_angle(m1.side(s).quats, b.side(s).quats).max() < 1e-7
        assert min(a.side(s).n, b.side(s).n) <= mh.side(s).n <= max(a.side(s).n, b.side(s).n)
        lo, hi = sorted([a.side(s).step_length, b.side(s).step_length])
        assert lo <= mh.side(s).step_length <= hi
        # the half-way mix is half-way in rotation, sample by sample
        ra, rb = a.side(s).resampled(mh.side(s).n), b.side(s).resampled(mh.side(s).n)
        da, db = R.quat_angle(mh.side(s).quats, ra.quats), R.quat_angle(mh.side(s).quats, rb.quats)
        assert np.allclose(da, db, atol=1e-7)
    with pytest.raises(A.AveragingError):
        A.blend_averaged(a, b, 1.5)


def test_truncated_after_the_blocks_is_an_error(drunk):
    text = A.average_motion(drunk, S16).to_text()
    with pytest.raises(A.AveragingError, match="missing 'end'"):
        A.AveragedMotion.from_text(text.replace("\nend\n", "\n"))
