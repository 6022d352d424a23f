"""glTF 2.0 scenes (``.gltf`` with external or embedded buffers, ``.glb``) as vkrender scenes.

`load(path)` reads the file with pygltflib and returns a `GltfScene`: a `Scene` of instances
(one per triangle primitive of every mesh node, at its world matrix ``parent × child``, the
mesh shared between nodes), the file's cameras and its lights. What the renderer has no
slot for is listed in ``GltfScene.notes``, never silently dropped. Every problem with the
file raises `SceneFileError` naming the file and the problem, before any GPU work.

How glTF maps onto the renderer:

* **Geometry.** POSITION, NORMAL and TEXCOORD_n of TRIANGLES / TRIANGLE_STRIP /
  TRIANGLE_FAN primitives, indexed or not; every accessor component type, normalised
  integers, byte strides and sparse accessors. glTF's UV origin is the image's top left;
  meshes here use OpenGL's (bottom left), so ``v`` becomes ``1 - v``. A primitive without
  normals gets area-weighted vertex normals. TANGENT is read and checked but not used: the
  renderer derives tangents from the UVs (Lengyel's per-triangle construction, the same as
  MikkTSpace on meshes without mirrored or split UVs). Points and lines are skipped (noted).
* **Materials** (metallic-roughness) become ``Material.metallic_roughness``: baseColorFactor
  × baseColorTexture (sRGB) as albedo; metallicFactor / roughnessFactor × the
  metallicRoughnessTexture, whose G (roughness) and B (metallic) channels are the
  renderer's ``roughness_metallic_texture`` convention as they are; normalTexture (its
  ``scale`` baked into the map's texels: n = normalize((2c − 1) · (s, s, 1))); emissiveFactor
  × emissiveTexture (× KHR_materials_emissive_strength) as ``emissive_texture`` (a 1×1
  texture where there is a factor and no map); occlusionTexture as ``occlusion_texture``
  (its R channel, linear, scales the ambient and environment light by 1 + strength (R − 1);
  its ``strength`` is ``occlusion_strength``; an image that also serves as the
  metallicRoughnessTexture, as glTF often packs them, is one Texture for both). One sampler
  per material (the renderer binds one): the base colour's, else the first map's.
  KHR_texture_transform is applied to the mesh's UVs when every map of the material shares
  one transform and one UV set.
* **Alpha.** OPAQUE: opacity 1. BLEND: opacity = the base colour's alpha (a map with alpha
  under a factor of 1 gets opacity 0.999 so the renderer's transparent path, which multiplies
  by the map's alpha, is taken). MASK: ``alpha_cutoff`` = alphaCutoff (0.5 when absent; in
  [0, 1]); a base colour alpha factor below 1 is multiplied into the map's alpha (rounded to
  the map's 8 or 16 bits), or without a map, where it is below the cutoff, becomes a 1×1
  white map of that alpha, so the renderer tests factor × map alpha as glTF does.
  doubleSided: the renderer culls back faces (counter-clockwise fronts, as glTF's), so a
  double-sided primitive's mesh gets a back copy with reversed winding and normals (twice
  the triangles); a node mirrored by its world matrix (negative determinant) has its
  winding reversed, as glTF §3.7.4 says.
* **Cameras**, placed by the first node that uses each: perspective (yfov, znear, zfar; an
  infinite zfar becomes one past the scene's bounds; aspectRatio is the image's) and
  orthographic (``ortho_height = 2 ymag``; the width is the image's aspect, xmag unused).
  ``GltfScene.camera(None)`` is camera 0, else the default rig below.
* **KHR_lights_punctual**: point, spot (inner / outer cone) and directional at their node's
  world position and direction (−Z of the node). Units: glTF gives point and spot lights in
  candela (lm/sr) and directional ones in lux (lm/m²). Facing a point light of I cd at
  distance d, a white Lambertian surface has illuminance E = I/d² and radiance E/π; the
  renderer's convention (SPEC §3) shows k_d · L_i / d², so ``L_i = I / π`` (directional:
  ``L_i = E / π``), times ``light_scale``. With ``light_scale=1`` a frame's linear values
  are luminances in cd/m² (nits). glTF's range window and cone falloff are the renderer's
  own (glsl/lib/lights.glsl); a cone narrower than the renderer's softest edge (0.1°) has its
  inner angle moved in to that edge.
* **Default rig.** Without cameras: a 45° perspective camera looking at the centre of the
  bounds from +Z and above (direction (0, 0.5, 1)), far enough that the bounding sphere
  fits the view with 10% to spare. Without lights: a white key light travelling along
  (0.4, −0.8, −0.45) with L_i = 0.8 and a fill along (−0.5, −0.3, 0.8) with L_i = 0.25
  (directional, so they light any size of scene alike). Every loaded scene has vkrender's
  default ambient level, 0.03 (glTF has none).

Not read: skins, morph targets, animations, KHR_materials_* other than emissive_strength
(noted when present). A file whose ``extensionsRequired`` names an extension not read here
is refused.
"""

from __future__ import annotations

import base64
import binascii
import json
import math
import os
import struct
import tempfile
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import SceneFileError
from ..options import Filter, MipmapMode, WrapMode
from ..scene.camera import MAX_DEPTH_RATIO, Camera
from ..scene.geometry import Mesh, vertex_normals
from ..scene.lights import (
    MAX_RANGE,
    MIN_CONE_GAP_DEG,
    MIN_RANGE,
    DirectionalLight,
    Light,
    PointLight,
    SpotLight,
)
from ..scene.materials import Material
from ..scene.scene import Scene
from ..scene.texture import Sampler, Texture, TextureFileError, read_image
from ..scene.transforms import transform_points
from .resources import MAX_FILE_BYTES, ResourcePolicy, read_json, read_regular

GLB_MAGIC = b"glTF"
GLB_JSON, GLB_BIN = 0x4E4F534A, 0x004E4942

COMPONENT_DTYPES: dict[int, np.dtype[Any]] = {
    5120: np.dtype("i1"),
    5121: np.dtype("u1"),
    5122: np.dtype("<i2"),
    5123: np.dtype("<u2"),
    5125: np.dtype("<u4"),
    5126: np.dtype("<f4"),
}
TYPE_SIZES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN = 4, 5, 6

