"""core/rotations.py against scipy's Rotation / Slerp and against the definitions."""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from mocapviewer.core import rotations as R


def _rand_quats(rng, shape):
    q = rng.normal(size=shape + (4,))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _same_rotation(q, ref, tol):
    return np.minimum(np.abs(q - ref).max(-1), np.abs(q + ref).max(-1)).max() < tol


def test_slerp_matches_scipy():
    rng = np.random.default_rng(1)
    q0, q1 = _rand_quats(rng, (50,)), _rand_quats(rng, (50,))
    t = rng.uniform(size=50)
    ours = R.quat_slerp(q0, q1, t)
    for i in range(0, 50, 7):
        ref = Slerp([0, 1], Rotation.from_quat([q0[i], q1[i]]))([t[i]]).as_quat()[0]
        assert min(np.abs(ours[i] - ref).max(), np.abs(ours[i] + ref).max()) < 1e-9
    assert np.allclose(R.quat_slerp(q0, q0, 0.3), q0, atol=1e-15)  # equal ends: no division by sin 0


def test_sample_quats_slerps_between_neighbouring_frames():
    rng = np.random.default_rng(6)
    q = R.hemisphere_align(_rand_quats(rng, (10, 3)))
    s = R.sample_quats(q, np.array([2.0, 4.25, 20.0, -1.0]))
    assert np.allclose(s[0], q[2]) and np.allclose(s[2], q[9]) and np.allclose(s[3], q[0])
    assert np.allclose(s[1], R.quat_slerp(q[4], q[5], 0.25))


def test_rotation_mean_matches_scipy_and_ignores_signs():
    rng = np.random.default_rng(2)
    base = Rotation.from_rotvec(rng.normal(size=(6, 3)) * 0.8)
    qs = np.stack([(Rotation.from_rotvec(rng.normal(size=(6, 3)) * 0.2) * base).as_quat() for _ in range(9)])
    flips = np.where(rng.uniform(size=(9, 6, 1)) < 0.5, -1.0, 1.0)
    m = R.rotation_mean(qs * flips, axis=0)
    for j in range(6):
        ref = Rotation.from_quat(qs[:, j]).mean().as_quat()
        assert R.quat_angle(m[j], ref) < 1e-7
    # the mean is not the normalised plain average of the raw (unaligned) quaternions
    naive = (qs * flips).mean(axis=0)
    naive /= np.linalg.norm(naive, axis=-1, keepdims=True)
    assert R.quat_angle(naive, m).max() > 1e-3


def test_rotation_mean_of_dispersed_sets_matches_scipy():
    """Widely spread rotations (the power iteration does not converge: eigh takes over)."""
    q = Rotation.random(15 * 40, random_state=5).as_quat().reshape(15, 40, 4)
    m = R.rotation_mean(q, axis=0)
    for j in range(40):
        assert R.quat_angle(m[j], Rotation.from_quat(q[:, j]).mean().as_quat()) < 1e-7


def test_log_exp_roundtrip_and_scipy():
    rng = np.random.default_rng(3)
    v = rng.normal(size=(20, 3))
    v *= (np.pi * 0.95 / np.linalg.norm(v, axis=1).max())
    assert np.allclose(R.quat_log(R.quat_exp(v)), v, atol=1e-10)
    assert np.allclose(Rotation.from_quat(R.quat_exp(v)).as_rotvec(), v, atol=1e-10)
    q = _rand_quats(rng, (30,))
    assert np.allclose(R.quat_log(q), Rotation.from_quat(q).as_rotvec(), atol=1e-12)
    assert np.allclose(R.quat_log(np.array([[0.0, 0.0, 1e-15, 1.0]])), [[0.0, 0.0, 2e-15]])
    assert R.quat_exp(np.zeros((2, 5, 3))).shape == (2, 5, 4)


def test_products_conjugates_and_angles_match_scipy():
    rng = np.random.default_rng(4)
    a, b = _rand_quats(rng, (40,)), _rand_quats(rng, (40,))
    ra, rb = Rotation.from_quat(a), Rotation.from_quat(b)
    assert _same_rotation(R.quat_mul(a, b), (ra * rb).as_quat(), 1e-12)
    assert _same_rotation(R.quat_conj(a), ra.inv().as_quat(), 1e-15)
    assert np.allclose(R.quat_angle(a, b), (ra.inv() * rb).magnitude(), atol=1e-12)
    assert np.all(R.quat_angle(a, -a) < 1e-7)  # q and -q: the same rotation


