"""The motion store: the one place that owns the document.

The document (``store.doc``) is an immutable ``Document`` of immutable records: the loaded
motions (each a ``MotionEntry``: source, edit stack, annotations, display), averaged motions,
the motion graph, the selection and the settings.  Every change replaces records and the
document; undo keeps the previous document, which shares every record the change left alone,
so an undo step costs a few pointers, never a copy of arrays.

Every mutating command runs inside ``store.transaction(label)``: all-or-nothing (the old
document comes back on an exception) and one undo step.  ``merge`` joins consecutive steps of
one gesture (a slider drag) into one.  The GUI and the console read the store and change it
only through commands; the GUI subscribes to change notifications and holds no data of its own.
The transport clock and the view (camera) are not part of the undoable document.
"""
from __future__ import annotations

import itertools
import logging
from contextlib import contextmanager
from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import Any, Callable

from ..core.motion import Motion
from .edits import Edit
from .entry import (AveragedEntry, Display, Document, FootplantNotes, GraphRecord, MotionEntry, Recipe,
                    SourceFiles, in_place)

log = logging.getLogger(__name__)

# character colours: 12 hues that stay apart (CIELAB distance >= 25) and away from white (the
# foot-plant markers), the selection rim, the magenta blend and mint path previews and the
# background; no greys or pinks.  The order puts the most distinct first.
PALETTE = [
    (0.92, 0.48, 0.15), (0.25, 0.52, 0.92), (0.30, 0.70, 0.25), (0.85, 0.20, 0.18),
    (0.55, 0.38, 0.88), (0.10, 0.62, 0.62), (0.88, 0.72, 0.10), (0.58, 0.38, 0.20),
    (0.45, 0.78, 0.98), (0.50, 0.55, 0.15), (0.12, 0.42, 0.30), (0.66, 0.85, 0.08),
]


class StoreError(Exception):
    pass


@dataclass(frozen=True)
class UndoStep:
    label: str
    doc: Document
    merge: Any = None


