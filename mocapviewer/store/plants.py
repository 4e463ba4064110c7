"""Foot plants as hashable records: the form the document and the caches keep them in."""
from __future__ import annotations

from ..analysis.footplants import drags_within
from ..core.bodyparts import FOOT_PARTS, PLANT_PARTS, UNHELD_PARTS
from ..core.intervals import map_forward


def freeze_plants(plants: dict | None) -> tuple:
    """{part: [[s, e], ...]} -> ((part, ((s, e), ...)), ...) in FOOT_PARTS order (hashable),
    then the UNHELD_PARTS that have intervals (a motion without drags or skids keeps its four
    parts)."""
    plants = plants or {}
    four = tuple((p, tuple((int(s), int(e)) for s, e in plants.get(p, []) or [])) for p in FOOT_PARTS)
    return four + tuple((p, tuple((int(s), int(e)) for s, e in plants[p])) for p in UNHELD_PARTS if plants.get(p))


def thaw_plants(frozen: tuple) -> dict:
    """{part: [[s, e], ...]} with every part of PLANT_PARTS (a drag part empty when not frozen)."""
    out = {p: [] for p in PLANT_PARTS}
    for p, ivs in frozen:
        out[p] = [[s, e] for s, e in ivs]
    return out


def map_plants(plants: dict, source_u) -> dict:
    """Plants on the frames of a re-timed output (``map_forward``): a drag or skid of a frame
    or two that no output frame shows lands on the next one (a re-timed landing's skid stays a
    skid, not a hold), kept inside its lane."""
    out = {p: map_forward(ivs, source_u, keep_short=p in UNHELD_PARTS) for p, ivs in plants.items()}
    out.update(drags_within(out))
    return out


def with_overrides(plants: dict, overrides: dict) -> dict:
    """``plants`` with the user's intervals winning; a foot's drags stay where its toe lane,
    its skids where its heel lane (the user's, if given) still covers them
    (``footplants.drags_within``)."""
    out = dict(plants)
    out.update(overrides)
    out.update(drags_within(out))
    return out
