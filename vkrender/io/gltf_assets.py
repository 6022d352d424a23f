"""glTF assets made here, with pygltflib, never downloaded: the scenes the tests and the
gallery use, written with `GltfWriter` (`vkrender.io.gltf_writer`).

* `textured_spot`: a 4 × 4 floor quad with a base-colour texture whose top-left quadrant
  (image rows and columns 0 .. n/2) is marked red, under a KHR spot light pointing straight
  down, seen from above by a perspective camera (0) and an orthographic one (1).
* `nested_hierarchy`: meshes under a node hierarchy with a translation, a rotation
  quaternion, a non-uniform scale and a matrix node, lit by a directional light.
* `vertex_colored`: the floor quad with a colour per corner (COLOR_0, unorm16 RGBA).
* `animated_boxes`: a box and its child under two animations (every interpolation, every
  TRS path).
* `morphing_plane`: a plane with two morph targets, mesh weights and a weights animation.
* `skinned_column`: a column on a two-joint skin, bent by its animation.
* `points_and_lines`: the floor quad under POINTS (with COLOR_0), LINES, LINE_STRIP and
  LINE_LOOP primitives, seen from above.

``python -m vkrender.io.gltf_assets DIR`` writes both (``.gltf`` + ``.bin`` + ``.png``, and
``.glb``) into DIR. The node parameters are module constants, so a test can compose them
with its own numpy.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..scene.geometry import Mesh, cube, uv_sphere
from .gltf_writer import GltfWriter

FLOOR_HALF = 2.0
TEXTURE_SIZE = 64
TEXEL_PLAIN = (230, 230, 230)
TEXEL_MARKED = (230, 60, 60)
BASE_COLOR_FACTOR = (1.0, 0.8, 0.6, 1.0)
METALLIC, ROUGHNESS = 0.0, 1.0
CAMERA_HEIGHT, CAMERA_YFOV = 6.0, math.radians(50.0)
ORTHO_YMAG = 1.25 * FLOOR_HALF  # camera 1: orthographic, the floor spans the middle 80%
SPOT_HEIGHT = 3.0
SPOT_INNER, SPOT_OUTER = math.radians(12.0), math.radians(24.0)
SPOT_CANDELA = 40.0
DOWN = (-math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))  # quaternion: −90° about X, −Z → −Y

# nested_hierarchy: root (T, R) → arm (S non-uniform, T) → hand (matrix); root → side (R, T).
ROOT_TRANSLATION = (0.5, 0.0, -1.0)
ROOT_ROTATION = (0.0, math.sin(math.radians(15.0)), 0.0, math.cos(math.radians(15.0)))
ARM_TRANSLATION = (-1.2, 0.8, 0.0)
ARM_SCALE = (1.6, 0.5, 1.0)
HAND_MATRIX = (  # column-major, as glTF stores it: a 30° turn about Z and a translation
    math.cos(math.radians(30.0)), math.sin(math.radians(30.0)), 0.0, 0.0,
    -math.sin(math.radians(30.0)), math.cos(math.radians(30.0)), 0.0, 0.0,
    0.0, 0.0, 1.0, 0.0,
    1.0, 2.2, 0.3, 1.0,
)  # fmt: skip
SIDE_TRANSLATION = (1.6, 0.6, 0.8)
SIDE_ROTATION = (math.sin(math.radians(20.0)), 0.0, 0.0, math.cos(math.radians(20.0)))
SUN_DIRECTION_NODE_ROTATION = (
    -math.sin(math.radians(30.0)),
    0.0,
    0.0,
    math.cos(math.radians(30.0)),
)
NESTED_CAMERA_TRANSLATION, NESTED_CAMERA_YFOV = (0.6, 1.2, 5.5), math.radians(45.0)


def floor_quad() -> Mesh:
    """The textured floor: y = 0, ±FLOOR_HALF, its glTF UV (0, 0) at world (−h, 0, −h)."""
    h = FLOOR_HALF
    positions = np.array([[-h, 0, -h], [h, 0, -h], [h, 0, h], [-h, 0, h]], dtype=np.float32)
    uvs_gl = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], dtype=np.float32)  # v up, as Mesh has
    normals = np.tile(np.array([0, 1, 0], dtype=np.float32), (4, 1))
    return Mesh(positions, normals, uvs_gl, np.array([[0, 2, 1], [0, 3, 2]]), name="floor")


def floor_texture() -> np.ndarray:
    """TEXTURE_SIZE² RGB: TEXEL_PLAIN, the top-left quadrant TEXEL_MARKED."""
    n = TEXTURE_SIZE
    img = np.empty((n, n, 3), dtype=np.uint8)
    img[:] = TEXEL_PLAIN
    img[: n // 2, : n // 2] = TEXEL_MARKED
    return img


def textured_spot(path: str | Path, embed: bool = False, external_image: bool = False) -> Path:
    """The textured floor under a spot light, with a camera (see the module docstring)."""
    w = GltfWriter()
    image = w.image_png(floor_texture(), "floor.png" if external_image else None)
    tex = w.texture(image, {"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33071})
    pbr = w.lib.PbrMetallicRoughness(
        baseColorFactor=list(BASE_COLOR_FACTOR),
        baseColorTexture=w.lib.TextureInfo(index=tex),
        metallicFactor=METALLIC,
        roughnessFactor=ROUGHNESS,
    )
    mat = w.material(name="floor", pbrMetallicRoughness=pbr)
    w.node(mesh=w.mesh(floor_quad(), mat), name="floor")
    _down_camera(w)
    w.gltf.cameras.append(
        w.lib.Camera(
            type="orthographic",
            orthographic=w.lib.Orthographic(xmag=ORTHO_YMAG, ymag=ORTHO_YMAG, znear=0.5, zfar=20.0),
        )
    )
    w.node(camera=1, translation=[0.0, CAMERA_HEIGHT, 0.0], rotation=list(DOWN), name="ortho")
    w.lights(
        {
            "type": "spot",
            "name": "spot",
            "intensity": SPOT_CANDELA,
            "spot": {"innerConeAngle": SPOT_INNER, "outerConeAngle": SPOT_OUTER},
        }
    )
    w.node(
        translation=[0.0, SPOT_HEIGHT, 0.0],
        rotation=list(DOWN),
        extensions={"KHR_lights_punctual": {"light": 0}},
        name="spot",
    )
    return w.save(path, embed)


def nested_hierarchy(path: str | Path, embed: bool = False) -> Path:
    """Meshes under nested transforms (see the module constants), a camera and a sun."""
    w = GltfWriter()
    grey = w.material(
        name="grey",
        pbrMetallicRoughness=w.lib.PbrMetallicRoughness(
            baseColorFactor=[0.7, 0.7, 0.7, 1.0], metallicFactor=0.0, roughnessFactor=1.0
        ),
    )
    sphere = w.mesh(uv_sphere(0.5, 48, 24), grey, "ball")
    box = w.mesh(cube(0.6), grey, "box")
    root = w.node(translation=list(ROOT_TRANSLATION), rotation=list(ROOT_ROTATION), name="root")
    arm = w.node(
        root=False, translation=list(ARM_TRANSLATION), scale=list(ARM_SCALE), mesh=sphere,
        name="arm",
    )  # fmt: skip
    hand = w.node(root=False, matrix=list(HAND_MATRIX), mesh=box, name="hand")
    side = w.node(
        root=False, translation=list(SIDE_TRANSLATION), rotation=list(SIDE_ROTATION), mesh=box,
        name="side",
    )  # fmt: skip
    w.gltf.nodes[root].children = [arm, side]
    w.gltf.nodes[arm].children = [hand]
    w.gltf.cameras.append(
        w.lib.Camera(
            type="perspective",
            perspective=w.lib.Perspective(yfov=NESTED_CAMERA_YFOV, znear=0.5, zfar=30.0),
        )
    )
    w.node(camera=0, translation=list(NESTED_CAMERA_TRANSLATION), name="camera")
    w.lights({"type": "directional", "name": "sun", "intensity": math.pi})
    w.node(
        rotation=list(SUN_DIRECTION_NODE_ROTATION),
        extensions={"KHR_lights_punctual": {"light": 0}},
        name="sun",
    )
    return w.save(path, embed)


# vertex_colored: the floor quad's corners (floor_quad's order) in COLOR_0, unorm16 RGBA.
CORNER_COLORS = np.array(
    [
        [65535, 0, 0, 65535],
        [0, 65535, 0, 65535],
        [0, 0, 65535, 65535],
        [65535, 65535, 65535, 65535],
    ],
    dtype=np.uint16,
)
VERTEX_COLOR_SUN = (0.0, -1.0, 0.0)


def vertex_colored(path: str | Path, embed: bool = False) -> Path:
    """The floor quad with CORNER_COLORS as COLOR_0 (white base colour, rough dielectric),
    under a sun straight down (KHR_lights_punctual), seen by the textured floor's camera."""
    w = GltfWriter()
    pbr = w.lib.PbrMetallicRoughness(
        baseColorFactor=[1.0, 1.0, 1.0, 1.0], metallicFactor=0.0, roughnessFactor=1.0
    )
    mat = w.material(name="painted", pbrMetallicRoughness=pbr)
    w.node(mesh=w.mesh(floor_quad(), mat, colors=CORNER_COLORS), name="floor")
    _down_camera(w)
    _sun_down(w)
    return w.save(path, embed)