class MotionStore:
    def __init__(self, max_undo: int = 1000):
        self.doc = Document()
        self.transport = {"time": 0.0, "playing": False, "speed": 1.0, "loop": True}
        self.view: dict = {}  # GUI state a project keeps (camera); not undoable
        self.project_path: str | None = None
        self._saved = self.doc
        self._undo: list[UndoStep] = []
        self._redo: list[UndoStep] = []
        self.max_undo = max_undo
        self._listeners: list[Callable[[str, str | None], None]] = []
        self._in_tx = 0
        self._tokens = itertools.count(1)

    # ------------------------------------------------------------ reading the document
    @property
    def motions(self):
        return self.doc.motions

    @property
    def averaged(self):
        return self.doc.averaged

    @property
    def settings(self):
        return self.doc.settings

    @property
    def graph(self) -> GraphRecord | None:
        return self.doc.graph

    @property
    def selected(self) -> str | None:
        return self.doc.selected

    @selected.setter
    def selected(self, name: str | None) -> None:
        if name != self.doc.selected:
            self.doc = replace(self.doc, selected=name)

    @property
    def dirty(self) -> bool:
        """True when the document differs from the one last saved or opened."""
        return self.doc is not self._saved

    def mark_unsaved(self) -> None:
        """The document differs from any file (a recovered one)."""
        self._saved = None
        self.notify("saved", None)

    def mark_saved(self, path: str | None = None) -> None:
        self._saved = self.doc
        if path is not None:
            self.project_path = path
        self.notify("saved", None)

    # ------------------------------------------------------------ notifications
    def subscribe(self, fn: Callable[[str, str | None], None]) -> Callable[[], None]:
        """Call ``fn(kind, motion_name_or_None)`` after every change; returns an unsubscribe."""
        self._listeners.append(fn)
        return lambda: self._listeners.remove(fn) if fn in self._listeners else None

    def notify(self, kind: str, name: str | None = None) -> None:
        for fn in list(self._listeners):
            try:
                fn(kind, name)
            except Exception:  # a listener must never break the store; its bug is logged
                log.exception("store listener %r failed on %s %s", fn, kind, name)

    # ------------------------------------------------------------ undo
    @contextmanager
    def transaction(self, label: str, merge: Any = None):
        """Run a change as one undoable step; on an exception the document is left as it was.
        ``merge``: a step with the same key as the last one (and nothing undone since) joins
        it, so a drag is one undo step."""
        if self._in_tx:
            yield
            return
        before = self.doc
        self._in_tx += 1
        try:
            yield
        except BaseException:
            self.doc = before
            raise
        finally:
            self._in_tx -= 1
        if self.doc is before:
            return
        last = self._undo[-1] if self._undo else None
        if merge is not None and last is not None and last.merge == merge and not self._redo:
            self._undo[-1] = replace(last, label=label)
        else:
            self._undo.append(UndoStep(label, before, merge))
            if len(self._undo) > self.max_undo:
                self._undo.pop(0)
        self._redo.clear()
        self.notify("changed", None)

    def can_undo(self) -> bool:
        return bool(self._undo)

    def can_redo(self) -> bool:
        return bool(self._redo)

    def undo_label(self) -> str | None:
        """The command the next undo takes back (None: nothing to undo)."""
        return self._undo[-1].label if self._undo else None

    def redo_label(self) -> str | None:
        return self._redo[-1].label if self._redo else None

    def undo(self) -> str:
        if not self._undo:
            raise StoreError("nothing to undo")
        step = self._undo.pop()
        self._redo.append(UndoStep(step.label, self.doc))
        self.doc = step.doc
        self.notify("undo", None)
        return step.label

    def redo(self) -> str:
        if not self._redo:
            raise StoreError("nothing to redo")
        step = self._redo.pop()
        self._undo.append(UndoStep(step.label, self.doc))
        self.doc = step.doc
        self.notify("redo", None)
        return step.label

    def history(self) -> list[str]:
        return [s.label for s in self._undo]

    def forget_history(self) -> None:
        """No undo or redo steps before here (the files a session starts with are its start,
        as an opened project is: no Ctrl+Z unloads them)."""
        self._undo.clear()
        self._redo.clear()
        self.notify("changed", None)

    def reset(self, doc: Document | None = None, path: str | None = None) -> None:
        """Start over with ``doc`` (a project just opened): no undo history, clean."""
        self.doc = doc or Document()
        self._undo.clear()
        self._redo.clear()
        self.project_path = path
        self._saved = self.doc
        self.notify("changed", None)

    # ------------------------------------------------------------ changing the document
    def _set(self, **changes) -> None:
        self.doc = replace(self.doc, **changes)

    def _put(self, entry: MotionEntry) -> None:
        d = dict(self.doc.motions)
        d[entry.name] = entry
        self._set(motions=MappingProxyType(d))

    def new_token(self) -> int:
        return next(self._tokens)

    def set_setting(self, key: str, value) -> None:
        d = dict(self.doc.settings)
        d[key] = value
        self._set(settings=MappingProxyType(d))

    def unique_name(self, name: str) -> str:
        """``name``, or ``stem(2).ext``... where a motion has it (or a kept record that could
        not open: its name stays its own, for when it opens again)."""
        taken = set(self.motions) | {u.name for u in self.doc.unopened}
        if name not in taken:
            return name
        stem, dot, ext = name.rpartition(".")
        if not dot:
            stem, ext = name, ""
        k = 2
        while True:
            cand = f"{stem}({k}).{ext}" if ext else f"{stem}({k})"
            if cand not in taken:
                return cand
            k += 1

    def listing(self) -> list:
        """The motions (MotionEntry) and the kept records that could not open (Unopened), in
        the project's order: each kept one in its place."""
        return in_place(self.doc.motions.values(), self.doc.unopened)

    def unopened_named(self, name: str):
        """The kept record of that name (a project's motion that could not open), or None."""
        return next((u for u in self.doc.unopened if u.name == name), None)

    def reopen_unopened(self, u, entry: MotionEntry) -> None:
        """A kept record opened again as ``entry``: in its place among the motions."""
        items = list(self.doc.motions.items())
        items.insert(min(u.index, len(items)), (entry.name, entry))
        self._set(motions=MappingProxyType(dict(items)), unopened=tuple(x for x in self.doc.unopened if x is not u))
        self.notify("added", entry.name)

    def has_unsaved_work(self) -> bool:
        """Unsaved changes to a document that holds anything (what opening another or closing asks about)."""
        d = self.doc
        return self.dirty and bool(d.motions or d.averaged or d.unopened or d.unopened_averaged)

    def next_color(self) -> tuple:
        c = PALETTE[self.doc.color_counter % len(PALETTE)]
        self._set(color_counter=self.doc.color_counter + 1)
        return tuple(c)

    def add_motion(self, motion: Motion, name: str | None = None, *, files: SourceFiles | None = None,
                   recipe: Recipe | None = None, plants: FootplantNotes | None = None, info=None,
                   edits: tuple = (), display: Display | None = None, stances=((), ())) -> MotionEntry:
        name = self.unique_name(name or motion.name or "motion")
        display = display or Display(color=self.next_color())
        entry = MotionEntry(name=name, source=motion, edits=tuple(edits), files=files or SourceFiles(),
                            display=display, plants=plants or FootplantNotes(), stances=stances,
                            recipe=recipe, info=MappingProxyType(dict(info or {})), token=self.new_token())
        self._put(entry)
        if self.selected is None:
            self.selected = name
        self.notify("added", name)
        return entry

    def replace(self, name: str, **changes) -> MotionEntry:
        """Replace fields of a motion's entry (``edits``, ``display``, ``plants``, ``source``...)."""
        old = self.get(name)
        if "source" in changes and changes["source"] is not old.source:
            changes.setdefault("token", self.new_token())
        entry = replace(old, **changes)
        self._put(entry)
        kind = "edited" if {"edits", "source"} & set(changes) else "display" if "display" in changes else "changed"
        self.notify(kind, name)
        if "plants" in changes:
            self.notify("footplants", name)
        return entry

    def remove_motion(self, name: str) -> None:
        self.get(name)
        d = dict(self.doc.motions)
        del d[name]
        sel = self.selected if self.selected != name else next(iter(d), None)
        self._set(motions=MappingProxyType(d), selected=sel)
        self.notify("removed", name)

    def forget_unopened(self, name: str) -> bool:
        """Drop the kept record of a project's motion that could not open (undoable); False
        when there is none of that name."""
        kept = tuple(u for u in self.doc.unopened if u.name != name)
        if len(kept) == len(self.doc.unopened):
            return False
        self._set(unopened=kept)
        self.notify("removed", name)
        return True

    def get(self, name: str) -> MotionEntry:
        try:
            return self.doc.motions[name]
        except KeyError:
            known = ", ".join(self.doc.motions)
            raise StoreError(f"unknown motion {name!r}" + (
                f" (loaded: {known})" if known else " (no motion is loaded)")) from None

    # ------------------------------------------------------------ edit stacks
    def layer(self, name: str, kind: str):
        """(index, Edit) of a motion's layer of ``kind``, or (None, None)."""
        for i, e in enumerate(self.get(name).edits):
            if e.kind == kind:
                return i, e
        return None, None

    def set_layer(self, name: str, kind: str, params, *, index: int | None = None) -> MotionEntry:
        """Give a motion's layer of ``kind`` these parameters (switching it on), or add the
        layer at ``index`` (default: on top) when it has none."""
        edits = list(self.get(name).edits)
        i, old = self.layer(name, kind)
        if old is not None:
            edits[i] = replace(old, params=params, enabled=True)
        else:
            edits.insert(len(edits) if index is None else index, Edit(kind, params))
        return self.replace(name, edits=tuple(edits))

    def remove_layer(self, name: str, index: int) -> MotionEntry:
        edits = list(self.get(name).edits)
        del edits[index]
        return self.replace(name, edits=tuple(edits))

    def move_layer(self, name: str, index: int, to: int) -> MotionEntry:
        edits = list(self.get(name).edits)
        e = edits.pop(index)
        edits.insert(to, e)
        return self.replace(name, edits=tuple(edits))

    def enable_layer(self, name: str, index: int, on: bool) -> MotionEntry:
        edits = list(self.get(name).edits)
        edits[index] = replace(edits[index], enabled=bool(on))
        return self.replace(name, edits=tuple(edits))

    # ------------------------------------------------------------ averaged motions, graph
    def add_averaged(self, data: Any, name: str | None = None, source: str = "",
                     recipe: Recipe | None = None) -> AveragedEntry:
        i = self.doc.next_averaged_id
        e = AveragedEntry(id=i, name=name or f"averaged_{i}", data=data, source=source, recipe=recipe,
                          token=self.new_token())
        d = dict(self.doc.averaged)
        d[i] = e
        self._set(averaged=MappingProxyType(d), next_averaged_id=i + 1)
        self.notify("averaged", None)
        return e

    def replace_averaged(self, aid: int, **changes) -> AveragedEntry:
        old = self.doc.averaged[aid]
        if "data" in changes:
            changes.setdefault("token", self.new_token())
        e = replace(old, **changes)
        d = dict(self.doc.averaged)
        d[aid] = e
        self._set(averaged=MappingProxyType(d))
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

    def set_graph(self, record: GraphRecord | None) -> None:
        self._set(graph=record)
        self.notify("graph", None)

    def count_graph_walk(self) -> int:
        n = self.doc.graph_walks
        self._set(graph_walks=n + 1)
        return n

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