# glTF sampler enums (OpenGL's) → vkrender.Sampler fields.
MAG_FILTERS: dict[int, Filter] = {9728: "nearest", 9729: "linear"}
MIN_FILTERS: dict[int, tuple[Filter, MipmapMode]] = {
    9728: ("nearest", "none"),
    9729: ("linear", "none"),
    9984: ("nearest", "nearest"),
    9985: ("linear", "nearest"),
    9986: ("nearest", "linear"),
    9987: ("linear", "linear"),
}
WRAPS: dict[int, WrapMode] = {33071: "clamp_to_edge", 33648: "mirrored_repeat", 10497: "repeat"}

SUPPORTED_EXTENSIONS = frozenset(
    {"KHR_lights_punctual", "KHR_texture_transform", "KHR_materials_emissive_strength"}
)
BLEND_MAP_OPACITY = 0.999
"""Opacity of a BLEND material whose alpha is all in its map (see the module docstring)."""

DEFAULT_FOV_DEG = 45.0
DEFAULT_VIEW_DIRECTION = (0.0, 0.5, 1.0)
DEFAULT_LIGHTS = (
    DirectionalLight((0.4, -0.8, -0.45), intensity=0.8),
    DirectionalLight((-0.5, -0.3, 0.8), intensity=0.25),
)


@dataclass
class GltfScene:
    """A loaded glTF file: the scene, its cameras by glTF index (None where no node of the
    scene places it), the world bounds of its geometry and what was not applied."""

    path: Path
    scene: Scene
    cameras: list[Camera | None]
    bounds: tuple[NDArray[np.float64], NDArray[np.float64]]
    notes: list[str] = field(default_factory=list)
    default_lights: bool = False

    def camera(self, index: int | None = None) -> Camera:
        """glTF camera ``index``; None: camera 0 if the file has a placed one, else the
        default rig framing the bounds. A bad index raises `SceneFileError`."""
        if index is None:
            placed = self.cameras[0] if self.cameras else None
            return placed if placed is not None else default_camera(self.bounds)
        if isinstance(index, bool) or not isinstance(index, int):
            raise SceneFileError(self.path, f"camera index must be an integer, got {index!r}")
        if not 0 <= index < len(self.cameras):
            have = f"cameras 0..{len(self.cameras) - 1}" if self.cameras else "no cameras"
            raise SceneFileError(self.path, f"camera {index} asked for, the file has {have}")
        cam = self.cameras[index]
        if cam is None:
            raise SceneFileError(self.path, f"camera {index} is placed by no node of the scene")
        return cam


def default_camera(bounds: tuple[NDArray[np.float64], NDArray[np.float64]]) -> Camera:
    """The default rig's camera: 45° perspective framing the bounding sphere of ``bounds``."""
    lo, hi = (np.asarray(b, dtype=np.float64) for b in bounds)
    centre = 0.5 * (lo + hi)
    radius = max(0.5 * float(np.linalg.norm(hi - lo)), 1e-3)
    direction = np.asarray(DEFAULT_VIEW_DIRECTION) / np.linalg.norm(DEFAULT_VIEW_DIRECTION)
    distance = 1.1 * radius / math.sin(math.radians(DEFAULT_FOV_DEG) / 2.0)
    near = max(distance - 1.5 * radius, distance * 1e-3)
    return Camera(
        eye=centre + distance * direction,
        target=centre,
        fov_y_deg=DEFAULT_FOV_DEG,
        near=near,
        far=distance + 2.0 * radius,
    )


def load(
    path: str | os.PathLike[str],
    *,
    scene: int | None = None,
    light_scale: float = 1.0,
    allowed: Sequence[str | os.PathLike[str]] = (),
    policy: ResourcePolicy | None = None,
) -> GltfScene:
    """Load the glTF 2.0 file ``path`` (``.gltf`` or ``.glb``); ``scene``: which of its
    scenes (default: the file's ``scene``, else 0); ``light_scale`` multiplies every
    light's L_i (see the module docstring for the units). The file reads only files in
    its own folder tree and the folders ``allowed`` (`vkrender.io.resources`; ``policy``:
    an includer's, widened by this file's folder). Raises `SceneFileError`."""
    file = Path(path)
    rules = policy.widened(file) if policy is not None else ResourcePolicy.for_file(file, allowed)
    loader = _Loader(file, light_scale, rules)
    try:
        with np.errstate(all="ignore"):  # non-finite results are checked where they matter
            return loader.load(scene)
    except SceneFileError:
        raise
    except (TypeError, ValueError, AttributeError, KeyError, IndexError, OverflowError) as exc:
        # A value of the wrong JSON type where no check above looked: still the one
        # documented error, naming the file.
        raise SceneFileError(
            file, f"malformed glTF document ({type(exc).__name__}: {exc})"
        ) from None


def _numbers(value: Any, count: int, what: str) -> NDArray[np.float64]:
    """``count`` finite numbers, or a ValueError naming ``what``."""
    if not isinstance(value, list) or len(value) != count:
        raise ValueError(f"{what} must be {count} numbers, got {value!r}")
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        raise ValueError(f"{what} must be {count} numbers, got {value!r}")
    a = np.asarray(value, dtype=np.float64)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be finite, got {value!r}")
    return a


def _matrix_of(node: Any) -> NDArray[np.float64]:
    """A node's local matrix: ``matrix`` (column-major), else T × R × S; a ValueError
    names a malformed field."""
    if node.matrix is not None:
        return _numbers(node.matrix, 16, "matrix").reshape(4, 4).T
    m = np.eye(4)
    if node.scale is not None:
        m = np.diag([*_numbers(node.scale, 3, "scale"), 1.0])
    if node.rotation is not None:
        q = _numbers(node.rotation, 4, "rotation")
        if not np.linalg.norm(q) > 0:
            raise ValueError(f"rotation must be a non-zero quaternion, got {node.rotation!r}")
        m = quaternion_matrix(q) @ m
    if node.translation is not None:
        t = np.eye(4)
        t[:3, 3] = _numbers(node.translation, 3, "translation")
        m = t @ m
    return m


def quaternion_matrix(q: Any) -> NDArray[np.float64]:
    """The 4×4 rotation of the quaternion ``(x, y, z, w)`` (glTF's order), normalised."""
    x, y, z, w = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    m = np.eye(4)
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    return m


