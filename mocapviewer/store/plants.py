"""Foot plants as hashable records: the form the document and the caches keep them in."""
from __future__ import annotations

from ..core.bodyparts import FOOT_PARTS


def freeze_plants(plants: dict | None) -> tuple:
    """{part: [[s, e], ...]} -> ((part, ((s, e), ...)), ...) in FOOT_PARTS order (hashable)."""
    plants = plants or {}
    return tuple((p, tuple((int(s), int(e)) for s, e in plants.get(p, []) or [])) for p in FOOT_PARTS)


def thaw_plants(frozen: tuple) -> dict:
    out = {p: [] for p in FOOT_PARTS}
    for p, ivs in frozen:
        out[p] = [[s, e] for s, e in ivs]
    return out