def test_matrix_quaternion_conversions_keep_the_leading_axes():
    r = Rotation.concatenate([Rotation.random(2000, random_state=4),
                              Rotation.from_rotvec(np.eye(3) * np.pi * 0.9999),
                              Rotation.from_rotvec(np.eye(3) * 1e-9)])
    M = r.as_matrix().reshape(2, -1, 3, 3)
    q = R.matrices_to_quats(M)
    assert q.shape == (2, (2000 + 6) // 2, 4)
    assert np.abs(R.quats_to_matrices(q) - M).max() < 1e-12
    assert np.abs(R.quats_to_matrices(3.0 * q) - M).max() < 1e-12  # normalised first


def test_hemisphere_align_makes_tracks_sign_continuous():
    rng = np.random.default_rng(8)
    q = R.hemisphere_align(_rand_quats(rng, (1, 4)).repeat(12, axis=0))
    flips = np.where(rng.uniform(size=(12, 4, 1)) < 0.5, -1.0, 1.0)
    a = R.hemisphere_align(q * flips)
    assert np.all(np.sum(a[1:] * a[:-1], axis=-1) > 0) and np.array_equal(a[0], (q * flips)[0])
    b = R.hemisphere_align(q * flips, R.IDENTITY_QUAT)
    assert np.all(b[..., 3] >= 0)


def test_yaw_quaternions_and_matrices_are_rotations_about_the_vertical():
    th = np.linspace(-4.0, 4.0, 17)
    ref = Rotation.from_euler("y", th[:, None])
    assert np.allclose(R.yaw_matrices(th), ref.as_matrix(), atol=1e-15)
    assert _same_rotation(R.yaw_quats(th), ref.as_quat(), 1e-15)
    assert R.yaw_matrices(0.3).shape == (3, 3) and R.yaw_matrices(th.reshape(1, 17)).shape == (1, 17, 3, 3)
    xz = np.array([[0.3, 1.0], [-2.0, 0.5]])
    turned = R.rotate_ground(xz, th[:2])
    full = np.einsum("nij,nj->ni", R.yaw_matrices(th[:2]), np.column_stack([xz[:, 0], np.zeros(2), xz[:, 1]]))
    assert np.allclose(turned, full[:, [0, 2]], atol=1e-15)
    assert np.allclose(R.ground_heading(np.column_stack([np.sin(th), np.cos(th)])), np.angle(np.exp(1j * th)))


def test_yaw_angle_of_an_axis_ignores_tilt_and_is_unwrapped():
    yaw = np.linspace(0.0, 3 * np.pi, 60)  # more than a full turn
    lean = Rotation.from_euler("x", 0.4 * np.sin(np.linspace(0, 9, 60))[:, None])  # leaning forward and back
    M = (Rotation.from_euler("y", yaw[:, None]) * lean).as_matrix()
    assert np.allclose(R.yaw_angle(M, np.array([1.0, 0.0, 0.0])), yaw, atol=1e-12)
    # the forward axis under the lean: its heading is still the yaw
    assert np.allclose(R.yaw_angle(M, np.array([0.0, 0.0, 1.0])), yaw, atol=1e-12)
    assert np.allclose(R.tilt_angle(M), 0.4 * np.abs(np.sin(np.linspace(0, 9, 60))), atol=1e-12)


def test_swing_and_axis_angle_matrices():
    rng = np.random.default_rng(9)
    a, b = rng.normal(size=(25, 3)), rng.normal(size=(25, 3))
    S = R.swing_matrices(a, b)
    ua, ub = a / np.linalg.norm(a, axis=1, keepdims=True), b / np.linalg.norm(b, axis=1, keepdims=True)
    assert np.allclose(np.einsum("nij,nj->ni", S, ua), ub, atol=1e-12)
    # the smallest rotation: its angle is the angle between the directions, about a x b
    ang = Rotation.from_matrix(S).magnitude()
    assert np.allclose(ang, np.arccos(np.clip(np.sum(ua * ub, axis=1), -1, 1)), atol=1e-9)
    assert np.allclose(R.swing_matrices(a, a), np.eye(3), atol=1e-15)
    axis = ua
    th = rng.uniform(-3, 3, 25)
    A = R.axis_angle_matrices(axis, th)
    assert np.allclose(np.einsum("nij,nj->ni", A, axis), axis, atol=1e-12)
    assert np.allclose(Rotation.from_matrix(A).as_rotvec(), axis * th[:, None], atol=1e-12)
    assert np.allclose(R.axis_angle_matrices(np.array([1.0, 0.0, 0.0]), th), R.euler_matrices("x", np.degrees(th)[:, None]))
