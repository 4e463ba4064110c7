"""Forward kinematics: the fast vectorized version against the per-frame reference, and poses
computed by hand."""
from __future__ import annotations

import numpy as np
import pytest

import mocapviewer as mv
from mocapviewer.core.kinematics import channels_from_local_rotations, local_rotations
from mocapviewer.core.rotations import euler_matrices
from mocapviewer.io.amc import read_amc
from mocapviewer.io.asf import parse_asf

from conftest import ASSETS, DATA, needs_shared, shared_pairs
from reference_fk import reference_positions

LOCAL = [(ASSETS / "07.asf", ASSETS / "07_01.amc"), (ASSETS / "09.asf", ASSETS / "09_01.amc"),
         (DATA / "HDM_mm.asf", DATA / "HDM_mm_hopBothLegs1hops_031_120.amc"),
         (DATA / "endorphin" / "skeleton.asf", DATA / "endorphin" / "walking.amc")]


def _check(asf, amc, n_frames=60):
    m = mv.load(asf, amc)
    fast = m.global_positions()
    idx = np.unique(np.linspace(0, m.n_frames - 1, min(n_frames, m.n_frames)).astype(int))
    ref = reference_positions(m.skeleton, m.channels, idx)
    scale = m.skeleton.size()
    dev = np.abs(fast[idx] - ref).max() / scale
    assert dev < 1e-9, f"{amc}: max deviation {dev:.3g} of the skeleton size"


@pytest.mark.parametrize("asf,amc", LOCAL, ids=lambda p: p.name)
def test_fast_fk_matches_reference_local(asf, amc):
    _check(asf, amc)


@pytest.mark.parametrize("asf,amc", LOCAL, ids=lambda p: p.name)
def test_numpy_fk_matches_compiled(asf, amc, monkeypatch):
    from mocapviewer.core import _jit
    from mocapviewer.core.kinematics import forward_kinematics, forward_kinematics_numpy
    if not _jit.have_numba():
        pytest.skip("numba is not installed")
    monkeypatch.setenv("MOCAPVIEWER_JIT", "1")  # the kernel, however short the file
    monkeypatch.setattr(_jit, "MIN_SPLIT", 50)  # and split over the cores
    m = mv.load(asf, amc)
    a, b = forward_kinematics(m.skeleton, m.channels), forward_kinematics_numpy(m.skeleton, m.channels)
    assert "fk" in _jit._loaded
    for x, y in ((a.positions, b.positions), (a.rotations, b.rotations), (a.starts, b.starts)):
        np.testing.assert_allclose(x, y, atol=1e-10 * m.skeleton.size())



def test_kernel_sine_and_cosine_of_degrees():
    """The kernel's table-and-series sine and cosine against libm on the exactly reduced angle
    (fmod by 360 is exact): a few units in the last place, on whole and half degrees (the
    table's and the reduction's edges), random angles and multi-turn root angles."""
    from mocapviewer.core import _jit
    if not _jit.have_numba():
        pytest.skip("numba is not installed")
    from mocapviewer.core._fk_jit import _sincos_deg
    rng = np.random.default_rng(3)
    edges = np.arange(-1080.0, 1080.5, 0.5)
    a = np.concatenate([edges, np.nextafter(edges, np.inf), np.nextafter(edges, -np.inf),
                        rng.uniform(-400, 400, 4000), rng.uniform(-1e6, 1e6, 1000), [0.0, -0.0, 1e-300]])
    got = np.array([_sincos_deg(x) for x in a])
    ref = np.deg2rad(np.fmod(a, 360.0))
    np.testing.assert_allclose(got[:, 0], np.cos(ref), rtol=0, atol=2e-15)
    np.testing.assert_allclose(got[:, 1], np.sin(ref), rtol=0, atol=2e-15)
    for bad in (np.nan, np.inf, -np.inf):
        assert np.isnan(_sincos_deg(bad)).all()
    huge = _sincos_deg(1e20)
    assert np.allclose(huge, (np.cos(np.deg2rad(1e20)), np.sin(np.deg2rad(1e20))))

@needs_shared
@pytest.mark.parametrize("asf,amc", shared_pairs(), ids=lambda p: p.name)
def test_fast_fk_matches_reference_shared(asf, amc):
    _check(asf, amc, n_frames=25)


def _tiny(bones: str, hierarchy: str, angle="deg", root_axis="XYZ"):
    text = f""":version 1.10
:name tiny
:units
  mass 1.0
  length 1.0
  angle {angle}
:root
  order TX TY TZ RX RY RZ
  axis {root_axis}
  position 0 0 0
  orientation 0 0 0
:bonedata
{bones}
:hierarchy
  begin
{hierarchy}
  end
"""
    return parse_asf(text, "tiny.asf")[0]


def _amc(tmp_path, skel, lines, radians=False):
    p = tmp_path / "t.amc"
    p.write_text(":FULLY-SPECIFIED\n" + (":RADIANS\n" if radians else ":DEGREES\n") + "1\n" + "\n".join(lines) + "\n")
    ch, _ = read_amc(p, skel)
    return mv.Motion(skel, ch)


