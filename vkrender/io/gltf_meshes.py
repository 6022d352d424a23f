"""glTF mesh primitives as vkrender `Mesh`es: attributes, index lists of every triangle
mode, vertex colours, the double-sided and mirrored variants (see `vkrender.io.gltf`)."""

from __future__ import annotations

import json
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..scene.deformation import Deformation
from ..scene.geometry import Mesh, vertex_normals
from .gltf_accessors import GltfDocument
from .gltf_materials import MeshNeeds, transformed_uvs

TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN = 4, 5, 6


class MeshReader:
    """The primitives of one document as Meshes, each made once per variant and shared."""

    def __init__(self, doc: GltfDocument) -> None:
        self.doc = doc
        self._meshes: dict[tuple[Any, ...], Mesh] = {}

    def mesh(
        self,
        mesh_index: int,
        prim_index: int,
        needs: MeshNeeds,
        mirrored: bool = False,
        owner: int | None = None,
        joint_count: int = 0,
    ) -> Mesh | None:
        """The Mesh of one primitive with the UV set and texture transform ``needs`` asks
        for; ``needs.two_sided``: with a back copy (reversed winding, reversed normals);
        ``mirrored``: for a node whose world matrix has a negative determinant, where
        glTF's front faces turn clockwise (§3.7.4). ``owner``: the node of a deformed
        mesh (morph targets, or a skin of ``joint_count`` joints), which gets a Mesh of its
        own, its pose being the node's. None: nothing to draw (noted)."""
        transform = json.dumps(needs.uv_transform, sort_keys=True)
        key = (mesh_index, prim_index, needs.uv_set, transform, owner)
        if key not in self._meshes:
            made = self._make(mesh_index, prim_index, needs.uv_set, joint_count)
            if made is None:
                return None
            if needs.uv_transform is not None:
                made = transformed_uvs(made, needs.uv_transform)
            self._meshes[key] = made
        mesh = self._meshes[key]
        variant = (*key, needs.two_sided, mirrored)
        if variant not in self._meshes:
            if needs.two_sided:
                mesh = _two_sided(mesh)
            if mirrored:
                mesh = replace(mesh, indices=mesh.indices[:, ::-1])
            self._meshes[variant] = mesh
        return self._meshes[variant]

    def _make(self, mesh_index: int, prim_index: int, uv_set: int, joint_count: int) -> Mesh | None:
        gmesh = self.doc.gltf.meshes[mesh_index]
        prim = gmesh.primitives[prim_index]
        name = gmesh.name or f"mesh {mesh_index}"
        what = f"mesh {mesh_index} ({name!r}) primitive {prim_index}"
        mode = TRIANGLES if prim.mode is None else prim.mode
        if mode not in (TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN):
            self.doc.note(f"{what}: mode {mode} is not a glTF primitive mode, not drawn")
            return None
        attrs = prim.attributes
        if getattr(attrs, "POSITION", None) is None:
            raise self.doc.fail(f"{what} has no POSITION attribute")
        positions = self.doc.accessor(attrs.POSITION)
        if positions.shape[1] != 3:
            raise self.doc.fail(f"{what}: POSITION must be VEC3")
        count = positions.shape[0]
        tris = _triangles(self.indices(prim, count, what), mode)
        if tris.shape[0] == 0:
            self.doc.note(f"{what} has no triangles")
            return None
        normals = self.attribute(attrs, "NORMAL", (3,), count, what)
        self.attribute(attrs, "TANGENT", (4,), count, what)
        uvs = self.attribute(attrs, f"TEXCOORD_{uv_set}", (2,), count, what)
        colors = self.colors(attrs, count, what)
        computed = vertex_normals(positions, tris)
        if normals is None:
            unit: Any = computed
        else:
            length = np.linalg.norm(normals, axis=1)
            good = length > 1e-6
            unit = np.where(good[:, None], normals / np.where(good, length, 1.0)[:, None], computed)
        flipped: Any = (
            np.zeros((count, 2)) if uvs is None else np.stack([uvs[:, 0], 1.0 - uvs[:, 1]], axis=1)
        )
        rgba: Any = colors
        deformation = None
        if prim.targets or joint_count:
            deformation = self._deformation(prim, count, joint_count, what)
        try:
            return Mesh(positions, unit, flipped, tris.astype(np.uint32), name, rgba, deformation)
        except ValueError as exc:
            raise self.doc.fail(f"{what} is not a valid mesh: {exc}") from None

    def indices(self, prim: Any, count: int, what: str) -> NDArray[np.int64]:
        """The primitive's index list (its vertices in order without one), checked."""
        if prim.indices is None:
            flat = np.arange(count, dtype=np.int64)
        else:
            raw = self.doc.accessor(prim.indices, normalize_ints=False)
            if raw.shape[1] != 1 or raw.dtype.kind != "u":
                raise self.doc.fail(f"{what}: indices accessor must be unsigned SCALAR")
            flat = raw[:, 0].astype(np.int64)
            if flat.size and flat.max() >= count:
                raise self.doc.fail(f"{what}: index {int(flat.max())} beyond its {count} vertices")
        mode = TRIANGLES if prim.mode is None else prim.mode
        if mode == TRIANGLES and flat.size % 3:
            raise self.doc.fail(f"{what}: {flat.size} indices, not a multiple of 3 (TRIANGLES)")
        return flat

    def attribute(
        self, attrs: Any, name: str, widths: tuple[int, ...], count: int, what: str
    ) -> NDArray[np.float64] | None:
        """Float (or normalised) attribute ``name`` of one of ``widths`` components for
        ``count`` vertices; None where the primitive has none."""
        index = getattr(attrs, name, None)
        if index is None:
            return None
        values = self.doc.accessor(index)
        if values.shape[0] != count or values.shape[1] not in widths or values.dtype.kind != "f":
            kinds = " or ".join(f"VEC{w}" for w in widths)
            raise self.doc.fail(
                f"{what}: {name} must be {count} float or normalised {kinds}, "
                f"got {values.shape[0]} × {values.shape[1]} {values.dtype}"
            )
        return values

    def colors(self, attrs: Any, count: int, what: str) -> NDArray[np.float64] | None:
        """COLOR_0 as linear RGBA in [0, 1] (RGB gets alpha 1; float, unorm8 or unorm16),
        which glTF multiplies into the base colour. COLOR_1 and beyond are noted."""
        index = getattr(attrs, "COLOR_0", None)
        if index is None:
            return None
        acc = (self.doc.gltf.accessors or [])[index] if isinstance(index, int) else None
        if acc is not None and acc.componentType in (5121, 5123) and not acc.normalized:
            raise self.doc.fail(
                f"{what}: COLOR_0 of unsigned byte or short components must be normalized"
            )
        values = self.attribute(attrs, "COLOR_0", (3, 4), count, what)
        assert values is not None
        if values.size and (values.min() < 0.0 or values.max() > 1.0):
            raise self.doc.fail(f"{what}: COLOR_0 must lie in [0, 1]")
        if values.shape[1] == 3:
            values = np.concatenate([values, np.ones((count, 1))], axis=1)
        return values

    def _deformation(self, prim: Any, count: int, joint_count: int, what: str) -> Deformation:
        """The primitive's morph targets (POSITION / NORMAL deltas; TANGENT deltas are
        noted: tangents are derived) and, under a skin of ``joint_count`` joints, its
        JOINTS_n / WEIGHTS_n (n = 0, 1), each joint checked against the skin."""
        targets = list(prim.targets or [])
        # float64 deltas for positions and normals, then their float32 copies; the skin's
        # joints and weights (V, 8) each
        self.doc.charge(len(targets) * count * 3 * (8 + 8 + 4 + 4), f"{what}: morph targets")
        if joint_count:
            self.doc.charge(count * 8 * (4 + 4), f"{what}: skin joints and weights")
        dp = np.zeros((len(targets), count, 3))
        dn = np.zeros((len(targets), count, 3))
        for t, target in enumerate(targets):
            if not isinstance(target, dict):
                raise self.doc.fail(f"{what}: morph target {t} is not an object")
            for name, out in (("POSITION", dp), ("NORMAL", dn)):
                if target.get(name) is not None:
                    values = self.doc.accessor(target[name])
                    if values.shape != (count, 3) or values.dtype.kind != "f":
                        raise self.doc.fail(
                            f"{what}: morph target {t} {name} must be {count} VEC3 deltas"
                        )
                    out[t] = values
            if target.get("TANGENT") is not None:
                self.doc.note(
                    f"{what}: morph TANGENT deltas are not applied (tangents are derived)"
                )
        if not joint_count:
            return Deformation(dp.astype(np.float32), dn.astype(np.float32))
        joints = np.zeros((count, 8), np.uint32)
        weights = np.zeros((count, 8), np.float32)
        attrs = prim.attributes
        for n in (0, 1):
            j_index = getattr(attrs, f"JOINTS_{n}", None)
            w_index = getattr(attrs, f"WEIGHTS_{n}", None)
            if j_index is None and w_index is None:
                continue
            if j_index is None or w_index is None:
                raise self.doc.fail(f"{what}: JOINTS_{n} and WEIGHTS_{n} come together")
            ids = self.doc.accessor(j_index, normalize_ints=False)
            if ids.shape != (count, 4) or ids.dtype.kind != "u":
                raise self.doc.fail(f"{what}: JOINTS_{n} must be {count} unsigned VEC4")
            if ids.size and int(ids.max()) >= joint_count:
                raise self.doc.fail(
                    f"{what}: JOINTS_{n} names joint {int(ids.max())}, beyond the skin's "
                    f"{joint_count} joints"
                )
            ws = self.attribute(attrs, f"WEIGHTS_{n}", (4,), count, what)
            assert ws is not None
            joints[:, 4 * n : 4 * n + 4] = ids
            weights[:, 4 * n : 4 * n + 4] = ws
        if not np.any(weights):
            raise self.doc.fail(f"{what}: skinned, but has no JOINTS_0 / WEIGHTS_0")
        return Deformation(
            dp.astype(np.float32), dn.astype(np.float32), joints, weights, joint_count
        )