# animated_boxes: keyframe times and values of its two animations (see the function).
SPIN_TIMES = np.array([0.0, 1.0, 2.5], dtype=np.float32)
SPIN_ROTATIONS = np.array(  # about +Y by 0°, 120°, 330° (q · q < 0 on the last leg)
    [
        [0.0, math.sin(math.radians(a) / 2), 0.0, math.cos(math.radians(a) / 2)]
        for a in (0, 120, 330)
    ],
    dtype=np.float32,
)
HOP_TIMES = np.array([0.0, 0.5, 2.0], dtype=np.float32)
HOP_TRANSLATIONS = np.array([[0.0, 0.0, 0.0], [0.5, 0.2, 0.0], [-0.4, 0.1, 0.3]], dtype=np.float32)
BOB_TIMES = np.array([0.0, 1.0, 3.0], dtype=np.float32)
BOB_CUBIC = np.array(  # per keyframe: in-tangent, value, out-tangent (child translation)
    [
        [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 2.0, 0.0]],
        [[0.0, -1.0, 0.5], [1.0, 2.0, 0.5], [0.5, 0.0, 0.0]],
        [[1.0, 0.0, 0.0], [1.2, 1.0, -0.5], [0.0, 0.0, 0.0]],
    ],
    dtype=np.float32,
)
GROW_TIMES = np.array([0.5, 2.0], dtype=np.float32)
GROW_SCALES = np.array([[1.0, 1.0, 1.0], [0.5, 1.5, 1.0]], dtype=np.float32)
SHUFFLE_TIMES = np.array([0.0, 1.0], dtype=np.float32)
SHUFFLE_TRANSLATIONS = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]], dtype=np.float32)


