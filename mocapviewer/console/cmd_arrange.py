"""``arrange [SPACING]``: spread the visible characters that start at the same place.

Characters whose roots stand (on the ground, offsets included) closer than SPACING to one
another at their first frame form a group (characters a metre apart whose arms cross are
spread by ``arrange 2``); each group is laid out side by side, SPACING
metres apart (default 1), across the direction its members walk (their mean travel from the
first to the last frame; across the x axis when they stay in place), centred on the group's
mean start; a group that lands closer than SPACING to another character takes it in and is
laid out again.  Only display offsets change (as ``offset`` sets them), in one undoable step.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..core.kinematics import forward_kinematics
from ..io.errors import quote
from ..io.limits import MAX_METRES
from .registry import CommandError, Reply, command, to_float


def start_and_travel(entry) -> tuple[np.ndarray, np.ndarray]:
    """(x, z) of the root at the first frame (world metres, offset included) and its travel
    to the last frame."""
    return _start_and_travel(entry.motion, entry.display.get("offset", (0.0, 0.0, 0.0)))


def _start_and_travel(m, offset) -> tuple[np.ndarray, np.ndarray]:
    scale = float(m.skeleton.metres_per_unit or 1.0)
    ends = forward_kinematics(m.skeleton, m.channels[[0, -1]]).positions[:, 0] * scale
    start = ends[0, [0, 2]] + np.asarray(offset, dtype=np.float64)[[0, 2]]
    return start, ends[1, [0, 2]] - ends[0, [0, 2]]


def beside(store, motion, spacing: float = 1.0) -> tuple[float, float, float]:
    """The display offset that starts a new character ``spacing`` from every visible one's
    start, across its own travel (the nearest free place: 0, +1, -1, +2 ... steps); none
    where its start is already that far from all (a blend or a graph walk then does not stand
    inside the motion it was made from)."""
    starts = [start_and_travel(e)[0] for e in store.motions.values() if e.display.get("visible", True)]
    if not starts or motion.n_frames == 0:
        return (0.0, 0.0, 0.0)
    s0, travel = _start_and_travel(motion, (0.0, 0.0, 0.0))
    side = across(travel[None])
    for k in (0, 1, -1, 2, -2, 3, -3, 4, -4, 5, -5):
        p = s0 + k * spacing * side
        if min(float(np.linalg.norm(p - s)) for s in starts) >= spacing * (1 - 1e-6):
            return (float(p[0] - s0[0]), 0.0, float(p[1] - s0[1]))
    return (0.0, 0.0, 0.0)


def components(n: int, pairs) -> list[list[int]]:
    """The groups of two or more indices chained by ``pairs``, in index order."""
    label = list(range(n))

    def root(i):
        while label[i] != i:
            i = label[i]
        return i
    for i, j in pairs:
        a, b = sorted((root(i), root(j)))
        label[b] = a
    out: dict[int, list[int]] = {}
    for i in range(n):
        out.setdefault(root(i), []).append(i)
    return [g for g in out.values() if len(g) > 1]


def close_pairs(points: np.ndarray, radius: float) -> list[tuple[int, int]]:
    d = np.linalg.norm(points[:, None] - points[None], axis=-1)
    return [(int(i), int(j)) for i, j in zip(*np.nonzero(np.triu(d < radius, 1)))]


def across(travels: np.ndarray) -> np.ndarray:
    """The unit ground direction across the group's mean travel ((1, 0) when it stays put)."""
    moving = [t / np.linalg.norm(t) for t in travels if np.linalg.norm(t) > 0.3]
    if not moving:
        return np.array([1.0, 0.0])
    d = np.mean(moving, axis=0)
    if np.linalg.norm(d) < 1e-6:
        return np.array([1.0, 0.0])
    d /= np.linalg.norm(d)
    return np.array([d[1], -d[0]])


def spread(starts: np.ndarray, travels: np.ndarray, spacing: float) -> np.ndarray:
    """New start points: each group of starts closer than ``spacing`` on a line across its
    travel, ``spacing`` apart, centred on the group's mean start; a group that lands closer
    than ``spacing`` to another character takes it in and is laid out again (so no character
    it moved stands closer than that to another), and a second call changes nothing."""
    groups = components(len(starts), close_pairs(starts, spacing * (1 - 1e-6)))
    while True:
        placed = starts.copy()
        for g in groups:
            side = across(travels[g])
            along = {i: float(np.dot(starts[i], side)) for i in g}
            if max(along.values()) - min(along.values()) > spacing / 2:  # a row: kept in the order it stands
                g = sorted(g, key=along.get)  # (characters at one place: in the order they were loaded)
            placed[g] = starts[g].mean(axis=0) + np.outer(np.arange(len(g)) - (len(g) - 1) / 2, side) * spacing
        grouped = {i for g in groups for i in g}
        near = [(i, j) for i, j in close_pairs(placed, spacing * (1 - 1e-6)) if i in grouped or j in grouped]
        if not near:
            return placed
        merged = components(len(starts), near + [(g[0], i) for g in groups for i in g[1:]])
        if merged == groups:  # cannot be resolved by merging (never seen): leave it there
            return placed
        groups = merged


@command("arrange", "arrange [SPACING]",
         "Spread the visible characters that start closer than SPACING metres (default 1) to one another "
         "side by side, SPACING apart, across their walking direction (undoable).", "arrange 1.2", mutates=True)
def cmd_arrange(ctx, args):
    if len(args) > 1:
        raise CommandError("expected at most one SPACING (metres)")
    spacing = to_float(args[0], "SPACING") if args else 1.0
    if not 0 < spacing <= MAX_METRES:
        raise CommandError(f"SPACING must be positive and at most {MAX_METRES:g} metres, found {quote(args[0])}")
    entries = [e for e in ctx.store.motions.values() if e.display.get("visible", True)]
    if len(entries) < 2:
        return Reply({"moved": {}}, "nothing to arrange (fewer than two visible characters)")
    info = [start_and_travel(e) for e in entries]
    starts = np.array([s for s, _ in info])
    travels = np.array([t for _, t in info])
    placed = spread(starts, travels, spacing)
    moved = {}
    for i in np.nonzero(np.abs(placed - starts).max(axis=1) > 1e-9)[0]:
        e = entries[i]
        off = [float(v) for v in e.display.offset]
        new = (off[0] + float(placed[i, 0] - starts[i, 0]), 0.0, off[2] + float(placed[i, 1] - starts[i, 1]))
        ctx.store.replace(e.name, display=replace(e.display, offset=new))
        moved[e.name] = [new[0], new[2]]
    if not moved:
        return Reply({"moved": {}}, f"nothing to arrange (no two visible characters start closer than {spacing:g} m; "
                                    f"arrange SPACING spreads them wider)")
    text = "\n".join(f"{n} offset ({x:.2f}, {z:.2f})" for n, (x, z) in moved.items())
    return Reply({"moved": moved}, text)
