"""glTF 2.0 scenes (``.gltf`` with external or embedded buffers, ``.glb``) as vkrender scenes.

`load(path)` reads the file with pygltflib and returns a `GltfScene`: a `Scene` of instances
(one per triangle primitive of every mesh node, at its world matrix ``parent × child``, the
mesh shared between nodes), the file's cameras and its lights. What the renderer has no
slot for is listed in ``GltfScene.notes``, never silently dropped. Every problem with the
file raises `SceneFileError` naming the file and the problem, before any GPU work.

How glTF maps onto the renderer:

* **Geometry.** POSITION, NORMAL, TEXCOORD_n and COLOR_0 of TRIANGLES / TRIANGLE_STRIP /
  TRIANGLE_FAN primitives, indexed or not; every accessor component type, normalised
  integers, byte strides and sparse accessors. COLOR_0 (RGB or RGBA; float, unorm8 or
  unorm16; linear) multiplies the base colour and its alpha, as glTF says, in every
  technique (`Mesh.colors`); a BLEND material follows its alpha. glTF's UV origin is the
  image's top left; meshes here use OpenGL's (bottom left), so ``v`` becomes ``1 - v``.
  A primitive without normals gets area-weighted vertex normals. TANGENT is read and
  checked but not used: the renderer derives tangents from the UVs (Lengyel's
  per-triangle construction, the same as MikkTSpace on meshes without mirrored or split
  UVs). POINTS, LINES, LINE_STRIP and LINE_LOOP become `PointSet`s and `LineSet`s drawn
  by their base colour (`vkrender.io.gltf_strokes`), strips and loops as line lists.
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
  KHR_texture_transform is applied to the mesh's UVs. The renderer reads one UV set and
  one transform per material: the maps that share the base colour map's (else the first
  map's) are applied, any other is dropped with a note (`vkrender.io.gltf_materials`).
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
* **Shadows.** The default rig's lights and every KHR_lights_punctual light cast shadows
  (``shadows=True``: point and spot lights a distance cube, directional lights a plane
  fitted to the scene's bounds; `vkrender.gpu_scene.shadows`); ``load(..., shadows=False)``
  turns them off.

* **Animations** (`vkrender.io.gltf_animation`, samplers in `vkrender.scene.animation`):
  translation / rotation / scale / weights channels with STEP, LINEAR (slerp for rotations) and
  CUBICSPLINE interpolation. ``load(path, animation=N, time=T)`` poses the scene at T
  seconds (lights and cameras at their nodes' posed places); ``GltfScene.pose(T)``
  re-poses the loaded scene's instances in place, and a frame prepared from it picks the
  new transforms up on its next ``run()`` without re-recording. A node scaled to zero is
  drawn at a sub-pixel scale (an instance needs an invertible transform).

* **Morph targets and skins** (`vkrender.scene.deformation`, blended on the GPU by the
  deform pre-pass, `vkrender.gpu_scene.deform`): POSITION and NORMAL deltas with the
  node's ``weights``, else the mesh's, else zeros, or a ``weights`` channel's (TANGENT
  deltas are noted: tangents are derived); JOINTS_0/WEIGHTS_0 and _1 with the skin's
  inverse bind matrices, skinned normals and tangents. A skinned mesh ignores its node's
  transform (glTF §3.7.3). Every deformed node gets a Mesh of its own. Weights of the
  wrong count and joints beyond the skin raise `SceneFileError`.

Not read: KHR_materials_* other than emissive_strength (noted when present). A file whose
``extensionsRequired`` names an extension not read here is refused.
"""

from __future__ import annotations

