"""Rotation math on whole arrays: the one home for quaternions, matrices, Euler angles,
slerp, yaw and heading.

Conventions: quaternions are scalar-last (x, y, z, w), as scipy's; the vertical is +y; a
yaw is a rotation about +y; a heading is the angle about +y from +z of a direction on the
ground, so ``ground_heading`` of (sin a, cos a) is a.

scipy's ``Rotation`` is the reference for every convention and does the conversions
between quaternions and matrices and the exponential.  Written by hand, with the measured
reason next to each (scipy 1.17 on this machine, 10,000-30,000 rotations, a motion's local
rotations): ``euler_matrices`` (``Rotation.from_euler`` costs ~1 microsecond a rotation, 95
ms for a 3,000-frame motion, which alone would break the loading budget; this is ~10x
faster); quaternion products, logarithms, angles and slerp (``Rotation`` composition and
``as_rotvec`` are 25-100x slower than the numpy below, ``Slerp`` interpolates one sequence,
not pairs); ``rotation_mean`` (``Rotation.mean`` takes one set at a time: ~10x slower over
the thousands of sets of an averaged style); ``swing_matrices`` (no batched scipy
equivalent).  The numba kernels of ``editing/ik.py`` carry their own scalar copies.
"""
from __future__ import annotations

import numpy as np

IDENTITY_QUAT = np.array([0.0, 0.0, 0.0, 1.0])
IDENTITY_QUAT.setflags(write=False)


