"""Points and lines: the lecture's GL_POINTS and GL_LINES, drawn by colour only (no lighting).

A `PointSet` is a list of points, each `point_size` pixels wide (a square, as GL rasterises
points); a `LineSet` a list of segments, one pixel wide, as pairs of endpoints (a line
list: `LineSet.strip` expands a strip or a loop into one). Both carry a colour (linear
RGB radiance, the colour they show before the display encode) times optional per-vertex
colours (RGBA in [0, 1]; the alpha is ignored: strokes are opaque), and an object → world
``transform``. The renderer draws them after the surfaces, depth-tested against them
(`vkrender.techniques.strokes`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .materials import Color, _rgb
from .transforms import transform_points

MAX_POINT_SIZE = 4096.0
"""A bound on `PointSet.point_size` before any device is asked (devices allow far less:
the renderer checks the device's pointSizeRange)."""


def _checked(
    cls: str, name: str, positions: object, colors: object
) -> tuple[NDArray, NDArray | None]:
    """``positions`` as finite (N, 3) float64 and ``colors`` as (N, 4) in [0, 1] (RGB gets
    alpha 1), or a ValueError naming the set."""
    what = f"{cls} {name!r}" if name else cls
    p = np.asarray(positions, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or not np.all(np.isfinite(p)):
        raise ValueError(f"{what}: positions must be a finite (N, 3) array, got shape {p.shape}")
    if colors is None:
        return p, None
    c = np.asarray(colors, dtype=np.float64)
    if c.ndim != 2 or c.shape[0] != p.shape[0] or c.shape[1] not in (3, 4):
        raise ValueError(
            f"{what}: colors must be ({p.shape[0]}, 3) or ({p.shape[0]}, 4), got shape {c.shape}"
        )
    if not np.all(np.isfinite(c)) or c.min(initial=0.0) < 0.0 or c.max(initial=0.0) > 1.0:
        raise ValueError(f"{what}: colors must lie in [0, 1]")
    if c.shape[1] == 3:
        c = np.concatenate([c, np.ones((c.shape[0], 1))], axis=1)
    return p, c


def _transform(what: str, transform: object) -> NDArray[np.float64]:
    m = np.asarray(transform, dtype=np.float64)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise ValueError(f"{what}: transform must be a finite 4x4 matrix, got shape {m.shape}")
    return m


def strip_segments(count: int, closed: bool = False) -> NDArray[np.int64]:
    """The (S, 2) vertex pairs of a line strip of ``count`` vertices (GL_LINE_STRIP: 0-1,
    1-2, ...), with ``closed`` the loop's last-to-first segment too (GL_LINE_LOOP)."""
    if count < 2:
        return np.zeros((0, 2), dtype=np.int64)
    k = np.arange(count - 1, dtype=np.int64)
    pairs = np.stack([k, k + 1], axis=1)
    if closed:
        pairs = np.concatenate([pairs, [[count - 1, 0]]])
    return pairs


class _Strokes:
    """What points and lines share: their vertices in world space with their colours."""

    positions: NDArray[np.float64]
    colors: NDArray[np.float64] | None
    color: Color
    transform: NDArray[np.float64]

    @property
    def vertex_count(self) -> int:
        return int(self.positions.shape[0])

    def world_positions(self) -> NDArray[np.float64]:
        return transform_points(self.transform, self.positions)

    def vertex_colors(self) -> NDArray[np.float64]:
        """(N, 3) linear RGB: the colour times each vertex's colour."""
        rgb = np.broadcast_to(np.asarray(self.color), (self.vertex_count, 3))
        return rgb * (self.colors[:, :3] if self.colors is not None else 1.0)


@dataclass(frozen=True, eq=False)
class PointSet(_Strokes):
    """Points at ``positions`` (N, 3, object space), squares ``point_size`` pixels wide."""

    positions: NDArray[np.float64]
    colors: NDArray[np.float64] | None = None
    color: Color = (1.0, 1.0, 1.0)
    point_size: float = 1.0
    transform: NDArray[np.float64] = field(default_factory=lambda: np.eye(4))
    name: str = ""

    def __post_init__(self) -> None:
        p, c = _checked("PointSet", self.name, self.positions, self.colors)
        object.__setattr__(self, "positions", p)
        object.__setattr__(self, "colors", c)
        object.__setattr__(self, "color", _rgb(self.color, f"PointSet {self.name!r} color"))
        object.__setattr__(self, "transform", _transform(f"PointSet {self.name!r}", self.transform))
        size = self.point_size
        if not (
            isinstance(size, (int, float, np.floating, np.integer))
            and not isinstance(size, bool)
            and 0.0 < float(size) <= MAX_POINT_SIZE
        ):
            raise ValueError(
                f"PointSet {self.name!r}: point_size must be a number in (0, "
                f"{MAX_POINT_SIZE:g}] pixels, got {size!r}"
            )
        object.__setattr__(self, "point_size", float(size))


@dataclass(frozen=True, eq=False)
class LineSet(_Strokes):
    """Segments one pixel wide: ``positions`` (2S, 3, object space) holds each segment's
    two endpoints in turn (a line list)."""

    positions: NDArray[np.float64]
    colors: NDArray[np.float64] | None = None
    color: Color = (1.0, 1.0, 1.0)
    transform: NDArray[np.float64] = field(default_factory=lambda: np.eye(4))
    name: str = ""

    def __post_init__(self) -> None:
        p, c = _checked("LineSet", self.name, self.positions, self.colors)
        if p.shape[0] % 2:
            raise ValueError(
                f"LineSet {self.name!r}: {p.shape[0]} positions, not pairs of segment endpoints "
                "(use LineSet.strip for a strip or a loop)"
            )
        object.__setattr__(self, "positions", p)
        object.__setattr__(self, "colors", c)
        object.__setattr__(self, "color", _rgb(self.color, f"LineSet {self.name!r} color"))
        object.__setattr__(self, "transform", _transform(f"LineSet {self.name!r}", self.transform))

    @classmethod
    def strip(
        cls,
        positions: object,
        colors: object = None,
        closed: bool = False,
        **fields: object,
    ) -> LineSet:
        """The segments joining ``positions`` in order (a line strip), and with ``closed``
        the last to the first (a line loop), expanded into a line list."""
        p, c = _checked("LineSet", str(fields.get("name", "")), positions, colors)
        pairs = strip_segments(p.shape[0], closed).reshape(-1)
        return cls(p[pairs], None if c is None else c[pairs], **fields)  # type: ignore[arg-type]

    @property
    def segment_count(self) -> int:
        return self.vertex_count // 2
