"""The motion store: the one place that owns the document.

It holds the loaded motions (each with its original and its current, edited version),
averaged motions, per-motion annotations (foot plants, paths, signal edits: kept in
``entry.state[feature]``), display flags, the selection, the transport clock and the undo
history.  The GUI and the console both read it and change it only through commands; the
GUI subscribes to its change notifications and holds no data of its own.

Undo works by snapshots of the document (not of the transport): every mutating command runs
inside ``store.transaction(label)``, which records the state before it and restores it if the
command fails, so a failing command never half-applies.  Motions are immutable, so a
snapshot shares them and copies only the small annotation objects.
"""
from __future__ import annotations

import copy
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Callable

from .core.bodyparts import FOOT_PARTS
from .core.motion import Motion

# character colours: 12 hues that stay apart (CIELAB distance >= 25) and away from white (the
# foot-plant markers), the selection rim, the magenta blend and mint path previews and the
# background; no greys or pinks.  The order puts the most distinct first.
PALETTE = [
    (0.92, 0.48, 0.15), (0.25, 0.52, 0.92), (0.30, 0.70, 0.25), (0.85, 0.20, 0.18),
    (0.55, 0.38, 0.88), (0.10, 0.62, 0.62), (0.88, 0.72, 0.10), (0.58, 0.38, 0.20),
    (0.45, 0.78, 0.98), (0.50, 0.55, 0.15), (0.12, 0.42, 0.30), (0.66, 0.85, 0.08),
]


@dataclass
class MotionEntry:
    name: str
    original: Motion
    motion: Motion  # the current (possibly edited) motion
    asf_path: str | None = None
    amc_path: str | None = None
    display: dict = field(default_factory=dict)
    # foot plants: detected intervals and user overrides (part -> list of [s, e])
    footplants: dict | None = None
    footplant_overrides: dict = field(default_factory=dict)
    # feature-owned state (paths, signal gains, ...): deep-copyable values only
    state: dict = field(default_factory=dict)

    @property
    def edited(self) -> bool:
        return self.motion is not self.original

    def effective_footplants(self) -> dict:
        """Detected intervals with the user's overrides applied (overrides always win)."""
        out = {p: [] for p in FOOT_PARTS}
        if self.footplants:
            for p in FOOT_PARTS:
                out[p] = [list(iv) for iv in self.footplants.get(p, [])]
        for p, ivs in self.footplant_overrides.items():
            out[p] = [list(iv) for iv in ivs]
        return out


@dataclass
class AveragedEntry:
    id: int
    name: str
    data: Any  # the averaged motion object (blending module)
    source: str = ""  # name of the motion it was made from
    state: dict = field(default_factory=dict)


class StoreError(Exception):
    pass