# Limits on what a file's numbers make the loader allocate, checked before it does: a
# 400-byte file may declare a 24 GiB accessor or a hierarchy of 2^40 paths.
MAX_ACCESSOR_BYTES = 1 << 30  # one accessor's decoded elements: 1 GiB
MAX_NODE_PLACEMENTS = 1 << 17  # nodes placed while walking the hierarchy: 131072 instances


def _placements(nodes: list[Any], roots: list[Any]) -> int:
    """How many nodes walking the hierarchy from ``roots`` places (a node reached along
    several paths counts once per path), counted per node from its children's counts
    without walking the paths, and capped just past `MAX_NODE_PLACEMENTS`. Malformed
    children and cycles count 1 here: the walk reports them."""
    cap = MAX_NODE_PLACEMENTS + 1
    counts: dict[int, int] = {}
    for root in roots:
        stack: list[tuple[Any, bool]] = [(root, False)]
        visiting: set[int] = set()
        while stack:
            i, done = stack.pop()
            if not isinstance(i, int) or not 0 <= i < len(nodes) or nodes[i] is None:
                continue
            if done:
                visiting.discard(i)
                kids = [c for c in (nodes[i].children or []) if isinstance(c, int)]
                counts[i] = min(cap, 1 + sum(counts.get(c, 1) for c in kids))
                continue
            if i in counts or i in visiting:
                continue
            visiting.add(i)
            stack.append((i, True))
            stack.extend((c, False) for c in nodes[i].children or [])
    return min(cap, sum(counts.get(r, 1) if isinstance(r, int) else 1 for r in roots))