LEG = """  begin
    id 1
    name femur
    direction 0 -1 0
    length 1
    axis 0 0 0 XYZ
    dof rx
  end
  begin
    id 2
    name tibia
    direction 0 -1 0
    length 1
    axis 0 0 0 XYZ
    dof rx
  end"""


def test_single_bent_knee(tmp_path):
    sk = _tiny(LEG, "    root femur\n    femur tibia")
    m = _amc(tmp_path, sk, ["root 0 0 0 0 0 0", "femur 0", "tibia 90"])
    p = m.global_positions()[0]
    np.testing.assert_allclose(p[sk.index("femur")], [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(p[sk.index("tibia")], [0, -1, -1], atol=1e-12)


def test_dof_order_rz_rx_applies_rz_first(tmp_path):
    bone = """  begin
    id 1
    name arm
    direction 1 0 0
    length 2
    axis 0 0 0 XYZ
    dof rz rx
  end"""
    sk = _tiny(bone, "    root arm")
    m = _amc(tmp_path, sk, ["root 0 0 0 0 0 0", "arm 90 90"])
    # Rx(90) Rz(90) (1,0,0) = Rx(90) (0,1,0) = (0,0,1)
    np.testing.assert_allclose(m.global_positions()[0, 1], [0, 0, 2], atol=1e-12)


def test_radian_file_gives_same_pose(tmp_path):
    sk_deg = _tiny(LEG, "    root femur\n    femur tibia")
    sk_rad = _tiny(LEG, "    root femur\n    femur tibia", angle="rad")
    a = _amc(tmp_path, sk_deg, ["root 1 2 3 10 20 30", "femur -30", "tibia 60"])
    b = _amc(tmp_path, sk_rad, ["root 1 2 3 " + " ".join(str(np.radians(v)) for v in (10, 20, 30)),
                                f"femur {np.radians(-30)}", f"tibia {np.radians(60)}"], radians=True)
    np.testing.assert_allclose(b.channels, a.channels, atol=1e-9)
    np.testing.assert_allclose(b.global_positions(), a.global_positions(), atol=1e-12)


def test_axis_rotation_is_conjugated(tmp_path):
    bone = """  begin
    id 1
    name b
    direction 1 0 0
    length 1
    axis 0 0 90 XYZ
    dof rx
  end"""
    sk = _tiny(bone, "    root b")
    m = _amc(tmp_path, sk, ["root 0 0 0 0 0 0", "b 90"])
    # C = Rz(90): the bone's local x axis is world y, so rx=90 turns (1,0,0) about y to (0,0,-1)
    np.testing.assert_allclose(m.global_positions()[0, 1], [0, 0, -1], atol=1e-12)


def test_translation_and_length_dofs(tmp_path):
    bone = """  begin
    id 1
    name b
    direction 0 1 0
    length 1
    axis 0 0 0 XYZ
    dof tx ty tz l
  end"""
    sk = _tiny(bone, "    root b")
    m = _amc(tmp_path, sk, ["root 0 0 0 0 0 0", "b 1 2 3 0.5"])
    np.testing.assert_allclose(m.global_positions()[0, 1], [1, 2 + 1.5, 3], atol=1e-12)
    ref = reference_positions(sk, m.channels)
    np.testing.assert_allclose(m.global_positions(), ref, atol=1e-12)


@pytest.mark.parametrize("order", ["xyz", "zyx", "zx", "y", "yzx"])
def test_euler_matrices_match_scipy(order):
    from scipy.spatial.transform import Rotation
    rng = np.random.default_rng(1)
    a = rng.uniform(-720, 720, (50, len(order)))
    np.testing.assert_allclose(euler_matrices(order, a), Rotation.from_euler(order, a, degrees=True).as_matrix(),
                               atol=1e-12)


def test_channels_round_trip_through_local_rotations():
    m = mv.load(DATA / "HDM_mm.asf", DATA / "HDM_mm_hopBothLegs1hops_031_120.amc")  # root angles past 1000 deg
    L = local_rotations(m.skeleton, m.channels)
    back = channels_from_local_rotations(m.skeleton, L, np.zeros_like(m.channels) + m.channels)
    np.testing.assert_allclose(back, m.channels, atol=1e-9)


def test_channels_round_trip_on_the_other_branch_of_the_euler_angles():
    """A root captured on the other triple of its rotation, (a + 180, 180 - b, c + 180) (HDM05's
    sneak: 1771.9, -127.4, -360.3), comes back as it was, not flipped to the first triple with
    360-degree jumps frame to frame (a path edit wrote those); joints of fewer dofs too."""
    m = mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    sk = m.skeleton
    ch = np.array(m.channels)
    cols = [sk.channel_index("root", "r" + a) for a in sk.joints[0].rotation_order]
    ch[:, cols] = ch[:, cols] * np.array([1.0, -1.0, 1.0]) + np.array([180.0, 180.0, 180.0]) + np.array([1440.0, 0, -360])
    other = m.with_channels(ch)
    np.testing.assert_allclose(other.fk().positions, m.fk().positions, atol=1e-9)  # (the same poses)
    back = channels_from_local_rotations(sk, local_rotations(sk, ch), ch)
    np.testing.assert_allclose(back, ch, atol=1e-9)
    yaw = np.radians(np.linspace(0.0, 40.0, m.n_frames))  # a turn, as a path edit makes
    from mocapviewer.core.rotations import yaw_matrices
    L = local_rotations(sk, ch)
    L[:, 0] = np.matmul(yaw_matrices(yaw), L[:, 0])
    turned = channels_from_local_rotations(sk, L, ch, joints=[0])
    assert np.abs(np.diff(turned[:, cols], axis=0)).max() < 5.0  # continuous: no 180 / 360 jumps
    assert np.abs(turned[:, cols] - ch[:, cols]).max() < 60.0


def test_channels_round_trip_a_2_dof_joint_past_90_degrees():
    """A 2-dof joint whose second angle passes 90 degrees (rfoot rx rz; 05_10's foot, 49_08's
    hands and thumbs on eight shared takes): the write-back took the Euler triple that holds
    180 in the dropped axis and dropped it, another rotation (51-329 mm off); now the triple
    whose dropped angle is 0, and the identity write-back gives the channels back."""
    m = mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    sk = m.skeleton
    j = sk.index("rfoot")
    dofs = [d for d in sk.joints[j].dofs if d.startswith("r")]
    assert len(dofs) == 2
    ch = np.array(m.channels)
    col = sk.channel_index("rfoot", dofs[1])
    ch[:, col] = np.linspace(60.1, 150.1, m.n_frames)  # through 90 degrees (never at it: gimbal lock)
    back = channels_from_local_rotations(sk, local_rotations(sk, ch), ch)
    np.testing.assert_allclose(back, ch, atol=1e-9)
    fingers = [k for k, jj in enumerate(sk.joints) if len([d for d in jj.dofs if d.startswith("r")]) == 1]
    assert fingers  # (1-dof joints too: lradius, ltibia...)
    for k in fingers[:3]:
        c = sk.channel_offset[k] + [d for d in sk.joints[k].dofs].index([d for d in sk.joints[k].dofs if d.startswith("r")][0])
        ch[:, c] = np.linspace(-170.0, 170.0, m.n_frames)
    back = channels_from_local_rotations(sk, local_rotations(sk, ch), ch)
    np.testing.assert_allclose(back, ch, atol=1e-9)


def test_quaternions_match_matrices():
    from scipy.spatial.transform import Rotation
    m = mv.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    q = m.global_quaternions()
    R = Rotation.from_quat(q.reshape(-1, 4)).as_matrix().reshape(m.global_rotations().shape)
    np.testing.assert_allclose(R, m.global_rotations(), atol=1e-12)


# Bones whose direction can be compared with the independent cgspeed BVH conversions of the same
# trials: (BVH start joint, BVH end joint) -> (our bone's parent, our bone)
CGSPEED_SEGMENTS = [
    (("LeftUpLeg", "LeftLeg"), ("lhipjoint", "lfemur")), (("LeftLeg", "LeftFoot"), ("lfemur", "ltibia")),
    (("LeftFoot", "LeftToeBase"), ("ltibia", "lfoot")), (("RightUpLeg", "RightLeg"), ("rhipjoint", "rfemur")),
    (("RightLeg", "RightFoot"), ("rfemur", "rtibia")), (("LeftArm", "LeftForeArm"), ("lclavicle", "lhumerus")),
    (("LeftForeArm", "LeftHand"), ("lhumerus", "lradius")), (("RightArm", "RightForeArm"), ("rclavicle", "rhumerus")),
    (("Neck1", "Head"), ("lowerneck", "upperneck")),
]


@needs_shared
@pytest.mark.parametrize("trial", ["02/02_01", "05/05_13", "49/49_08", "01/01_01"])
def test_bone_directions_match_independent_bvh_conversion(trial):
    """cgspeed's BVH (made with other software, frame 1 an added T-pose) must give the same bone
    directions in every frame: an independent check of the axis/dof-order/Euler conventions."""
    from conftest import SHARED
    from mocapviewer.io.bvh import read_bvh
    subj, name = trial.split("/")
    b = read_bvh(SHARED / "cmu-bvh-cgspeed" / subj / f"{name}.bvh")
    m = mv.load(SHARED / "cmu" / subj / f"{subj}.asf", SHARED / "cmu" / subj / f"{name}.amc")
    P, _ = b.fk()
    p = m.global_positions()
    assert P.shape[0] == m.n_frames + 1
    for (ba, bb), (ma, mb) in CGSPEED_SEGMENTS:
        x = P[1:, b.names.index(bb)] - P[1:, b.names.index(ba)]
        y = p[:, m.skeleton.index(mb)] - p[:, m.skeleton.index(ma)]
        cos = (x * y).sum(-1) / np.linalg.norm(x, axis=-1) / np.linalg.norm(y, axis=-1)
        worst = np.degrees(np.arccos(np.clip(cos, -1, 1))).max()
        assert worst < 0.05, f"{trial} {mb}: bone direction differs by up to {worst:.3f} degrees"
