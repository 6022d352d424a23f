"""Cube maps in Vulkan's convention: face order, face selection, and the six face cameras.

The one place the cube-face convention lives. A cube map's layer ``i`` is face
``FACES[i]``: +X, −X, +Y, −Y, +Z, −Z. The Vulkan specification's face selection (§16.5.4,
"Cube Map Face Selection", the same table as OpenGL's) picks the face of a direction r by
its major axis and maps r to that face's (s, t) ∈ [0, 1]² as

    s = (sc / |ma| + 1) / 2,   t = (tc / |ma| + 1) / 2,

with (sc, tc) the components of r the table names (`FACE_TABLE`); t = 0 is the image's
first row. Rendering a face is then a camera at the cube's centre whose pixel (x, y) looks
along the direction with s = (x + ½) / size, t = (y + ½) / size: view-space rows
x = S·d, y = −T·d, z = −M·d for the face's major axis M and the (sc, tc) axes S, T, under
a 90° projection (`vkrender.scene.transforms.perspective`, Vulkan clip space). That view is
a reflection (determinant −1, the cube is seen from inside), so triangles wound
counter-clockwise in the world are clockwise on a face: the cube passes flip their front
face. The lecture's OpenGL matrices (lookAt per face with the classic up vectors) give the
same images in OpenGL's clip space; Vulkan's y-down clip space is why the rows are built
from the table here instead.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import transforms

FACES = ("+X", "-X", "+Y", "-Y", "+Z", "-Z")

# face → (major axis M, axis of sc S, axis of tc T): sc = S·r, tc = T·r (spec table 16.5.4).
FACE_TABLE: dict[str, tuple[tuple[int, int, int], ...]] = {
    "+X": ((1, 0, 0), (0, 0, -1), (0, -1, 0)),
    "-X": ((-1, 0, 0), (0, 0, 1), (0, -1, 0)),
    "+Y": ((0, 1, 0), (1, 0, 0), (0, 0, 1)),
    "-Y": ((0, -1, 0), (1, 0, 0), (0, 0, -1)),
    "+Z": ((0, 0, 1), (1, 0, 0), (0, -1, 0)),
    "-Z": ((0, 0, -1), (-1, 0, 0), (0, -1, 0)),
}
_AXES = np.array([FACE_TABLE[f] for f in FACES], dtype=np.float64)  # (6, 3 rows, 3)


def face_view(position: ArrayLike, face: int) -> NDArray[np.float64]:
    """World-to-view matrix of cube face ``face`` (an index into `FACES`) seen from
    ``position``: rows S, −T, −M (a reflection, see the module docstring)."""
    p = np.asarray(position, dtype=np.float64)
    if p.shape != (3,) or not np.isfinite(p).all():
        raise ValueError(f"cube map position must be 3 finite numbers, got {position!r}")
    if not 0 <= face < 6:
        raise ValueError(f"cube face index must be 0..5, got {face!r}")
    m_axis, s_axis, t_axis = _AXES[face]
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s_axis, -t_axis, -m_axis
    m[:3, 3] = -m[:3, :3] @ p
    return m


def face_projection(near: float, far: float) -> NDArray[np.float64]:
    """The 90° square projection every face shares (Vulkan clip space, depth 0..1)."""
    return transforms.perspective(np.pi / 2.0, 1.0, near, far)


def face_view_projections(position: ArrayLike, near: float, far: float) -> NDArray[np.float64]:
    """(6, 4, 4): world → clip of each face, in `FACES` order."""
    proj = face_projection(near, far)
    return np.stack([proj @ face_view(position, i) for i in range(6)])


def select_face(directions: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """The specification's face selection for (N, 3) directions: each one's face index and
    (s, t) in [0, 1]². Ties between axes go to X before Y before Z, as in the spec's table
    order (the spec leaves them to the implementation; only edges are affected)."""
    r = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    a = np.abs(r)
    major = np.where(
        (a[:, 0] >= a[:, 1]) & (a[:, 0] >= a[:, 2]), 0, np.where(a[:, 1] >= a[:, 2], 1, 2)
    )
    rows = np.arange(len(r))
    face = 2 * major + (r[rows, major] < 0)
    ma = a[rows, major]
    s_axis, t_axis = _AXES[face, 1], _AXES[face, 2]
    sc = np.einsum("ij,ij->i", s_axis, r)
    tc = np.einsum("ij,ij->i", t_axis, r)
    st = np.stack([(sc / ma + 1.0) * 0.5, (tc / ma + 1.0) * 0.5], axis=1)
    return face.astype(np.int64), st


def face_directions(face: int, size: int) -> NDArray[np.float64]:
    """(size, size, 3) unit directions through the pixel centres of face ``face``: the
    inverse of `select_face` (row y is t = (y + ½) / size, column x is s)."""
    m_axis, s_axis, t_axis = _AXES[face]
    c = (np.arange(size) + 0.5) / size * 2.0 - 1.0
    sc, tc = np.meshgrid(c, c)  # sc varies along x (columns), tc along y (rows)
    d = m_axis + sc[..., None] * s_axis + tc[..., None] * t_axis
    return d / np.linalg.norm(d, axis=-1, keepdims=True)