class _Loader:
    """One load: the parsed file, its buffers and the objects made from it, shared."""

    def __init__(self, path: Path, light_scale: float, policy: ResourcePolicy) -> None:
        self.path = path
        self.policy = policy
        if not (isinstance(light_scale, (int, float)) and math.isfinite(light_scale)) or (
            light_scale < 0
        ):
            raise ValueError(f"light_scale must be a finite number >= 0, got {light_scale!r}")
        self.light_scale = float(light_scale)
        self.notes: list[str] = []
        self._buffers: dict[int, bytes] = {}
        self._meshes: dict[tuple[Any, ...], Mesh] = {}
        self.gltf: Any = None
        self.blob: bytes | None = None
        self._images: dict[int, np.ndarray] = {}
        self._materials: dict[int, tuple[Material, tuple[int, Any, bool]]] = {}

    def fail(self, problem: str) -> SceneFileError:
        return SceneFileError(self.path, problem)

    def note(self, text: str) -> None:
        if text not in self.notes:
            self.notes.append(text)

    # -- the file ------------------------------------------------------------------------

    def _parse(self) -> Any:
        import pygltflib

        if not self.path.exists():
            raise self.fail("file not found")
        data = read_regular(self.path, self.path, "the file", self.path.name, MAX_FILE_BYTES)
        if data[:4] == GLB_MAGIC:
            text, self.blob = self._glb_chunks(data)
        elif self.path.suffix.lower() == ".glb":
            raise self.fail("not a binary glTF (.glb): its first bytes are not 'glTF'")
        else:
            try:
                text = data.decode("utf-8-sig")
            except UnicodeDecodeError as exc:
                raise self.fail(f"not UTF-8 JSON (byte {exc.start} is invalid)") from None
        raw = read_json(self.path, text)
        if not isinstance(raw, dict):
            raise self.fail("the JSON is not an object")
        version = str((raw.get("asset") or {}).get("version", ""))
        if not version.startswith("2."):
            raise self.fail(f"asset.version is {version!r}; only glTF 2.x is read")
        try:
            with warnings.catch_warnings():
                # dataclasses-json warns of every optional field a file leaves out.
                warnings.simplefilter("ignore", RuntimeWarning)
                gltf = pygltflib.GLTF2.gltf_from_json(text)
        except Exception as exc:
            raise self.fail(f"not a valid glTF document: {type(exc).__name__}: {exc}") from None
        for ext in gltf.extensionsRequired or []:
            if ext not in SUPPORTED_EXTENSIONS:
                raise self.fail(f"requires extension {ext}, which vkrender does not read")
        for ext in gltf.extensionsUsed or []:
            if ext not in SUPPORTED_EXTENSIONS:
                self.note(f"extension {ext} is not read")
        return gltf

    def _glb_chunks(self, data: bytes) -> tuple[str, bytes | None]:
        """The JSON text and BIN chunk of a .glb, checking every length against the file."""
        if len(data) < 20:
            raise self.fail(f"truncated .glb: {len(data)} bytes, shorter than its header")
        _, version, length = struct.unpack_from("<4sII", data)
        if version != 2:
            raise self.fail(f".glb container version {version}; only 2 is read")
        if length > len(data):
            raise self.fail(
                f"truncated .glb: the header says {length} bytes, the file has {len(data)}"
            )
        offset, text, blob = 12, None, None
        while offset < length:
            if offset + 8 > length:
                raise self.fail(f"truncated .glb: a chunk header at byte {offset} is cut off")
            size, kind = struct.unpack_from("<II", data, offset)
            if offset + 8 + size > length:
                raise self.fail(
                    f"truncated .glb: chunk at byte {offset} needs {size} bytes, "
                    f"{length - offset - 8} remain"
                )
            chunk = data[offset + 8 : offset + 8 + size]
            if kind == GLB_JSON and text is None:
                try:
                    text = chunk.decode("utf-8")
                except UnicodeDecodeError:
                    raise self.fail("the .glb JSON chunk is not UTF-8") from None
            elif kind == GLB_BIN and blob is None:
                blob = chunk
            offset += 8 + size
        if text is None:
            raise self.fail(".glb has no JSON chunk")
        return text, blob

    def _size(self, value: Any, what: str) -> int:
        """A byte offset, length or stride: an integer >= 0."""
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise self.fail(f"{what} must be an integer >= 0, got {value!r}")
        return value

    def buffer(self, index: int) -> bytes:
        if index in self._buffers:
            return self._buffers[index]
        buffers = self.gltf.buffers or []
        if not 0 <= index < len(buffers):
            raise self.fail(f"buffer {index} does not exist ({len(buffers)} buffers)")
        buf = buffers[index]
        what = f"buffer {index}"
        if buf.uri is None:
            if index != 0 or self.blob is None:
                raise self.fail(f"{what} has no uri and the file has no .glb BIN chunk")
            data = self.blob
        else:
            data = self._uri_bytes(buf.uri, what)
        if buf.byteLength is None or len(data) < buf.byteLength:
            raise self.fail(f"{what} holds {len(data)} bytes, byteLength says {buf.byteLength}")
        self._buffers[index] = data
        return data

    def _uri_bytes(self, uri: str, what: str) -> bytes:
        if uri.startswith("data:"):
            head, _, payload = uri.partition(",")
            if not head.endswith(";base64"):
                raise self.fail(f"{what}: data URI is not base64")
            try:
                return base64.b64decode(payload, validate=True)
            except (binascii.Error, ValueError):
                raise self.fail(f"{what}: data URI is not valid base64") from None
        return self.policy.read(self.path, uri, what, self.path.parent)

    # -- accessors -----------------------------------------------------------------------

    def accessor(self, index: int, normalize_ints: bool = True) -> np.ndarray:
        """Accessor ``index`` as an (count, components) array: floats for float or
        normalised data, else its integer type. Sparse substitutions applied."""
        accessors = self.gltf.accessors or []
        if not isinstance(index, int) or not 0 <= index < len(accessors):
            raise self.fail(f"accessor {index} does not exist ({len(accessors)} accessors)")
        acc = accessors[index]
        what = f"accessor {index}"
        dtype = COMPONENT_DTYPES.get(acc.componentType)
        if dtype is None:
            raise self.fail(f"{what}: unknown componentType {acc.componentType}")
        width = TYPE_SIZES.get(acc.type)
        if width is None:
            raise self.fail(f"{what}: type {acc.type!r} is not read (SCALAR, VEC2-4, MAT4)")
        count = acc.count
        if not isinstance(count, int) or count < 1:
            raise self.fail(f"{what}: count must be a positive integer, got {count!r}")
        if count * width * dtype.itemsize > MAX_ACCESSOR_BYTES:
            raise self.fail(
                f"{what}: count {count} of {acc.type} {dtype.name} is "
                f"{count * width * dtype.itemsize} bytes, over the limit of {MAX_ACCESSOR_BYTES}"
            )
        if acc.bufferView is None:
            out = np.zeros((count, width), dtype=dtype)
        else:
            out = self._view_elements(
                acc.bufferView, acc.byteOffset or 0, dtype, width, count, what
            )
        if acc.sparse is not None:
            out = out.copy()
            sp = acc.sparse
            n = sp.count
            if not isinstance(n, int) or not 1 <= n <= count:
                raise self.fail(f"{what}: sparse count {n!r} not in 1..{count}")
            idt = COMPONENT_DTYPES.get(sp.indices.componentType)
            if idt is None or idt.kind != "u":
                raise self.fail(f"{what}: sparse indices componentType {sp.indices.componentType}")
            where = self._view_elements(
                sp.indices.bufferView,
                sp.indices.byteOffset or 0,
                idt,
                1,
                n,
                what + " sparse indices",
            )[:, 0].astype(np.int64)
            if where.max() >= count:
                raise self.fail(f"{what}: sparse index {int(where.max())} beyond count {count}")
            values = self._view_elements(
                sp.values.bufferView,
                sp.values.byteOffset or 0,
                dtype,
                width,
                n,
                what + " sparse values",
            )
            out[where] = values
        if dtype.kind == "f":
            result = out.astype(np.float64)
            if not np.all(np.isfinite(result)):
                raise self.fail(f"{what}: holds a non-finite value")
            return result
        if acc.normalized and normalize_ints:
            scale = float(np.iinfo(dtype).max)
            return np.maximum(out.astype(np.float64) / scale, -1.0)
        return out

    def _view_elements(
        self, view_index: Any, offset: int, dtype: np.dtype, width: int, count: int, what: str
    ) -> np.ndarray:
        views = self.gltf.bufferViews or []
        if not isinstance(view_index, int) or not 0 <= view_index < len(views):
            raise self.fail(f"{what}: bufferView {view_index} does not exist")
        view = views[view_index]
        if view is None or view.buffer is None:
            raise self.fail(f"{what}: bufferView {view_index} names no buffer")
        data = self.buffer(view.buffer)
        start = self._size(view.byteOffset or 0, f"bufferView {view_index} byteOffset")
        length = self._size(view.byteLength or 0, f"bufferView {view_index} byteLength")
        offset = self._size(offset, f"{what} byteOffset")
        if start + length > len(data):
            raise self.fail(
                f"{what}: bufferView {view_index} ends at byte {start + length}, "
                f"beyond its buffer's {len(data)}"
            )
        element = dtype.itemsize * width
        stride = self._size(view.byteStride or element, f"bufferView {view_index} byteStride")
        if stride < element:
            raise self.fail(f"{what}: byteStride {stride} is smaller than an element ({element})")
        need = offset + stride * (count - 1) + element
        if need > length:
            raise self.fail(
                f"{what}: needs {need} bytes of bufferView {view_index}, which has {length}"
            )
        raw = np.frombuffer(data, dtype=np.uint8, count=need, offset=start)
        rows = np.lib.stride_tricks.as_strided(
            raw[offset:], shape=(count, element), strides=(stride, 1), writeable=False
        )
        return np.ascontiguousarray(rows).view(dtype).reshape(count, width)

    # -- meshes --------------------------------------------------------------------------

    def mesh(
        self,
        mesh_index: int,
        prim_index: int,
        uv_set: int,
        uv_transform: Any,
        two_sided: bool = False,
        mirrored: bool = False,
    ) -> Mesh | None:
        """The Mesh of one primitive with UV set ``uv_set`` (KHR_texture_transform applied),
        made once and shared by every node that draws it; ``two_sided``: with a back copy
        (reversed winding, reversed normals); ``mirrored``: for a node whose world matrix
        has a negative determinant, where glTF's front faces turn clockwise (§3.7.4)."""
        key = (mesh_index, prim_index, uv_set, json.dumps(uv_transform, sort_keys=True))
        if key not in self._meshes:
            made = self._make_mesh(mesh_index, prim_index, uv_set)
            if made is None:
                return None
            self._meshes[key] = (
                made if uv_transform is None else _transformed_uvs(made, uv_transform)
            )
        mesh = self._meshes[key]
        variant = (*key, str(two_sided), str(mirrored))
        if variant not in self._meshes:
            if two_sided:
                mesh = _two_sided(mesh)
            if mirrored:
                mesh = Mesh(
                    mesh.positions, mesh.normals, mesh.uvs, mesh.indices[:, ::-1], mesh.name
                )
            self._meshes[variant] = mesh
        return self._meshes[variant]

    def _make_mesh(self, mesh_index: int, prim_index: int, uv_set: int) -> Mesh | None:
        gmesh = self.gltf.meshes[mesh_index]
        prim = gmesh.primitives[prim_index]
        name = gmesh.name or f"mesh {mesh_index}"
        what = f"mesh {mesh_index} ({name!r}) primitive {prim_index}"
        mode = TRIANGLES if prim.mode is None else prim.mode
        if mode not in (TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN):
            self.note(f"{what}: mode {mode} (points or lines) is not drawn")
            return None
        attrs = prim.attributes
        if getattr(attrs, "POSITION", None) is None:
            raise self.fail(f"{what} has no POSITION attribute")
        positions = self.accessor(attrs.POSITION)
        if positions.shape[1] != 3:
            raise self.fail(f"{what}: POSITION must be VEC3")
        count = positions.shape[0]

        def attribute(name_: str, width: int) -> np.ndarray | None:
            index = getattr(attrs, name_, None)
            if index is None:
                return None
            values = self.accessor(index)
            if values.shape != (count, width) or values.dtype.kind != "f":
                raise self.fail(
                    f"{what}: {name_} must be {count} float or normalised VEC{width}, "
                    f"got {values.shape[0]} × {values.shape[1]} {values.dtype}"
                )
            return values

        if prim.indices is not None:
            flat = self.accessor(prim.indices, normalize_ints=False)
            if flat.shape[1] != 1 or flat.dtype.kind != "u":
                raise self.fail(f"{what}: indices accessor must be unsigned SCALAR")
            flat = flat[:, 0].astype(np.int64)
            if flat.size and flat.max() >= count:
                raise self.fail(f"{what}: index {int(flat.max())} beyond its {count} vertices")
        else:
            flat = np.arange(count, dtype=np.int64)
        if mode == TRIANGLES and flat.size % 3:
            raise self.fail(f"{what}: {flat.size} indices, not a multiple of 3 (TRIANGLES)")
        tris = _triangles(flat, mode)
        if tris.shape[0] == 0:
            self.note(f"{what} has no triangles")
            return None
        normals = attribute("NORMAL", 3)
        attribute("TANGENT", 4)
        uvs = attribute(f"TEXCOORD_{uv_set}", 2)
        computed = vertex_normals(positions, tris)
        if normals is None:
            normals = computed
        else:
            length = np.linalg.norm(normals, axis=1)
            good = length > 1e-6
            normals = np.where(
                good[:, None], normals / np.where(good, length, 1.0)[:, None], computed
            )
        if uvs is None:
            uvs = np.zeros((count, 2), dtype=np.float32)
        else:
            uvs = np.stack([uvs[:, 0], 1.0 - uvs[:, 1]], axis=1).astype(np.float32)
        try:
            return Mesh(positions, normals, uvs, tris.astype(np.uint32), name=name)
        except ValueError as exc:
            raise self.fail(f"{what} is not a valid mesh: {exc}") from None

    # -- materials -----------------------------------------------------------------------

    def material(self, index: int | None) -> tuple[Material, tuple[int, Any, bool]]:
        """The material and what its meshes need: (UV set, texture transform or None,
        double-sided)."""
        if index is None:
            default = Material.metallic_roughness((1.0, 1.0, 1.0), 1.0, 1.0, "glTF default")
            return default, (0, None, False)
        if index not in self._materials:
            materials = self.gltf.materials or []
            if not isinstance(index, int) or not 0 <= index < len(materials):
                raise self.fail(f"material {index} does not exist ({len(materials)} materials)")
            self._materials[index] = self._make_material(index, materials[index])
        return self._materials[index]

    def _make_material(self, index: int, gm: Any) -> tuple[Material, tuple[int, Any, bool]]:
        name = gm.name or f"material {index}"
        what = f"material {index} ({name!r})"
        pbr = gm.pbrMetallicRoughness
        factor = list(pbr.baseColorFactor) if pbr and pbr.baseColorFactor else [1.0, 1.0, 1.0, 1.0]
        metallic = 1.0 if pbr is None or pbr.metallicFactor is None else pbr.metallicFactor
        roughness = 1.0 if pbr is None or pbr.roughnessFactor is None else pbr.roughnessFactor
        if len(factor) != 4 or not all(0.0 <= float(c) <= 1.0 for c in factor):
            raise self.fail(f"{what}: baseColorFactor must be 4 numbers in [0, 1], got {factor}")
        for label, v in (("metallicFactor", metallic), ("roughnessFactor", roughness)):
            if not 0.0 <= float(v) <= 1.0:
                raise self.fail(f"{what}: {label} must be in [0, 1], got {v}")
        mat = Material.metallic_roughness(
            _vec3(factor[:3]), float(metallic), float(roughness), name
        )
        infos: list[tuple[str, Any]] = []
        if pbr and pbr.baseColorTexture is not None:
            infos.append(("base", pbr.baseColorTexture))
        if pbr and pbr.metallicRoughnessTexture is not None:
            infos.append(("mr", pbr.metallicRoughnessTexture))
        if gm.normalTexture is not None:
            infos.append(("normal", gm.normalTexture))
        if gm.emissiveTexture is not None:
            infos.append(("emissive", gm.emissiveTexture))
        if gm.occlusionTexture is not None:
            infos.append(("occlusion", gm.occlusionTexture))
        uv_sets = {info.texCoord or 0 for _, info in infos}
        transforms = {
            json.dumps((info.extensions or {}).get("KHR_texture_transform"), sort_keys=True)
            for _, info in infos
        }
        if len(uv_sets) > 1:
            raise self.fail(f"{what}: its maps use UV sets {sorted(uv_sets)}; vkrender has one")
        if len(transforms) > 1:
            raise self.fail(
                f"{what}: its maps have different KHR_texture_transforms; vkrender applies one "
                "per material"
            )
        uv_transform = json.loads(transforms.pop()) if transforms else None
        if uv_transform is not None and "texCoord" in uv_transform:
            uv_sets = {int(uv_transform["texCoord"])}
        sampler = None
        maps: dict[str, Any] = {}
        linear: dict[Any, Texture] = {}  # image → its linear Texture (metallicRoughness, occlusion)
        base_alpha = False
        occlusion_strength = 1.0
        mode = gm.alphaMode or "OPAQUE"
        for role, info in infos:
            tex_index = info.index
            textures = self.gltf.textures or []
            if not isinstance(tex_index, int) or not 0 <= tex_index < len(textures):
                raise self.fail(f"{what}: texture {tex_index} does not exist")
            gtex = textures[tex_index]
            if sampler is None:
                sampler = self.sampler(gtex.sampler)
            pixels = self.image(gtex.source, f"{what} texture {tex_index}")
            label = f"{name} {role}"
            if role == "base":
                base_alpha = pixels.shape[2] in (2, 4) and int(pixels[..., -1].min()) < (
                    255 if pixels.dtype == np.uint8 else 65535
                )
                if mode == "MASK" and float(factor[3]) < 1.0:
                    pixels = _alpha_scaled(pixels, float(factor[3]))
                maps["albedo_texture"] = Texture.from_array(pixels, srgb=True, name=label)
            elif role in ("mr", "occlusion"):
                if gtex.source not in linear:
                    linear[gtex.source] = Texture.from_array(pixels, name=label)
                slot = "roughness_metallic_texture" if role == "mr" else "occlusion_texture"
                maps[slot] = linear[gtex.source]
                if role == "occlusion":
                    occlusion_strength = 1.0 if info.strength is None else float(info.strength)
                    if not 0.0 <= occlusion_strength <= 1.0:
                        raise self.fail(
                            f"{what}: occlusionTexture strength must be in [0, 1], "
                            f"got {info.strength}"
                        )
            elif role == "normal":
                scale = 1.0 if info.scale is None else float(info.scale)
                maps["normal_texture"] = Texture.from_array(
                    _scaled_normals(pixels, scale), name=label
                )
            else:
                maps["emissive_texture"] = self._emissive(gm, pixels, label)
        if gm.emissiveTexture is None:
            emission = self._emission(gm)
            if np.any(emission > 0):
                maps["emissive_texture"] = Texture.from_array(
                    np.array([[[*emission, 1.0]]], dtype=np.float32), name=f"{name} emissive"
                )
        opacity = 1.0
        cutoff = None
        if mode == "BLEND":
            opacity = float(factor[3])
            if opacity >= 1.0 and base_alpha:
                opacity = BLEND_MAP_OPACITY
        elif mode == "MASK":
            cutoff = 0.5 if gm.alphaCutoff is None else gm.alphaCutoff
            if not isinstance(cutoff, (int, float)) or not 0.0 <= cutoff <= 1.0:
                raise self.fail(f"{what}: alphaCutoff must be a number in [0, 1], got {cutoff}")
            cutoff = float(cutoff)
            if "albedo_texture" not in maps and float(factor[3]) < cutoff:
                maps["albedo_texture"] = Texture.from_array(
                    np.array([[[1.0, 1.0, 1.0, float(factor[3])]]], dtype=np.float32),
                    name=f"{name} alpha",
                )
        elif mode != "OPAQUE":
            raise self.fail(f"{what}: alphaMode {mode!r} is not OPAQUE, MASK or BLEND")
        if maps and sampler is None:
            sampler = Sampler()
        mat = replace(
            mat,
            opacity=opacity,
            alpha_cutoff=cutoff,
            occlusion_strength=occlusion_strength,
            sampler=sampler if maps else None,
            **maps,
        )
        return mat, (uv_sets.pop() if uv_sets else 0, uv_transform, bool(gm.doubleSided))

    def _emission(self, gm: Any) -> NDArray[np.float64]:
        e = np.asarray(gm.emissiveFactor or (0.0, 0.0, 0.0), dtype=np.float64)
        strength = ((gm.extensions or {}).get("KHR_materials_emissive_strength") or {}).get(
            "emissiveStrength", 1.0
        )
        e = e * float(strength)
        if e.shape != (3,) or not np.all(np.isfinite(e)) or np.any(e < 0):
            raise self.fail(f"material {gm.name!r}: emissiveFactor must be 3 numbers >= 0")
        return e

    def _emissive(self, gm: Any, pixels: np.ndarray, label: str) -> Texture:
        """The emissive map, its factor multiplied in (in linear space) unless it is white."""
        from ..color import srgb_to_linear

        e = self._emission(gm)
        if np.array_equal(e, (1.0, 1.0, 1.0)):
            return Texture.from_array(pixels, srgb=True, name=label)
        rgba = _rgba(pixels)
        scale = 255.0 if rgba.dtype == np.uint8 else 65535.0
        linear = srgb_to_linear(rgba[..., :3].astype(np.float64) / scale) * e
        out = np.concatenate([linear, np.ones(linear.shape[:2] + (1,))], axis=2)
        return Texture.from_array(out.astype(np.float32), name=label)

    def sampler(self, index: int | None) -> Sampler:
        if index is None:
            return Sampler()
        samplers = self.gltf.samplers or []
        if not isinstance(index, int) or not 0 <= index < len(samplers):
            raise self.fail(f"sampler {index} does not exist ({len(samplers)} samplers)")
        s = samplers[index]
        try:
            mag: Filter = MAG_FILTERS[s.magFilter] if s.magFilter is not None else "linear"
            min_, mip = (
                MIN_FILTERS[s.minFilter] if s.minFilter is not None else ("linear", "linear")
            )
            wrap_u = WRAPS[s.wrapS if s.wrapS is not None else 10497]
            wrap_v = WRAPS[s.wrapT if s.wrapT is not None else 10497]
        except KeyError as exc:
            raise self.fail(f"sampler {index}: unknown filter or wrap enum {exc.args[0]}") from None
        return Sampler(mag=mag, min=min_, mipmap=mip, wrap_u=wrap_u, wrap_v=wrap_v)

    def image(self, index: Any, what: str) -> np.ndarray:
        images = self.gltf.images or []
        if not isinstance(index, int) or not 0 <= index < len(images):
            raise self.fail(f"{what}: image {index} does not exist ({len(images)} images)")
        if index not in self._images:
            img = images[index]
            label = f"image {index}"
            if img.uri is not None and not img.uri.startswith("data:"):
                file = self.policy.check_file(self.path, img.uri, label, self.path.parent, True)
                try:
                    pixels = read_image(file)
                except TextureFileError as exc:
                    raise self.fail(f"{label}: {exc}") from None
            else:
                if img.uri is not None:
                    data = self._uri_bytes(img.uri, label)
                elif img.bufferView is not None:
                    data = self._view_bytes(img.bufferView, label)
                else:
                    raise self.fail(f"{label} has neither uri nor bufferView")
                pixels = self._decode(data, label)
            self._images[index] = pixels
        return self._images[index]

    def _view_bytes(self, view_index: Any, what: str) -> bytes:
        views = self.gltf.bufferViews or []
        if not isinstance(view_index, int) or not 0 <= view_index < len(views):
            raise self.fail(f"{what}: bufferView {view_index} does not exist")
        view = views[view_index]
        data = self.buffer(view.buffer)
        start, length = view.byteOffset or 0, view.byteLength or 0
        if start + length > len(data):
            raise self.fail(f"{what}: bufferView {view_index} runs past its buffer")
        return data[start : start + length]

    def _decode(self, data: bytes, what: str) -> np.ndarray:
        """Embedded image bytes through the texture file reader (same formats and checks)."""
        with tempfile.TemporaryDirectory() as tmp:
            file = Path(tmp) / "embedded"
            file.write_bytes(data)
            try:
                return read_image(file)
            except TextureFileError as exc:
                reason = str(exc).split(":", 1)[-1].strip() if ":" in str(exc) else str(exc)
                raise self.fail(f"{what} (embedded): {reason}") from None

    # -- lights and cameras --------------------------------------------------------------

    def light(self, index: Any, world: NDArray[np.float64]) -> Light:
        lights = ((self.gltf.extensions or {}).get("KHR_lights_punctual") or {}).get("lights")
        lights = lights or []
        if not isinstance(index, int) or not 0 <= index < len(lights):
            raise self.fail(f"KHR_lights_punctual light {index} does not exist")
        spec = lights[index]
        what = f"light {index} ({spec.get('name', '')!r})"
        try:
            color = _vec3(spec.get("color", (1.0, 1.0, 1.0)))
            intensity = float(spec.get("intensity", 1.0)) / math.pi * self.light_scale
            position = _vec3(world[:3, 3])
            axis = world[:3, :3] @ np.array([0.0, 0.0, -1.0])
            direction = _vec3(axis / np.linalg.norm(axis))
            kind = spec.get("type")
            bound = spec.get("range")
            reach = None if bound is None else min(max(float(bound), MIN_RANGE), MAX_RANGE)
            if kind == "directional":
                return DirectionalLight(direction, color, intensity)
            if kind == "point":
                return PointLight(position, color, intensity, range=reach)
            if kind == "spot":
                cone = spec.get("spot") or {}
                outer = math.degrees(float(cone.get("outerConeAngle", math.pi / 4)))
                inner = math.degrees(float(cone.get("innerConeAngle", 0.0)))
                outer = min(max(outer, MIN_CONE_GAP_DEG), 90.0)
                inner = min(max(inner, 0.0), outer - MIN_CONE_GAP_DEG)
                return SpotLight(position, direction, color, intensity, inner, outer, range=reach)
        except (TypeError, ValueError) as exc:
            raise self.fail(f"{what}: {exc}") from None
        raise self.fail(f"{what}: type {kind!r} is not point, spot or directional")

    def camera(self, index: Any, world: NDArray[np.float64], far_hint: float) -> Camera:
        cams = self.gltf.cameras or []
        if not isinstance(index, int) or not 0 <= index < len(cams):
            raise self.fail(f"camera {index} does not exist ({len(cams)} cameras)")
        cam = cams[index]
        what = f"camera {index} ({cam.name or ''!r})"
        eye = world[:3, 3]
        forward = world[:3, :3] @ np.array([0.0, 0.0, -1.0])
        up = world[:3, :3] @ np.array([0.0, 1.0, 0.0])
        target = eye + forward / np.linalg.norm(forward)
        try:
            if cam.type == "orthographic" and cam.orthographic is not None:
                o = cam.orthographic
                return Camera(
                    eye, target, up, near=float(o.znear), far=float(o.zfar),
                    ortho_height=2.0 * float(o.ymag),
                )  # fmt: skip
            if cam.type == "perspective" and cam.perspective is not None:
                p = cam.perspective
                near = float(p.znear)
                far = float(p.zfar) if p.zfar is not None else max(far_hint, 2.0 * near)
                far = min(far, near * MAX_DEPTH_RATIO)
                return Camera(eye, target, up, math.degrees(float(p.yfov)), near, far)
        except (TypeError, ValueError) as exc:
            raise self.fail(f"{what}: {exc}") from None
        raise self.fail(f"{what}: type {cam.type!r} without its perspective/orthographic block")

    # -- the scene -----------------------------------------------------------------------

    def load(self, scene_index: int | None) -> GltfScene:
        self.gltf = self._parse()
        g = self.gltf
        nodes = g.nodes or []
        scenes = g.scenes or []
        if scene_index is None:
            scene_index = g.scene if g.scene is not None else 0
        if scenes:
            if not isinstance(scene_index, int) or not 0 <= scene_index < len(scenes):
                raise self.fail(f"scene {scene_index} does not exist ({len(scenes)} scenes)")
            roots = list(scenes[scene_index].nodes or [])
        else:
            children = {c for n in nodes for c in (n.children or [])}
            roots = [i for i in range(len(nodes)) if i not in children]
        for attr in ("skins", "animations"):
            if getattr(g, attr):
                self.note(f"{attr} are not read")
        if _placements(nodes, roots) > MAX_NODE_PLACEMENTS:
            raise self.fail(
                f"the node hierarchy places more than {MAX_NODE_PLACEMENTS} nodes (a node "
                "listed as the child of several parents repeats its whole subtree)"
            )
        placed: list[tuple[int, NDArray[np.float64]]] = []
        stack: list[tuple[Any, NDArray[np.float64], tuple[int, ...]]] = [
            (r, np.eye(4), ()) for r in reversed(roots)
        ]
        while stack:
            i, parent, path = stack.pop()
            if not isinstance(i, int) or not 0 <= i < len(nodes):
                raise self.fail(f"node {i} does not exist ({len(nodes)} nodes)")
            if i in path:
                raise self.fail(f"node {i} is its own ancestor (a cycle in the hierarchy)")
            if nodes[i] is None:
                raise self.fail(f"node {i} is not an object")
            try:
                local = _matrix_of(nodes[i])
            except ValueError as exc:
                raise self.fail(f"node {i}: {exc}") from None
            world = parent @ local
            placed.append((i, world))
            for c in reversed(nodes[i].children or []):
                stack.append((c, world, (*path, i)))
        scene = Scene(ambient=(0.03, 0.03, 0.03))
        for i, world in placed:
            node = nodes[i]
            if node.mesh is None:
                continue
            meshes = g.meshes or []
            if not isinstance(node.mesh, int) or not 0 <= node.mesh < len(meshes):
                raise self.fail(f"node {i}: mesh {node.mesh} does not exist")
            if getattr(meshes[node.mesh], "weights", None) or any(
                p.targets for p in meshes[node.mesh].primitives
            ):
                self.note("morph targets are not read")
            if abs(np.linalg.det(world[:3, :3])) < 1e-12:
                self.note(f"node {i}: a singular (zero-scale) transform, not drawn")
                continue
            for k, prim in enumerate(meshes[node.mesh].primitives):
                material, (uv_set, uv_transform, two_sided) = self.material(prim.material)
                mirrored = bool(np.linalg.det(world[:3, :3]) < 0)
                mesh = self.mesh(node.mesh, k, uv_set, uv_transform, two_sided, mirrored)
                if mesh is None:
                    continue
                scene.add(mesh, material, world, name=node.name or "")
        if not scene.instances:
            raise self.fail("no geometry: no node of the scene draws a triangle")
        corners = np.concatenate(
            [transform_points(inst.transform, inst.mesh.positions) for inst in scene.instances]
        )
        bounds = (corners.min(axis=0), corners.max(axis=0))
        far_hint = 4.0 * float(np.linalg.norm(bounds[1] - bounds[0])) + 1.0
        cameras: list[Camera | None] = [None] * len(g.cameras or [])
        for i, world in placed:
            node = nodes[i]
            if node.camera is not None:
                cam = self.camera(
                    node.camera, world, far_hint + float(np.linalg.norm(world[:3, 3]))
                )
                if cameras[node.camera] is None:
                    cameras[node.camera] = cam
            ext = (node.extensions or {}).get("KHR_lights_punctual")
            if ext is not None:
                scene.add_light(self.light(ext.get("light"), world))
        default_lights = not scene.lights
        if default_lights:
            for light in DEFAULT_LIGHTS:
                scene.add_light(light)
        return GltfScene(self.path, scene, cameras, bounds, self.notes, default_lights)


