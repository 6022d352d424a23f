"""Points and lines (`vkrender.scene.strokes`) as the lecture's GL primitives: a frame-graph
pass after the technique's surfaces (forward: after its opaque draws, with the sky;
deferred: after the lighting), drawn into the technique's ``color``, ``linear`` and
``depth`` targets (`backdrop_targets`, kept) with a POINT_LIST and a LINE_LIST pipeline.

Rasterisation is Vulkan's: a point is a square ``point_size`` pixels wide centred on its
projected position (gl_PointSize; sizes other than 1 need the device's largePoints and
must lie in its pointSizeRange, checked before anything is made); a line is one pixel
wide (lineWidth 1), the pixels Vulkan's non-strict (Bresenham-like, diamond-exit) or
strict rule picks along the projected segment. Both are tested LESS_OR_EQUAL against the
surfaces' depth, read-only (strokes write no depth), and show their colour unlit: the
linear radiance and its display encode (`Display`), as the surfaces' passes write theirs.
The vertices are world-space, uploaded when the frame is prepared: a re-posed glTF scene
moves its surfaces, not its strokes. Prepared frames draw them; cube maps, planar mirrors'
reflected views and the path tracer do not.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..errors import OptionError
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.formats import FormatInfo
from ..gpu.graph import Resource, Use
from ..gpu.memory import Buffer, Image
from ..gpu.ownership import Owner
from ..gpu.pipelines import DescriptorSet, GraphicsPipeline, GraphicsState, VertexLayout
from ..gpu_scene.view import ViewBuffer
from ..scene.scene import Scene
from .backdrop import backdrop_framebuffer
from .display import Display

STROKE_DTYPE = np.dtype([("position", "<f4", 3), ("point_size", "<f4"), ("color", "<f4", 3)])


def _offset(name: str) -> int:
    fields = STROKE_DTYPE.fields
    assert fields is not None
    return int(fields[name][1])


STROKE_LAYOUT = VertexLayout(
    stride=STROKE_DTYPE.itemsize,
    attributes=(
        (0, vk.VK_FORMAT_R32G32B32_SFLOAT, _offset("position")),
        (1, vk.VK_FORMAT_R32_SFLOAT, _offset("point_size")),
        (2, vk.VK_FORMAT_R32G32B32_SFLOAT, _offset("color")),
    ),
)


def check_point_sizes(device: Device, scene: Scene) -> None:
    """OptionError naming the first PointSet whose size ``device`` cannot rasterise: any
    size but 1 needs largePoints, and every size must lie in pointSizeRange."""
    lo, hi = (float(v) for v in device.limits.pointSizeRange)
    large = device.features.get("largePoints", False)
    for k, points in enumerate(scene.points):
        size = points.point_size
        what = f"scene.points[{k}] ({points.name!r})" if points.name else f"scene.points[{k}]"
        if size != 1.0 and not large:
            raise OptionError(
                f"{what}: point_size {size:g} needs the feature largePoints, which "
                f"{device.info.name} lacks; use point_size=1"
            )
        if not lo <= size <= hi:
            raise OptionError(
                f"{what}: point_size {size:g} is outside {device.info.name}'s pointSizeRange "
                f"[{lo:g}, {hi:g}]; use a size in that range"
            )


def stroke_vertices(scene: Scene) -> tuple[np.ndarray, int]:
    """Every point's vertex then every line's (world space, `STROKE_DTYPE`), and how many
    of them are points."""
    sets = [*scene.points, *scene.lines]
    out = np.zeros(sum(s.vertex_count for s in sets), STROKE_DTYPE)
    at = 0
    for s in sets:
        part = out[at : at + s.vertex_count]
        part["position"] = s.world_positions()
        part["point_size"] = getattr(s, "point_size", 1.0)
        part["color"] = s.vertex_colors()
        at += s.vertex_count
    return out, sum(p.vertex_count for p in scene.points)


class StrokesPass(Owner):
    """Draws ``scene``'s points and lines into ``targets`` (the technique's ``color``,
    ``linear`` and ``depth``, display format ``output``; multisampled targets before the
    resolve have no ``color``), seen through ``view``. A frame-graph pass."""

    queue = "graphics"
    name = label = "strokes"

    def __init__(
        self,
        device: Device,
        targets: Mapping[str, Image],
        output: FormatInfo,
        scene: Scene,
        view: ViewBuffer,
        display: Display | None = None,
    ) -> None:
        check_point_sizes(device, scene)
        display = display or Display.of(output)
        vertices, self.point_vertices = stroke_vertices(scene)
        self.line_vertices = len(vertices) - self.point_vertices
        self.view = view
        self.vertices = self.own(
            Buffer.from_array(
                device, vertices, vk.VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, name="strokes"
            )
        )
        self.framebuffer = backdrop_framebuffer(self, device, targets, output)
        self.render_pass = self.framebuffer.render_pass
        n = targets["linear"].samples
        self.pipelines = {
            topology: self.own(self._pipeline(device, topology, n, display))
            for topology, count in (
                (vk.VK_PRIMITIVE_TOPOLOGY_POINT_LIST, self.point_vertices),
                (vk.VK_PRIMITIVE_TOPOLOGY_LINE_LIST, self.line_vertices),
            )
            if count
        }
        first = next(iter(self.pipelines.values()))
        self.descriptors = self.own(DescriptorSet(first.layout))
        self.descriptors.write_buffer("view", view.buffer)
        self.clear_values = self.render_pass.clear_values(None)

    def _pipeline(
        self, device: Device, topology: int, samples: int, display: Display
    ) -> GraphicsPipeline:
        state = GraphicsState(
            vertex=STROKE_LAYOUT,
            cull_back=False,
            depth_write=False,
            depth_compare=vk.VK_COMPARE_OP_LESS_OR_EQUAL,
            color_count=2,
            topology=topology,
            samples=samples,
            spec=display.spec(),
        )
        stages = ["strokes.vert", "strokes.frag"]
        return GraphicsPipeline(device, stages, self.render_pass.handle, state)

    def uses(self) -> Sequence[Use]:
        return [
            *self.framebuffer.uses(),
            Use(self.view.buffer, "uniform"),
            Use(self.vertices, "vertex"),
        ]

    def inputs(self) -> list[Resource]:
        """What the host writes: the vertex buffer."""
        return [self.vertices]

    def record(self, cmd: object) -> None:
        self.framebuffer.begin(cmd, self.clear_values)
        vk.vkCmdBindVertexBuffers(cmd, 0, 1, [self.vertices.buffer], [0])
        first = 0
        for topology, count in (
            (vk.VK_PRIMITIVE_TOPOLOGY_POINT_LIST, self.point_vertices),
            (vk.VK_PRIMITIVE_TOPOLOGY_LINE_LIST, self.line_vertices),
        ):
            if count:
                self.pipelines[topology].bind(cmd, self.descriptors)
                vk.vkCmdDraw(cmd, count, 1, first, 0)
            first += count
        vk.vkCmdEndRenderPass(cmd)


def strokes_pass(
    device: Device,
    targets: Mapping[str, Image],
    output: FormatInfo,
    scene: Scene,
    view: ViewBuffer,
    display: Display | None = None,
) -> StrokesPass | None:
    """The `StrokesPass` of ``scene``, None where it has no points or lines."""
    if not any(s.vertex_count for s in (*scene.points, *scene.lines)):
        return None
    return StrokesPass(device, targets, output, scene, view, display)
