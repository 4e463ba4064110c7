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
        self.bytes = 0
        self.hits = self.misses = 0
        self._lock = threading.Lock()

    def get(self, key: Hashable, compute: Callable[[], Any]):
        with self._lock:  # (the viewer's background warm-up runs a clean-up beside the UI thread)
            hit = self._data.get(key)
            if hit is not None:
                self._data.move_to_end(key)
                self.hits += 1
                return hit[0]
            self.misses += 1
        value = compute()
        size = nbytes(value)
        with self._lock:
            old = self._data.pop(key, None)  # another thread computed it meanwhile
            self.bytes += size - (old[1] if old is not None else 0)
            self._data[key] = (value, size)
            while len(self._data) > 1 and (self.bytes > self.max_bytes or
                                           (self.max_items is not None and len(self._data) > self.max_items)):
                _, (_, s) = self._data.popitem(last=False)
                self.bytes -= s
        return value

    def clear(self) -> None:
        with self._lock:
            self._data.clear()
            self.bytes = 0

    def __len__(self) -> int:
        return len(self._data)