def _vec3(values: Any) -> tuple[float, float, float]:
    """Three floats (a TypeError / ValueError for anything else)."""
    x, y, z = (float(c) for c in values)
    return (x, y, z)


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
    return Mesh(
        np.concatenate([mesh.positions, mesh.positions]),
        np.concatenate([mesh.normals, -mesh.normals]),
        np.concatenate([mesh.uvs, mesh.uvs]),
        np.concatenate([mesh.indices, mesh.indices[:, ::-1] + v]),
        mesh.name,
    )


def _rgba(pixels: np.ndarray) -> np.ndarray:
    """(H, W, 4) of a 1-4 channel image, by the texture channel convention."""
    c = pixels.shape[2]
    full = np.iinfo(pixels.dtype).max
    if c == 4:
        return pixels
    if c == 3:
        return np.concatenate([pixels, np.full(pixels.shape[:2] + (1,), full, pixels.dtype)], 2)
    grey = np.repeat(pixels[..., :1], 3, axis=2)
    alpha = pixels[..., 1:2] if c == 2 else np.full(pixels.shape[:2] + (1,), full, pixels.dtype)
    return np.concatenate([grey, alpha], axis=2)


def _alpha_scaled(pixels: np.ndarray, factor: float) -> np.ndarray:
    """RGBA ``pixels`` with alpha × ``factor`` (rounded to the array's integer steps)."""
    rgba = _rgba(pixels).copy()
    rgba[..., 3] = np.round(rgba[..., 3].astype(np.float64) * factor).astype(rgba.dtype)
    return rgba


