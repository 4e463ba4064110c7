"""Body parts (ALL, LOWER, UPPER, LEFT_LEG, RIGHT_LEG, LEFT_ARM, RIGHT_ARM, SPINE, HEAD) and the
leg points (hip, knee, ankle, ball, toe) of a skeleton, by its joint names when it follows a
known naming scheme, else from the hierarchy.

Naming schemes (``naming_scheme``; a namespace prefix such as ``mixamorig:`` is ignored when
matching):

* ``cmu`` -- the CMU/HDM05 ASF bone names (``lfemur``, ``ltibia``, ``lfoot``, ``ltoes``, ...);
* ``mixamo`` -- ``mixamorig:Hips``, ``mixamorig:LeftUpLeg`` ... ``LeftToeBase``, ``LeftToe_End``;
* ``cmu-bvh`` -- the same names without the prefix: the CMU BVH conversions (cgspeed:
  ``LHipJoint``, ``LeftUpLeg``, ``LeftLeg``, ``LeftFoot``, ``LeftToeBase``, ``LowerBack``), and
  MotionBuilder / HumanIK exports;
* ``lafan1`` -- Ubisoft LAFAN1 (``LeftUpLeg``, ``LeftLeg``, ``LeftFoot``, ``LeftToe``);
* ``bandai-namco`` -- the Bandai-Namco research motion sets (``UpperLeg_L``, ``LowerLeg_L``,
  ``Foot_L``, ``Toes_L``, ``Shoulder_L``, ...);
* ``hierarchy`` -- anything else: the legs are the two subtrees under the root that go down
  (their rest end points lie below the root), left/right by the sign of x of the subtree
  (the Acclaim convention, and the usual BVH one: +x is the character's left); the spine is the
  chain that goes up from the root until it branches; arms are the subtrees that branch off
  the top of the spine sideways, the head the one that continues upwards.

A scheme names, per part, the joint where the part starts (``lhipjoint`` or the bone from the
hip, the first spine bone, the neck, the clavicle / shoulder); the part is that bone's subtree,
extended upwards through dof-less single-child bones (a BVH file's connector bones) and
without the parts nested in it (the spine stops below the neck and the clavicles).
LOWER is the legs plus the joints above them (the root, a pelvis under a ground-level root);
UPPER the spine, head and arms plus every joint not in a leg.
"""
from __future__ import annotations

import re

import numpy as np

from .cache import memo
from .skeleton import Skeleton

# The four foot points whose contact with the floor is tracked (foot plants), per foot heel then toe
FOOT_PARTS = ("left_heel", "left_toe", "right_heel", "right_toe")
# ... and per foot the frames of its toe interval where the forefoot drags (slides on the floor)
# and of its heel interval where the heel skids as it lands: contact, but that point holds still
# nowhere there, so a clean-up pins it nowhere there
DRAG_PARTS = ("left_drag", "right_drag")
SKID_PARTS = ("left_skid", "right_skid")
UNHELD_PARTS = DRAG_PARTS + SKID_PARTS
UNHELD_OF = {f"{side}_{lane}": f"{side}_{unheld}" for side in ("left", "right")
             for lane, unheld in (("toe", "drag"), ("heel", "skid"))}  # a lane -> its unheld part
LANE_OF = {unheld: lane for lane, unheld in UNHELD_OF.items()}  # an unheld part -> its lane
PLANT_PARTS = FOOT_PARTS + UNHELD_PARTS  # every interval list a plant dict carries

BODY_PARTS = ("ALL", "LOWER", "UPPER", "LEFT_LEG", "RIGHT_LEG", "LEFT_ARM", "RIGHT_ARM", "SPINE", "HEAD")

LEG_POINTS = ("hip", "knee", "ankle", "ball", "toe")


def _scheme(leg_l, leg_r, **tops) -> dict:
    """A scheme: per side, the joints STARTING at the hip, knee, ankle, ball and toe tip (the toe
    tip joint may be None: the end of the chain below the ball), and each part's first joint
    (candidates, the first present wins; a leg defaults to its hip joint)."""
    return {"legs": {"left": leg_l, "right": leg_r}, "tops": tops}


def _humanik(toe: str, tip=None) -> dict:
    """The MotionBuilder/HumanIK names the CMU-BVH, Mixamo and LAFAN1 schemes share."""
    legs = {s: (f"{S}UpLeg", f"{S}Leg", f"{S}Foot", f"{S}{toe}", tip and f"{S}{tip}")
            for s, S in (("left", "Left"), ("right", "Right"))}
    return _scheme(legs["left"], legs["right"], LEFT_LEG=("LHipJoint",), RIGHT_LEG=("RHipJoint",),
                   SPINE=("LowerBack", "Spine"), HEAD=("Neck",), LEFT_ARM=("LeftShoulder",), RIGHT_ARM=("RightShoulder",))


