"""Foot plants as hashable records: the form the document and the caches keep them in."""
from __future__ import annotations

from ..core.bodyparts import DRAG_PARTS, FOOT_PARTS


def freeze_plants(plants: dict | None) -> tuple:
    """{part: [[s, e], ...]} -> ((part, ((s, e), ...)), ...) in FOOT_PARTS order (hashable),
    then the DRAG_PARTS that have intervals (a motion without drags keeps its four parts)."""
    plants = plants or {}
    four = tuple((p, tuple((int(s), int(e)) for s, e in plants.get(p, []) or [])) for p in FOOT_PARTS)
    return four + tuple((p, tuple((int(s), int(e)) for s, e in plants[p])) for p in DRAG_PARTS if plants.get(p))


def thaw_plants(frozen: tuple) -> dict:
    out = {p: [] for p in FOOT_PARTS}
    for p, ivs in frozen:
        out[p] = [[s, e] for s, e in ivs]
    return out


def with_overrides(plants: dict, overrides: dict) -> dict:
    """``plants`` with the user's intervals winning; a foot whose toe intervals are the user's
    keeps none of the detector's drags (read on the detector's own toe intervals)."""
    out = dict(plants)
    out.update(overrides)
    for p in overrides:
        if p.endswith("_toe"):
            out.pop(p[:-len("toe")] + "drag", None)
    return out
