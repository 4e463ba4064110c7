"""Forward kinematics for all frames at once.

For joint j with axis rotation C (from the ASF ``axis`` angles in their order) and the
dof-ordered Euler rotation M (first listed dof applied first):

    L_j = C M C^-1,   G_j = G_parent L_j,   p_j = p_parent + (length + l) * G_j d

(column vectors; d is the bone's rest direction in world coordinates).  A bone's ``tx ty
tz`` dofs move its start point by G_parent C t (a translation in the bone's axis frame);
``l`` adds to its length.  The root's rotation uses the order of its ``axis`` line and its
``orientation`` as C; its position is the AMC's TX TY TZ.

Every step is vectorized over frames; the only Python loop is over the ~31 joints.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _jit
from .cache import memo
from .rotations import euler_matrices, matrices_to_quats
from .skeleton import TRANS_DOFS, Skeleton


@dataclass
class FKResult:
    rotations: np.ndarray  # (F, J, 3, 3) global rotation matrices
    positions: np.ndarray  # (F, J, 3) root position / bone end points, file units
    starts: np.ndarray  # (F, J, 3) bone start points (parent's end, shifted by tx ty tz)

    def quaternions(self) -> np.ndarray:
        """(F, J, 4) global rotations as scalar-last unit quaternions (scipy convention)."""
        return matrices_to_quats(self.rotations)


def _rot_plan(skel: Skeleton):
    """Per joint: (euler order, channel indices) of its rotation dofs; cached beside the skeleton."""
    return memo(skel, "fk_plan", lambda: _make_rot_plan(skel))


def _make_rot_plan(skel: Skeleton):
    groups: dict[str, list[tuple[int, list[int]]]] = {}
    trans, length = {}, {}
    for i, j in enumerate(skel.joints):
        o = int(skel.channel_offset[i])
        order = j.rotation_order
        if order:
            cols = [o + j.dofs.index("r" + c) for c in order]
            groups.setdefault(order, []).append((i, cols))
        t = [(k, o + j.dofs.index(d)) for k, d in enumerate(TRANS_DOFS) if d in j.dofs]
        if t:
            trans[i] = t
        if "l" in j.dofs:
            length[i] = o + j.dofs.index("l")
    return groups, trans, length


def dof_rotations(skel: Skeleton, channels: np.ndarray) -> np.ndarray:
    """(F, J, 3, 3) Euler rotations M of every joint (identity for joints without rotation dofs)."""
    channels = np.asarray(channels, dtype=np.float64)
    F = channels.shape[0]
    J = skel.n_joints
    groups, _, _ = _rot_plan(skel)
    M = np.zeros((F, J, 3, 3))
    M[:, :, 0, 0] = M[:, :, 1, 1] = M[:, :, 2, 2] = 1.0
    # One call per distinct Euler order (all joints and frames of that order at once).
    for order, members in groups.items():
        ids = [i for i, _ in members]
        cols = np.array([c for _, c in members])  # (n, len(order))
        angles = channels[:, cols]  # (F, n, k)
        M[:, ids] = euler_matrices(order, angles.reshape(-1, len(order))).reshape(F, len(ids), 3, 3)
    return M


def local_rotations(skel: Skeleton, channels: np.ndarray) -> np.ndarray:
    """(F, J, 3, 3) local rotations C M C^-1 for every joint and frame."""
    M = dof_rotations(skel, channels)
    return np.matmul(np.matmul(skel.C[None], M), skel.Cinv[None])


def _jit_plan(skel: Skeleton):
    return memo(skel, "fk_jit_plan", lambda: _make_jit_plan(skel))


def _make_jit_plan(skel: Skeleton):
    J = skel.n_joints
    rot_axis = np.full((J, 3), -1, dtype=np.int64)
    rot_col = np.zeros((J, 3), dtype=np.int64)
    trans_col = np.full((J, 3), -1, dtype=np.int64)
    len_col = np.full(J, -1, dtype=np.int64)
    for i, j in enumerate(skel.joints):
        o = int(skel.channel_offset[i])
        for m, c in enumerate(j.rotation_order):
            rot_axis[i, m] = "xyz".index(c)
            rot_col[i, m] = o + j.dofs.index("r" + c)
        for k, d in enumerate(TRANS_DOFS):
            if d in j.dofs:
                trans_col[i, k] = o + j.dofs.index(d)
        if "l" in j.dofs and i > 0:
            len_col[i] = o + j.dofs.index("l")
    lengths = np.array([j.length for j in skel.joints], dtype=np.float64)
    dirs = np.array([j.direction for j in skel.joints], dtype=np.float64)
    return (np.asarray(skel.parents, dtype=np.int64), rot_axis, rot_col, np.ascontiguousarray(skel.C),
            np.ascontiguousarray(skel.Cinv), trans_col, len_col, lengths, dirs)


def forward_kinematics(skel: Skeleton, channels: np.ndarray) -> FKResult:
    """Global rotations, end points and start points of every joint for all frames."""
    channels = np.asarray(channels, dtype=np.float64)
    if channels.ndim != 2 or channels.shape[1] != skel.n_channels:
        raise ValueError(f"channels must be (frames, {skel.n_channels}), got {channels.shape}")
    if _jit.use_kernels("fk", channels.shape[0]):
        try:
            from . import _fk_jit
            G, P, S = _fk_jit.fk(np.ascontiguousarray(channels), _jit_plan(skel))
            return FKResult(rotations=G, positions=P, starts=S)
        except Exception:  # numba broken or no cache location: the numpy version gives the same result
            _jit.broken("fk")
    return forward_kinematics_numpy(skel, channels)


def forward_kinematics_numpy(skel: Skeleton, channels: np.ndarray) -> FKResult:
    """The same as ``forward_kinematics`` in plain numpy (vectorized over frames)."""
    channels = np.asarray(channels, dtype=np.float64)
    F = channels.shape[0]
    J = skel.n_joints
    _, trans, length = _rot_plan(skel)
    # Joint-major work arrays so that each joint's (F, 3, 3) block is contiguous: numpy's
    # batched matmul is several times slower on strided blocks.
    M = np.ascontiguousarray(dof_rotations(skel, channels).transpose(1, 0, 2, 3))
    G = np.empty((J, F, 3, 3))
    pos = np.empty((J, F, 3))
    start = np.empty((J, F, 3))
    G[0] = skel.C[0] @ M[0] @ skel.Cinv[0]
    rp = np.zeros((F, 3))
    for k, c in trans.get(0, []):
        rp[:, k] = channels[:, c]
    pos[0] = rp
    start[0] = rp
    parents = skel.parents
    for i in range(1, J):
        p = parents[i]
        joint = skel.joints[i]
        # G_i = (G_p C_i) M_i C_i^-1; H = G_p C_i M_i carries the bone in its axis frame.
        GpC = G[p] @ skel.C[i]
        H = np.matmul(GpC, M[i])
        np.matmul(H, skel.Cinv[i], out=G[i])
        s = pos[p]
        if i in trans:
            t = np.zeros((F, 3))
            for k, c in trans[i]:
                t[:, k] = channels[:, c]
            s = s + np.einsum("fij,fj->fi", GpC, t)
        start[i] = s
        d_axis = skel.Cinv[i] @ joint.direction  # the direction in the bone's axis frame
        if i in length:
            seg = (joint.length + channels[:, length[i]])[:, None] * (H @ d_axis)
        else:
            seg = H @ (joint.length * d_axis)
        np.add(s, seg, out=pos[i])
    return FKResult(rotations=np.ascontiguousarray(G.transpose(1, 0, 2, 3)),
                    positions=np.ascontiguousarray(pos.transpose(1, 0, 2)),
                    starts=np.ascontiguousarray(start.transpose(1, 0, 2)))


def channels_from_local_rotations(skel: Skeleton, L: np.ndarray, template: np.ndarray,
                                  joints=None) -> np.ndarray:
    """Write local rotations back into Euler channels (the inverse of ``local_rotations``).

    ``L`` is (F, J, 3, 3) local rotations C M C^-1; ``template`` (F, n_channels) supplies every
    channel that is not rewritten (translations, joints not in ``joints``) and the branch of
    each angle: results are shifted by multiples of 360 degrees to lie nearest the template, so
    root angles past +-1000 degrees and other unwrapped curves stay continuous.  A joint with
    fewer than three rotation dofs keeps only its own angles of the Euler decomposition in
    (its order + the missing axes): exact when L is reachable with those dofs, a projection
    otherwise.
    """
    from scipy.spatial.transform import Rotation
    out = np.array(template, dtype=np.float64, copy=True)
    F = out.shape[0]
    groups, _, _ = _rot_plan(skel)
    wanted = set(range(skel.n_joints)) if joints is None else set(int(j) for j in joints)
    for order, members in groups.items():
        ids = [i for i, _ in members if i in wanted]
        if not ids:
            continue
        cols = np.array([c for i, c in members if i in wanted])
        full = order + "".join(c for c in "xyz" if c not in order)
        M = np.matmul(np.matmul(skel.Cinv[ids][None], L[:, ids]), skel.C[ids][None])
        # the inputs are rotations (products of rotations, or from unit quaternions): skip the
        # orthogonalisation, which is most of the cost
        ang = Rotation.from_matrix(M.reshape(-1, 3, 3), assume_valid=True).as_euler(full, degrees=True)
        ang = ang.reshape(F, len(ids), 3)
        out[:, cols] = _nearest_angles(ang, out[:, cols], len(order))  # (cols: (J, dofs))
    return out


def _nearest_angles(ang: np.ndarray, ref: np.ndarray, n: int) -> np.ndarray:
    """(F, J, n): the Euler angles ``ang`` (F, J, 3, degrees, three distinct axes) of each
    joint's first ``n`` dofs, from whichever of the rotation's two triples -- ``ang`` and
    (a + 180, 180 - b, c + 180) -- fits: for three dofs the one nearer the template ``ref``
    (F, J, n) (a root captured on the other branch, HDM05's: the first triple alone flipped
    its angles by 180 and 360 frame to frame); for fewer, the one whose dropped angles are
    nearer 0 (a 2-dof foot whose second angle passes 90 degrees: the first triple then holds
    180 in the dropped axis, and dropping it gave another rotation).  Then each angle is
    shifted by whole turns to lie nearest the template."""
    def near(x):
        return x + 360.0 * np.round((ref - x) / 360.0)

    def off_zero(x):  # how far the dropped angles lie from 0, mod 360
        return np.abs((x[..., n:] + 180.0) % 360.0 - 180.0).sum(axis=-1)
    other = ang * np.array([1.0, -1.0, 1.0]) + np.array([180.0, 180.0, 180.0])
    if n < 3:
        pick = off_zero(other) < off_zero(ang) - 1e-9
        return near(np.where(pick[..., None], other, ang)[..., :n])
    one, two = near(ang), near(other)
    pick = np.abs(two - ref).sum(axis=-1) < np.abs(one - ref).sum(axis=-1)
    return np.where(pick[..., None], two, one)
