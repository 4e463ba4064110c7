"""The document's records: every one immutable, so an undo step keeps the records it
replaced (sharing everything unchanged) instead of a copy of the document.

``MotionEntry`` is a loaded (or derived) motion: its source, its edit stack, annotations
(foot-plant method and the user's intervals, given stance frames), display and, for a derived
motion, the recipe that made it.  Changing any of these makes a new entry
(``MotionStore.replace``); ``entry.motion``, the current motion, is the stack's fold
(``store.evaluate``), computed once per entry and cached beside it.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

from ..core.bodyparts import PLANT_PARTS
from ..core.motion import Motion
from ..io.atomic import sha256_of
from .plants import freeze_plants, thaw_plants  # noqa: F401 (re-exported)


@dataclass(frozen=True)
class Display:
    visible: bool = True
    color: tuple = (0.7, 0.7, 0.7)
    offset: tuple = (0.0, 0.0, 0.0)
    show_path: bool = False

    # read like the dict it used to be (panels: ``e.display.get("visible", True)``)
    def get(self, key: str, default=None):
        v = getattr(self, key, default)
        return list(v) if isinstance(v, tuple) else v

    def __getitem__(self, key: str):
        if not hasattr(self, key):
            raise KeyError(key)
        return self.get(key)


@dataclass(frozen=True)
class FootplantNotes:
    """How a motion's foot plants are found: the detection method, the user's intervals per
    part (frames of the source; they win over detection), and for a derived motion the plants
    it inherited and from where."""
    method: str = "auto"
    overrides: tuple = ()  # ((part, ((s, e), ...)), ...) for the parts the user set
    params: tuple = ()  # ((threshold, value), ...): the detection thresholds the user set (footplants.TUNABLE)
    inherited: tuple | None = None  # frozen plants on the source's frames
    inherited_from: str = ""

    def overrides_dict(self) -> dict:
        return {p: [[s, e] for s, e in ivs] for p, ivs in self.overrides}

    def with_override(self, part: str, ivs) -> "FootplantNotes":
        d = dict(self.overrides)
        d[part] = tuple((int(s), int(e)) for s, e in ivs)
        return replace(self, overrides=tuple((p, d[p]) for p in PLANT_PARTS if p in d))

    def without_overrides(self, part: str | None = None) -> "FootplantNotes":
        if part is None:
            return replace(self, overrides=())
        return replace(self, overrides=tuple(x for x in self.overrides if x[0] != part))


@dataclass(frozen=True)
class Recipe:
    """How a derived motion was made: the command kind, its inputs (motion names, averaged
    motion ids) with the version of each it read (``tokens``), and its parameters."""
    kind: str  # blend | transition | graph_walk | graph_follow | average | blend_averaged | file
    inputs: tuple = ()
    params: tuple = ()  # ((name, value), ...)
    tokens: tuple = ()

    def param(self, name: str, default=None):
        return dict(self.params).get(name, default)


@dataclass(frozen=True)
class SourceFiles:
    """The files a motion was read from (absolute paths) and, where ``read`` made the record
    (as the files were read: a motion a project may save), their size and sha256: a project
    records the files as they were read, so a file changed on disk afterwards is told apart
    (``store/project.py``).  One-shot commands that never save a project record no digest."""
    asf: str | None = None
    amc: str | None = None
    bvh: str | None = None
    digests: tuple = ()  # ((path, size, sha256), ...)

    @classmethod
    def read(cls, known=(), **paths) -> "SourceFiles":
        """The record of ``paths`` (asf, amc, bvh) with their digests now, a digest another
        record in ``known`` holds for the same path taken from it (a blend's ASF: as its
        target read it)."""
        digests = []
        for path in (paths.get("asf"), paths.get("amc"), paths.get("bvh")):
            held = next((f.digest(path) for f in known if f.digest(path) is not None), None) if path else None
            d = (path, *held) if held is not None else file_digest(path)
            if d is not None:
                digests.append(d)
        return cls(**paths, digests=tuple(digests))

    def digest(self, path: str) -> tuple | None:
        """(size, sha256) of ``path`` as it was read, or None (not read, or unreadable then)."""
        return next(((size, sha) for p, size, sha in self.digests if p == path), None)


def file_digest(path: str | None) -> tuple | None:
    """(path, size, sha256) of a file as it is now, or None (no path, unreadable)."""
    if not path:
        return None
    try:
        return path, os.path.getsize(path), sha256_of(path)
    except OSError:
        return None


@dataclass(frozen=True, eq=False)  # identity: caches key on the entry object
class MotionEntry:
    name: str
    source: Motion
    edits: tuple = ()
    files: SourceFiles = SourceFiles()
    display: Display = Display()
    plants: FootplantNotes = FootplantNotes()
    stances: tuple = ((), ())  # given strike frames (left, right) for averaging
    recipe: Recipe | None = None
    info: Any = None  # what the command that made a derived motion reported (read-only mapping)
    token: int = 0  # changes with every new source: part of what derived motions record

    # ---------------------------------------------------------------- the current motion
    @property
    def motion(self) -> Motion:
        from .evaluate import evaluate
        return evaluate(self).motion

    @property
    def original(self) -> Motion:
        """The source at the stack's frame rate (what every layer starts from)."""
        from .evaluate import evaluate
        return evaluate(self).source

    @property
    def edited(self) -> bool:
        """The motion differs from its source: a layer changed its channels or its frame rate
        (``original`` is the source at the stack's rate, so a rate alone is checked apart)."""
        return self.motion is not self.original or self.motion.fps != self.source.fps

    @property
    def asf_path(self) -> str | None:
        return self.files.asf

    @property
    def amc_path(self) -> str | None:
        return self.files.amc

    @property
    def bvh_path(self) -> str | None:
        return self.files.bvh

    @property
    def footplant_overrides(self) -> dict:
        return self.plants.overrides_dict()

    def effective_footplants(self) -> dict:
        """The plants of the current motion (detected or inherited, the user's intervals
        winning, carried through the layers that re-time): {part: [[s, e], ...]}."""
        from .evaluate import final_plants
        return thaw_plants(final_plants(self))

    def layer_index(self, kind: str) -> int | None:
        """Index of the (first) layer of a kind, or None."""
        for i, e in enumerate(self.edits):
            if e.kind == kind:
                return i
        return None

    def stack_key(self) -> tuple:
        """What the current motion depends on: derived motions record it to know when they
        are stale (equal keys give equal motions)."""
        return (self.token, tuple(e.key for e in self.edits if e.enabled and not e.leaves_as_is))


