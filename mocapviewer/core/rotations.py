"""Rotation helpers on whole arrays.

scipy's Rotation is the reference for every convention used here and the tests compare
against it.  ``euler_matrices`` is written by hand only because ``Rotation.from_euler`` costs
about 1 microsecond per rotation on this machine (95 ms for the 100,000 joint rotations of a
3,000-frame motion), which alone would break the loading budget; the numpy version below
builds the same matrices from cos/sin in about a tenth of that.
"""
from __future__ import annotations

import numpy as np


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


def matrices_to_quats(m: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices (orthonormal, not re-orthogonalised) -> (..., 4) scalar-last quaternions."""
    from scipy.spatial.transform import Rotation  # scipy loads when first used
    shape = m.shape[:-2]
    return Rotation.from_matrix(m.reshape(-1, 3, 3), assume_valid=True).as_quat().reshape(*shape, 4)


def quats_to_matrices(q: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation
    shape = q.shape[:-1]
    return Rotation.from_quat(q.reshape(-1, 4)).as_matrix().reshape(*shape, 3, 3)


def hemisphere_align(q: np.ndarray, ref: np.ndarray | None = None) -> np.ndarray:
    """Flip quaternions (..., 4) so each has a non-negative dot product with ``ref`` (or with
    its predecessor along axis 0 when ``ref`` is None), removing sign flips before averaging
    or interpolating."""
    q = np.array(q, dtype=np.float64, copy=True)
    if ref is not None:
        sign = np.sign(np.sum(q * ref, axis=-1, keepdims=True))
        sign[sign == 0] = 1
        return q * sign
    d = np.sum(q[1:] * q[:-1], axis=-1)
    flips = np.cumprod(np.where(d < 0, -1.0, 1.0), axis=0)
    q[1:] *= flips[..., None]
    return q
