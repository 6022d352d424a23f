"""The scene as GPU buffers: vertices, indices, instances, lights and the scene's constants
(ambient, background, light count; the camera's are per view, `vkrender.gpu_scene.view`).

Meshes shared by several instances are uploaded once and drawn with one instanced draw:
instances are sorted by mesh, and ``gl_InstanceIndex`` (firstInstance + i) indexes the
instance buffer. The numpy dtypes below mirror the std140/std430 structs of
``glsl/lib/scene.glsl``, ``glsl/lib/material.glsl`` and ``glsl/lib/lights.glsl``; every
pipeline built from shaders that declare them checks them against the SPIR-V
(`vkrender.gpu.layouts`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import cast

import numpy as np

from ..glsl_constants import glsl_ids
from ..gpu import layouts
from ..gpu._vk import ffi, vk
from ..gpu.device import Device
from ..gpu.layouts import gl_matrix
from ..gpu.memory import Buffer
from ..gpu.ownership import Owner
from ..gpu.pipelines import DescriptorSet, PipelineLayout, VertexLayout
from ..scene.geometry import Mesh, vertex_tangents
from ..scene.lights import DirectionalLight, Light, PointLight, SpotLight
from ..scene.materials import Color, Material
from ..scene.scene import Instance, Scene
from ..scene.transforms import normal_matrix
from .draw_order import Run, front_to_back
from .material_maps import MAP_SET, NORMAL_MAP, MaterialMaps, scene_has_maps

VERTEX_DTYPE = np.dtype([("position", "<f4", 3), ("normal", "<f4", 3), ("uv", "<f4", 2)])
# The dtypes below mirror GLSL structs; `layouts.register` has every pipeline whose shaders
# declare one check it against their SPIR-V when built (names, offsets, types, strides).
# Material (glsl/lib/material.glsl): albedo rgb k_d; f0_shininess rgb F0, w s;
# params x roughness, y metallic, z model id (BRDF_*), w anisotropy.
MATERIAL_DTYPE = layouts.register(
    "Material",
    np.dtype([("albedo", "<f4", 4), ("f0_shininess", "<f4", 4), ("params", "<f4", 4)]),
    "MATERIAL_DTYPE (vkrender.gpu_scene.scene_buffers)",
)
# Instance (glsl/lib/scene.glsl), one element of the instance buffer: matrices column-major.
INSTANCE_DTYPE = layouts.register(
    "Instance",
    np.dtype([("model", "<f4", 16), ("normal_matrix", "<f4", 16), ("material", MATERIAL_DTYPE)]),
    "INSTANCE_DTYPE (vkrender.gpu_scene.scene_buffers)",
)
_VEC4 = vk.VK_FORMAT_R32G32B32A32_SFLOAT
# The instance buffer is also vertex binding 1 (per instance): the vertex stage gets each
# instance's matrices as attributes (locations 3-6 model, 7-9 normal matrix columns), which
# lavapipe fetches once per instance instead of gathering them from the storage buffer per
# vertex.
VERTEX_LAYOUT = VertexLayout(
    stride=VERTEX_DTYPE.itemsize,
    attributes=(
        (0, vk.VK_FORMAT_R32G32B32_SFLOAT, 0),
        (1, vk.VK_FORMAT_R32G32B32_SFLOAT, 12),
        (2, vk.VK_FORMAT_R32G32_SFLOAT, 24),
    ),
    instance_stride=INSTANCE_DTYPE.itemsize,
    instance_attributes=tuple(
        [(3 + c, _VEC4, 16 * c) for c in range(4)]
        + [
            (7 + c, _VEC4, layouts.field_offset(INSTANCE_DTYPE, "normal_matrix") + 16 * c)
            for c in range(3)
        ]
    ),
)
# The G-buffer pass takes each instance's albedo as an attribute too (location 10).
_ALBEDO_OFFSET = layouts.field_offset(INSTANCE_DTYPE, "material") + layouts.field_offset(
    MATERIAL_DTYPE, "albedo"
)
VERTEX_LAYOUT_WITH_ALBEDO = replace(
    VERTEX_LAYOUT,
    instance_attributes=(*VERTEX_LAYOUT.instance_attributes, (10, _VEC4, _ALBEDO_OFFSET)),
)
# Scenes with normal maps: + the tangent per vertex (glsl/lib/vertex_tangent.glsl), after
# position, normal and uv; see `textured_vertex_layout`.
_TANGENT = (11, _VEC4, VERTEX_DTYPE.itemsize)
_COLOR_LOCATION = 12  # glsl/lib/vertex_color.glsl


def vertex_dtype(tangents: bool, colors: bool) -> np.dtype:
    """A scene's vertex record: position, normal, uv, then the tangent where a normal map
    needs it and the colour where some mesh has vertex colours (`Mesh.colors`)."""
    fields = list(VERTEX_DTYPE.descr)
    if tangents:
        fields.append(("tangent", "<f4", (4,)))
    if colors:
        fields.append(("color", "<f4", (4,)))
    return np.dtype(fields)


def textured_vertex_layout(tangents: bool, colors: bool, albedo: bool = False) -> VertexLayout:
    """The vertex layout of the textured stages (forward_textured_vert.glsl,
    gbuffer_textured_vert.glsl; ``albedo``: the G-buffer's, with the instance albedo): the
    tangent where ``tangents``, and the colour attribute (location 12) from the vertex
    buffer where ``colors``, else from the instance buffer, a stand-in the stages do not
    read (VERTEX_COLORS = 0), so that scenes without colours keep their vertex stride."""
    base = VERTEX_LAYOUT_WITH_ALBEDO if albedo else VERTEX_LAYOUT
    dtype = vertex_dtype(tangents, colors)
    attributes = list(base.attributes)
    if tangents:
        attributes.append(_TANGENT)
    instance_attributes = list(base.instance_attributes)
    if colors:
        attributes.append((_COLOR_LOCATION, _VEC4, layouts.field_offset(dtype, "color")))
    else:
        instance_attributes.append((_COLOR_LOCATION, _VEC4, _ALBEDO_OFFSET))
    return replace(
        base,
        stride=dtype.itemsize,
        attributes=tuple(attributes),
        instance_attributes=tuple(instance_attributes),
    )


# Light (glsl/lib/lights.glsl), one element of the light buffer; baked lights are its floats.
LIGHT_DTYPE = layouts.register(
    "Light",
    np.dtype(
        [
            ("position_type", "<f4", 4),
            ("radiance_range", "<f4", 4),
            ("direction_cos_outer", "<f4", 4),
            ("cos_inner_pad", "<f4", 4),
        ]
    ),
    "LIGHT_DTYPE (vkrender.gpu_scene.scene_buffers)",
)
# FrameBlock (glsl/lib/scene.glsl), the scene's uniform buffer `frame` (the camera's is
# passes/view.py), and the light count, a storage buffer of its own (see scene.glsl).
FRAME_DTYPE = layouts.register(
    "FrameBlock",
    np.dtype([("ambient", "<f4", 4), ("background", "<f4", 4)]),
    "FRAME_DTYPE (vkrender.gpu_scene.scene_buffers)",
)
LIGHT_COUNT_DTYPE = layouts.register(
    "LightCountBlock",
    np.dtype([("light_count", "<u4")]),
    "LIGHT_COUNT_DTYPE (vkrender.gpu_scene.scene_buffers)",
)
_LIGHT_IDS = glsl_ids("lib/lights.glsl", "LIGHT_")
LIGHT_POINT, LIGHT_SPOT, LIGHT_DIRECTIONAL = (
    _LIGHT_IDS[k] for k in ("point", "spot", "directional")
)
LIGHT_FEATURE_RANGE = _LIGHT_IDS["feature_range"]


def _origin(transform: np.ndarray) -> tuple[float, float, float]:
    x, y, z = (float(c) for c in transform[:3, 3])
    return (x, y, z)


def max_lights() -> int:
    """How many lights the light uniform buffer holds (MAX_LIGHTS in glsl/lib/scene.glsl)."""
    return glsl_ids("lib/scene.glsl", "MAX_")["lights"]


def pack_lights(lights: list[Light]) -> np.ndarray:
    """Lights as LIGHT_DTYPE records, padded to the uniform buffer's full MAX_LIGHTS."""
    capacity = max_lights()
    if len(lights) > capacity:
        raise ValueError(
            f"scene has {len(lights)} lights; vkrender shades at most {capacity} "
            "(one 64 KiB uniform buffer)"
        )
    out = np.zeros(capacity, dtype=LIGHT_DTYPE)
    casters = planes = 0
    for rec, light in zip(out, lights, strict=False):  # out: capacity >= len(lights)
        rng = 0.0
        if isinstance(light, DirectionalLight):
            rec["position_type"] = (0.0, 0.0, 0.0, LIGHT_DIRECTIONAL)
            rec["direction_cos_outer"][:3] = light.direction
            if light.shadows:  # 1 + its shadow plane (lib/shadows.glsl)
                planes += 1
                rec["cos_inner_pad"][2] = planes
        elif isinstance(light, SpotLight):
            rec["position_type"] = (*light.position, LIGHT_SPOT)
            rec["direction_cos_outer"] = (*light.direction, np.cos(np.radians(light.outer_deg)))
            rec["cos_inner_pad"][0] = np.cos(np.radians(light.inner_deg))
            rng = light.range or 0.0
        elif isinstance(light, PointLight):
            rec["position_type"] = (*light.position, LIGHT_POINT)
            rng = light.range or 0.0
        else:
            raise TypeError(f"not a light: {light!r}")
        if not isinstance(light, DirectionalLight) and light.shadows:
            casters += 1  # 1 + its shadow cube's slot (lib/shadows.glsl)
            rec["cos_inner_pad"][1] = casters
        rec["radiance_range"] = (*light.radiance, rng)
    return out


def instance_matrices(transform: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """An Instance record's model and normal matrices (column-major, 4×4) of a transform."""
    nm = np.eye(4)
    nm[:3, :3] = normal_matrix(transform)
    return gl_matrix(transform), gl_matrix(nm)


def vertex_rows(mesh: Mesh, record: np.dtype) -> np.ndarray:
    """A mesh's vertex records of dtype ``record`` (`vertex_dtype`): its attributes, the
    tangents derived from its UVs and white where the record has colours it lacks."""
    v = np.zeros(mesh.vertex_count, dtype=record)
    v["position"], v["normal"], v["uv"] = mesh.positions, mesh.normals, mesh.uvs
    names = record.names or ()
    if "color" in names:
        v["color"] = 1.0 if mesh.colors is None else mesh.colors
    if "tangent" in names:
        v["tangent"] = vertex_tangents(mesh.positions, mesh.normals, mesh.uvs, mesh.indices)
    return v


def instance_record(inst: Instance) -> np.ndarray:
    """An instance's INSTANCE_DTYPE record: its matrices and material."""
    rec = np.zeros((), dtype=INSTANCE_DTYPE)
    rec["model"], rec["normal_matrix"] = instance_matrices(inst.transform)
    mat, out = inst.material, rec["material"]
    out["albedo"] = (*mat.albedo, mat.opacity)  # a: opacity (transparent draws)
    out["f0_shininess"] = (*cast(Color, mat.f0), mat.shininess)
    out["params"] = (mat.roughness, mat.metallic, mat.model_id, mat.anisotropy)
    return rec


def max_baked_lights() -> int:
    """How many lights a pipeline can compile in (BAKED_MAX in glsl/lib/baked_lights.glsl)."""
    return glsl_ids("lib/baked_lights.glsl", "BAKED_")["max"]


def baked_light_constants(packed: np.ndarray) -> dict[str, int | float]:
    """Specialisation constants that compile LIGHT_DTYPE records into a pipeline.

    lavapipe reads each float of a uniform buffer through a bounds-checked load; as constants
    the lights cost nothing to read (~2.6 ms a light in a 1080p lighting pass), at the price
    of a pipeline compile per light set. Float f of light k is ``baked_<k>_<f>``; a light
    has as many floats as LIGHT_DTYPE, which pipelines check against GLSL's Light struct (the
    one definition, lib/lights.glsl).
    """
    if len(packed) > max_baked_lights():
        raise ValueError(f"{len(packed)} lights; a pipeline bakes at most {max_baked_lights()}")
    if packed.dtype != LIGHT_DTYPE:
        raise TypeError(f"baked lights are LIGHT_DTYPE records (pack_lights), got {packed.dtype}")
    floats = (
        np.ascontiguousarray(packed)
        .view(np.float32)
        .reshape(len(packed), LIGHT_DTYPE.itemsize // 4)
    )
    out: dict[str, int | float] = {"BAKED_LIGHTS": len(packed)}
    for k, row in enumerate(floats):
        out.update({f"baked_{k}_{f}": float(v) for f, v in enumerate(row)})
    return out


def shared_material_constants(materials: list[Material]) -> dict[str, int | float]:
    """SHARED_MATERIAL and its values when ``materials`` differ in albedo at most (the
    passes then compile the rest in, glsl/lib/material.glsl), else {}."""
    rest = {
        # __post_init__ made f0 an RGB triple.
        (cast(Color, m.f0), m.shininess, m.roughness, m.metallic, m.model_id, m.anisotropy)
        for m in materials
    }
    if len(rest) != 1:
        return {}
    f0, shininess, roughness, metallic, model, anisotropy = rest.pop()
    values = dict(zip(("shared_f0_r", "shared_f0_g", "shared_f0_b"), map(float, f0), strict=True))
    values.update(
        shared_shininess=float(shininess),
        shared_roughness=float(roughness),
        shared_metallic=float(metallic),
        shared_model=float(model),
        shared_anisotropy=float(anisotropy),
    )
    return {"SHARED_MATERIAL": 1, **values}


def _draw_groups(
    scene: Scene, maps: MaterialMaps | None, transparent: bool
) -> dict[tuple[int, int | None, int], list[Instance]]:
    """The scene's instances by draw: (mesh, group of maps, 0 or a transparent instance's
    number) → its instances. Opaque instances share draws; each transparent one is a draw
    of its own, after them."""
    groups: dict[tuple[int, int | None, int], list[Instance]] = {}
    for k, inst in enumerate(scene.instances):
        group = maps.group(inst.material) if maps is not None else None
        alone = k + 1 if inst.material.opacity < 1.0 else 0
        groups.setdefault((id(inst.mesh), group, alone), []).append(inst)
    if transparent:
        groups = dict(sorted(groups.items(), key=lambda item: item[0][2] > 0))
    return groups


def _scene_features(
    scene: Scene, maps: MaterialMaps | None, colors: bool
) -> dict[str, int | float]:
    """Specialisation constants that compile out what ``scene`` does not use (lavapipe
    runs both sides of every divergent branch); passes key their pipelines on them."""
    model_mask = 0
    for inst in scene.instances:
        model_mask |= 1 << inst.material.model_id
    light_features = 1 << LIGHT_POINT  # the (unused) padding record of a light-less scene
    for light in scene.lights:
        kind = {DirectionalLight: LIGHT_DIRECTIONAL, SpotLight: LIGHT_SPOT}.get(
            type(light), LIGHT_POINT
        )
        light_features |= 1 << kind
        if getattr(light, "range", None):
            light_features |= LIGHT_FEATURE_RANGE
    shininess = {inst.material.shininess for inst in scene.instances if inst.material.model_id == 0}
    s = shininess.pop() if len(shininess) == 1 else 0.0
    const_shininess = int(s) if s == int(s) and 1 <= s <= 4096 else 0
    features: dict[str, int | float] = {
        "BRDF_MODEL_MASK": model_mask,
        "LIGHT_FEATURES": light_features,
        "CONST_SHININESS": const_shininess,
    }
    features.update(shared_material_constants([i.material for i in scene.instances]))
    if maps is not None:
        features["MATERIAL_MAPS"] = maps.mask
        if maps.alpha_mask:  # the alpha test (lib/material_maps.glsl)
            features["ALPHA_MASK"] = 1
        if colors:  # lib/vertex_color.glsl
            features["VERTEX_COLORS"] = 1
    return features


@dataclass(frozen=True)
class Draw:
    """One instanced indexed draw: a mesh and the consecutive instances that use it."""

    index_count: int
    instance_count: int
    first_index: int
    vertex_offset: int
    first_instance: int
    maps: int = -1  # the draw's group of texture maps (MaterialMaps), -1: an untextured scene
    transparent: bool = False  # one transparent instance, drawn after the opaque ones
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)  # its world position (for sorting)


class SceneBuffers(Owner):
    """Uploads a Scene, once: no buffer here depends on the camera."""

    def __init__(self, device: Device, scene: Scene, bake_lights: bool = True) -> None:
        """``bake_lights``: compile the scene's lights into the pipelines (at most
        `max_baked_lights`; more are read from the light buffer), see `baked_light_constants`."""
        if not scene.instances:
            strokes = " (points and lines are drawn with surfaces: add a mesh)"
            raise ValueError(
                "scene has no instances to render"
                + (strokes if scene.points or scene.lines else "")
            )
        self.device = device
        self.scene = scene
        # Texture maps (passes/material_maps.py): uploaded now; instances are drawn in groups
        # of one mesh and one set of maps. A scene without maps has no groups (None).
        materials = [inst.material for inst in scene.instances]
        # Transparent materials take the textured stages too (their blending pipeline).
        self.transparent = any(m.opacity < 1.0 for m in materials)
        # Vertex colours take the textured stages too (lib/vertex_color.glsl).
        self.colors = any(inst.mesh.colors is not None for inst in scene.instances)
        needs_maps = self.transparent or self.colors or scene_has_maps(materials)
        self.maps = self.own(MaterialMaps(device, materials)) if needs_maps else None
        self._upload(device, scene, bake_lights)

    def _upload(self, device: Device, scene: Scene, bake_lights: bool) -> None:
        """Pack the scene's meshes and instances into draws, specialise on what it uses,
        and upload vertices, indices, instances, lights and the frame constants."""
        maps = self.maps
        # Tangents only where a normal map needs them (the *_normal_mapped stages).
        self.tangents = maps is not None and bool(maps.mask & NORMAL_MAP)
        self.vertex_record = vertex_dtype(self.tangents, self.colors)
        self.deformed: list[tuple[Mesh, int]] = []  # (mesh, first vertex): gpu_scene/deform
        groups = _draw_groups(scene, maps, self.transparent)
        vertices, indices, records = self._pack(groups)
        self.scene_index = _scene_index(scene, [i for insts in groups.values() for i in insts])
        # Which instance record each scene instance is (gpu_scene/posing.py re-poses them).
        self.record_of = [0] * len(scene.instances)
        for record, k in enumerate(self.scene_index):
            self.record_of[int(k)] = record
        self.recorded = list(scene.instances)
        self.features: dict[str, int | float] = _scene_features(scene, maps, self.colors)
        packed = pack_lights(scene.lights)
        self.baked_lights = bake_lights and 0 < len(scene.lights) <= max_baked_lights()
        if self.baked_lights:
            self.features.update(baked_light_constants(packed[: len(scene.lights)]))
        usage_storage = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
        usage_instances = usage_storage | vk.VK_BUFFER_USAGE_VERTEX_BUFFER_BIT
        vertex_usage = vk.VK_BUFFER_USAGE_VERTEX_BUFFER_BIT
        if self.deformed:  # written by the deform pre-pass
            vertex_usage |= usage_storage
        self.vertices = self.own(Buffer.from_array(device, vertices, vertex_usage))
        self.indices = self.own(
            Buffer.from_array(device, indices, vk.VK_BUFFER_USAGE_INDEX_BUFFER_BIT)
        )
        self.instances = self.own(Buffer.from_array(device, records, usage_instances))
        self.lights = self.own(
            Buffer.from_array(device, packed, vk.VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT)
        )
        self.frame = self.own(
            Buffer(device, FRAME_DTYPE.itemsize, vk.VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT)
        )
        self.frame_constants = self.frame.view(FRAME_DTYPE, (1,))
        self.defer(lambda: delattr(self, "frame_constants"))  # no view outlives the buffer
        f = self.frame_constants
        f["ambient"][0] = (*scene.ambient, 0.0)
        f["background"][0] = (*scene.background, 1.0)
        count = np.zeros(1, LIGHT_COUNT_DTYPE)
        count["light_count"] = len(scene.lights)
        self.light_count = self.own(
            Buffer.from_array(device, count, usage_storage, name="light_count")
        )
        # Passes that draw positions alone (the shadow cubes) read them at this stride.
        self.vertex_layout = replace(VERTEX_LAYOUT, stride=self.vertex_record.itemsize)

    def _pack(
        self, groups: dict[tuple[int, int | None, int], list[Instance]]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One `Draw` per group (``draws``), each mesh's vertices and indices once: the
        vertex, index (uint32) and instance arrays, in draw order."""
        vertices, indices, records, draws, centres = [], [], [], [], []
        self._instance_draws: list[tuple[object, Draw]] = []
        bases: dict[int, tuple[int, int]] = {}  # mesh → (first vertex, first index)
        v_base = i_base = n_inst = 0
        for (key, group, alone), insts in groups.items():
            mesh = insts[0].mesh
            if key not in bases:
                vertices.append(vertex_rows(mesh, self.vertex_record))
                indices.append(mesh.indices.reshape(-1))
                bases[key] = (v_base, i_base)
                if mesh.deformation is not None:
                    self.deformed.append((mesh, v_base))
                v_base += mesh.vertex_count
                i_base += mesh.indices.size
            first_vertex, first_index = bases[key]
            draws.append(
                Draw(
                    mesh.indices.size,
                    len(insts),
                    first_index,
                    first_vertex,
                    n_inst,
                    -1 if group is None else group,
                    alone > 0,
                    _origin(insts[0].transform),
                )
            )
            for j, inst in enumerate(insts):
                alone_draw = Draw(mesh.indices.size, 1, first_index, first_vertex, n_inst + j)
                self._instance_draws.append((inst, alone_draw))
            records += [instance_record(inst) for inst in insts]
            centre = np.append(mesh.positions.min(axis=0) + mesh.positions.max(axis=0), 2.0) / 2
            centres += [(np.asarray(inst.transform) @ centre)[:3] for inst in insts]
            n_inst += len(insts)
        self.draws = draws
        # Each instance record's bounding-box centre in the world (`draw_order`).
        self.centres = np.array(centres, dtype=np.float64).reshape(-1, 3)
        self.instance_count = n_inst
        return (
            np.concatenate(vertices),
            np.concatenate(indices).astype(np.uint32),
            np.stack(records),
        )

    def instance_draw(self, k: int) -> Draw:
        """The draw of scene instance ``k`` alone (one instance of its mesh's draw)."""
        inst = self.scene.instances[k]
        return next(d for i, d in self._instance_draws if i is inst)

    def record_draws(
        self,
        cmd: object,
        layout: PipelineLayout | None = None,
        map_sets: Sequence[DescriptorSet] = (),
        transparent: bool = False,
        eye: Sequence[float] | None = None,
    ) -> None:
        """Bind vertex and index buffers and issue one instanced draw per mesh (per mesh
        and group of maps in a textured scene, binding the group's ``map_sets`` entry as
        set 1 of ``layout`` and pushing its DrawMaps constants; without ``layout``, geometry
        only, as the shadow cubes draw it). With ``eye``, each mesh's opaque instances are
        drawn nearest first (`draw_order.front_to_back`). ``transparent``: the transparent
        instances instead of the opaque ones, back to front from ``eye`` (the origin if
        None)."""
        vk.vkCmdBindVertexBuffers(cmd, 0, 2, [self.vertices.buffer, self.instances.buffer], [0, 0])
        vk.vkCmdBindIndexBuffer(cmd, self.indices.buffer, 0, vk.VK_INDEX_TYPE_UINT32)
        draws = [d for d in self.draws if d.transparent == transparent]
        if transparent:
            e = np.asarray(eye if eye is not None else (0.0, 0.0, 0.0), dtype=np.float64)
            draws.sort(key=lambda d: -float(np.linalg.norm(np.asarray(d.origin) - e)))
        if transparent or eye is None:
            runs = [Run(d, d.first_instance, d.instance_count) for d in draws]
        else:
            runs = front_to_back(draws, self.centres, eye)
        bound: Draw | None = None
        for run in runs:
            d = cast(Draw, run.draw)
            if layout is not None and d is not bound:
                self.bind_maps(cmd, d, layout, map_sets)
                bound = d
            vk.vkCmdDrawIndexed(
                cmd, d.index_count, run.instances, d.first_index, d.vertex_offset, run.first
            )

    def bind_maps(
        self, cmd: object, d: Draw, layout: PipelineLayout, map_sets: Sequence[DescriptorSet]
    ) -> None:
        """Before draw ``d`` of a textured scene: its group's ``map_sets`` entry as set 1
        of ``layout`` and its DrawMaps push constants (nothing for an untextured draw)."""
        if d.maps < 0:
            return
        assert self.maps is not None
        vk.vkCmdBindDescriptorSets(
            cmd,
            vk.VK_PIPELINE_BIND_POINT_GRAPHICS,
            layout.handle,
            MAP_SET,
            1,
            [map_sets[d.maps].handle],
            0,
            None,
        )
        push = self.maps.group_constants(d.maps)
        vk.vkCmdPushConstants(
            cmd, layout.handle, layout.push_stages, 0, len(push), ffi.from_buffer(push)
        )


def _scene_index(scene: Scene, drawn: list[Instance]) -> np.ndarray:
    """int32 array: for each instance record (``gl_InstanceIndex``, sorted by mesh), its
    place in ``scene.instances`` (what instance masks report)."""
    places: dict[int, list[int]] = {}
    for k, inst in enumerate(scene.instances):
        places.setdefault(id(inst), []).append(k)
    return np.array([places[id(inst)].pop(0) for inst in drawn], dtype=np.int32)
