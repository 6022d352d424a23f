"""The path tracer's scene on the device: a `Scene` flattened into world-space triangles,
a BVH over them (`vkrender.scene.bvh`), their shading normals, each instance's material and
emission, the emissive triangles' power distribution and the punctual lights, as arrays
(`PathScene`, host side) and as storage buffers (`PathSceneBuffers`). `check_limits` tells,
before the BVH is built, whether they fit the device.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import LimitError
from ..gpu import layouts
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.memory import Buffer
from ..gpu.ownership import Owner
from ..scene import bvh
from ..scene.scene import Scene
from ..scene.transforms import normal_matrix
from .scene_buffers import MATERIAL_DTYPE, pack_lights

ENV_KINDS = {None: 0, "constant": 1, "sky": 2}
"""The environments the path tracer lights with, by the kernel's id (none: black)."""
MAX_BVH_DEPTH = 64
"""The traversal stack's depth (BVH_STACK in glsl/lib/bvh.glsl)."""
ACCUM_BYTES = 32
"""Bytes of the accumulation a pixel (running mean and second moment, two vec4)."""

NODE_DTYPE = layouts.register(
    "BvhNode",
    np.dtype([("lo", "<f4", 3), ("first", "<i4"), ("hi", "<f4", 3), ("count", "<i4")]),
    "NODE_DTYPE (vkrender.gpu_scene.path_scene)",
)
TRIANGLE_DTYPE = layouts.register(
    "BvhTriangle",
    np.dtype([("v0", "<f4", 4), ("v1", "<f4", 4), ("v2", "<f4", 4)]),
    "TRIANGLE_DTYPE (vkrender.gpu_scene.path_scene)",
)
SHADING_DTYPE = layouts.register(
    "TriangleShading",
    np.dtype([("n0", "<f4", 4), ("n1", "<f4", 4), ("n2", "<f4", 4)]),
    "SHADING_DTYPE (vkrender.gpu_scene.path_scene)",
)
PATH_INSTANCE_DTYPE = layouts.register(
    "PathInstance",
    np.dtype([("material", MATERIAL_DTYPE), ("emission", "<f4", 4)]),
    "PATH_INSTANCE_DTYPE (vkrender.gpu_scene.path_scene)",
)
EMITTER_DTYPE = layouts.register(
    "Emitter",
    np.dtype([("cdf", "<f4"), ("triangle", "<u4")]),
    "EMITTER_DTYPE (vkrender.gpu_scene.path_scene)",
)


@dataclass
class PathScene:
    """A scene as the path tracer's arrays (host side, before any GPU work)."""

    nodes: np.ndarray
    triangles: np.ndarray
    shading: np.ndarray
    instances: np.ndarray
    emitters: np.ndarray
    lights: np.ndarray
    light_count: int
    depth: int
    emissive_power: float

    @classmethod
    def of(cls, scene: Scene) -> PathScene:
        """Flatten, build the BVH, and lay out every buffer of ``scene``."""
        if not scene.instances:
            raise ValueError("scene has no instances to render")
        env = scene.environment
        if env is not None and env.kind not in ENV_KINDS:
            raise ValueError(
                f"the path tracer lights scenes by constant and sky environments; "
                f"this scene's is {env.kind!r}"
            )
        world, owner, local = bvh.world_triangles(scene.instances)
        tree = bvh.build(world)
        if tree.depth > MAX_BVH_DEPTH:
            raise LimitError(
                f"the BVH is {tree.depth} levels deep; traversal holds {MAX_BVH_DEPTH}"
            )
        order = tree.order
        nodes = np.zeros(tree.node_count, NODE_DTYPE)
        nodes["lo"], nodes["hi"] = tree.lo, tree.hi
        nodes["first"], nodes["count"] = tree.first, tree.count
        tris = np.zeros(order.size, TRIANGLE_DTYPE)
        wt = world[order]
        tris["v0"][:, :3], tris["v1"][:, :3], tris["v2"][:, :3] = wt[:, 0], wt[:, 1], wt[:, 2]
        shading = _shading(scene, owner[order], local[order])
        instances = np.zeros(len(scene.instances), PATH_INSTANCE_DTYPE)
        for k, inst in enumerate(scene.instances):
            mat, out = inst.material, instances[k]["material"]
            out["albedo"] = (*mat.albedo, mat.opacity)
            out["f0_shininess"] = (*mat.f0, mat.shininess)  # type: ignore[misc]
            out["params"] = (mat.roughness, mat.metallic, mat.model_id, mat.anisotropy)
            instances[k]["emission"] = (*mat.emission, 0.0)
        emitters, power = _emitters(scene, wt, owner[order], shading)
        lights = pack_lights(scene.lights)[: max(1, len(scene.lights))]
        return cls(
            nodes, tris, shading, instances, emitters, lights, len(scene.lights), tree.depth, power
        )

    def arrays(self) -> dict[str, np.ndarray]:
        """Binding name → contents."""
        return {
            "BvhNodes": self.nodes,
            "BvhTriangles": self.triangles,
            "Shading": self.shading,
            "PathInstances": self.instances,
            "Emitters": self.emitters,
            "PathLights": self.lights,
        }


