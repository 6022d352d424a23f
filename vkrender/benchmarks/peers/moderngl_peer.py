"""A moderngl (OpenGL 4.5 core, llvmpipe via EGL) peer that draws vkrender scenes identically.

It exists to put vkrender's frame times next to another renderer's on the same CPU rasteriser
(SPEC §9), so it is meant to be the fastest *straightforward* OpenGL program of a workload:
the designs it keeps are the ones that measured fastest (BENCHMARKS.md, "The peer"), and it
uses none of vkrender's specialisations (lights and materials compiled into the shaders).
Same maths as vkrender: Lambert + the lecture's energy-normalised Blinn-Phong with Schlick
Fresnel at v·h, point lights falling off as 1/d², clamp, exact sRGB encode in the shader into
an RGBA8 texture. Same conventions: right-handed world, counter-clockwise front faces culled
at the back, depth test, and ``read()`` returns row 0 = top of the image. The benchmark runs
it in a process of its own (`vkrender.benchmarks.peers.process`), never beside a Vulkan device.

GL specifics: the projection is OpenGL's (NDC y up, depth −1..1) built from the camera's view,
field of view, near and far, so the frame comes out bottom row first and is flipped on read.
Instances sharing a mesh are one instanced draw; each instance's model matrix, normal matrix,
albedo (with its material's index) and (F0, shininess) are per-instance vertex attributes
(divisor 1) from a buffer of that mesh's instances, and reach the fragment stage as flat
varyings. Lights are a std140 UBO (position, radiance = colour × intensity).

Variants:

* ``forward``: one pass, every light per fragment; varyings: world position, normal, flat
  albedo, flat (F0, shininess).
* ``deferred``: a G-buffer pass (albedo RGBA8 with a = material index / 255; octahedral
  normal in RG16 unorm; depth 24-bit; varyings: normal and flat albedo + material index) and a
  full-screen fragment lighting pass that reconstructs the world position from depth with
  the inverse view-projection, reads (F0, shininess) from a std140 material table and writes
  the sRGB-encoded result.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from types import TracebackType
from typing import Any, cast

import numpy as np

from ...scene.camera import Camera
from ...scene.geometry import Mesh
from ...scene.lights import PointLight
from ...scene.materials import Color
from ...scene.scene import Scene
from ...scene.transforms import normal_matrix

INSTALL_HINT = (
    "the moderngl peer needs moderngl (`pip install .[bench]`) and OpenGL through "
    "EGL from the versioned libGL.so.1 and libEGL.so.1: on Debian install libgl1 "
    "libegl1 libegl-mesa0 libgl1-mesa-dri"
)
LIBGL, LIBEGL = "libGL.so.1", "libEGL.so.1"  # a fresh Debian 12 has no unversioned libGL.so
VARIANTS = ("forward", "deferred")
PASSES = {"forward": ("forward",), "deferred": ("gbuffer", "lighting")}
LECTURE_MODEL = "blinn_phong_normalized"  # Lambert + energy-normalised Blinn-Phong (SPEC §9)
MAX_MATERIALS = 256  # (F0, shininess) pairs: the index is stored in the albedo's 8-bit alpha

# One row per instance, read as per-instance vertex attributes in this order.
INSTANCE_DTYPE = np.dtype(
    [
        ("model", "<f4", 16),
        ("normal_matrix", "<f4", 9),
        ("albedo_material", "<f4", 4),
        ("f0_shininess", "<f4", 4),
    ]
)
INSTANCE_FORMATS = {
    "forward": (
        "16f 9f 4f 4f/i",
        ("in_model", "in_normal_matrix", "in_albedo_material", "in_f0_shininess"),
    ),
    "gbuffer": ("16f 9f 4f 4x4/i", ("in_model", "in_normal_matrix", "in_albedo_material")),
}

VERTEX_INPUTS = """
#version 450 core
layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in mat4 in_model;            // per instance: object -> world
layout(location = 6) in mat3 in_normal_matrix;    // per instance: (M^T)^-1 of the upper 3x3
layout(location = 9) in vec4 in_albedo_material;  // per instance: rgb k_d, w material index
uniform mat4 u_view_proj;                         // OpenGL clip space: y up, depth -1..1
"""

FORWARD_VERTEX = (
    VERTEX_INPUTS
    + """
