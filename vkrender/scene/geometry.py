"""Triangle meshes: the vertex data the renderer uploads, built-in shapes and an OBJ loader.

Conventions (shared with :mod:`vkrender.scene.transforms`):

* Right-handed world, +Y up.
* Front faces are counter-clockwise when seen from outside, so the face normal
  ``AB x AC`` of triangle ``(A, B, C)`` points out of the solid.
* Texture coordinates use the OpenGL convention: ``(0, 0)`` is the bottom-left of
  the image and ``v`` grows upwards. Whoever samples an image stored top row first
  must flip ``v``.
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import mesh_colors, transforms

if TYPE_CHECKING:
    import trimesh

    from .deformation import Deformation

_Fail = Callable[[str], ValueError]
_UNIT_TOLERANCE = 1e-3
_DEGENERATE_RELATIVE = 1e-12
MAX_SPHERE_VERTICES = 2**22
"""Most vertices `uv_sphere` builds (its float64 temporaries take ~200 bytes a vertex)."""


@dataclass(frozen=True, eq=False)
class Mesh:
    """An indexed triangle mesh in the layout the GPU vertex and index buffers use.

    ``positions`` (V, 3) float32, ``normals`` (V, 3) float32 of unit length,
    ``uvs`` (V, 2) float32 and ``indices`` (T, 3) uint32; optional ``colors``, per-vertex
    linear RGBA in [0, 1] (V, 4) float32 (V × 3 gets alpha 1), which multiply the
    material's albedo and opacity (glTF's COLOR_0); optional ``deformation``, its morph
    targets and skin, which the GPU applies before each frame (`Deformation`). The
    constructor coerces
    the arrays to those dtypes (C-contiguous, ready to copy into a buffer) and
    rejects anything a draw call would choke on, with a ``ValueError`` naming the
    mesh. The arrays are not copied when they already have the right layout.
    """

    positions: NDArray[np.float32]
    normals: NDArray[np.float32]
    uvs: NDArray[np.float32]
    indices: NDArray[np.uint32]
    name: str = ""
    colors: NDArray[np.float32] | None = None
    deformation: Deformation | None = None

    def __post_init__(self) -> None:
        label = f"mesh {self.name!r}" if self.name else "unnamed mesh"

        def fail(problem: str) -> ValueError:
            return ValueError(f"{label}: {problem}")

        positions = _float_array(self.positions, 3, "positions", fail)
        vertex_count = positions.shape[0]
        if vertex_count == 0:
            raise fail("positions is empty; a mesh needs at least one vertex")
        normals = _float_array(self.normals, 3, "normals", fail)
        uvs = _float_array(self.uvs, 2, "uvs", fail)
        for field, array in (("normals", normals), ("uvs", uvs)):
            if array.shape[0] != vertex_count:
                raise fail(f"{field} has {array.shape[0]} rows but positions has {vertex_count}")
        lengths = np.linalg.norm(normals.astype(np.float64), axis=1)
        bad = np.flatnonzero(np.abs(lengths - 1.0) > _UNIT_TOLERANCE)
        if bad.size:
            raise fail(
                f"normals must have unit length; {bad.size} do not "
                f"(first: vertex {bad[0]}, length {lengths[bad[0]]:.6g})"
            )
        indices = _index_array(self.indices, vertex_count, fail)
        if self.colors is not None:
            colors = _float_array(mesh_colors.rgba(self.colors), 4, "colors", fail)
            mesh_colors.check(colors, vertex_count, fail)
            object.__setattr__(self, "colors", colors)
        d = self.deformation
        if d is not None and d.position_deltas.shape[1:] != (vertex_count, 3):
            raise fail(f"its deformation is for {d.position_deltas.shape[1]} vertices")
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "normals", normals)
        object.__setattr__(self, "uvs", uvs)
        object.__setattr__(self, "indices", indices)

    @property
    def vertex_count(self) -> int:
        """Number of vertices V."""
        return int(self.positions.shape[0])

    @property
    def triangle_count(self) -> int:
        """Number of triangles T."""
        return int(self.indices.shape[0])


def _float_array(values: ArrayLike, columns: int, field: str, fail: _Fail) -> NDArray[np.float32]:
    """Coerce one per-vertex attribute to C-contiguous float32 (V, columns), checking it."""
    try:
        array = np.asarray(values)
    except ValueError as exc:
        raise fail(f"{field} is not a rectangular array: {exc}") from exc
    if array.dtype.kind not in "biuf":
        raise fail(f"{field} must be numeric, got dtype {array.dtype}")
    if array.ndim != 2 or array.shape[1] != columns:
        raise fail(f"{field} must have shape (V, {columns}), got {array.shape}")
    result = np.ascontiguousarray(array, dtype=np.float32)
    finite = np.all(np.isfinite(result), axis=1)
    if not np.all(finite):
        row = int(np.flatnonzero(~finite)[0])
        raise fail(
            f"{field} has a non-finite value or one too large for float32 (first at vertex {row})"
        )
    return result


def _index_array(values: ArrayLike, vertex_count: int, fail: _Fail) -> NDArray[np.uint32]:
    """Coerce the triangle list to C-contiguous uint32 (T, 3), checking every index."""
    try:
        array = np.asarray(values)
    except ValueError as exc:
        raise fail(f"indices is not a rectangular array: {exc}") from exc
    if array.dtype.kind not in "iu":
        raise fail(f"indices must be integers, got dtype {array.dtype}")
    if array.ndim != 2 or array.shape[1] != 3:
        raise fail(f"indices must have shape (T, 3), got {array.shape}")
    if array.shape[0] == 0:
        raise fail("indices is empty; a mesh needs at least one triangle")
    low, high = int(array.min()), int(array.max())
    if low < 0:
        raise fail(f"indices has a negative index ({low})")
    if high >= vertex_count:
        raise fail(f"indices refers to vertex {high} but the mesh has only {vertex_count} vertices")
    return np.ascontiguousarray(array, dtype=np.uint32)


def _triangle_corners(
    positions: ArrayLike, indices: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.intp]]:
    """Corners A, B, C of every triangle in float64, plus the indices as intp."""
    p = np.asarray(positions, dtype=np.float64)
    idx = np.asarray(indices).astype(np.intp, copy=False)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"positions must have shape (V, 3), got {p.shape}")
    if idx.ndim != 2 or idx.shape[1] != 3:
        raise ValueError(f"indices must have shape (T, 3), got {idx.shape}")
    if idx.size and (idx.min() < 0 or idx.max() >= p.shape[0]):
        raise ValueError(f"indices must lie in [0, {p.shape[0]}) for {p.shape[0]} positions")
    return p[idx[:, 0]], p[idx[:, 1]], p[idx[:, 2]], idx


def face_normals(
    positions: ArrayLike, indices: ArrayLike, normalize: bool = True
) -> NDArray[np.float64]:
    """Per-triangle normals ``AB x AC`` (T, 3) float64, outward for counter-clockwise faces.

    Unnormalised, the length is twice the triangle's area, which is what makes
    :func:`vertex_normals` area-weighted. With ``normalize=True`` the result is
    unit length, except degenerate triangles (cross product zero, or below
    rounding noise relative to ``|AB| |AC|``) which give ``(0, 0, 0)``, never NaN.
    """
    a, b, c, _ = _triangle_corners(positions, indices)
    ab = b - a
    ac = c - a
    cross = np.cross(ab, ac)
    if not normalize:
        return cross
    length = np.linalg.norm(cross, axis=1)
    scale = np.linalg.norm(ab, axis=1) * np.linalg.norm(ac, axis=1)
    valid = length > _DEGENERATE_RELATIVE * scale
    result = np.zeros_like(cross)
    result[valid] = cross[valid] / length[valid, None]
    return result


def vertex_normals(positions: ArrayLike, indices: ArrayLike) -> NDArray[np.float32]:
    """Smooth per-vertex normals (V, 3) float32: the normalised sum of adjacent face normals.

    The face normals are summed unnormalised, so each triangle counts in
    proportion to its area and slivers barely tilt the result. A vertex whose sum
    vanishes (used by no triangle, or by faces that cancel, such as a two-sided
    sheet) has no meaningful direction; it gets ``(0, 1, 0)`` so that every normal
    stays unit length, as :class:`Mesh` requires.
    """
    p = np.asarray(positions, dtype=np.float64)
    cross = face_normals(p, indices, normalize=False)
    _, _, _, idx = _triangle_corners(p, indices)
    summed = np.zeros((p.shape[0], 3), dtype=np.float64)
    weight = np.zeros(p.shape[0], dtype=np.float64)
    face_length = np.linalg.norm(cross, axis=1)
    for corner in range(3):
        np.add.at(summed, idx[:, corner], cross)
        np.add.at(weight, idx[:, corner], face_length)
    length = np.linalg.norm(summed, axis=1)
    valid = length > _DEGENERATE_RELATIVE * weight
    result = np.tile(np.array([0.0, 1.0, 0.0]), (p.shape[0], 1))
    result[valid] = summed[valid] / length[valid, None]
    return result.astype(np.float32)


def vertex_tangents(
    positions: ArrayLike, normals: ArrayLike, uvs: ArrayLike, indices: ArrayLike
) -> NDArray[np.float32]:
    """Per-vertex tangents (V, 4) float32 for tangent-space normal mapping: xyz a unit
    tangent along +u, orthogonal to the normal, w = ±1 the handedness, so that the bitangent
    (along +v) is ``w * cross(normal, tangent)``.

    The standard per-triangle derivation (Lengyel, "Computing Tangent Space Basis Vectors
    for an Arbitrary Mesh", 2001): with edges e1 = B - A, e2 = C - A and their UV deltas
    (du1, dv1), (du2, dv2), T = (dv2 e1 - dv1 e2) / det and Bt = (du1 e2 - du2 e1) / det,
    det = du1 dv2 - du2 dv1. Each triangle's T and Bt are summed into its three corners,
    weighted by the corner's angle (MikkTSpace's weighting; Lengyel sums them unweighted,
    which tilts a vertex's tangent towards the side with more triangles), then T is made
    orthogonal to the normal (Gram-Schmidt) and
    w = sign((N x T) . Bt). Triangles with degenerate UVs (det = 0) add nothing; a
    vertex left without a tangent gets any unit vector orthogonal to its normal (w = 1).
    """
    p = np.asarray(positions, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    uv = np.asarray(uvs, dtype=np.float64)
    a, b, c, idx = _triangle_corners(p, indices)
    e1, e2 = b - a, c - a
    d1 = uv[idx[:, 1]] - uv[idx[:, 0]]
    d2 = uv[idx[:, 2]] - uv[idx[:, 0]]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    usable = np.abs(det) > 1e-14
    inv = np.where(usable, 1.0 / np.where(usable, det, 1.0), 0.0)[:, None]
    t = (d2[:, 1:2] * e1 - d1[:, 1:2] * e2) * inv
    bt = (d1[:, 0:1] * e2 - d2[:, 0:1] * e1) * inv
    t_sum = np.zeros_like(p)
    b_sum = np.zeros_like(p)
    corners = (a, b, c)
    for corner in range(3):
        # The corner's angle weights the triangle (as MikkTSpace weighs it): a vertex's
        # tangent does not lean towards the side that happens to have more triangles.
        e_next = corners[(corner + 1) % 3] - corners[corner]
        e_prev = corners[(corner + 2) % 3] - corners[corner]
        cos = np.sum(e_next * e_prev, axis=1) / np.maximum(
            np.linalg.norm(e_next, axis=1) * np.linalg.norm(e_prev, axis=1), 1e-30
        )
        angle = np.arccos(np.clip(cos, -1.0, 1.0))[:, None]
        np.add.at(t_sum, idx[:, corner], t * angle)
        np.add.at(b_sum, idx[:, corner], bt * angle)
    t_orth = t_sum - n * np.sum(n * t_sum, axis=1, keepdims=True)
    length = np.linalg.norm(t_orth, axis=1)
    ok = length > 1e-12
    # Fallback: the axis least aligned with the normal, made orthogonal.
    axis = np.eye(3)[np.argmin(np.abs(n), axis=1)]
    fallback = axis - n * np.sum(n * axis, axis=1, keepdims=True)
    fallback /= np.linalg.norm(fallback, axis=1, keepdims=True)
    tangent = np.where(ok[:, None], t_orth / np.where(ok, length, 1.0)[:, None], fallback)
    w = np.where(np.sum(np.cross(n, tangent) * b_sum, axis=1) < 0.0, -1.0, 1.0)
    return np.concatenate([tangent, w[:, None]], axis=1).astype(np.float32)


def uv_sphere(
    radius: float = 1.0, segments: int = 96, rings: int = 48, name: str = "sphere"
) -> Mesh:
    """A latitude/longitude sphere centred on the origin with analytic normals.

    Vertex ``(i, j)`` for ring ``i = 0..rings`` (``i = 0`` is the north pole, +Y)
    and segment ``j = 0..segments`` (the seam column is duplicated so that ``u``
    can run from 0 to 1) sits at ``theta = pi*i/rings``, ``phi = 2*pi*j/segments``::

        position = radius * (sin(theta) cos(phi), cos(theta), -sin(theta) sin(phi))

    so increasing ``phi`` turns right-handedly about +Y (+X towards -Z) and, seen
    from outside with +Y up, ``u = j/segments`` grows to the right (the texture is
    not mirrored); ``v = 1 - i/rings`` is 1 at the north pole. There are
    ``(rings+1)(segments+1)`` vertices, at most MAX_SPHERE_VERTICES. The quads touching a
    pole would have one zero-area triangle each; those are dropped, leaving ``2*segments*(rings-1)``
    counter-clockwise triangles (9024 for 96 x 48).
    """
    if not (np.isfinite(radius) and radius > 0):
        raise ValueError(
            f"uv_sphere {name!r}: radius must be a positive finite number, got {radius!r}"
        )
    segments = _count(segments, 3, f"uv_sphere {name!r}: segments")
    rings = _count(rings, 2, f"uv_sphere {name!r}: rings")
    vertices = (rings + 1) * (segments + 1)
    if vertices > MAX_SPHERE_VERTICES:
        raise ValueError(
            f"uv_sphere {name!r}: {segments} segments x {rings} rings make {vertices} "
            f"vertices (~{vertices * 200 / 2**30:.1f} GiB to build); at most "
            f"{MAX_SPHERE_VERTICES} (e.g. 2047 x 2047)"
        )

    theta = np.pi * np.arange(rings + 1) / rings
    phi = 2.0 * np.pi * np.arange(segments + 1) / segments
    sin_t, cos_t = np.sin(theta), np.cos(theta)
    sin_t[[0, -1]] = 0.0
    cos_t[[0, -1]] = [1.0, -1.0]
    sin_p, cos_p = np.sin(phi), np.cos(phi)
    sin_p[-1], cos_p[-1] = sin_p[0], cos_p[0]
    direction = np.stack(
        [
            np.outer(sin_t, cos_p),
            np.repeat(cos_t[:, None], segments + 1, axis=1),
            -np.outer(sin_t, sin_p),
        ],
        axis=-1,
    ).reshape(-1, 3)
    u, v = np.meshgrid(np.arange(segments + 1) / segments, 1.0 - np.arange(rings + 1) / rings)
    uvs = np.stack([u.ravel(), v.ravel()], axis=-1)

    row = np.arange(rings)[:, None]
    col = np.arange(segments)[None, :]
    a = row * (segments + 1) + col
    b = a + segments + 1
    c = b + 1
    d = a + 1
    lower = np.stack([a, b, c], axis=-1)[: rings - 1].reshape(-1, 3)
    upper = np.stack([a, c, d], axis=-1)[1:].reshape(-1, 3)
    indices = np.concatenate([lower, upper])

    return Mesh(
        positions=(radius * direction).astype(np.float32),
        normals=direction.astype(np.float32),
        uvs=uvs.astype(np.float32),
        indices=indices.astype(np.uint32),
        name=name,
    )


def _count(value: object, minimum: int, what: str) -> int:
    """``value`` as an int >= ``minimum`` (an integral float counts), else a ValueError."""
    if isinstance(value, (float, np.floating)) and math.isfinite(value) and value == int(value):
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{what} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def plane(size: float = 20.0, y: float = 0.0, name: str = "plane") -> Mesh:
    """A square ground plane in XZ at height ``y``, facing +Y, corners at ``+-size/2``.

    Two counter-clockwise (seen from above) triangles. ``u`` grows along +X and
    ``v`` along -Z: ``uv (0, 0)`` is the ``(-x, +z)`` corner and ``(1, 1)`` the
    ``(+x, -z)`` corner, so the texture reads unmirrored from above with -Z at the
    top of the view.
    """
    if not (np.isfinite(size) and size > 0):
        raise ValueError(f"plane {name!r}: size must be a positive finite number, got {size!r}")
    if not np.isfinite(y):
        raise ValueError(f"plane {name!r}: y must be finite, got {y!r}")
    h = 0.5 * size
    positions = np.array([[-h, y, h], [h, y, h], [h, y, -h], [-h, y, -h]], dtype=np.float32)
    uvs = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], dtype=np.float32)
    normals = np.array([[0.0, 1.0, 0.0]] * 4, dtype=np.float32)
    indices = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32)
    return Mesh(positions=positions, normals=normals, uvs=uvs, indices=indices, name=name)


_CUBE_FACES = (
    ((1, 0, 0), (0, 0, -1), (0, 1, 0)),
    ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
    ((0, 1, 0), (1, 0, 0), (0, 0, -1)),
    ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
    ((0, 0, 1), (1, 0, 0), (0, 1, 0)),
    ((0, 0, -1), (-1, 0, 0), (0, 1, 0)),
)
"""Per face: outward normal n, tangent t (u direction), bitangent b (v direction),
with t x b = n."""


def cube(size: float = 1.0, name: str = "cube") -> Mesh:
    """An axis-aligned cube centred on the origin with edge ``size`` and flat shading.

    Each face has its own 4 vertices (24 in all) so each can carry its face normal;
    12 counter-clockwise triangles. Per face, ``u`` runs along a tangent ``t`` and
    ``v`` along ``b`` with ``t x b`` = the outward normal, so every face's texture
    reads unmirrored from outside, upright on the side faces.
    """
    if not (np.isfinite(size) and size > 0):
        raise ValueError(f"cube {name!r}: size must be a positive finite number, got {size!r}")
    h = 0.5 * size
    corners_uv = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    positions: list[NDArray[np.float64]] = []
    normals: list[NDArray[np.float64]] = []
    uvs: list[NDArray[np.float64]] = []
    indices: list[list[int]] = []
    for face, axes in enumerate(_CUBE_FACES):
        n, t, b = (np.array(axis, float) for axis in axes)
        for u, v in corners_uv:
            positions.append(h * (n + (2.0 * u - 1.0) * t + (2.0 * v - 1.0) * b))
            normals.append(n)
        uvs.extend(corners_uv)
        base = 4 * face
        indices.extend([[base, base + 1, base + 2], [base, base + 2, base + 3]])
    return Mesh(
        positions=np.array(positions, dtype=np.float32),
        normals=np.array(normals, dtype=np.float32),
        uvs=np.array(uvs, dtype=np.float32),
        indices=np.array(indices, dtype=np.uint32),
        name=name,
    )


def load_obj(path: str | os.PathLike[str]) -> Mesh:
    """Load a Wavefront OBJ file with trimesh into one :class:`Mesh` named after the file.

    Every triangle mesh in the file is merged (with its scene transform applied).
    Normals come from the file where it has a normal for every vertex (renormalised;
    any zero ones are replaced by computed ones), otherwise they are computed with
    :func:`vertex_normals`. UVs come from the file where present, else zeros. Vertex
    colours (``v x y z r g b``) become ``Mesh.colors``, decoded from sRGB to linear (white
    for the vertices of parts without them); None when the file has none.

    Raises ``FileNotFoundError`` for a missing file and ``ValueError`` naming the
    path for a file that is not UTF-8 text, cannot be parsed or holds no triangles; a face
    index that is not an integer, is 0 or points past the file's vertices (texture
    coordinates, normals) is reported with its line number and the 1-based index as
    written. A leading UTF-8 byte-order mark is ignored.
    """
    import trimesh

    file = Path(path)
    if not file.exists():
        raise FileNotFoundError(f"OBJ file not found: {str(file)!r}")
    if not file.is_file():
        raise ValueError(f"OBJ path {str(file)!r} is not a regular file")
    data = file.read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(
            f"OBJ file {str(file)!r} is not UTF-8 text (byte {exc.start} is invalid)"
        ) from exc
    if b"\0" in data:
        raise ValueError(f"OBJ file {str(file)!r} is not a text file (it contains NUL bytes)")
    bom = text.startswith("\ufeff")
    _check_obj_indices(text.removeprefix("\ufeff"), str(file))
    try:
        # force="scene" makes load() return a Scene (its annotation is the base Geometry).
        # A byte-order mark would glue itself to the first keyword (and lose that line):
        # such a file is handed over without it, its material files found beside it.
        source = (
            dict(
                file_obj=io.BytesIO(data[len("\ufeff".encode()) :]),
                resolver=trimesh.resolvers.FilePathResolver(str(file)),
            )
            if bom
            else dict(file_obj=str(file))
        )
        scene = cast(
            "trimesh.Scene",
            trimesh.load(**source, file_type="obj", force="scene", process=False),
        )
        parts = []
        for node in scene.graph.nodes_geometry:
            transform, geometry_name = scene.graph[node]
            geometry = scene.geometry[geometry_name]
            if isinstance(geometry, trimesh.Trimesh) and len(geometry.faces):
                parts.append(_obj_part(geometry, np.asarray(transform, dtype=np.float64)))
    except Exception as exc:
        raise ValueError(
            f"could not parse OBJ file {str(file)!r}: {type(exc).__name__}: {exc}"
        ) from exc
    if not parts:
        raise ValueError(f"OBJ file {str(file)!r} contains no triangle faces")

    try:
        return _merged(parts, file.stem)
    except ValueError as exc:
        raise ValueError(f"OBJ file {str(file)!r} is not a valid mesh: {exc}") from exc


def _merged(
    parts: list[tuple[NDArray, NDArray, NDArray, NDArray, NDArray | None]], name: str
) -> Mesh:
    """One Mesh of the OBJ parts (`_obj_part`), indices offset; colours where any part
    has them (white for the others)."""
    positions, normals, uvs, indices, colors = [], [], [], [], []
    offset = 0
    colored = any(part[4] is not None for part in parts)
    for part_positions, part_normals, part_uvs, part_indices, part_colors in parts:
        if colored:
            white = np.ones((part_positions.shape[0], 4))
            colors.append(white if part_colors is None else part_colors)
        positions.append(part_positions)
        normals.append(part_normals)
        uvs.append(part_uvs)
        indices.append(part_indices + offset)
        offset += part_positions.shape[0]
    return Mesh(
        positions=np.concatenate(positions),
        normals=np.concatenate(normals),
        uvs=np.concatenate(uvs),
        indices=np.concatenate(indices),
        name=name,
        colors=np.concatenate(colors) if colored else None,
    )


_OBJ_ELEMENTS = {"v": "vertices", "vt": "texture coordinates", "vn": "normals"}


def _check_obj_indices(text: str, name: str) -> None:
    """Every face (``f``), line (``l``) and point (``p``) index of an OBJ text refers to an
    element the file has (OBJ indices are 1-based; negative ones count back from the last
    element read so far), or a ValueError names the line, the index and the count."""
    counts = dict.fromkeys(_OBJ_ELEMENTS, 0)
    faces: list[tuple[int, str, list[str]]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        words = line.split("#", 1)[0].split()
        if not words:
            continue
        key = words[0]
        if key in counts:
            counts[key] += 1
        elif key in ("f", "l", "p"):
            faces.append((number, line.strip(), words[1:]))
            for word in words[1:]:  # relative indices resolve against what came before
                for kind, token in zip(("v", "vt", "vn"), word.split("/"), strict=False):
                    if token.startswith("-"):
                        _obj_index(token, kind, counts[kind], number, name, line)
    for number, line, words in faces:
        for word in words:
            for kind, token in zip(("v", "vt", "vn"), word.split("/"), strict=False):
                if token and not token.startswith("-"):
                    _obj_index(token, kind, counts[kind], number, name, line)


def _obj_index(token: str, kind: str, count: int, number: int, name: str, line: str) -> None:
    where = f"OBJ file {name!r} line {number} ({line.strip()[:60]!r})"
    try:
        index = int(token)
    except ValueError:
        raise ValueError(f"{where}: index {token!r} is not an integer") from None
    if index == 0:
        raise ValueError(f"{where}: index 0; OBJ indices start at 1")
    if index > count or -index > count:
        raise ValueError(
            f"{where}: index {index} refers past the file's {count} {_OBJ_ELEMENTS[kind]} "
            "(OBJ indices are 1-based)"
        )


def _obj_part(
    geometry: trimesh.Trimesh, transform: NDArray[np.float64]
) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray | None]:
    """Positions, normals, uvs, indices and vertex colours (None: the file has none) of one
    trimesh geometry, in world space.

    trimesh keeps normals read from the file in its cache and computes them
    otherwise; its own OBJ exporter tells the two apart the same way as here.
    """
    positions = np.asarray(geometry.vertices, dtype=np.float64)
    indices = np.asarray(geometry.faces, dtype=np.int64)
    identity = np.allclose(transform, np.eye(4))
    if not identity:
        positions = transforms.transform_points(transform, positions)
    computed = vertex_normals(positions, indices).astype(np.float64)

    cached = geometry._cache.cache.get("vertex_normals")
    if cached is not None and np.shape(cached) == positions.shape:
        file_normals = np.asarray(cached, dtype=np.float64)
        if not identity:
            file_normals = file_normals @ transforms.normal_matrix(transform).T
        length = np.linalg.norm(file_normals, axis=1)
        usable = np.isfinite(length) & (length > 1e-12)
        normals = computed
        normals[usable] = file_normals[usable] / length[usable, None]
    else:
        normals = computed

    uv = getattr(geometry.visual, "uv", None)
    if uv is not None and np.shape(uv) == (positions.shape[0], 2):
        uvs = np.asarray(uv, dtype=np.float64)
    else:
        uvs = np.zeros((positions.shape[0], 2))
    return positions, normals, uvs, indices, mesh_colors.from_trimesh(geometry)