def _shading(scene: Scene, owner: np.ndarray, local: np.ndarray) -> np.ndarray:
    """World vertex normals of each triangle (leaf order), n0.w its instance."""
    out = np.zeros(owner.size, SHADING_DTYPE)
    for k, inst in enumerate(scene.instances):
        rows = np.flatnonzero(owner == k)
        if rows.size == 0:
            continue
        mesh = inst.mesh
        nm = normal_matrix(inst.transform)
        n = mesh.normals.astype(np.float64) @ nm.T
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
        idx = mesh.indices[local[rows]]
        for j, name in enumerate(("n0", "n1", "n2")):
            out[name][rows, :3] = n[idx[:, j]]
    out["n0"][:, 3] = owner
    return out


def _emitters(
    scene: Scene, world: np.ndarray, owner: np.ndarray, shading: np.ndarray
) -> tuple[np.ndarray, float]:
    """The emissive triangles' cumulative distribution by power (area × luminance of L_e),
    and each one's density per area written into shading n1.w; the total power."""
    emission = np.array([inst.material.emission for inst in scene.instances], np.float64)
    lum = emission @ np.array([0.2126, 0.7152, 0.0722])
    lum = np.where(emission.max(axis=1) > 0, np.maximum(lum, 1e-12), 0.0)
    w = world.astype(np.float64)
    area = 0.5 * np.linalg.norm(np.cross(w[:, 1] - w[:, 0], w[:, 2] - w[:, 0]), axis=1)
    power = area * lum[owner]
    idx = np.flatnonzero(power > 0)
    if idx.size == 0:
        return np.zeros(1, EMITTER_DTYPE), 0.0
    total = float(power[idx].sum())
    out = np.zeros(idx.size, EMITTER_DTYPE)
    cdf = np.cumsum(power[idx]) / total
    cdf[-1] = 1.0
    out["cdf"], out["triangle"] = cdf, idx
    shading["n1"][idx, 3] = (power[idx] / total) / area[idx]
    return out, total


def storage_limit(device: Device) -> int:
    """The most bytes one storage buffer may hold on ``device`` (maxStorageBufferRange)."""
    return int(device.limits.maxStorageBufferRange)


def check_limits(device: Device, scene: Scene, width: int, height: int) -> None:
    """LimitError, before the BVH is built or anything allocated, when a buffer of the path
    tracer would exceed the device's storage-buffer range (its largest: the triangles, two
    BVH nodes a triangle at most, and the accumulation, 32 bytes a pixel) or all of them
    its heap."""
    limit = storage_limit(device)
    triangles = scene.triangle_count
    needs = {
        "triangle": triangles * TRIANGLE_DTYPE.itemsize,
        "shading": triangles * SHADING_DTYPE.itemsize,
        "BVH node": 2 * triangles * NODE_DTYPE.itemsize,
        "accumulation": width * height * ACCUM_BYTES,
    }
    for name, size in needs.items():
        if size > limit:
            what = f"{triangles} triangles" if name != "accumulation" else f"{width}x{height}"
            raise LimitError(
                f"path tracing {what}: its {name} buffer needs {size} bytes "
                f"({size / 2**20:.1f} MiB); {device.info.name} allows {limit} bytes in one "
                "storage buffer (maxStorageBufferRange)"
            )
    total = sum(needs.values())
    if total > device.heap_bytes:
        raise LimitError(
            f"path tracing needs {total / 2**20:.1f} MiB of buffers; the device heap holds "
            f"{device.heap_bytes / 2**20:.1f} MiB"
        )


class PathSceneBuffers(Owner):
    """A `PathScene`'s arrays in storage buffers, by binding name (`PathScene.arrays`)."""

    def __init__(self, device: Device, host: PathScene) -> None:
        self.host = host
        storage = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
        self.buffers: dict[str, Buffer] = {
            name: self.own(Buffer.from_array(device, a, storage))
            for name, a in host.arrays().items()
        }

    @property
    def emitter_count(self) -> int:
        """Emissive triangles the kernel samples (0 for a scene without emission)."""
        return 0 if self.host.emissive_power <= 0 else int(self.host.emitters.size)