@dataclass(frozen=True, eq=False)
class AveragedEntry:
    id: int
    name: str
    data: Any  # editing.averaging.AveragedMotion
    source: str = ""
    recipe: Recipe | None = None
    token: int = 0


@dataclass(frozen=True, eq=False)
class GraphRecord:
    graph: Any  # analysis.graph.MotionGraph
    recipe: Recipe
    source_asf: str | None = None


def readonly(d: dict | None):
    return MappingProxyType(dict(d or {}))


@dataclass(frozen=True)
class Unopened:
    """A project's motion record that could not open (its source is missing, or the record is
    damaged): kept as it was read, so saving the project again loses nothing.  ``record`` is
    its JSON text, ``folder`` the folder its relative paths were written against."""
    name: str | None
    record: str
    reason: str
    folder: str
    index: int = 0  # its place among the project's motions (saved back there)


def in_place(motions, unopened) -> list:
    """``motions`` (a list) with the kept ``unopened`` records put back in their places: the
    project's order (what ``list`` shows and a save writes)."""
    out = list(motions)
    for u in sorted(unopened, key=lambda u: u.index):
        out.insert(min(u.index, len(out)), u)
    return out


@dataclass(frozen=True)
class Document:
    """The whole undoable document: replaced, never changed."""
    motions: Any = field(default_factory=lambda: MappingProxyType({}))
    averaged: Any = field(default_factory=lambda: MappingProxyType({}))
    next_averaged_id: int = 1
    selected: str | None = None
    graph: GraphRecord | None = None
    settings: Any = field(default_factory=lambda: MappingProxyType({"clamp_limits": True, "auto_footskate": True}))
    color_counter: int = 0
    graph_walks: int = 0
    unopened: tuple = ()  # Unopened records of the project, written back on save
    unopened_averaged: tuple = ()  # (place, JSON text, why) of its averaged motions that could not open, likewise