import math
import os
import struct
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import SceneFileError
from ..scene.animation import Animation
from ..scene.camera import Camera
from ..scene.geometry import Mesh
from ..scene.lights import DirectionalLight
from ..scene.materials import Material
from ..scene.scene import Instance, Scene
from ..scene.strokes import LineSet, PointSet
from ..scene.transforms import transform_points
from .gltf_accessors import COMPONENT_DTYPES, MAX_ACCESSOR_BYTES, TYPE_SIZES, GltfDocument
from .gltf_animation import (
    MAX_NODE_PLACEMENTS,
    Placement,
    Rig,
    RigNode,
    Skin,
    check_time,
    check_weight_channels,
    placement_count,
    posed_instances,
    quaternion_matrix,
    read_animations,
    read_skins,
)
from .gltf_materials import BLEND_MAP_OPACITY, MaterialReader
from .gltf_meshes import TRIANGLE_FAN, TRIANGLE_STRIP, TRIANGLES, MeshReader, raw_weights
from .gltf_punctual import read_camera, read_light
from .gltf_strokes import STROKE_MODES, read_strokes
from .resources import MAX_FILE_BYTES, ResourcePolicy, read_json, read_regular

__all__ = [
    "BLEND_MAP_OPACITY", "COMPONENT_DTYPES", "DEFAULT_LIGHTS", "MAX_ACCESSOR_BYTES",
    "MAX_NODE_PLACEMENTS", "TRIANGLES", "TRIANGLE_FAN", "TRIANGLE_STRIP", "TYPE_SIZES",
    "GltfScene", "default_camera", "load", "quaternion_matrix",
]  # fmt: skip

GLB_MAGIC = b"glTF"
GLB_JSON, GLB_BIN = 0x4E4F534A, 0x004E4942

SUPPORTED_EXTENSIONS = frozenset(
    {"KHR_lights_punctual", "KHR_texture_transform", "KHR_materials_emissive_strength"}
)

DEFAULT_FOV_DEG = 45.0
DEFAULT_VIEW_DIRECTION = (0.0, 0.5, 1.0)
DEFAULT_LIGHTS = (
    DirectionalLight((0.4, -0.8, -0.45), intensity=0.8, shadows=True),
    DirectionalLight((-0.5, -0.3, 0.8), intensity=0.25, shadows=True),
)


@dataclass
class GltfScene:
    """A loaded glTF file: the scene, its cameras by glTF index (None where no node of the
    scene places it), the world bounds of its geometry and what was not applied; with
    its animations, the node rig and which instance each placement is, for `pose`."""

    path: Path
    scene: Scene
    cameras: list[Camera | None]
    bounds: tuple[NDArray[np.float64], NDArray[np.float64]]
    notes: list[str] = field(default_factory=list)
    default_lights: bool = False
    animations: list[Animation] = field(default_factory=list)
    rig: Rig | None = None
    placements: list[Placement] = field(default_factory=list)
    animation: int | None = None
    time: float | None = None
    skins: list[Skin] = field(default_factory=list)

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

    def pose(self, time: float, animation: int | None = None) -> None:
        """Move the scene's instances to their place at ``time`` seconds of ``animation``
        (default: the one loaded with, else 0), in place: a frame prepared from
        ``self.scene`` draws the new pose on its next ``run()``. Lights and cameras stay
        where the load placed them. Bad input raises `SceneFileError`."""
        index = self._animation_index(self.animation if animation is None else animation)
        t = check_time(self.path, time)
        assert self.rig is not None
        values = self.animations[index].evaluate(t) if index is not None else {}
        posed = posed_instances(self.rig, self.placements, self.skins, values)
        self.scene.instances[: len(posed)] = posed
        self.animation, self.time = index, t

    def _animation_index(self, index: Any) -> int | None:
        if index is None:
            return 0 if self.animations else None
        return check_animation(self.path, index, len(self.animations))


def check_animation(path: Path, index: Any, count: int) -> int:
    """An animation index of a file with ``count`` animations, else `SceneFileError`."""
    if isinstance(index, bool) or not isinstance(index, int):
        raise SceneFileError(path, f"animation index must be an integer, got {index!r}")
    if not 0 <= index < count:
        have = f"animations 0..{count - 1}" if count else "no animations"
        raise SceneFileError(path, f"animation {index} asked for, the file has {have}")
    return index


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
    animation: int | None = None,
    time: float | None = None,
    shadows: bool = True,
) -> GltfScene:
    """Load the glTF 2.0 file ``path`` (``.gltf`` or ``.glb``); ``scene``: which of its
    scenes (default: the file's ``scene``, else 0); ``light_scale`` multiplies every
    light's L_i (see the module docstring for the units). The file reads only files in
    its own folder tree and the folders ``allowed`` (`vkrender.io.resources`; ``policy``:
    an includer's, widened by this file's folder). ``animation`` / ``time``: pose the
    scene at ``time`` seconds of that animation (``time`` alone: animation 0;
    ``animation`` alone: time 0); ``shadows``: whether the file's lights and the default
    rig cast shadows. Raises `SceneFileError`."""
    file = Path(path)
    if time is not None:
        check_time(file, time)
    rules = policy.widened(file) if policy is not None else ResourcePolicy.for_file(file, allowed)
    loader = _Loader(file, light_scale, rules, shadows)
    try:
        with np.errstate(all="ignore"):  # non-finite results are checked where they matter
            return loader.load(scene, animation, time)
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