def _scaled_normals(pixels: np.ndarray, scale: float) -> np.ndarray:
    """A normal map with glTF's ``scale`` baked in: normalize((2c − 1) · (s, s, 1))."""
    if scale == 1.0:
        return pixels
    rgba = _rgba(pixels)
    full = float(np.iinfo(rgba.dtype).max)
    n = rgba[..., :3].astype(np.float64) / full * 2.0 - 1.0
    n[..., :2] *= scale
    n /= np.maximum(np.linalg.norm(n, axis=2, keepdims=True), 1e-12)
    out = np.round((n * 0.5 + 0.5) * full).astype(rgba.dtype)
    return np.concatenate([out, rgba[..., 3:]], axis=2)


def _transformed_uvs(mesh: Mesh, spec: dict[str, Any]) -> Mesh:
    """``mesh`` with KHR_texture_transform applied to its UVs (in glTF's v-down space)."""
    ox, oy = (float(c) for c in spec.get("offset", (0.0, 0.0)))
    r = float(spec.get("rotation", 0.0))
    sx, sy = (float(c) for c in spec.get("scale", (1.0, 1.0)))
    m = (
        np.array([[1.0, 0.0, ox], [0.0, 1.0, oy], [0.0, 0.0, 1.0]])
        @ np.array([[math.cos(r), math.sin(r), 0.0], [-math.sin(r), math.cos(r), 0.0], [0, 0, 1]])
        @ np.diag([sx, sy, 1.0])
    )
    gltf_uv = np.stack([mesh.uvs[:, 0], 1.0 - mesh.uvs[:, 1], np.ones(mesh.vertex_count)], axis=1)
    out = gltf_uv.astype(np.float64) @ m.T
    uvs = np.stack([out[:, 0], 1.0 - out[:, 1]], axis=1)
    return Mesh(mesh.positions, mesh.normals, uvs, mesh.indices, mesh.name)
