"""A deliberately simple per-frame forward kinematics, written independently of
mocapviewer.core.kinematics, used as the reference the fast version is checked against.

Per frame, per joint: build M from the dof values one axis at a time in the listed order
(first listed applied first), C from the axis angles, G = G_parent C M C^-1, and
end = start + length * G d.  Plain Python loops and 3x3 numpy matrices only."""
from __future__ import annotations

import math

import numpy as np


def rot(axis: str, deg: float) -> np.ndarray:
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def axis_matrix(angles, order: str) -> np.ndarray:
    m = np.eye(3)
    for ax, v in zip(order.lower(), angles):  # first letter applied first
        m = rot(ax, v) @ m
    return m


def reference_positions(skel, channels, frames=None) -> np.ndarray:
    frames = range(channels.shape[0]) if frames is None else frames
    out = []
    for f in frames:
        row = channels[f]
        G = [None] * skel.n_joints
        P = [None] * skel.n_joints
        for i, j in enumerate(skel.joints):
            vals = {d: row[skel.channel_offset[i] + k] for k, d in enumerate(j.dofs)}
            if i == 0:
                C = axis_matrix(skel.root_orientation, j.axis_order)
                M = np.eye(3)
                for ax in j.axis_order.lower():
                    if "r" + ax in vals:
                        M = rot(ax, vals["r" + ax]) @ M
                G[0] = C @ M @ C.T
                P[0] = np.array([vals.get("tx", 0.0), vals.get("ty", 0.0), vals.get("tz", 0.0)])
                continue
            C = axis_matrix(j.axis, j.axis_order)
            M = np.eye(3)
            for d in j.dofs:
                if d in ("rx", "ry", "rz"):
                    M = rot(d[1], vals[d]) @ M
            Gp = G[j.parent]
            G[i] = Gp @ C @ M @ C.T
            t = np.array([vals.get("tx", 0.0), vals.get("ty", 0.0), vals.get("tz", 0.0)])
            start = P[j.parent] + Gp @ C @ t
            length = j.length + vals.get("l", 0.0)
            P[i] = start + length * (G[i] @ np.asarray(j.direction))
        out.append(np.array(P))
    return np.array(out)
