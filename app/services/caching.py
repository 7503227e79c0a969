"""A bounded, thread-safe least-recently-used map: the per-process caches of what the bench
read paths computed (``app/services/bench_views.py``, the bench page's renders).

A cache here never decides on its own that an entry is still right: every entry carries the
stored state it was computed from (a bench's :func:`~app.services.benches.bench_stamp`, read
from the database on every request), and is answered only for that stamp. :class:`StampedLRU`
keeps one entry per key (a bench, a viewer, a page) and a newer stamp's entry replaces the
older one, so a bench under a stream of events holds one render, not one per event it had
(the soak of issue 11 grew 39 MB in ten minutes with the stamp in the key). Memory is bounded
by ``size``.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Hashable
from typing import Generic, TypeVar

__all__ = ["LRU", "StampedLRU"]

_K = TypeVar("_K", bound=Hashable)
_V = TypeVar("_V")


class LRU(Generic[_K, _V]):
    """At most ``size`` entries; the least recently used one goes first."""

    def __init__(self, size: int) -> None:
        if size < 1:
            raise ValueError("size must be at least 1")
        self._size = size
        self._data: OrderedDict[_K, _V] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: _K) -> _V | None:
        with self._lock:
            value = self._data.get(key)
            if value is not None:
                self._data.move_to_end(key)
            return value

    def put(self, key: _K, value: _V) -> None:
        with self._lock:
            self._data[key] = value
            self._data.move_to_end(key)
            while len(self._data) > self._size:
                self._data.popitem(last=False)

    def clear(self) -> None:
        with self._lock:
            self._data.clear()

    def __len__(self) -> int:
        return len(self._data)


class StampedLRU(Generic[_K, _V]):
    """An :class:`LRU` of ``key → (stamp, value)``: :meth:`get` answers only for the stamp the
    value was computed at, and :meth:`put` replaces whatever the key held."""

    def __init__(self, size: int) -> None:
        self._lru: LRU[_K, tuple[Hashable, _V]] = LRU(size)

    def get(self, key: _K, stamp: Hashable) -> _V | None:
        entry = self._lru.get(key)
        return entry[1] if entry is not None and entry[0] == stamp else None

    def put(self, key: _K, stamp: Hashable, value: _V) -> None:
        self._lru.put(key, (stamp, value))

    def clear(self) -> None:
        self._lru.clear()

    def __len__(self) -> int:
        return len(self._lru)
