"""Renderers and prepared frames across threads and the garbage collector.

Threads: a `Renderer` and its prepared frames share one re-entrant lock, held by each of
their public calls (`synchronized`): Vulkan wants a queue, a command pool and the command
buffers and fences made from them used by one thread at a time, and one Renderer has one
of each. Two threads may share a Renderer: their calls run one after the other (a Renderer
per thread renders at the same time instead).

Garbage collection: a Renderer or prepared frame dropped without ``close()`` (no ``with``
block, a reference lost) would keep its Vulkan device, the driver's threads and its memory
for the life of the process. Each registers a finalizer (`track`) that holds its attribute
dictionary, not the object: when the object is collected, `release` warns
(``ResourceWarning``, naming the line that created it, outside vkrender) and closes the
same state through a stand-in of the same class. ``close()`` detaches the finalizer. A
prepared frame holds its Renderer, so a Renderer is collected only after all its frames.
(An attribute set on one that refers back to it would keep it, and its device, alive.)
"""

from __future__ import annotations

import functools
import sys
import threading
import warnings
import weakref
from collections.abc import Callable
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])


def synchronized(method: F) -> F:
    """``method`` run holding ``self._lock`` (the Renderer's lock, which its prepared
    frames share)."""

    @functools.wraps(method)
    def locked(self: Any, *args: Any, **kwargs: Any) -> Any:
        with self._lock:
            return method(self, *args, **kwargs)

    return locked  # type: ignore[return-value]


def new_lock() -> threading.RLock:
    """The lock of one Renderer and its prepared frames: re-entrant, since a call may make
    another (``render`` prepares, runs and closes a frame)."""
    return threading.RLock()


def creation_site() -> tuple[str, int]:
    """(file, line) of the innermost caller outside vkrender: where the user created the
    object a warning is about."""
    frame = sys._getframe(1)
    while frame.f_back is not None and frame.f_globals.get("__name__", "").startswith(
        ("vkrender.", "vkrender")
    ):
        frame = frame.f_back
    return frame.f_code.co_filename, frame.f_lineno


def track(obj: Any, what: str) -> weakref.finalize:
    """Register ``obj`` (a Renderer or prepared frame, with a ``close`` method) to be
    closed, with a ResourceWarning naming ``what`` and where it was created, if it is
    garbage-collected unclosed; ``close`` must ``detach`` the finalizer returned."""
    return weakref.finalize(obj, release, type(obj), obj.__dict__, what, creation_site())


def release(cls: type, state: dict[str, Any], what: str, site: tuple[str, int]) -> None:
    """The finalizer of an object of ``cls`` collected unclosed: warn (at the line that
    created it), then close its ``state`` through a stand-in sharing that dictionary."""
    warnings.warn_explicit(
        f"{what} created at {site[0]}:{site[1]} was garbage-collected without close(); "
        "closing it now (call close() or use a with block)",
        ResourceWarning,
        site[0],
        site[1],
    )
    stand_in: Any = object.__new__(cls)
    stand_in.__dict__ = state
    stand_in.close()


def close_tracked(finalizers: list[weakref.finalize]) -> None:
    """Close the objects of ``finalizers``, newest first: each one alive by its ``close``,
    each one collected whose finalizer has not run yet (collected with its Renderer, in
    either order) by running it now."""
    for finalizer in reversed(finalizers):
        live = finalizer.peek()
        if live is not None:
            live[0].close()
        elif finalizer.alive:
            finalizer()