def animated_boxes(path: str | Path) -> Path:
    """A box ("spinner", node 0) with a child box ("bob", node 1). Animation 0 ("dance"):
    the spinner's rotation LINEAR (slerp) over SPIN_*, its translation STEP over HOP_*, the
    child's translation CUBICSPLINE over BOB_*, its scale LINEAR over GROW_*. Animation 1
    ("shuffle"): the spinner's translation LINEAR over SHUFFLE_*. A sun from above."""
    w = GltfWriter()
    grey = w.material(
        name="grey",
        pbrMetallicRoughness=w.lib.PbrMetallicRoughness(
            baseColorFactor=[0.7, 0.7, 0.7, 1.0], metallicFactor=0.0, roughnessFactor=1.0
        ),
    )
    box = w.mesh(cube(0.6), grey, "box")
    spinner = w.node(mesh=box, name="spinner")
    bob = w.node(root=False, mesh=box, translation=[1.0, 1.0, 0.0], name="bob")
    w.gltf.nodes[spinner].children = [bob]
    _sun_down(w)

    def sampler(times: np.ndarray, values: np.ndarray, kind: str, interpolation: str) -> Any:
        flat = values.reshape(-1, values.shape[-1])
        return w.lib.AnimationSampler(
            input=w.accessor(times, "SCALAR"),
            output=w.accessor(flat, kind),
            interpolation=interpolation,
        )

    def channel(sampler: int, node: int, path: str) -> Any:
        return w.lib.AnimationChannel(
            sampler=sampler, target=w.lib.AnimationChannelTarget(node=node, path=path)
        )

    dance = [
        sampler(SPIN_TIMES, SPIN_ROTATIONS, "VEC4", "LINEAR"),
        sampler(HOP_TIMES, HOP_TRANSLATIONS, "VEC3", "STEP"),
        sampler(BOB_TIMES, BOB_CUBIC, "VEC3", "CUBICSPLINE"),
        sampler(GROW_TIMES, GROW_SCALES, "VEC3", "LINEAR"),
    ]
    paths = [(spinner, "rotation"), (spinner, "translation"), (bob, "translation"), (bob, "scale")]
    w.gltf.animations.append(
        w.lib.Animation(
            name="dance",
            samplers=dance,
            channels=[channel(i, node, p) for i, (node, p) in enumerate(paths)],
        )
    )
    w.gltf.animations.append(
        w.lib.Animation(
            name="shuffle",
            samplers=[sampler(SHUFFLE_TIMES, SHUFFLE_TRANSLATIONS, "VEC3", "LINEAR")],
            channels=[channel(0, spinner, "translation")],
        )
    )
    return w.save(path)


