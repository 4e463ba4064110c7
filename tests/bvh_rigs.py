"""Test rigs: a CMU walk re-expressed as BVH files in other naming schemes and structures.

Written independently of mocapviewer.io.bvh (its own hierarchy layout, Euler decomposition and
number format), so reading these files checks the reader against a separately made truth: rig
joint J carries the global rotation of CMU bone b(J) times a fixed rest-frame change A_J and
sits at b(J)'s START, so its position must come out as the CMU start point (times the unit
change), frame by frame.

* ``mixamo``  -- ``mixamorig:`` names, ``LeftToe_End``/``HeadTop_End`` tip joints, cm, ZXY;
  the hips' children have non-zero offsets (connector bones in the model).
* ``lafan1``  -- LAFAN1 names (``LeftToe``), six channels on every joint (constant positions),
  every bone along its own +x in the zero pose (not a standing rest pose), cm, ZYX.
* ``bandai``  -- Bandai-Namco names (``UpperLeg_L``, ``Toes_L``), a ground-level ``joint_Root``
  above ``Hips`` whose position channels vary, six channels on every joint, cm, ZXY.
* ``ue4``     -- Unreal mannequin names (no scheme here: body parts from the hierarchy), metres,
  XYZ, T-pose rest.

``python tests/bvh_rigs.py`` rewrites the small fixtures in tests/data/bvh/ (10 frames of
assets/07_01.amc at 30 fps, 5 decimals).
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parent.parent


@dataclass
class Rig:
    joints: list  # (name, CMU bone or None for a tip at the parent bone's end, parent name)
    order: str = "ZXY"  # rotation channels as listed
    unit: float = 0.01  # metres per file unit
    prefix: str = ""
    six: bool = False  # position channels on every joint
    along_x: bool = False  # each joint's frame turned so that its first target lies on +x
    ground_root: str | None = None  # an extra root at the ground under the CMU root


def _arm(side, names):
    s = side[0]
    return [(names[0], f"{s}clavicle", names[-1]), (names[1], f"{s}humerus", names[0]),
            (names[2], f"{s}radius", names[1]), (names[3], f"{s}wrist", names[2])]


def _leg(s, names, hips, tip=None):
    out = [(names[0], f"{s}femur", hips), (names[1], f"{s}tibia", names[0]),
           (names[2], f"{s}foot", names[1]), (names[3], f"{s}toes", names[2])]
    return out + ([(tip, None, names[3])] if tip else [])


MIXAMO = Rig([("Hips", "root", None)]
             + _leg("l", ["LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase"], "Hips", "LeftToe_End")
             + _leg("r", ["RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"], "Hips", "RightToe_End")
             + [("Spine", "lowerback", "Hips"), ("Spine1", "upperback", "Spine"), ("Spine2", "thorax", "Spine1"),
                ("Neck", "lowerneck", "Spine2"), ("Neck1", "upperneck", "Neck"), ("Head", "head", "Neck1"),
                ("HeadTop_End", None, "Head")]
             + _arm("left", ["LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "Spine2"])
             + [("LeftHandIndex1", "lhand", "LeftHand"), ("LeftHandIndex2", "lfingers", "LeftHandIndex1"),
                ("LeftHandThumb1", "lthumb", "LeftHand")]
             + _arm("right", ["RightShoulder", "RightArm", "RightForeArm", "RightHand", "Spine2"])
             + [("RightHandIndex1", "rhand", "RightHand"), ("RightHandIndex2", "rfingers", "RightHandIndex1"),
                ("RightHandThumb1", "rthumb", "RightHand")],
             order="ZXY", prefix="mixamorig:")
LAFAN1 = Rig([("Hips", "root", None)]
             + _leg("l", ["LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToe"], "Hips")
             + _leg("r", ["RightUpLeg", "RightLeg", "RightFoot", "RightToe"], "Hips")
             + [("Spine", "lowerback", "Hips"), ("Spine1", "upperback", "Spine"), ("Spine2", "thorax", "Spine1"),
                ("Neck", "lowerneck", "Spine2"), ("Head", "upperneck", "Neck")]
             + _arm("left", ["LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "Spine2"])
             + _arm("right", ["RightShoulder", "RightArm", "RightForeArm", "RightHand", "Spine2"]),
             order="ZYX", six=True, along_x=True)
BANDAI = Rig([("Hips", "root", "joint_Root")]
             + _leg("l", ["UpperLeg_L", "LowerLeg_L", "Foot_L", "Toes_L"], "Hips")
             + _leg("r", ["UpperLeg_R", "LowerLeg_R", "Foot_R", "Toes_R"], "Hips")
             + [("Spine", "lowerback", "Hips"), ("Chest", "upperback", "Spine"), ("Chest2", "thorax", "Chest"),
                ("Neck", "lowerneck", "Chest2"), ("Head", "upperneck", "Neck")]
             + _arm("left", ["Shoulder_L", "UpperArm_L", "LowerArm_L", "Hand_L", "Chest2"])
             + _arm("right", ["Shoulder_R", "UpperArm_R", "LowerArm_R", "Hand_R", "Chest2"]),
             order="ZXY", six=True, ground_root="joint_Root")
UE4 = Rig([("pelvis", "root", None)]
          + _leg("l", ["thigh_l", "calf_l", "foot_l", "ball_l"], "pelvis")
          + _leg("r", ["thigh_r", "calf_r", "foot_r", "ball_r"], "pelvis")
          + [("spine_01", "lowerback", "pelvis"), ("spine_02", "upperback", "spine_01"),
             ("spine_03", "thorax", "spine_02"), ("neck_01", "lowerneck", "spine_03"), ("head", "upperneck", "neck_01")]
          + _arm("left", ["clavicle_l", "upperarm_l", "lowerarm_l", "hand_l", "spine_03"])
          + _arm("right", ["clavicle_r", "upperarm_r", "lowerarm_r", "hand_r", "spine_03"]),
          order="XYZ", unit=1.0)
RIGS = {"mixamo": MIXAMO, "lafan1": LAFAN1, "bandai": BANDAI, "ue4": UE4}


def _turn_x_to(v):
    """A rotation taking +x to the direction of v (identity for a zero v)."""
    n = np.linalg.norm(v)
    if n == 0:
        return np.eye(3)
    rot, _ = Rotation.align_vectors([v / n], [[1.0, 0.0, 0.0]])
    return rot.as_matrix()


def rig_frames(motion, rig: Rig):
    """Per rig joint: name, parent index, OFFSET, End Site (or None), and per frame its local
    rotation (F, 3, 3), position channels (F, 3) or None, and the true position (F, 3)."""
    sk, fk = motion.skeleton, motion.fk()
    scale = sk.metres_per_unit / rig.unit
    rest = sk.rest_positions()
    names = [n for n, _, _ in rig.joints]
    bone, start, frame = {}, {}, {}  # CMU bone whose rotation J carries; rest start; A_J
    for n, b, p in rig.joints:
        bone[n] = sk.index(b) if b else bone[p]
        start[n] = rest[bone[n]] if b is None else rest[max(sk.joints[bone[n]].parent, 0)]
    kids = {n: [k for k, _, p in rig.joints if p == n] for n in names}
    ends = {n: (None if b is None else rest[bone[n]] - start[n]) if not kids[n] else None for n, b, _ in rig.joints}
    for n in names:
        first = start[kids[n][0]] - start[n] if kids[n] else (ends[n] if ends[n] is not None else np.zeros(3))
        frame[n] = _turn_x_to(first) if rig.along_x else np.eye(3)
    out = []
    G = fk.rotations
    for n, b, p in rig.joints:
        B = G[:, bone[n]] @ frame[n]
        Bp = G[:, bone[p]] @ frame[p] if p in bone else np.broadcast_to(np.eye(3), B.shape)
        off = frame[p].T @ (start[n] - start[p]) * scale if p in bone else np.zeros(3)
        end = frame[n].T @ ends[n] * scale if ends[n] is not None else (np.zeros(3) if not kids[n] else None)
        truth = (fk.starts[:, bone[n]] if b else fk.positions[:, bone[n]]) * scale
        pos = np.broadcast_to(off, (G.shape[0], 3)) if rig.six else None
        out.append([n, p, off, end, np.swapaxes(Bp, 1, 2) @ B, pos, truth])
    if rig.ground_root:
        ground = out[0][6] * np.array([1.0, 0.0, 1.0])
        out[0][1], out[0][5] = rig.ground_root, out[0][6] - ground
        out.insert(0, [rig.ground_root, None, np.zeros(3), None, np.broadcast_to(np.eye(3), G.shape[:1] + (3, 3)),
                       ground, ground])
    else:
        out[0][5] = out[0][6]
    return out


def rig_text(motion, rig: Rig, frames=None, digits: int | None = None) -> str:
    """The BVH text of ``motion`` (its ``frames``) on ``rig``; numbers with ``digits`` decimals
    (None: shortest round-trip repr)."""
    joints = rig_frames(motion, rig)
    names = [j[0] for j in joints]
    sel = slice(None) if frames is None else frames
    fmt = repr if digits is None else (lambda v: f"{v:.{digits}f}")
    lines, cols = ["HIERARCHY"], []
    euler = rig.order.lower()[::-1]  # scipy's extrinsic order: the last listed applied first

    def emit(i, depth):
        n, p, off, end, R, pos, _ = joints[i]
        ind = "\t" * depth
        lines.append(f"{ind}{'ROOT' if p is None else 'JOINT'} {rig.prefix}{n}")
        lines.append(f"{ind}{{")
        lines.append(f"{ind}\tOFFSET " + " ".join(fmt(float(v)) for v in off))
        ch = (["Xposition", "Yposition", "Zposition"] if pos is not None else []) + [f"{c}rotation" for c in rig.order]
        lines.append(f"{ind}\tCHANNELS {len(ch)} {' '.join(ch)}")
        if pos is not None:
            cols.append(np.asarray(pos)[sel])
        cols.append(Rotation.from_matrix(R[sel]).as_euler(euler, degrees=True)[:, ::-1])
        for k, jk in enumerate(joints):
            if jk[1] == n:
                emit(k, depth + 1)
        if end is not None:
            lines.extend([f"{ind}\tEnd Site", f"{ind}\t{{", f"{ind}\t\tOFFSET " + " ".join(fmt(float(v)) for v in end),
                          f"{ind}\t}}"])
        lines.append(f"{ind}}}")

    emit(0, 0)
    data = np.concatenate(cols, axis=1)
    lines += ["MOTION", f"Frames: {len(data)}", f"Frame Time: {(1 if frames is None else frames.step or 1) / motion.fps:.7f}"]
    lines += [" ".join(fmt(float(v)) for v in row) for row in data]
    assert len(set(names)) == len(names)
    return "\n".join(lines) + "\n"


def rig_truth(motion, rig: Rig, frames=None) -> dict:
    """{rig joint name (with prefix): (F, 3) true position in the rig's units}."""
    sel = slice(None) if frames is None else frames
    return {rig.prefix + j[0]: j[6][sel] for j in rig_frames(motion, rig)}


FIXTURE_FRAMES = slice(0, 40, 4)  # 10 frames at 30 fps


def write_fixtures(out_dir=ROOT / "tests" / "data" / "bvh"):
    sys.path.insert(0, str(ROOT))
    import mocapviewer as mv
    m = mv.load(ROOT / "assets" / "07.asf", ROOT / "assets" / "07_01.amc")
    for name, rig in RIGS.items():
        (Path(out_dir) / f"{name}.bvh").write_text(rig_text(m, rig, FIXTURE_FRAMES, digits=5))


if __name__ == "__main__":
    write_fixtures()