layout(location = 10) in vec4 in_f0_shininess;    // per instance: rgb F0, w shininess
out vec3 v_world;
out vec3 v_normal;
flat out vec3 v_albedo;
flat out vec4 v_f0_shininess;

void main() {
    vec4 world = in_model * vec4(in_position, 1.0);
    v_world = world.xyz;
    v_normal = in_normal_matrix * in_normal;
    v_albedo = in_albedo_material.rgb;
    v_f0_shininess = in_f0_shininess;
    gl_Position = u_view_proj * world;
}
"""
)

GBUFFER_VERTEX = (
    VERTEX_INPUTS
    + """
out vec3 v_normal;
flat out vec4 v_albedo_material;

void main() {
    v_normal = in_normal_matrix * in_normal;
    v_albedo_material = in_albedo_material;
    gl_Position = u_view_proj * (in_model * vec4(in_position, 1.0));
}
"""
)

SHADING_GLSL = """
const float PI = 3.14159265358979323846;

layout(std140, binding = 0) uniform Lights {
    vec4 light_position[LIGHT_SLOTS];   // xyz world position
    vec4 light_radiance[LIGHT_SLOTS];   // rgb L_i = colour * intensity
};
uniform vec3 u_eye;
uniform vec3 u_ambient;

// L = k_d ambient + sum_i (k_d/pi + F k_n (n.h)^s) max(n.l, 0) pi L_i / d^2. Fragment
// threads flush denormals, so pow's underflow below 2^-126 costs nothing here.
vec3 shade(vec3 x, vec3 n, vec3 kd, vec3 f0, float s) {
    vec3 v = normalize(u_eye - x);
    float kn = (s + 2.0) * (s + 4.0) / (8.0 * PI * (exp2(-0.5 * s) + s));
    vec3 diffuse = kd / PI;
    vec3 radiance = kd * u_ambient;
    for (int i = 0; i < NUM_LIGHTS; ++i) {
        vec3 to_light = light_position[i].xyz - x;
        float d2 = dot(to_light, to_light);
        vec3 l = to_light * inversesqrt(d2);
        float nl = max(dot(n, l), 0.0);
        vec3 h = l + v;
        float h2 = dot(h, h);
        h = h2 > 1e-12 ? h * inversesqrt(h2) : vec3(0.0);
        float nh = clamp(dot(n, h), 0.0, 1.0);
        float m = 1.0 - clamp(dot(v, h), 0.0, 1.0);
        float m2 = m * m;
        vec3 fresnel = f0 + (1.0 - f0) * (m2 * m2 * m);
        vec3 brdf = diffuse + kn * fresnel * pow(nh, s);
        radiance += brdf * (nl * PI / d2) * light_radiance[i].rgb;
    }
    return radiance;
}

// Exact IEC 61966-2-1 encode of a radiance clamped to [0, 1].
vec3 encode_srgb(vec3 radiance) {
    vec3 c = clamp(radiance, 0.0, 1.0);
    vec3 hi = 1.055 * pow(max(c, vec3(0.0031308)), vec3(1.0 / 2.4)) - 0.055;
    return mix(hi, 12.92 * c, lessThanEqual(c, vec3(0.0031308)));
}
"""

OCTAHEDRAL_GLSL = """
vec2 sign_not_zero(vec2 p) {
    return vec2(p.x >= 0.0 ? 1.0 : -1.0, p.y >= 0.0 ? 1.0 : -1.0);
}

// Any non-zero direction -> a point of [-1, 1]^2 (the octahedral map); no need to normalise.
vec2 oct_encode(vec3 n) {
    vec2 p = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    return n.z >= 0.0 ? p : (1.0 - abs(p.yx)) * sign_not_zero(p);
}

vec3 oct_decode(vec2 e) {
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    if (n.z < 0.0) n.xy = (1.0 - abs(n.yx)) * sign_not_zero(n.xy);
    return normalize(n);
}
"""

FORWARD_FRAGMENT = """
#version 450 core
{defines}
{shading}
in vec3 v_world;
in vec3 v_normal;
flat in vec3 v_albedo;
flat in vec4 v_f0_shininess;
layout(location = 0) out vec4 out_color;