# morphing_plane: a 2 × 2 plane, 5 × 5 vertices; target 0 lifts by MORPH_LIFT · (1 − r²),
# target 1 shears x by MORPH_SHEAR · z and tilts its normals; mesh weights MORPH_WEIGHTS;
# animation 0 ("breathe") keys the weights LINEAR.
MORPH_LIFT, MORPH_SHEAR = 0.6, 0.4
MORPH_WEIGHTS = (0.25, 0.5)
MORPH_TIMES = np.array([0.0, 1.0, 2.0], dtype=np.float32)
MORPH_KEYS = np.array([[0.0, 0.0], [1.0, 0.5], [0.2, 1.0]], dtype=np.float32)


def morph_base() -> Mesh:
    """The morphing plane's base mesh: 5 × 5 vertices over x, z in [−1, 1], y = 0, +Y."""
    n = 5
    x, z = np.meshgrid(np.linspace(-1.0, 1.0, n), np.linspace(-1.0, 1.0, n))
    positions = np.stack([x.ravel(), np.zeros(n * n), z.ravel()], axis=1)
    uvs = np.stack([(x.ravel() + 1) / 2, (1 - z.ravel()) / 2], axis=1)
    quads = [(r * n + c, (r + 1) * n + c, (r + 1) * n + c + 1, r * n + c + 1)
             for r in range(n - 1) for c in range(n - 1)]  # fmt: skip
    tris = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    normals = np.tile(np.array([0.0, 1.0, 0.0], np.float32), (n * n, 1))
    f32 = np.float32
    return Mesh(positions.astype(f32), normals, uvs.astype(f32), np.array(tris), "sheet")