def raw_weights(raw: dict[str, Any], kind: str, index: int) -> Any:
    """The ``weights`` the JSON gives ``raw[kind][index]``, None where it gives none."""
    items = raw.get(kind)
    item = items[index] if isinstance(items, list) and index < len(items) else None
    return item.get("weights") if isinstance(item, dict) else None


def _triangles(flat: NDArray[np.int64], mode: int) -> NDArray[np.int64]:
    """Triangle corner indices (T, 3) of a TRIANGLES, TRIANGLE_STRIP or TRIANGLE_FAN list."""
    if mode == TRIANGLES:
        n = flat.size // 3
        return flat[: 3 * n].reshape(n, 3)
    if flat.size < 3:
        return np.zeros((0, 3), dtype=np.int64)
    k = np.arange(flat.size - 2)
    if mode == TRIANGLE_FAN:
        return np.stack([flat[k + 1], flat[k + 2], np.full_like(k, flat[0])], axis=1)
    even = k % 2 == 0  # strips alternate their winding (glTF 2.0 §3.7.2.1)
    a = np.where(even, flat[k], flat[k + 1])
    b = np.where(even, flat[k + 1], flat[k])
    return np.stack([a, b, flat[k + 2]], axis=1)


def _two_sided(mesh: Mesh) -> Mesh:
    """``mesh`` and a back copy of it (reversed winding and normals): the renderer culls
    back faces, so from either side exactly one copy is drawn, lit with the normal facing
    the viewer (glTF's doubleSided)."""
    v = mesh.vertex_count
    colors = None if mesh.colors is None else np.concatenate([mesh.colors, mesh.colors])
    d = mesh.deformation
    if d is not None:  # the back copy's normal deltas reversed with its normals
        d = Deformation(
            np.concatenate([d.position_deltas, d.position_deltas], axis=1),
            np.concatenate([d.normal_deltas, -d.normal_deltas], axis=1),
            None if d.joints is None else np.concatenate([d.joints, d.joints]),
            None if d.weights is None else np.concatenate([d.weights, d.weights]),
            d.joint_count,
        )
    return Mesh(
        np.concatenate([mesh.positions, mesh.positions]),
        np.concatenate([mesh.normals, -mesh.normals]),
        np.concatenate([mesh.uvs, mesh.uvs]),
        np.concatenate([mesh.indices, mesh.indices[:, ::-1] + v]),
        mesh.name,
        colors,
        d,
    )
