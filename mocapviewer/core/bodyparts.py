"""Body parts: ALL, LOWER, UPPER, LEFT_LEG, RIGHT_LEG, LEFT_ARM, RIGHT_ARM, SPINE, HEAD.

For CMU/HDM05 skeletons (VICON bone names) the parts are fixed name lists.  For any other
skeleton they come from the hierarchy: the legs are the two subtrees under the root that go
down (their rest end points lie below the root), left/right by the sign of x of the
subtree's first bone (the Acclaim convention: +x is the character's left); the spine is the
chain that goes up from the root until it branches; arms are the subtrees that branch off
the top of the spine sideways, the head the one that continues upwards.

The root itself belongs to ALL and LOWER (its rotation and translation), and to no other part.
"""
from __future__ import annotations

import numpy as np

from .skeleton import Skeleton

# The four foot points whose contact with the floor is tracked (foot plants), per foot heel then toe
FOOT_PARTS = ("left_heel", "left_toe", "right_heel", "right_toe")

BODY_PARTS = ("ALL", "LOWER", "UPPER", "LEFT_LEG", "RIGHT_LEG", "LEFT_ARM", "RIGHT_ARM", "SPINE", "HEAD")

CMU = {
    "LEFT_LEG": ["lhipjoint", "lfemur", "ltibia", "lfoot", "ltoes"],
    "RIGHT_LEG": ["rhipjoint", "rfemur", "rtibia", "rfoot", "rtoes"],
    "SPINE": ["lowerback", "upperback", "thorax"],
    "HEAD": ["lowerneck", "upperneck", "head"],
    "LEFT_ARM": ["lclavicle", "lhumerus", "lradius", "lwrist", "lhand", "lfingers", "lthumb"],
    "RIGHT_ARM": ["rclavicle", "rhumerus", "rradius", "rwrist", "rhand", "rfingers", "rthumb"],
}


def _is_cmu(skel: Skeleton) -> bool:
    need = ["lfemur", "rfemur", "ltibia", "rtibia", "lowerback", "lhumerus", "rhumerus", "head"]
    return all(skel.has_joint(n) for n in need)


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


def body_part_joints(skel: Skeleton, part: str) -> list[int]:
    """Joint indices of a body part (sorted, topological)."""
    part = part.upper()
    if part not in BODY_PARTS:
        raise KeyError(f"unknown body part {part!r} (expected one of {', '.join(BODY_PARTS)})")
    if part == "ALL":
        return list(range(skel.n_joints))
    if _is_cmu(skel):
        base = {k: [skel.index(n) for n in v if skel.has_joint(n)] for k, v in CMU.items()}
    else:
        base = _hierarchy_parts(skel)
    if part == "LOWER":
        out = [0] + base["LEFT_LEG"] + base["RIGHT_LEG"]
    elif part == "UPPER":
        out = base["SPINE"] + base["HEAD"] + base["LEFT_ARM"] + base["RIGHT_ARM"]
        assigned = set(out) | set(base["LEFT_LEG"]) | set(base["RIGHT_LEG"]) | {0}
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
