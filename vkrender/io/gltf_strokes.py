"""glTF POINTS, LINES, LINE_LOOP and LINE_STRIP primitives as vkrender `PointSet`s and
`LineSet`s (`vkrender.scene.strokes`): POSITION and COLOR_0 (as triangles read them), the
index list or the vertices in order; strips and loops expanded into line lists on the host
(glTF 2.0 §3.7.2.1: a strip joins p_i to p_i+1, a loop also p_n-1 to p_0). Their colour is
the material's base colour factor (times COLOR_0), unlit: a base colour map, normals and
every other material input are not read (noted), and points are one pixel wide (glTF has
no point size). A primitive under a skin or morph targets is drawn undeformed (noted);
they stay where the load placed them (`GltfScene.pose` moves the surfaces only).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..scene.materials import Material
from ..scene.strokes import LineSet, PointSet, strip_segments
from .gltf_accessors import GltfDocument
from .gltf_meshes import MeshReader

POINTS, LINES, LINE_LOOP, LINE_STRIP = 0, 1, 2, 3
STROKE_MODES = (POINTS, LINES, LINE_LOOP, LINE_STRIP)
# Per expanded vertex: positions and colours (float64) and the renderer's upload record.
_BYTES_PER_VERTEX = 3 * 8 + 4 * 8 + 28


def read_strokes(
    doc: GltfDocument,
    reader: MeshReader,
    node: Any,
    prim_index: int,
    material: Material,
    world: np.ndarray,
    deformed: bool = False,
) -> list[PointSet | LineSet]:
    """Primitive ``prim_index`` (mode 0 to 3) of ``node``'s mesh at the node's matrix
    ``world``, coloured by ``material``: one set, or none where it has nothing to draw
    (noted)."""
    mesh_index, name = node.mesh, node.name or ""
    gmesh = doc.gltf.meshes[mesh_index]
    prim = gmesh.primitives[prim_index]
    what = f"mesh {mesh_index} ({gmesh.name or f'mesh {mesh_index}'!r}) primitive {prim_index}"
    mode = int(prim.mode)
    attrs = prim.attributes
    if getattr(attrs, "POSITION", None) is None:
        raise doc.fail(f"{what} has no POSITION attribute")
    positions = doc.accessor(attrs.POSITION)
    if positions.shape[1] != 3:
        raise doc.fail(f"{what}: POSITION must be VEC3")
    count = positions.shape[0]
    flat = reader.indices(prim, count, what)
    colors = reader.colors(attrs, count, what)
    if mode == LINES and flat.size % 2:
        raise doc.fail(f"{what}: {flat.size} indices, not a multiple of 2 (LINES)")
    n = flat.size
    expanded = {POINTS: n, LINES: n, LINE_STRIP: 2 * max(n - 1, 0), LINE_LOOP: 2 * n}[mode]
    if n < (1 if mode == POINTS else 2):
        doc.note(f"{what}: {'no points' if mode == POINTS else 'no segments'} to draw")
        return []
    doc.charge(
        expanded * _BYTES_PER_VERTEX, f"{what}: its {'points' if mode == POINTS else 'lines'}"
    )
    if mode in (LINE_STRIP, LINE_LOOP):
        flat = flat[strip_segments(n, closed=mode == LINE_LOOP).reshape(-1)]
    _notes(doc, what, material, deformed)
    kept: Any = None if colors is None else colors[flat]
    try:
        if mode == POINTS:
            return [PointSet(positions[flat], kept, material.albedo, 1.0, world, name)]
        return [LineSet(positions[flat], kept, material.albedo, world, name)]
    except ValueError as exc:
        raise doc.fail(
            f"{what} is not a valid {'point' if mode == POINTS else 'line'} list: {exc}"
        ) from None


def _notes(doc: GltfDocument, what: str, material: Material, deformed: bool) -> None:
    """What a stroke primitive does not show, noted."""
    if material.albedo_texture is not None:
        doc.note(f"{what}: points and lines show the base colour factor, not its map")
    if deformed:
        doc.note(f"{what}: points and lines are drawn undeformed (no skin or morph targets)")