def _rig_node(index: int, parent: int, node: Any) -> RigNode:
    """A node's rest local transform: ``matrix`` (column-major), else its T, R, S; a
    ValueError names a malformed field."""
    if node.matrix is not None:
        matrix = _numbers(node.matrix, 16, "matrix").reshape(4, 4).T
        return RigNode(index, parent, np.zeros(3), np.array([0.0, 0, 0, 1]), np.ones(3), matrix)
    t = np.zeros(3) if node.translation is None else _numbers(node.translation, 3, "translation")
    s = np.ones(3) if node.scale is None else _numbers(node.scale, 3, "scale")
    r = np.array([0.0, 0.0, 0.0, 1.0])
    if node.rotation is not None:
        r = _numbers(node.rotation, 4, "rotation")
        if not np.linalg.norm(r) > 0:
            raise ValueError(f"rotation must be a non-zero quaternion, got {node.rotation!r}")
    return RigNode(index, parent, t, r, s)


class _Loader:
    """One load: the parsed file, its buffers and the objects made from it, shared."""

    def __init__(
        self, path: Path, light_scale: float, policy: ResourcePolicy, shadows: bool = True
    ) -> None:
        self.path = path
        self.policy = policy
        self.shadows = bool(shadows)
        if not (isinstance(light_scale, (int, float)) and math.isfinite(light_scale)) or (
            light_scale < 0
        ):
            raise ValueError(f"light_scale must be a finite number >= 0, got {light_scale!r}")
        self.light_scale = float(light_scale)
        self.notes: list[str] = []
        self.gltf: Any = None
        self.blob: bytes | None = None
        self.raw: dict[str, Any] = {}
        self.strokes: list[PointSet | LineSet] = []  # the points and lines primitives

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
        self.raw = raw  # what pygltflib does not keep (a node's morph weights)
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

    # -- the scene -----------------------------------------------------------------------

    def load(self, scene_index: int | None, animation: int | None, time: float | None) -> GltfScene:
        self.gltf = self._parse()
        self.doc = GltfDocument(self.path, self.gltf, self.blob, self.notes, self.policy)
        self.materials = MaterialReader(self.doc)
        self.meshes = MeshReader(self.doc)
        animations = read_animations(self.doc)
        skins = read_skins(self.doc)
        if time is not None and animation is None:
            animation = 0
        if animation is not None:
            check_animation(self.path, animation, len(animations))
        roots = self._roots(scene_index)
        if placement_count(self.gltf.nodes or [], roots) > MAX_NODE_PLACEMENTS:
            raise self.fail(
                f"the node hierarchy places more than {MAX_NODE_PLACEMENTS} nodes (a node "
                "listed as the child of several parents repeats its whole subtree)"
            )
        rig = Rig(self._placed(roots))
        values = animations[animation].evaluate(float(time or 0.0)) if animation is not None else {}
        worlds = rig.worlds(values)
        scene = Scene(ambient=(0.03, 0.03, 0.03))
        placements = self._placements(rig, worlds, skins, collapse=bool(animations))
        if not placements and not self.strokes:
            raise self.fail("no geometry: no node of the scene draws a triangle, line or point")
        check_weight_channels(self.doc, animations, placements)
        scene.instances = posed_instances(rig, placements, skins, values)
        scene.points = [s for s in self.strokes if isinstance(s, PointSet)]
        scene.lines = [s for s in self.strokes if isinstance(s, LineSet)]
        points = [
            *map(_world_points, scene.instances),
            *(s.world_positions() for s in self.strokes),
        ]
        corners = np.concatenate(points)
        bounds = (corners.min(axis=0), corners.max(axis=0))
        cameras = self._cameras_and_lights(rig, worlds, scene, bounds)
        default_lights = not scene.lights
        if default_lights:
            for light in DEFAULT_LIGHTS:
                scene.add_light(replace(light, shadows=self.shadows))
        return GltfScene(
            self.path, scene, cameras, bounds, self.notes, default_lights, animations, rig,
            placements, animation, None if animation is None else float(time or 0.0), skins,
        )  # fmt: skip

    def _roots(self, scene_index: int | None) -> list[Any]:
        g = self.gltf
        nodes = g.nodes or []
        scenes = g.scenes or []
        if scene_index is None:
            scene_index = g.scene if g.scene is not None else 0
        if scenes:
            if not isinstance(scene_index, int) or not 0 <= scene_index < len(scenes):
                raise self.fail(f"scene {scene_index} does not exist ({len(scenes)} scenes)")
            return list(scenes[scene_index].nodes or [])
        children = {c for n in nodes for c in (n.children or [])}
        return [i for i in range(len(nodes)) if i not in children]

    def _placed(self, roots: list[Any]) -> list[RigNode]:
        """Every node reached from ``roots``, depth first, parents before children."""
        nodes = self.gltf.nodes or []
        placed: list[RigNode] = []
        stack: list[tuple[Any, int, tuple[int, ...]]] = [(r, -1, ()) for r in reversed(roots)]
        while stack:
            i, parent, path = stack.pop()
            if not isinstance(i, int) or not 0 <= i < len(nodes):
                raise self.fail(f"node {i} does not exist ({len(nodes)} nodes)")
            if i in path:
                raise self.fail(f"node {i} is its own ancestor (a cycle in the hierarchy)")
            if nodes[i] is None:
                raise self.fail(f"node {i} is not an object")
            try:
                placed.append(_rig_node(i, parent, nodes[i]))
            except ValueError as exc:
                raise self.fail(f"node {i}: {exc}") from None
            here = len(placed) - 1
            for c in reversed(nodes[i].children or []):
                stack.append((c, here, (*path, i)))
        return placed

    def _placements(
        self, rig: Rig, worlds: list[NDArray[np.float64]], skins: list[Skin], collapse: bool
    ) -> list[Placement]:
        """What the scene draws, one placement per triangle primitive of every mesh node;
        a node with a singular world matrix is skipped (noted), or in an animated file
        drawn collapsed (`gltf_animation.drawable`) so that a later pose can show it."""
        nodes = self.gltf.nodes or []
        meshes = self.gltf.meshes or []
        placed = {rn.node for rn in rig.nodes}
        placements: list[Placement] = []
        for r, (rn, world) in enumerate(zip(rig.nodes, worlds, strict=True)):
            i, node = rn.node, nodes[rn.node]
            if node.mesh is None:
                continue
            if not isinstance(node.mesh, int) or not 0 <= node.mesh < len(meshes):
                raise self.fail(f"node {i}: mesh {node.mesh} does not exist")
            gmesh = meshes[node.mesh]
            skin = self._skin_of(i, node, skins, placed)
            weights = self._rest_weights(i, node, gmesh)
            if abs(np.linalg.det(world[:3, :3])) < 1e-12 and not collapse and skin is None:
                self.note(f"node {i}: a singular (zero-scale) transform, not drawn")
                continue
            mirrored = skin is None and bool(np.linalg.det(world[:3, :3]) < 0)
            deformed = skin is not None or weights is not None
            joints = 0 if skin is None else len(skins[skin].joints)
            self.doc.charge(joints * 16 * 8, f"node {i}: its skin's joint matrices")
            for k, prim in enumerate(gmesh.primitives):
                material, needs = self.materials.material(prim.material)
                if prim.mode in STROKE_MODES:
                    made = read_strokes(self.doc, self.meshes, node, k, material, world, deformed)
                    self.strokes += made
                    continue
                owner = i if deformed else None
                mesh = self.meshes.mesh(node.mesh, k, needs, mirrored, owner, joints)
                if mesh is None:
                    continue
                material = self._vertex_alpha(material, mesh, needs.blend)
                placements.append(
                    Placement(r, mesh, material, i, skin, weights, name=node.name or "")
                )
        return placements

    def _skin_of(self, i: int, node: Any, skins: list[Skin], placed: set[int]) -> int | None:
        """Node ``i``'s skin index (its joints all placed in the scene), or None."""
        if node.skin is None:
            return None
        if not isinstance(node.skin, int) or not 0 <= node.skin < len(skins):
            raise self.fail(f"node {i}: skin {node.skin} does not exist ({len(skins)} skins)")
        missing = [j for j in skins[node.skin].joints if j not in placed]
        if missing:
            raise self.fail(f"skin {node.skin}: joint node {missing[0]} is not in the scene")
        return int(node.skin)

    def _rest_weights(self, i: int, node: Any, gmesh: Any) -> NDArray[np.float64] | None:
        """The morph weights of node ``i`` when no animation sets them: the node's, else
        the mesh's, else zeros; None for a mesh without morph targets. Their count must be
        the targets' (every primitive of a mesh has as many)."""
        counts = {len(p.targets or []) for p in gmesh.primitives}
        if counts == {0}:
            return None
        if len(counts) != 1:
            raise self.fail(f"node {i}: its mesh's primitives have {sorted(counts)} targets")
        n = counts.pop()
        node_weights = raw_weights(self.raw, "nodes", i)  # pygltflib: [] when absent
        mesh_weights = raw_weights(self.raw, "meshes", node.mesh)
        for what, weights in (("node", node_weights), ("mesh", mesh_weights)):
            if weights is not None:
                if not isinstance(weights, list):
                    raise self.fail(f"node {i}: its {what} weights are not a list of numbers")
                w = np.asarray(weights, dtype=np.float64)
                if w.shape != (n,) or not np.all(np.isfinite(w)):
                    raise self.fail(
                        f"node {i}: its {what} weights are {len(weights)} numbers for {n} "
                        "morph targets"
                    )
                return w
        return np.zeros(n)

    def _vertex_alpha(self, material: Material, mesh: Mesh, blend: bool) -> Material:
        """A BLEND material drawn transparent where its vertex colours' alpha is below 1
        (the renderer takes its transparent path only for opacity < 1)."""
        if blend and material.opacity >= 1.0 and mesh.colors is not None:
            if float(mesh.colors[:, 3].min()) < 1.0:
                return replace(material, opacity=BLEND_MAP_OPACITY)
        return material

    def _cameras_and_lights(
        self,
        rig: Rig,
        worlds: list[NDArray[np.float64]],
        scene: Scene,
        bounds: tuple[NDArray[np.float64], NDArray[np.float64]],
    ) -> list[Camera | None]:
        """The file's cameras at the first node placing each, and its lights (added to
        ``scene``) at their nodes."""
        nodes = self.gltf.nodes or []
        far_hint = 4.0 * float(np.linalg.norm(bounds[1] - bounds[0])) + 1.0
        cameras: list[Camera | None] = [None] * len(self.gltf.cameras or [])
        for rn, world in zip(rig.nodes, worlds, strict=True):
            node = nodes[rn.node]
            if node.camera is not None:
                far = far_hint + float(np.linalg.norm(world[:3, 3]))
                cam = read_camera(self.doc, node.camera, world, far)
                if cameras[node.camera] is None:
                    cameras[node.camera] = cam
            ext = (node.extensions or {}).get("KHR_lights_punctual")
            if ext is not None:
                light = read_light(self.doc, ext.get("light"), world, self.light_scale)
                scene.add_light(replace(light, shadows=self.shadows))
        return cameras


def _world_points(inst: Instance) -> NDArray[np.float64]:
    """An instance's vertices in world space, in the pose its deformation holds."""
    mesh = inst.mesh
    if mesh.deformation is None:
        return transform_points(inst.transform, mesh.positions)
    positions, _ = mesh.deformation.posed(mesh.positions, mesh.normals)
    return transform_points(inst.transform, positions)