def morph_deltas(base: Mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Target 0's POSITION deltas, target 1's POSITION and NORMAL deltas (float32)."""
    x, z = base.positions[:, 0], base.positions[:, 2]
    lift = np.zeros_like(base.positions)
    lift[:, 1] = MORPH_LIFT * (1.0 - (x * x + z * z) / 2.0)
    shear = np.zeros_like(base.positions)
    shear[:, 0] = MORPH_SHEAR * z
    tilt = np.zeros_like(base.positions)
    tilt[:, 0] = -0.3
    return lift.astype(np.float32), shear.astype(np.float32), tilt.astype(np.float32)


def morphing_plane(path: str | Path) -> Path:
    """The morphing plane (see the constants), with a sun from above."""
    w = GltfWriter()
    grey = w.material(
        name="grey",
        pbrMetallicRoughness=w.lib.PbrMetallicRoughness(
            baseColorFactor=[0.7, 0.7, 0.7, 1.0], metallicFactor=0.0, roughnessFactor=1.0
        ),
    )
    base = morph_base()
    mesh = w.mesh(base, grey, "sheet")
    lift, shear, tilt = morph_deltas(base)
    w.gltf.meshes[mesh].primitives[0].targets = [
        {"POSITION": w.accessor(lift, "VEC3")},
        {"POSITION": w.accessor(shear, "VEC3"), "NORMAL": w.accessor(tilt, "VEC3")},
    ]
    w.gltf.meshes[mesh].weights = list(MORPH_WEIGHTS)
    node = w.node(mesh=mesh, name="sheet")
    _sun_down(w)
    sampler = w.lib.AnimationSampler(
        input=w.accessor(MORPH_TIMES, "SCALAR"), output=w.accessor(MORPH_KEYS.reshape(-1), "SCALAR")
    )
    target = w.lib.AnimationChannelTarget(node=node, path="weights")
    w.gltf.animations.append(
        w.lib.Animation(
            name="breathe",
            samplers=[sampler],
            channels=[w.lib.AnimationChannel(sampler=0, target=target)],
        )
    )
    return w.save(path)


# skinned_column: an ellipsoid column (y 0..2) on two joints, the root at the origin and
# the elbow (its child) at y = 1; a vertex's elbow weight is clamp(y − 0.5, 0, 1).
# Animation 0 ("bend"): the elbow turns about Z, LINEAR over BEND_TIMES by BEND_DEGREES.
BEND_TIMES = np.array([0.0, 1.0, 2.0], dtype=np.float32)
BEND_DEGREES = (0.0, 60.0, -30.0)
SKINNED_NODE_TRANSLATION = (5.0, 0.0, 0.0)  # the mesh node's own: glTF ignores it


def column_mesh() -> Mesh:
    """The skinned column in its bind pose."""
    sphere = uv_sphere(1.0, 12, 16)
    positions = sphere.positions * np.array([0.3, 1.0, 0.3], np.float32) + np.array(
        [0.0, 1.0, 0.0], np.float32
    )
    from ..scene.geometry import vertex_normals

    normals = vertex_normals(positions, sphere.indices)
    return Mesh(positions, normals, sphere.uvs, sphere.indices, "column")


def column_weights(mesh: Mesh) -> np.ndarray:
    """Each vertex's elbow weight (the root's is 1 minus it)."""
    return np.clip(mesh.positions[:, 1].astype(np.float64) - 0.5, 0.0, 1.0)


def skinned_column(path: str | Path) -> Path:
    """The skinned column (see the constants), JOINTS_0 as bytes and a JOINTS_1 / WEIGHTS_1
    set of zero weight."""
    w = GltfWriter()
    grey = w.material(name="grey")
    column = column_mesh()
    mesh = w.mesh(column, grey, "column")
    elbow_w = column_weights(column).astype(np.float32)
    v = column.vertex_count
    weights = np.zeros((v, 4), np.float32)
    weights[:, 0], weights[:, 1] = 1.0 - elbow_w, elbow_w
    joints = np.tile(np.array([0, 1, 0, 0], np.uint8), (v, 1))
    attrs = w.gltf.meshes[mesh].primitives[0].attributes
    attrs.JOINTS_0 = w.accessor(joints, "VEC4")
    attrs.WEIGHTS_0 = w.accessor(weights, "VEC4")
    attrs.JOINTS_1 = w.accessor(np.ones((v, 4), np.uint16), "VEC4")
    attrs.WEIGHTS_1 = w.accessor(np.zeros((v, 4), np.float32), "VEC4")
    root = w.node(name="root")
    elbow = w.node(root=False, translation=[0.0, 1.0, 0.0], name="elbow")
    w.gltf.nodes[root].children = [elbow]
    binds = np.stack([np.eye(4), np.eye(4)]).astype(np.float32)
    binds[1, 1, 3] = -1.0  # the elbow's inverse bind: translate(0, -1, 0)
    ibm = w.accessor(binds.transpose(0, 2, 1).reshape(2, 16), "MAT4")
    w.gltf.skins.append(w.lib.Skin(joints=[root, elbow], inverseBindMatrices=ibm))
    w.node(mesh=mesh, skin=0, translation=list(SKINNED_NODE_TRANSLATION), name="skinned")
    _sun_down(w)
    quats = np.array(
        [
            [0.0, 0.0, math.sin(math.radians(a) / 2), math.cos(math.radians(a) / 2)]
            for a in BEND_DEGREES
        ],
        dtype=np.float32,
    )
    sampler = w.lib.AnimationSampler(
        input=w.accessor(BEND_TIMES, "SCALAR"), output=w.accessor(quats, "VEC4")
    )
    target = w.lib.AnimationChannelTarget(node=elbow, path="rotation")
    w.gltf.animations.append(
        w.lib.Animation(
            name="bend",
            samplers=[sampler],
            channels=[w.lib.AnimationChannel(sampler=0, target=target)],
        )
    )
    return w.save(path)


# points_and_lines: one mesh of four primitives on a translated node, over the floor quad.
STROKES_TRANSLATION = (0.25, 0.5, -0.15)
STROKE_POINTS = np.array(
    [[-1.5, 0.0, -1.2], [-0.7, 0.2, -1.3], [0.4, 0.0, -1.1], [1.1, 0.3, -0.9], [-1.2, 0.1, 1.3]],
    dtype=np.float32,
)
STROKE_POINT_COLORS = np.array(  # COLOR_0, float RGB, under a white base colour
    [[1.0, 0.2, 0.2], [0.2, 1.0, 0.2], [0.2, 0.2, 1.0], [1.0, 1.0, 0.2], [0.2, 1.0, 1.0]],
    dtype=np.float32,
)
STROKE_LINES = np.array(  # LINES, indexed (uint16): two segments
    [[-1.6, 0.0, -0.4], [1.4, 0.0, -0.2], [-1.0, 0.1, 0.9], [-0.3, 0.1, -0.6]], dtype=np.float32
)
STROKE_LINE_INDICES = np.array([0, 1, 2, 3], dtype=np.uint16)
STROKE_STRIP = np.array(  # LINE_STRIP, not indexed: three segments
    [[0.2, 0.0, 0.3], [0.9, 0.0, 0.5], [1.2, 0.2, 1.2], [0.5, 0.0, 1.4]], dtype=np.float32
)
STROKE_LOOP = np.array(  # LINE_LOOP, indexed (uint8): a triangle's three edges
    [[-1.5, 0.0, 0.2], [-0.6, 0.0, 0.4], [-1.1, 0.0, 0.8]], dtype=np.float32
)
STROKE_LOOP_INDICES = np.array([0, 1, 2], dtype=np.uint8)
STROKE_COLORS = {  # the base colour factor of each primitive's material
    "points": (1.0, 1.0, 1.0), "lines": (1.0, 0.3, 0.1),
    "strip": (0.1, 1.0, 0.3), "loop": (0.3, 0.4, 1.0),
}  # fmt: skip


def points_and_lines(path: str | Path) -> Path:
    """The strokes above (see the constants) over the grey floor quad, a sun straight down
    and the textured floor's camera."""
    w = GltfWriter()
    floor = w.lib.PbrMetallicRoughness(baseColorFactor=[0.5, 0.5, 0.5, 1.0], roughnessFactor=1.0)
    w.node(mesh=w.mesh(floor_quad(), w.material(name="floor", pbrMetallicRoughness=floor)))
    prims = []
    parts = (
        ("points", 0, STROKE_POINTS, None),
        ("lines", 1, STROKE_LINES, STROKE_LINE_INDICES),
        ("loop", 2, STROKE_LOOP, STROKE_LOOP_INDICES),
        ("strip", 3, STROKE_STRIP, None),
    )
    for name, mode, positions, indices in parts:
        pbr = w.lib.PbrMetallicRoughness(baseColorFactor=[*STROKE_COLORS[name], 1.0])
        attrs = w.lib.Attributes(POSITION=w.accessor(positions, "VEC3", 34962))
        if name == "points":
            attrs.COLOR_0 = w.accessor(STROKE_POINT_COLORS, "VEC3", 34962)
        index = None if indices is None else w.accessor(indices, "SCALAR", 34963)
        material = w.material(name=name, pbrMetallicRoughness=pbr)
        prims.append(w.lib.Primitive(attributes=attrs, indices=index, material=material, mode=mode))
    w.gltf.meshes.append(w.lib.Mesh(primitives=prims, name="strokes"))
    w.node(mesh=len(w.gltf.meshes) - 1, translation=list(STROKES_TRANSLATION), name="strokes")
    _down_camera(w)
    _sun_down(w)
    return w.save(path)


