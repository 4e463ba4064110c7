"""BVH export (and a small reader used to check it and to compare with other conversions).

Export: one BVH joint per skeleton joint.  A bone's OFFSET is its parent bone's vector
(direction x length) expressed in the parent's axis frame, since a BVH joint sits at the
start of its bone and our joint positions are bone END points: BVH joint k is placed at the
end of bone parent(k), which is where bone k starts.  Each BVH joint carries the rotation of
its own bone, in the axis frame C of that bone: its local BVH rotation is C_p^-1 C M  (so the
global BVH rotation is G C, and G = G_parent C M C^-1 holds), written as Euler angles in the
bone's own dof order completed to three axes (the first dof applied first, i.e. the
rightmost in the BVH channel product).  A joint whose place relative to its parent changes
(its bone's ``tx ty tz`` dofs, or an ``l`` dof on the parent bone: a stretched limb) gets
position channels as well, so the BVH reproduces those too; only an ``l`` dof on a leaf bone,
whose End Site is fixed in BVH, is not carried.  End Sites close every leaf.  The root
carries position and rotation channels.  Positions are in the file's units (``scale`` to
convert, e.g. to centimetres).
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..core.motion import Motion
from .atomic import atomic_write_text
from .errors import ParseError, read_text


def _euler_from_matrices(order: str, R: np.ndarray) -> np.ndarray:
    """Extrinsic Euler angles (degrees) in ``order`` (first applied first) from matrices."""
    return Rotation.from_matrix(R).as_euler(order, degrees=True)


def format_bvh(motion: Motion, scale: float = 1.0) -> str:
    sk = motion.skeleton
    F = motion.n_frames
    fk = motion.fk()
    C, Cinv = sk.C, sk.Cinv
    # local BVH rotations per joint: Cp^-1 * G_p^-1 * G * C  ==  Cp^-1 C M
    G = fk.rotations
    lines = ["HIERARCHY"]
    chan_spec = []  # (joint, kind, order)
    orders = {}
    # joints whose place relative to their parent changes per frame (a translation dof, or an
    # `l` dof lengthening the parent bone) get position channels; the others a fixed OFFSET
    varying = {i for i, j in enumerate(sk.joints) if i > 0 and (
        any(d in j.dofs for d in ("tx", "ty", "tz")) or "l" in sk.joints[j.parent].dofs)}
    for i, j in enumerate(sk.joints):
        # Every joint gets three rotation channels: its dof order completed with the missing
        # axes.  Fewer would be lossy, because the local BVH rotation C_p^-1 C M includes the
        # change of axis frame between parent and child (e.g. CMU's tibia -> foot).
        rot = j.rotation_order
        orders[i] = rot + "".join(c for c in "xyz" if c not in rot)

    def emit(i, depth):
        j = sk.joints[i]
        ind = "  " * depth
        if i == 0:
            lines.append(f"ROOT {j.name}")
        else:
            lines.append(f"{ind}JOINT {j.name}")
        lines.append(f"{ind}{{")
        if i == 0:
            off = np.zeros(3)
        else:
            p = j.parent
            # vector from the parent's start to this joint's start = the parent's bone vector
            off = Cinv[p] @ sk.offsets[p] if p > 0 else np.zeros(3)
        lines.append(f"{ind}  OFFSET {' '.join(repr(float(v * scale)) for v in off)}")
        names = []
        if i == 0:
            names += ["Xposition", "Yposition", "Zposition"]
            chan_spec.append((i, "pos", None))
        elif i in varying:
            names += ["Xposition", "Yposition", "Zposition"]
            chan_spec.append((i, "offset", None))
        rot = orders[i]
        if rot:
            # BVH channels are listed outermost first: the product R_first_listed ... ; our
            # order applies its first letter first (rightmost), so list it reversed.
            names += [f"{c.upper()}rotation" for c in reversed(rot)]
            chan_spec.append((i, "rot", rot))
        if names:
            lines.append(f"{ind}  CHANNELS {len(names)} {' '.join(names)}")
        kids = sk.children(i)
        for k in kids:
            emit(k, depth + 1)
        if not kids:
            end = Cinv[i] @ sk.offsets[i] if i > 0 else np.zeros(3)
            lines.append(f"{ind}  End Site")
            lines.append(f"{ind}  {{")
            lines.append(f"{ind}    OFFSET {' '.join(repr(float(v * scale)) for v in end)}")
            lines.append(f"{ind}  }}")
        lines.append(f"{ind}}}")

    emit(0, 0)
    cols = []
    for i, kind, rot in chan_spec:
        if kind == "pos":
            cols.append(fk.positions[:, 0] * scale)
        elif kind == "offset":
            # where this joint sits, in its parent's BVH frame (B_p = G_p C_p), every frame
            p = sk.joints[i].parent
            Bp = G[:, p] @ C[p]
            rel = fk.starts[:, i] - fk.starts[:, p]
            cols.append(np.einsum("fji,fj->fi", Bp, rel) * scale)
        else:
            j = sk.joints[i]
            if i == 0:
                local = G[:, 0] @ C[0]
            else:
                local = np.einsum("ij,fjk->fik", Cinv[j.parent], np.swapaxes(G[:, j.parent], 1, 2) @ G[:, i] @ C[i])
            ang = _euler_from_matrices(rot, local)  # columns in `rot` order
            cols.append(ang[:, ::-1])  # listed reversed, as in CHANNELS
    data = np.concatenate(cols, axis=1) if cols else np.zeros((F, 0))
    lines.append("MOTION")
    lines.append(f"Frames: {F}")
    lines.append(f"Frame Time: {1.0 / motion.fps:.10f}")
    body = [" ".join(repr(float(v)) for v in row) for row in data]
    return "\n".join(lines + body) + "\n"


def write_bvh(motion: Motion, path, *, scale: float = 1.0, protect: tuple = ()) -> Path:
    return atomic_write_text(path, format_bvh(motion, scale), protect=protect)


# ---------------------------------------------------------------------------- reader
class BVH:
    def __init__(self, names, parents, offsets, channels, frame_time, data, end_sites):
        self.names = names
        self.parents = np.array(parents)
        self.offsets = np.array(offsets, float)
        self.channels = channels  # per joint list of channel names
        self.frame_time = frame_time
        self.data = data
        self.end_sites = end_sites  # joint index -> offset

    def fk(self):
        """(F, J, 3) joint positions and (F, J, 3, 3) global rotations, vectorized over frames."""
        F = self.data.shape[0]
        J = len(self.names)
        G = np.zeros((F, J, 3, 3))
        P = np.zeros((F, J, 3))
        col = 0
        for i in range(J):
            t = self.offsets[i][None].repeat(F, 0)
            R = np.broadcast_to(np.eye(3), (F, 3, 3)).copy()
            for ch in self.channels[i]:
                v = self.data[:, col]
                col += 1
                if ch.endswith("position"):
                    t[:, "XYZ".index(ch[0].upper())] = v
                else:
                    R = R @ Rotation.from_euler(ch[0].lower(), v[:, None], degrees=True).as_matrix()
            p = self.parents[i]
            if p < 0:
                G[:, i] = R
                P[:, i] = t
            else:
                G[:, i] = G[:, p] @ R
                P[:, i] = P[:, p] + np.einsum("fij,fj->fi", G[:, p], t)
        return P, G


def read_bvh(path) -> BVH:
    path = str(path)
    _, text = read_text(path)
    toks = []
    for no, line in enumerate(text.splitlines(), 1):
        for t in re.findall(r"[{}]|[^\s{}]+", line):
            toks.append((no, t))
    pos = 0

    def nxt():
        nonlocal pos
        if pos >= len(toks):
            raise ParseError(path, toks[-1][0] if toks else 1, "unexpected end of BVH file")
        pos += 1
        return toks[pos - 1]

    names, parents, offsets, channels, ends = [], [], [], [], {}
    no, t = nxt()
    if t != "HIERARCHY":
        raise ParseError(path, no, "expected HIERARCHY")
    stack = []
    while True:
        no, t = nxt()
        if t in ("ROOT", "JOINT"):
            _, name = nxt()
            names.append(name)
            parents.append(stack[-1] if stack else -1)
            offsets.append([0, 0, 0])
            channels.append([])
            stack.append(len(names) - 1)
            nxt()  # {
        elif t == "End":
            nxt()  # Site
            nxt()  # {
            nxt()  # OFFSET
            ends[stack[-1]] = [float(nxt()[1]) for _ in range(3)]
            nxt()  # }
        elif t == "OFFSET":
            offsets[stack[-1]] = [float(nxt()[1]) for _ in range(3)]
        elif t == "CHANNELS":
            n = int(nxt()[1])
            channels[stack[-1]] = [nxt()[1] for _ in range(n)]
        elif t == "}":
            stack.pop()
        elif t == "MOTION":
            break
        else:
            raise ParseError(path, no, f"unexpected token {t!r} in HIERARCHY")
    nxt()  # Frames:
    frames = int(nxt()[1])
    nxt(); nxt()  # Frame Time:
    ft = float(nxt()[1])
    vals = np.array([float(t) for _, t in toks[pos:]])
    width = sum(len(c) for c in channels)
    if vals.size != frames * width:
        raise ParseError(path, toks[pos][0] if pos < len(toks) else None,
                         f"expected {frames} frames of {width} values, found {vals.size} values")
    return BVH(names, parents, offsets, channels, ft, vals.reshape(frames, width), ends)