void main() {{
    vec3 radiance = shade(v_world, normalize(v_normal), v_albedo, v_f0_shininess.rgb,
                          v_f0_shininess.w);
    out_color = vec4(encode_srgb(radiance), 1.0);
}}
"""

GBUFFER_FRAGMENT = """
#version 450 core
{octahedral}
in vec3 v_normal;
flat in vec4 v_albedo_material;
layout(location = 0) out vec4 out_albedo;   // RGBA8: rgb k_d, a material index / 255
layout(location = 1) out vec2 out_normal;   // RG16 (unorm): octahedral world normal

void main() {{
    out_albedo = vec4(v_albedo_material.rgb, v_albedo_material.w * (1.0 / 255.0));
    out_normal = oct_encode(v_normal) * 0.5 + 0.5;
}}
"""

FULLSCREEN_VERTEX = """
#version 450 core
void main() {
    vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
"""

LIGHTING_FRAGMENT = """
#version 450 core
{defines}
{shading}
{octahedral}
layout(binding = 0) uniform sampler2D g_albedo;
layout(binding = 1) uniform sampler2D g_normal;
layout(binding = 2) uniform sampler2D g_depth;
layout(std140, binding = 1) uniform Materials {{
    vec4 material_f0_shininess[NUM_MATERIALS];   // rgb F0, w shininess
}};
uniform mat4 u_inv_view_proj;   // OpenGL NDC -> world
uniform vec2 u_inv_size;        // 1 / (width, height)
uniform vec3 u_background;      // already sRGB-encoded
layout(location = 0) out vec4 out_color;

void main() {{
    ivec2 p = ivec2(gl_FragCoord.xy);
    float depth = texelFetch(g_depth, p, 0).r;
    if (depth >= 1.0) {{
        out_color = vec4(u_background, 1.0);
        return;
    }}
    vec4 ndc = vec4(gl_FragCoord.xy * u_inv_size * 2.0 - 1.0, depth * 2.0 - 1.0, 1.0);
    vec4 world = u_inv_view_proj * ndc;
    vec4 albedo_material = texelFetch(g_albedo, p, 0);
    vec4 spec = material_f0_shininess[int(albedo_material.a * 255.0 + 0.5)];
    vec3 n = oct_decode(texelFetch(g_normal, p, 0).xy * 2.0 - 1.0);
    vec3 radiance = shade(world.xyz / world.w, n, albedo_material.rgb, spec.rgb, spec.w);
    out_color = vec4(encode_srgb(radiance), 1.0);
}}
"""


def _gl_projection(camera: Camera, aspect: float) -> np.ndarray:
    """OpenGL perspective (view → clip, NDC y up, depth −1..1) with the camera's fov, near, far."""
    f = 1.0 / math.tan(math.radians(camera.fov_y_deg) / 2.0)
    n, fa = camera.near, camera.far
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (fa + n) / (n - fa)
    m[2, 3] = 2.0 * fa * n / (n - fa)
    m[3, 2] = -1.0
    return m


def _mat_bytes(m: np.ndarray) -> bytes:
    """A column-vector 4×4 matrix as the column-major float32 bytes GLSL reads."""
    return np.ascontiguousarray(np.asarray(m, dtype=np.float64).T, dtype=np.float32).tobytes()


def _linear_to_srgb(c: float) -> float:
    """Exact sRGB encode of one channel clamped to [0, 1] (for the clear colour)."""
    c = min(max(c, 0.0), 1.0)
    return 12.92 * c if c <= 0.0031308 else 1.055 * c ** (1.0 / 2.4) - 0.055


def create_context() -> Any:
    """A standalone OpenGL 4.5 core context on EGL, loading the versioned GL and EGL sonames."""
    try:
        import moderngl
    except ImportError as exc:
        raise RuntimeError(f"moderngl is not installed: {INSTALL_HINT}") from exc
    try:
        # moderngl's stub annotates each **settings value as dict[str, Any]; glcontext takes
        # these as strings.
        settings: dict[str, Any] = {"backend": "egl", "libgl": LIBGL, "libegl": LIBEGL}
        return moderngl.create_context(standalone=True, require=450, **settings)
    except Exception as exc:  # moderngl raises bare Exception subclasses from glcontext
        raise RuntimeError(
            f"could not create an OpenGL 4.5 context through EGL ({exc}): {INSTALL_HINT}"
        ) from exc


class ModernGLPeer:
    """The scene and camera on an OpenGL 4.5 llvmpipe context, renderable as forward or deferred.

    ``front_to_back`` sorts the instances of each mesh nearest first and draws the mesh groups
    with the most instances first (so the ground, one large quad, comes last and loses its
    hidden fragments to the depth test); off by default, keeping vkrender's order (the
    scene's, grouped by mesh). Either order gives the same image.
    """

    def __init__(
        self, scene: Scene, camera: Camera, width: int, height: int, *, front_to_back: bool = False
    ) -> None:
        if int(width) != width or int(height) != height or width < 1 or height < 1:
            raise ValueError(f"width and height must be positive integers, got {width}×{height}")
        self.width, self.height = int(width), int(height)
        self.ctx = create_context()
        import moderngl

        self._moderngl = moderngl
        self._objects: list[Any] = []
        try:
            self._build(scene, camera, front_to_back)
        except BaseException:
            self.close()
            raise

    def _keep(self, obj: Any) -> Any:
        """Remember a GL object so that close() releases it."""
        self._objects.append(obj)
        return obj

    @staticmethod
    def _check(scene: Scene) -> None:
        """Reject what this peer does not draw: other lights, other BRDFs, empty scenes."""
        for light in scene.lights:
            if not isinstance(light, PointLight) or light.range is not None:
                raise ValueError(
                    f"the moderngl peer draws unbounded point lights only, got {light!r}"
                )
        if not scene.instances:
            raise ValueError("the scene has no instances to draw")
        for inst in scene.instances:
            model = getattr(inst.material, "model", LECTURE_MODEL)
            if model != LECTURE_MODEL:
                raise ValueError(
                    f"the moderngl peer draws the {LECTURE_MODEL!r} BRDF only; "
                    f"material {inst.material.name!r} uses {model!r}"
                )

    # The benchmark's peer must not be cleverer than the OpenGL program a user would write.
    # Long on purpose: that program's set-up, read top to bottom as one piece.
    def _build(self, scene: Scene, camera: Camera, front_to_back: bool) -> None:
        """Upload meshes, instances, lights and materials; compile programs; make targets."""
        self._check(scene)
        mgl, ctx = self._moderngl, self.ctx
        w, h = self.width, self.height
        lights = [light for light in scene.lights if isinstance(light, PointLight)]  # all (_check)
        view = camera.view()
        self._view_proj = _gl_projection(camera, w / h) @ view
        eye = np.asarray(camera.eye, dtype=np.float64)

        groups: dict[int, tuple[Mesh, list[int]]] = {}
        for index, inst in enumerate(scene.instances):
            groups.setdefault(id(inst.mesh), (inst.mesh, []))[1].append(index)
        ordered = list(groups.values())
        if front_to_back:

            def distance(i: int) -> float:
                return float(np.linalg.norm(scene.instances[i].transform[:3, 3] - eye))

            for _, members in ordered:
                members.sort(key=distance)
            ordered.sort(key=lambda g: len(g[1]), reverse=True)

        defines = self._defines(len(lights))
        forward = self._keep(
            ctx.program(
                vertex_shader=FORWARD_VERTEX,
                fragment_shader=FORWARD_FRAGMENT.format(defines=defines, shading=SHADING_GLSL),
            )
        )
        gbuffer = self._keep(
            ctx.program(
                vertex_shader=GBUFFER_VERTEX,
                fragment_shader=GBUFFER_FRAGMENT.format(octahedral=OCTAHEDRAL_GLSL),
            )
        )
        self._programs = {"forward": forward, "gbuffer": gbuffer}

        materials: dict[tuple[float, float, float, float], int] = {}  # (F0, shininess) -> index
        self._draws: list[tuple[dict[str, Any], int]] = []
        for mesh, members in ordered:
            vertices = np.hstack([mesh.positions, mesh.normals]).astype(np.float32)
            vbo = self._keep(ctx.buffer(vertices.tobytes()))
            ibo = self._keep(ctx.buffer(mesh.indices.astype(np.uint32).tobytes()))
            rows = np.zeros(len(members), dtype=INSTANCE_DTYPE)
            for row, i in zip(rows, members, strict=True):
                inst = scene.instances[i]
                mat = inst.material
                key = (*cast(Color, mat.f0), float(mat.shininess))  # f0: RGB after __post_init__
                row["model"] = inst.transform.T.ravel()
                row["normal_matrix"] = normal_matrix(inst.transform).T.ravel()
                row["albedo_material"] = (*mat.albedo, materials.setdefault(key, len(materials)))
                row["f0_shininess"] = key
            per_instance = self._keep(ctx.buffer(rows.tobytes()))
            vaos = {}
            for name, prog in self._programs.items():
                fmt, attributes = INSTANCE_FORMATS[name]
                vaos[name] = self._keep(
                    ctx.vertex_array(
                        prog,
                        [
                            (vbo, "3f 3f", "in_position", "in_normal"),
                            (per_instance, fmt, *attributes),
                        ],
                        index_buffer=ibo,
                        index_element_size=4,
                    )
                )
            self._draws.append((vaos, len(members)))
        if len(materials) > MAX_MATERIALS:
            raise ValueError(
                f"the deferred G-buffer indexes at most {MAX_MATERIALS} distinct "
                f"(F0, shininess) pairs, the scene has {len(materials)}"
            )

        slots = max(1, len(lights))
        light_data = np.zeros((2, slots, 4), dtype=np.float32)
        for i, light in enumerate(lights):
            light_data[0, i, :3] = light.position
            light_data[1, i, :3] = light.radiance
        self._lights = self._keep(ctx.buffer(light_data.tobytes()))
        table = np.zeros((len(materials), 4), dtype=np.float32)
        for key, k in materials.items():
            table[k] = key
        self._materials = self._keep(ctx.buffer(table.tobytes()))

        lighting = self._keep(
            ctx.program(
                vertex_shader=FULLSCREEN_VERTEX,
                fragment_shader=LIGHTING_FRAGMENT.format(
                    defines=defines + f"#define NUM_MATERIALS {len(table)}\n",
                    shading=SHADING_GLSL,
                    octahedral=OCTAHEDRAL_GLSL,
                ),
            )
        )
        self._fullscreen = self._keep(ctx.vertex_array(lighting, []))

        for prog in (forward, gbuffer):
            prog["u_view_proj"].write(_mat_bytes(self._view_proj))
        for prog in (forward, lighting):
            prog["u_eye"].value = tuple(float(c) for c in eye)
            prog["u_ambient"].value = tuple(float(c) for c in scene.ambient)
        lighting["u_inv_view_proj"].write(_mat_bytes(np.linalg.inv(self._view_proj)))
        lighting["u_inv_size"].value = (1.0 / w, 1.0 / h)
        self._background = tuple(_linear_to_srgb(c) for c in scene.background)
        lighting["u_background"].value = self._background

        self._color = self._keep(ctx.texture((w, h), 4, dtype="f1"))
        self._depth_rb = self._keep(ctx.depth_renderbuffer((w, h)))
        self._forward_fbo = self._keep(ctx.framebuffer([self._color], self._depth_rb))
        self._albedo = self._keep(ctx.texture((w, h), 4, dtype="f1"))
        # RG16 unorm: llvmpipe clamps what a shader writes to an SNORM target at 0.
        self._normal = self._keep(ctx.texture((w, h), 2, dtype="nu2"))
        self._depth = self._keep(ctx.depth_texture((w, h)))
        self._depth.compare_func = ""
        for tex in (self._albedo, self._normal, self._depth):
            tex.filter = (mgl.NEAREST, mgl.NEAREST)
        self._gbuffer_fbo = self._keep(ctx.framebuffer([self._albedo, self._normal], self._depth))
        self._lighting_fbo = self._keep(ctx.framebuffer([self._color]))

        self._raw = np.empty((h, w, 4), dtype=np.uint8)
        self._frame = np.empty((h, w, 4), dtype=np.uint8)
        self._queries = {
            name: self._keep(ctx.query(time=True)) for name in ("forward", "gbuffer", "lighting")
        }
        self._marks: list[tuple[str, float]] = []
        ctx.front_face = "ccw"
        ctx.cull_face = "back"

    @staticmethod
    def _defines(light_count: int) -> str:
        return f"#define NUM_LIGHTS {light_count}\n#define LIGHT_SLOTS {max(1, light_count)}\n"

    def _draw_scene(self, program: str) -> None:
        """Every mesh group as one instanced draw with ``program`` ("forward" or "gbuffer")."""
        self.ctx.enable(self._moderngl.DEPTH_TEST | self._moderngl.CULL_FACE)
        for vaos, count in self._draws:
            vaos[program].render(self._moderngl.TRIANGLES, instances=count)

    def _pass(self, name: str, draw: Callable[[], None], timed: bool) -> None:
        """Run one pass; when timed, inside a GL timer query and followed by ctx.finish().

        The finish costs nothing measurable here (llvmpipe waits for the G-buffer before the
        lighting pass samples it anyway) and gives each pass a host wall time.
        """
        if not timed:
            draw()
            return
        with self._queries[name]:
            draw()
        self.ctx.finish()
        self._marks.append((name, time.perf_counter()))

    def _forward(self, timed: bool) -> None:
        self._forward_fbo.use()
        self._forward_fbo.clear(*self._background, 1.0, depth=1.0)
        self._lights.bind_to_uniform_block(0)
        self._pass("forward", lambda: self._draw_scene("forward"), timed)

    def _deferred(self, timed: bool) -> None:
        mgl, ctx = self._moderngl, self.ctx
        self._gbuffer_fbo.use()
        self._gbuffer_fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        self._pass("gbuffer", lambda: self._draw_scene("gbuffer"), timed)
        self._lighting_fbo.use()
        ctx.disable(mgl.DEPTH_TEST | mgl.CULL_FACE)
        self._lights.bind_to_uniform_block(0)
        self._materials.bind_to_uniform_block(1)
        self._albedo.use(0)
        self._normal.use(1)
        self._depth.use(2)
        self._pass("lighting", lambda: self._fullscreen.render(mgl.TRIANGLES, vertices=3), timed)

    def forward(self) -> None:
        """Render one frame in one pass, all lights per fragment (no wait for completion)."""
        self._forward(False)

    def deferred(self) -> None:
        """Render one frame as G-buffer pass + full-screen lighting pass (no wait)."""
        self._deferred(False)

    def _read_into(self) -> np.ndarray:
        """Read the colour texture into the preallocated frame, flipped to row 0 = top."""
        self._color.read_into(self._raw)
        np.copyto(self._frame, self._raw[::-1])
        return self._frame

    def read(self) -> np.ndarray:
        """The last frame as a new (H, W, 4) uint8 sRGB array, row 0 = top of the image."""
        return self._read_into().copy()

    def frame_timer(self, name: str, readback: bool = False) -> Callable[[], dict[str, Any]]:
        """A function that renders one timed frame of variant ``name`` and returns its sample.

        A frame is timed on the host from its first GL call to ``ctx.finish()``, plus the read
        into a preallocated top-row-first numpy array when ``readback``. Per pass it records the
        host wall time (a finish closes each pass) and the GL timer query; llvmpipe takes those
        timestamps in its rasteriser threads, so they leave out vertex shading and binning,
        which run on the calling thread.
        """
        if name not in VARIANTS:
            raise ValueError(f"unknown variant {name!r}; choose one of {', '.join(VARIANTS)}")
        render = self._forward if name == "forward" else self._deferred

        def frame() -> dict[str, Any]:
            self._marks.clear()
            start = time.perf_counter()
            render(True)
            rendered = time.perf_counter()
            if readback:
                self._read_into()
            self.ctx.finish()
            end = time.perf_counter()
            pass_wall, previous = {}, start
            for p, mark in self._marks:
                pass_wall[p] = (mark - previous) * 1e3
                previous = mark
            return {
                "wall": (end - start) * 1e3,
                "read": (end - rendered) * 1e3,
                "pass_wall": pass_wall,
                "pass_gl": {p: self._queries[p].elapsed / 1e6 for p in PASSES[name]},
            }

        return frame

    def close(self) -> None:
        """Release every GL object and the context; safe to call twice."""
        for obj in reversed(self._objects):
            release = getattr(obj, "release", None)
            if release is not None:
                release()
        self._objects.clear()
        ctx = getattr(self, "ctx", None)
        if ctx is not None:
            ctx.release()
            self.ctx = None

    def __enter__(self) -> ModernGLPeer:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
