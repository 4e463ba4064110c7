"""Caches of data derived from immutable objects: the one caching style of the package.

``memo(obj, key, compute)`` keeps ``compute()``'s result beside ``obj`` (never on it) for as
long as ``obj`` lives: a weak-keyed table, so nothing is patched onto immutable objects and
nothing outlives them.  ``LRU`` bounds a cache by the bytes of the arrays it holds, for
results whose inputs are not one object (the edit stack's per-step results).
"""
from __future__ import annotations

import threading
import weakref
from collections import OrderedDict
from typing import Any, Callable, Hashable

import numpy as np

_MEMO: "weakref.WeakKeyDictionary[Any, dict]" = weakref.WeakKeyDictionary()


def memo(obj, key: Hashable, compute: Callable[[], Any]):
    """``compute()`` once per (``obj``, ``key``) while ``obj`` is alive."""
    table = _MEMO.get(obj)
    if table is None:
        table = _MEMO[obj] = {}
    try:
        return table[key]
    except KeyError:
        value = table[key] = compute()
        return value


def nbytes(x) -> int:
    """A rough size of a cached value: the bytes of the numpy arrays it holds."""
    if isinstance(x, np.ndarray):
        return int(x.nbytes)
    if isinstance(x, (tuple, list)):
        return sum(nbytes(v) for v in x)
    if isinstance(x, dict):
        return sum(nbytes(v) for v in x.values())
    size = getattr(x, "cache_nbytes", None)
    return int(size()) if callable(size) else 64


class LRU:
    """A least-recently-used cache bounded by ``max_bytes`` (sizes from ``nbytes``) and by
    ``max_items``."""

    def __init__(self, max_bytes: int, max_items: int | None = None):
        self.max_bytes = int(max_bytes)
        self.max_items = max_items
        self._data: "OrderedDict[Hashable, tuple[Any, int]]" = OrderedDict()
        self._used: dict[Hashable, int] = {}  # the epoch each key was last computed or used in
        self.epoch = 0
        self.bytes = 0
        self.hits = self.misses = 0
        self._lock = threading.RLock()  # (re-entered by WeakLRU's drop, run by a collection inside get)

    def get(self, key: Hashable, compute: Callable[[], Any]):
        with self._lock:  # (the viewer's background warm-up runs a clean-up beside the UI thread)
            hit = self._data.get(key)
            if hit is not None:
                self._data.move_to_end(key)
                self._used[key] = self.epoch
                self.hits += 1
                return hit[0]
            self.misses += 1
        value = compute()
        size = nbytes(value)
        with self._lock:
            old = self._data.pop(key, None)  # another thread computed it meanwhile
            self.bytes += size - (old[1] if old is not None else 0)
            self._data[key], self._used[key] = (value, size), self.epoch
            while len(self._data) > 1 and (self.bytes > self.max_bytes or
                                           (self.max_items is not None and len(self._data) > self.max_items)):
                self._remove(next(iter(self._data)))
        return value

    def _remove(self, key: Hashable) -> None:
        """(under the lock)"""
        self._used.pop(key, None)
        self.bytes -= self._data.pop(key)[1]

    def new_epoch(self) -> int:
        """Start counting uses in a new epoch; returns it."""
        with self._lock:
            self.epoch += 1
            return self.epoch

    def forget_epoch(self, epoch: int) -> None:
        """Drop what was last computed or used in ``epoch`` (a drag's step that the next step
        replaced: nothing will ask for it again)."""
        with self._lock:
            for k in [k for k, e in self._used.items() if e == epoch]:
                self._remove(k)

    def clear(self) -> None:
        with self._lock:
            self._data.clear()
            self._used.clear()
            self.bytes = 0

    def __len__(self) -> int:
        return len(self._data)


class WeakLRU(LRU):
    """An ``LRU`` whose keys -- an object, or a tuple starting with one -- hold that object
    weakly, by identity: once nothing else holds it its results go at once (a drag's
    intermediate documents, which the undo history does not keep), while the bounds keep
    those of the objects still alive (the undo history's) from keeping all their data."""

    def __init__(self, max_bytes: int, max_items: int | None = None):
        super().__init__(max_bytes, max_items)
        self._refs: dict[int, weakref.ref] = {}

    def get(self, key: Hashable, compute: Callable[[], Any]):
        owner, rest = (key[0], key[1:]) if isinstance(key, tuple) else (key, ())
        oid = id(owner)
        with self._lock:
            if oid not in self._refs:
                self._refs[oid] = weakref.ref(owner, lambda _, oid=oid: self._drop(oid))
        return super().get((oid, rest), compute)

    def _drop(self, oid: int) -> None:
        with self._lock:
            self._refs.pop(oid, None)
            for k in [k for k in self._data if k[0] == oid]:
                self._remove(k)

    def clear(self) -> None:
        with self._lock:
            super().clear()
            self._refs.clear()