class MotionStore:
    def __init__(self, max_undo: int = 200):
        self.motions: dict[str, MotionEntry] = {}
        self.averaged: dict[int, AveragedEntry] = {}
        self.next_averaged_id = 1
        self.selected: str | None = None
        self.globals: dict = {}  # document-wide feature state (e.g. a motion graph)
        self.transport = {"time": 0.0, "playing": False, "speed": 1.0, "loop": True}
        self.settings: dict = {"clamp_limits": True, "auto_footskate": True}
        self._undo: list[tuple[str, dict]] = []
        self._redo: list[tuple[str, dict]] = []
        self.max_undo = max_undo
        self._listeners: list[Callable[[str, str | None], None]] = []
        self._in_tx = 0
        self._color_counter = 0

    # ------------------------------------------------------------ notifications
    def subscribe(self, fn: Callable[[str, str | None], None]) -> Callable[[], None]:
        """Call ``fn(kind, motion_name_or_None)`` after every change; returns an unsubscribe."""
        self._listeners.append(fn)
        return lambda: self._listeners.remove(fn) if fn in self._listeners else None

    def notify(self, kind: str, name: str | None = None) -> None:
        for fn in list(self._listeners):
            try:
                fn(kind, name)
            except Exception:  # a listener must never break the store
                pass

    # ------------------------------------------------------------ undo
    def _snapshot(self) -> dict:
        memo: dict = {}
        return {
            "motions": copy.deepcopy(self.motions, memo),
            "averaged": copy.deepcopy(self.averaged, memo),
            "next_averaged_id": self.next_averaged_id,
            "selected": self.selected,
            "globals": copy.deepcopy(self.globals, memo),
            "settings": dict(self.settings),
            "color_counter": self._color_counter,
        }

    def _restore(self, snap: dict) -> None:
        memo: dict = {}
        self.motions = copy.deepcopy(snap["motions"], memo)
        self.averaged = copy.deepcopy(snap["averaged"], memo)
        self.next_averaged_id = snap["next_averaged_id"]
        self.selected = snap["selected"]
        self.globals = copy.deepcopy(snap["globals"], memo)
        self.settings = dict(snap["settings"])
        self._color_counter = snap["color_counter"]

    @contextmanager
    def transaction(self, label: str):
        """Run a change as one undoable step; on an exception the store is left unchanged."""
        if self._in_tx:
            yield
            return
        before = self._snapshot()
        self._in_tx += 1
        try:
            yield
        except BaseException:
            self._restore(before)
            raise
        finally:
            self._in_tx -= 1
        self._undo.append((label, before))
        if len(self._undo) > self.max_undo:
            self._undo.pop(0)
        self._redo.clear()
        self.notify("changed", None)

    def can_undo(self) -> bool:
        return bool(self._undo)

    def can_redo(self) -> bool:
        return bool(self._redo)

    def undo(self) -> str:
        if not self._undo:
            raise StoreError("nothing to undo")
        label, snap = self._undo.pop()
        self._redo.append((label, self._snapshot()))
        self._restore(snap)
        self.notify("undo", None)
        return label

    def redo(self) -> str:
        if not self._redo:
            raise StoreError("nothing to redo")
        label, snap = self._redo.pop()
        self._undo.append((label, self._snapshot()))
        self._restore(snap)
        self.notify("redo", None)
        return label

    def history(self) -> list[str]:
        return [label for label, _ in self._undo]

    # ------------------------------------------------------------ motions
    def unique_name(self, name: str) -> str:
        if name not in self.motions:
            return name
        stem, dot, ext = name.rpartition(".")
        if not dot:
            stem, ext = name, ""
        k = 2
        while True:
            cand = f"{stem}({k}).{ext}" if ext else f"{stem}({k})"
            if cand not in self.motions:
                return cand
            k += 1

    def add_motion(self, motion: Motion, name: str | None = None, *, asf_path=None, amc_path=None,
                   original: Motion | None = None) -> MotionEntry:
        name = self.unique_name(name or motion.name or "motion")
        color = PALETTE[self._color_counter % len(PALETTE)]
        self._color_counter += 1
        entry = MotionEntry(name=name, original=original or motion, motion=motion, asf_path=asf_path,
                            amc_path=amc_path,
                            display={"visible": True, "color": list(color), "offset": [0.0, 0.0, 0.0],
                                     "show_path": False})
        self.motions[name] = entry
        if self.selected is None:
            self.selected = name
        self.notify("added", name)
        return entry

    def remove_motion(self, name: str) -> None:
        self.get(name)
        del self.motions[name]
        if self.selected == name:
            self.selected = next(iter(self.motions), None)
        self.notify("removed", name)

    def get(self, name: str) -> MotionEntry:
        try:
            return self.motions[name]
        except KeyError:
            raise StoreError(f"unknown motion {name!r}" + (
                f" (loaded: {', '.join(self.motions)})" if self.motions else " (no motion is loaded)")) from None

    def set_motion(self, name: str, motion: Motion) -> None:
        """Replace the current motion of an entry (an edit)."""
        self.get(name).motion = motion
        self.notify("edited", name)

    # ------------------------------------------------------------ averaged motions
    def add_averaged(self, data: Any, name: str | None = None, source: str = "") -> AveragedEntry:
        i = self.next_averaged_id
        self.next_averaged_id += 1
        e = AveragedEntry(id=i, name=name or f"averaged_{i}", data=data, source=source)
        self.averaged[i] = e
        self.notify("averaged", None)
        return e

    def get_averaged(self, key: str | int) -> AveragedEntry:
        s = str(key)
        if s.isdigit() and int(s) in self.averaged:
            return self.averaged[int(s)]
        for e in self.averaged.values():
            if e.name == s:
                return e
        known = ", ".join(f"{e.id} ({e.name})" for e in self.averaged.values()) or "none yet"
        raise StoreError(f"unknown averaged motion {key!r} (known: {known})")

    # ------------------------------------------------------------ time
    def frame_of(self, name: str, time: float | None = None) -> int:
        """The frame a motion shows at the global clock, at its own fps: with loop on it wraps
        at its own end (a short motion repeats while a longer one plays, as the CMU player
        does), with loop off it holds its last frame."""
        m = self.get(name).motion
        t = self.transport["time"] if time is None else time
        f = max(0, int(round(t * m.fps + 1e-9)))
        return f % m.n_frames if self.transport.get("loop") else min(m.n_frames - 1, f)

    def duration(self) -> float:
        """The timeline's length: the longest visible motion's duration (all of them when
        none is visible); the looping clock wraps there."""
        shown = [e for e in self.motions.values() if e.display.get("visible", True)] or list(self.motions.values())
        return max((e.motion.n_frames - 1) / e.motion.fps for e in shown) if shown else 0.0