SCHEMES = {
    "cmu": _scheme(("lfemur", "ltibia", "lfoot", "ltoes", None), ("rfemur", "rtibia", "rfoot", "rtoes", None),
                   LEFT_LEG=("lhipjoint",), RIGHT_LEG=("rhipjoint",), SPINE=("lowerback",), HEAD=("lowerneck",),
                   LEFT_ARM=("lclavicle",), RIGHT_ARM=("rclavicle",)),
    "mixamo": _humanik("ToeBase", "Toe_End"),
    "cmu-bvh": _humanik("ToeBase", "Toe_End"),
    "lafan1": _humanik("Toe"),
    "bandai-namco": _scheme(("UpperLeg_L", "LowerLeg_L", "Foot_L", "Toes_L", None),
                            ("UpperLeg_R", "LowerLeg_R", "Foot_R", "Toes_R", None),
                            SPINE=("Spine",), HEAD=("Neck",), LEFT_ARM=("Shoulder_L",), RIGHT_ARM=("Shoulder_R",)),
}
_PREFIX = re.compile(r"^.*:")  # a namespace (mixamorig:, mixamorig1:, Character1:)

# The CMU/HDM05 parts as fixed name lists (what the scheme above gives; kept for reference and tests)
CMU = {
    "LEFT_LEG": ["lhipjoint", "lfemur", "ltibia", "lfoot", "ltoes"],
    "RIGHT_LEG": ["rhipjoint", "rfemur", "rtibia", "rfoot", "rtoes"],
    "SPINE": ["lowerback", "upperback", "thorax"],
    "HEAD": ["lowerneck", "upperneck", "head"],
    "LEFT_ARM": ["lclavicle", "lhumerus", "lradius", "lwrist", "lhand", "lfingers", "lthumb"],
    "RIGHT_ARM": ["rclavicle", "rhumerus", "rradius", "rwrist", "rhand", "rfingers", "rthumb"],
}


# ------------------------------------------------------------------ naming schemes
def _stripped(skel: Skeleton) -> dict[str, int]:
    """Joint names without a namespace prefix -> joint index (the first of equal names)."""
    out: dict[str, int] = {}
    for i, j in enumerate(skel.joints):
        out.setdefault(_PREFIX.sub("", j.name), i)
    return out


def naming_scheme(skel: Skeleton) -> str:
    """The naming scheme a skeleton follows (see the module doc): one of ``SCHEMES`` or ``hierarchy``.
    A scheme matches when both legs' hip, knee, ankle and ball joints are there (a second pass
    without the ball, for skeletons without toes)."""
    def compute():
        names = _stripped(skel)
        prefixed = any(j.name.lower().startswith("mixamorig") for j in skel.joints)
        return next((scheme for n in (4, 3) for scheme, spec in SCHEMES.items()
                     if all(j in names for side in spec["legs"].values() for j in side[:n])
                     and (scheme != "mixamo" or prefixed)), "hierarchy")
    return memo(skel, "naming_scheme", compute)


def _find(names: dict, candidates) -> int | None:
    return next((names[c] for c in candidates if c and c in names), None)


def _start_point(skel: Skeleton, k: int) -> int:
    """The joint whose END point is where bone k starts: its parent, or k itself when k is a
    zero-length bone placed by its own translation dofs (a BVH joint with moving positions)."""
    j = skel.joints[k]
    if k == 0 or (j.length == 0 and any(d in j.dofs for d in ("tx", "ty", "tz"))):
        return k
    return j.parent


def _chain_end(skel: Skeleton, k: int) -> int:
    """The last joint of the first-child chain from k (its end is the tip)."""
    kids = skel.children(k)
    while kids:
        k = kids[0]
        kids = skel.children(k)
    return k


def leg_points(skel: Skeleton) -> dict | None:
    """Per side (``left``, ``right``), the joints whose END points are the ``hip``, ``knee``,
    ``ankle``, ``ball`` and ``toe`` (tip) of that leg, and ``foot``: the joint whose global
    rotation is the foot's (the bone from the ankle to the ball).  None when the skeleton
    follows no naming scheme (the foot-plant code then reads the hierarchy)."""
    scheme = naming_scheme(skel)
    if scheme == "hierarchy":
        return None
    names = _stripped(skel)
    out = {}
    for side, (hip, knee, ankle, ball, tip) in SCHEMES[scheme]["legs"].items():
        pts = {p: _start_point(skel, names[n]) for p, n in zip(LEG_POINTS, (hip, knee, ankle))}
        end = _chain_end(skel, names[ball] if ball in names else names[ankle])
        pts["ball"] = _start_point(skel, names[ball]) if ball in names else end
        pts["toe"] = _start_point(skel, names[tip]) if tip in names else end
        pts["foot"] = names[ankle]
        out[side] = pts
    return out