# ------------------------------------------------------------------ Euler angles and matrices
def _elementary(axis: str, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    n = c.shape[0]
    m = np.zeros((n, 3, 3))
    if axis == "x":
        m[:, 0, 0] = 1
        m[:, 1, 1] = c; m[:, 1, 2] = -s
        m[:, 2, 1] = s; m[:, 2, 2] = c
    elif axis == "y":
        m[:, 1, 1] = 1
        m[:, 0, 0] = c; m[:, 0, 2] = s
        m[:, 2, 0] = -s; m[:, 2, 2] = c
    else:
        m[:, 2, 2] = 1
        m[:, 0, 0] = c; m[:, 0, 1] = -s
        m[:, 1, 0] = s; m[:, 1, 1] = c
    return m


def euler_matrices(order: str, angles_deg: np.ndarray) -> np.ndarray:
    """Rotation matrices for extrinsic Euler angles (scipy's lowercase convention).

    ``order`` like "xyz" or "zx": the first axis is applied first, about the fixed axes, so the
    matrix is R_last ... R_first.  ``angles_deg`` is (N, len(order)).  Equal to
    ``Rotation.from_euler(order, angles, degrees=True).as_matrix()`` to rounding.
    """
    a = np.radians(np.asarray(angles_deg, dtype=np.float64).reshape(-1, len(order)))
    c, s = np.cos(a), np.sin(a)
    if order == "xyz":  # the CMU order: closed form of Rz Ry Rx, no matrix products
        cx, cy, cz = c.T
        sx, sy, sz = s.T
        out = np.empty((a.shape[0], 3, 3))
        out[:, 0, 0] = cy * cz
        out[:, 0, 1] = sx * sy * cz - cx * sz
        out[:, 0, 2] = cx * sy * cz + sx * sz
        out[:, 1, 0] = cy * sz
        out[:, 1, 1] = sx * sy * sz + cx * cz
        out[:, 1, 2] = cx * sy * sz - sx * cz
        out[:, 2, 0] = -sy
        out[:, 2, 1] = sx * cy
        out[:, 2, 2] = cx * cy
        return out
    out = _elementary(order[0], c[:, 0], s[:, 0])
    for k in range(1, len(order)):
        out = np.matmul(_elementary(order[k], c[:, k], s[:, k]), out)
    return out


def axis_angle_matrices(axis: np.ndarray, ang: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations by ``ang`` (radians, (N,)) about unit axes ((3,) or (N, 3))."""
    from scipy.spatial.transform import Rotation  # scipy loads when first used
    ang = np.asarray(ang, dtype=np.float64)
    axis = np.broadcast_to(np.asarray(axis, dtype=np.float64), ang.shape + (3,))
    return Rotation.from_rotvec((axis * ang[..., None]).reshape(-1, 3)).as_matrix().reshape(ang.shape + (3, 3))


def rotate(G: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(N, 3) the vectors ``v`` turned by the rotations G (N, 3, 3): one vector (3,) for all
    of them, or one per rotation (N, 3).  (One vector: a single (3N, 3) product, several times
    faster than numpy's stacked matmul of 3x3 matrices, strided views of joints included.)"""
    if v.ndim == 1:
        return (G.reshape(-1, 3) @ v).reshape(G.shape[:-1])
    return np.einsum("nij,nj->ni", G, v)


def swing_matrices(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N, 3, 3) smallest rotations taking the directions a to b (N, 3); identity for a = b."""
    a = a / np.maximum(np.linalg.norm(a, axis=-1, keepdims=True), 1e-300)
    b = b / np.maximum(np.linalg.norm(b, axis=-1, keepdims=True), 1e-300)
    v = np.empty(a.shape)
    v[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    v[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    v[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    c = np.sum(a * b, axis=-1)
    K = np.zeros(a.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2] = -v[..., 2], v[..., 1]
    K[..., 1, 0], K[..., 1, 2] = v[..., 2], -v[..., 0]
    K[..., 2, 0], K[..., 2, 1] = -v[..., 1], v[..., 0]
    f = 1.0 / np.maximum(1.0 + c, 1e-12)
    return np.eye(3) + K + np.matmul(K, K) * f[..., None, None]


# ------------------------------------------------------------------ quaternions
def matrices_to_quats(m: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices (orthonormal, not re-orthogonalised) -> (..., 4) unit
    quaternions (the largest of |x|, |y|, |z|, |w| positive)."""
    m = np.asarray(m, dtype=np.float64)
    from scipy.spatial.transform import Rotation  # scipy loads when first used
    shape = m.shape[:-2]
    return Rotation.from_matrix(m.reshape(-1, 3, 3), assume_valid=True).as_quat().reshape(*shape, 4)


def quats_to_matrices(q: np.ndarray) -> np.ndarray:
    """(..., 4) quaternions (normalised first) -> (..., 3, 3) rotation matrices."""
    q = np.asarray(q, dtype=np.float64)
    from scipy.spatial.transform import Rotation  # scipy loads when first used
    shape = q.shape[:-1]
    return Rotation.from_quat(q.reshape(-1, 4)).as_matrix().reshape(*shape, 3, 3)


def hemisphere_align(q: np.ndarray, ref: np.ndarray | None = None) -> np.ndarray:
    """Flip quaternions (..., 4) so each has a non-negative dot product with ``ref`` (or with
    its predecessor along axis 0 when ``ref`` is None: sign-continuous in time), removing sign
    flips before averaging or interpolating."""
    q = np.array(q, dtype=np.float64, copy=True)
    if ref is not None:
        sign = np.sign(np.sum(q * ref, axis=-1, keepdims=True))
        sign[sign == 0] = 1
        return q * sign
    d = np.sum(q[1:] * q[:-1], axis=-1)
    flips = np.cumprod(np.where(d < 0, -1.0, 1.0), axis=0)
    q[1:] *= flips[..., None]
    return q


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products a b of quaternions (..., 4), broadcasting."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def quat_conj(q: np.ndarray) -> np.ndarray:
    """Conjugates (inverses of unit quaternions) of (..., 4) quaternions."""
    out = np.array(q, dtype=np.float64, copy=True)
    out[..., :3] *= -1
    return out


def quat_log(q: np.ndarray) -> np.ndarray:
    """Rotation vectors (radians * axis, (..., 3)) of unit quaternions, on the shorter arc."""
    q = np.where(q[..., 3:4] < 0, -q, q)
    v = q[..., :3]
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    ang = 2.0 * np.arctan2(n, q[..., 3:4])
    scale = np.where(n < 1e-12, 2.0, ang / np.where(n < 1e-12, 1.0, n))
    return v * scale


def quat_exp(v: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) of rotation vectors (..., 3) (the inverse of quat_log)."""
    from scipy.spatial.transform import Rotation  # scipy loads when first used
    v = np.asarray(v, dtype=np.float64)
    return Rotation.from_rotvec(v.reshape(-1, 3)).as_quat().reshape(v.shape[:-1] + (4,))


def quat_angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle (radians) of the rotation between two unit quaternions (..., 4)."""
    r = quat_mul(quat_conj(a), b)  # atan2 form: accurate for tiny angles too
    return 2.0 * np.arctan2(np.linalg.norm(r[..., :3], axis=-1), np.abs(r[..., 3]))


def quat_slerp(q0: np.ndarray, q1: np.ndarray, t) -> np.ndarray:
    """Spherical linear interpolation q0 (q0^-1 q1)^t on the shorter arc, broadcasting
    (``t`` broadcasts against the quaternions without their last axis)."""
    q0 = np.asarray(q0, dtype=np.float64)
    q1 = np.asarray(q1, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)[..., None]
    d = np.einsum("...i,...i->...", q0, q1)[..., None]
    sign = np.where(d < 0, -1.0, 1.0)
    d = np.minimum(d * sign, 1.0)
    theta = np.arccos(d)
    s = np.sin(theta)
    small = s < 1e-9
    inv = 1.0 / np.where(small, 1.0, s)
    w0 = np.where(small, 1.0 - t, np.sin((1.0 - t) * theta) * inv)
    w1 = np.where(small, t, np.sin(t * theta) * inv) * sign
    out = w0 * q0 + w1 * q1
    out /= np.sqrt(np.einsum("...i,...i->...", out, out))[..., None]
    return out


def sample_quats(q: np.ndarray, times: np.ndarray) -> np.ndarray:
    """A sign-continuous quaternion track (F, ..., 4) at fractional frames (slerp between the
    two neighbouring frames)."""
    times = np.clip(np.asarray(times, dtype=np.float64), 0, len(q) - 1)
    i0 = np.floor(times).astype(np.int64)
    i1 = np.minimum(i0 + 1, len(q) - 1)
    frac = times - i0
    frac = frac.reshape(frac.shape + (1,) * (q.ndim - 2))
    return quat_slerp(q[i0], q[i1], frac)


def rotation_mean(q: np.ndarray, axis: int = 0) -> np.ndarray:
    """Quaternion mean along ``axis`` (Markley et al. 2007; ``Rotation.mean``): the unit
    eigenvector of the largest eigenvalue of sum q q^T, signed like the first sample after the
    samples are aligned to its hemisphere."""
    q = np.moveaxis(np.asarray(q, dtype=np.float64), axis, 0)
    ref = q[0]
    sign = np.where(np.sum(q * ref[None], axis=-1, keepdims=True) < 0, -1.0, 1.0)
    q = q * sign  # hemisphere-aligned (the mean itself does not depend on the signs)
    A = np.einsum("k...i,k...j->...ij", q, q)
    # Power iteration from the aligned arithmetic mean (converges in a few steps for the tight
    # clusters of a style's steps); eigh for whatever has not converged.
    m = q.sum(axis=0)
    m /= np.maximum(np.linalg.norm(m, axis=-1, keepdims=True), 1e-300)
    for _ in range(12):
        m2 = np.einsum("...ij,...j->...i", A, m)
        m2 /= np.maximum(np.linalg.norm(m2, axis=-1, keepdims=True), 1e-300)
        m = m2
    lam = np.einsum("...i,...ij,...j->...", m, A, m)
    resid = np.linalg.norm(np.einsum("...ij,...j->...i", A, m) - lam[..., None] * m, axis=-1)
    bad = resid > 1e-12 * np.maximum(lam, 1e-300)
    if np.any(bad):
        _, vecs = np.linalg.eigh(A[bad])
        m[bad] = vecs[..., :, -1]
    m = np.where(np.sum(m * ref, axis=-1, keepdims=True) < 0, -m, m)
    return m / np.linalg.norm(m, axis=-1, keepdims=True)


# ------------------------------------------------------------------ yaw and heading (about +y)
def yaw_quats(theta) -> np.ndarray:
    """Rotations about +y (the vertical) by ``theta`` radians, (..., 4)."""
    theta = np.asarray(theta, dtype=np.float64)
    out = np.zeros(theta.shape + (4,))
    out[..., 1] = np.sin(0.5 * theta)
    out[..., 3] = np.cos(0.5 * theta)
    return out


def yaw_matrices(theta) -> np.ndarray:
    """Rotations about +y by ``theta`` radians, (..., 3, 3)."""
    c, s = np.cos(theta), np.sin(theta)
    R = np.zeros(np.shape(theta) + (3, 3))
    R[..., 0, 0] = c
    R[..., 0, 2] = s
    R[..., 1, 1] = 1.0
    R[..., 2, 0] = -s
    R[..., 2, 2] = c
    return R


def ground_heading(xz: np.ndarray) -> np.ndarray:
    """Headings (radians about +y, from +z) of ground vectors given as (..., 2) (x, z)."""
    return np.arctan2(xz[..., 0], xz[..., 1])


def rotate_ground(xz: np.ndarray, ang: np.ndarray) -> np.ndarray:
    """Ground vectors (N, 2) (x, z) turned about +y by ``ang`` (radians): the (x, z) of
    yaw_matrices(ang) applied to (x, 0, z)."""
    c, s = np.cos(ang), np.sin(ang)
    return np.stack([c * xz[:, 0] + s * xz[:, 1], -s * xz[:, 0] + c * xz[:, 1]], axis=1)


def yaw_angle(matrices: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """(F,) the turn about +y (radians, unwrapped) carrying the horizontal unit vector
    ``axis`` to its image under the rotations (F, 3, 3), both projected on the ground: with
    the body's lateral axis, its facing relative to the rest pose (leaning forward does not
    change it); with +z, the heading of its forward axis."""
    b = matrices @ axis
    a = axis
    cross_y = a[2] * b[:, 0] - a[0] * b[:, 2]
    dot = a[0] * b[:, 0] + a[2] * b[:, 2]
    return np.unwrap(np.arctan2(cross_y, dot))


def tilt_angle(matrices: np.ndarray) -> np.ndarray:
    """(F,) angle (radians) of the rotated up axis (+y) from the vertical."""
    return np.arccos(np.clip(matrices[:, 1, 1], -1.0, 1.0))