def write_all(folder: str | Path) -> list[Path]:
    """Every asset into ``folder`` (made if missing): .gltf with .bin and .png, and .glb."""
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    return [
        textured_spot(out / "textured_spot.gltf", external_image=True),
        textured_spot(out / "textured_spot.glb"),
        nested_hierarchy(out / "nested_hierarchy.gltf"),
        nested_hierarchy(out / "nested_hierarchy.glb"),
        vertex_colored(out / "vertex_colored.glb"),
        animated_boxes(out / "animated_boxes.glb"),
        morphing_plane(out / "morphing_plane.glb"),
        skinned_column(out / "skinned_column.glb"),
        points_and_lines(out / "points_and_lines.glb"),
    ]


def _down_camera(w: GltfWriter) -> None:
    """Camera 0: perspective, CAMERA_HEIGHT above the origin, looking straight down."""
    w.gltf.cameras.append(
        w.lib.Camera(
            type="perspective",
            perspective=w.lib.Perspective(yfov=CAMERA_YFOV, znear=0.5, zfar=20.0),
        )
    )
    w.node(camera=0, translation=[0.0, CAMERA_HEIGHT, 0.0], rotation=list(DOWN), name="camera")


def _sun_down(w: GltfWriter) -> None:
    """Light 0: a directional sun of intensity π shining straight down (KHR_lights_punctual)."""
    w.lights({"type": "directional", "name": "sun", "intensity": math.pi})
    w.node(rotation=list(DOWN), extensions={"KHR_lights_punctual": {"light": 0}}, name="sun")


if __name__ == "__main__":
    for written in write_all(sys.argv[1] if len(sys.argv) > 1 else "out/assets"):
        print(written)