# ------------------------------------------------------------------ body parts
def _top(skel: Skeleton, k: int) -> int:
    """Bone k extended upwards through dof-less single-child bones below the root."""
    while True:
        p = skel.joints[k].parent
        if p <= 0 or skel.joints[p].dofs or len(skel.children(p)) != 1:
            return k
        k = p


def _named_parts(skel: Skeleton, scheme: str) -> dict[str, list[int]]:
    spec, names = SCHEMES[scheme], _stripped(skel)
    tops = {}
    for part in CMU:
        k = _find(names, spec["tops"].get(part, ()))
        if k is None and part.endswith("_LEG"):
            k = names[spec["legs"][part[:-4].lower()][0]]
        if k is not None:
            tops[part] = _top(skel, k)
    parts = {part: set(skel.subtree(k)) for part, k in tops.items()}
    for part in ("HEAD", "LEFT_ARM", "RIGHT_ARM"):  # nested in the spine: not the spine's
        if "SPINE" in parts and part in parts:
            parts["SPINE"] -= parts[part]
    return {part: sorted(parts.get(part, ())) for part in CMU}


def _hierarchy_parts(skel: Skeleton) -> dict[str, list[int]]:
    rest = skel.rest_positions()
    parts = {k: [] for k in CMU}
    root_kids = skel.children(0)

    def lowest(sub):
        return rest[sub, 1].min()

    subs = {k: skel.subtree(k) for k in root_kids}
    down = sorted(root_kids, key=lambda k: lowest(subs[k]))
    legs = [k for k in down if lowest(subs[k]) < rest[0, 1] - 0.25 * skel.size()][:2]
    for k in legs:
        x = np.mean(rest[subs[k], 0])
        parts["LEFT_LEG" if x > 0 else "RIGHT_LEG"] = subs[k]
    ups = [k for k in root_kids if k not in legs]
    if ups:
        top = max(ups, key=lambda k: rest[subs[k], 1].max())
        chain = [top]
        cur = top
        while True:
            kids = skel.children(cur)
            if len(kids) != 1:
                break
            cur = kids[0]
            chain.append(cur)
        parts["SPINE"] = chain
        branches = skel.children(cur)
        if branches:
            headk = max(branches, key=lambda k: rest[skel.subtree(k), 1].max() - abs(rest[skel.subtree(k), 0]).max())
            parts["HEAD"] = skel.subtree(headk)
            for k in branches:
                if k == headk:
                    continue
                x = np.mean(rest[skel.subtree(k), 0])
                parts["LEFT_ARM" if x > 0 else "RIGHT_ARM"] += skel.subtree(k)
    return parts


def _parts(skel: Skeleton) -> dict[str, list[int]]:
    def compute():
        scheme = naming_scheme(skel)
        return _hierarchy_parts(skel) if scheme == "hierarchy" else _named_parts(skel, scheme)
    return memo(skel, "body_parts", compute)


def _above(skel: Skeleton, joints) -> set[int]:
    """The joints on the way from the root to ``joints`` (the root included)."""
    out = {0}
    for k in joints:
        p = skel.joints[k].parent
        while p > 0 and p not in out:
            out.add(p)
            p = skel.joints[p].parent
    return out


def body_part_joints(skel: Skeleton, part: str) -> list[int]:
    """Joint indices of a body part (sorted, topological)."""
    part = part.upper()
    if part not in BODY_PARTS:
        raise KeyError(f"unknown body part {part!r} (expected one of {', '.join(BODY_PARTS)})")
    if part == "ALL":
        return list(range(skel.n_joints))
    base = _parts(skel)
    legs = base["LEFT_LEG"] + base["RIGHT_LEG"]
    if part == "LOWER":
        out = list(_above(skel, legs)) + legs
    elif part == "UPPER":
        out = base["SPINE"] + base["HEAD"] + base["LEFT_ARM"] + base["RIGHT_ARM"]
        assigned = set(out) | set(legs) | _above(skel, legs)
        out += [i for i in range(skel.n_joints) if i not in assigned]
    else:
        out = base[part]
    return sorted(set(out))


def leg_length(skel: Skeleton) -> float:
    """Rest height of the root above the lowest point of the legs (file units; every joint
    when the legs are not found): the scale that carries step lengths and root heights from
    one skeleton to another."""
    rest = skel.rest_positions()
    try:
        legs = body_part_joints(skel, "LEFT_LEG") + body_part_joints(skel, "RIGHT_LEG")
    except Exception:  # noqa: BLE001 - no recognisable legs
        legs = []
    if not legs:
        legs = list(range(skel.n_joints))
    h = float(rest[0, 1] - rest[legs, 1].min())
    return h if h > 1e-9 else float(skel.size() or 1.0)
