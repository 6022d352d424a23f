"""One ownership idiom for everything that holds GPU resources.

An `Owner` owns what it made: ``self.x = self.own(Image(...))`` takes ``x``'s ``close``
onto a stack, ``self.defer(fn)`` any other undo step (destroying a Vulkan handle), and
`close` runs the stack once, newest first, so a thing is released before what it was made
from. A constructor that raises is undone by the base, once, in the same order: a subclass
never writes its own ``except BaseException`` block, and a half-built object releases
exactly what it had made. A function that makes an object and works with it before
returning it writes ``with closed_on_error(thing):`` around that work.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from typing import Any, Protocol, TypeVar


class Closeable(Protocol):
    def close(self) -> None: ...


T = TypeVar("T", bound=Closeable)


class Owner:
    """Base of every object that owns GPU resources (see the module docstring)."""

    _owned: ExitStack
    _closed: bool

    def __new__(cls, *args: Any, **kwargs: Any) -> Owner:
        self = super().__new__(cls)
        self._owned = ExitStack()
        self._closed = False
        return self

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        init = cls.__dict__.get("__init__")
        if init is None or getattr(init, "_undoes_itself", False):
            return

        @functools.wraps(init)
        def guarded(self: Owner, *args: Any, **kwargs: Any) -> None:
            try:
                init(self, *args, **kwargs)
            except BaseException:
                self.close()
                raise

        guarded._undoes_itself = True  # type: ignore[attr-defined]
        cls.__init__ = guarded  # type: ignore[method-assign,assignment]

    def own(self, thing: T) -> T:
        """Take ``thing`` (anything with ``close()``) to be closed with this object."""
        self._owned.callback(thing.close)
        return thing

    def defer(self, undo: Callable[[], object]) -> None:
        """Run ``undo()`` when this object closes, before what was owned earlier."""
        self._owned.callback(undo)

    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        """Release everything owned, newest first; a second call does nothing."""
        if self._closed:
            return
        self._closed = True
        self._owned.close()

    def __enter__(self: Any) -> Any:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@contextmanager
def closed_on_error(thing: T) -> Iterator[T]:
    """``thing``, closed if the ``with`` block raises and left open otherwise: for a
    function that makes an object, then works with it before handing it to its caller."""
    try:
        yield thing
    except BaseException:
        thing.close()
        raise
