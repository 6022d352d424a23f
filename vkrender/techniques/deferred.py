"""Deferred shading (SPEC §6): a G-buffer render pass, then a lighting pass over it.

G-buffer layout (chosen for precision per byte, 10 bytes a pixel with depth):

| attachment | format      | holds                                                        |
|------------|-------------|--------------------------------------------------------------|
| albedo     | RGBA8_UNORM | linear k_d (±1/510; an sRGB attachment costs ~8 ms a frame)   |
| normal     | RG16_SNORM  | world-space normal, octahedral (≈3e-5 per component)          |
| instance   | R16_UINT    | instance index: the exact material comes from the instance SSBO |
| depth      | D32_SFLOAT  | depth; position = inverse view-projection of (pixel, depth)   |

Scenes with roughness-metallic, emissive or occlusion maps add material targets, only those
their maps need (`GBUFFER_TARGETS`; the output locations of the others are left without
attachment):

| attachment         | format        | holds                                                  |
|--------------------|---------------|--------------------------------------------------------|
| roughness_metallic | RG16_UNORM    | roughness, metallic × the map's G, B (±1/131070)        |
| emissive           | RGBA16F       | the emissive map's radiance (half float, 2⁻¹¹ relative) |
| occlusion          | R8_UNORM      | the indirect light's factor 1 + s (ao − 1) (±1/510)     |

The occlusion factor is stored as it is applied (strength included), in 8 bits like the
albedo the ambient term multiplies it with: one byte a pixel, in scenes with occlusion maps
only. Cut-out fragments (``Material.alpha_cutoff``) are discarded by the G-buffer pass, so
the lighting sees what is behind them.

Scenes without them keep the three targets above, their pipelines and their cost.

Lighting shades each pixel with the same light terms as the forward pass, in one of two
passes (both read the G-buffer through ``glsl/lib/gbuffer_read.glsl``):

- every light for every pixel (``culling="none"``, or a scene whose lights have no range,
  so nothing can be culled): a full-screen triangle (``glsl/deferred_light.frag``) drawn at
  depth 1 and tested GREATER against the G-buffer's depth, bound read-only, so the sky is
  never shaded and keeps the render pass's clear to the background. On spheres-1080p this
  measured 24 ms without lights against 39 for the compute pass with its tile list, and
  56 against 75 with 32 lights (BENCHMARKS.md);
- ``culling="tiled"`` with ranged lights: ``glsl/deferred_tiles.comp`` lists the 32×8
  tiles whose depth shows a surface, the outputs are cleared to the background, and
  ``glsl/deferred_light.comp`` runs one workgroup per listed tile (indirect dispatch),
  culling the lights against the tile's depth-bounded frustum into shared memory first, so
  that cost follows the lights that reach a tile.

The number of lights evaluated per pixel is written too (``frame.gbuffer["light_count"]``,
a debug heat map).

Transparent materials (opacity < 1) are left out of the G-buffer and drawn after the
lighting, the usual way: forward's transparent pipeline (`forward.TransparentDraws`) draws
them back to front, blended "over" in linear space into the lit linear target and
depth-tested read-only against the G-buffer's depth, then the display colour is encoded
from the linear target once (forward_encode.frag).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import FormatError
from ..glsl_constants import glsl_ids
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.formats import FormatInfo, format_name
from ..gpu.graph import Pass, Resource, Use, layout_of
from ..gpu.memory import Buffer, Image
from ..gpu.passes import ClearPass, ComputePass, FillPass, FullscreenPass
from ..gpu.pipelines import (
    ComputePipeline,
    DescriptorSet,
    GraphicsPipeline,
    GraphicsState,
    PipelineCache,
)
from ..gpu.renderpass import Attachment, Framebuffer, RenderPass
from ..gpu.samplers import Sampler
from ..gpu_scene.material_maps import (
    EMISSIVE_MAP,
    MAP_FEATURES,
    NORMAL_MAP,
    OCCLUSION_MAP,
    ROUGHNESS_METALLIC_MAP,
    textured_stages,
)
from ..gpu_scene.prepared import PreparedScene
from ..gpu_scene.scene_buffers import (
    LIGHT_FEATURE_RANGE,
    VERTEX_LAYOUT_WITH_ALBEDO,
    textured_vertex_layout,
)
from ..gpu_scene.view import ViewBuffer
from ..options import CULLING_MODES, check_choice
from .ambient_occlusion import AmbientOcclusionBinding, AmbientOcclusionPass
from .display import Display
from .forward import DisplayEncode, TransparentDraws, forward_pipeline
from .scene_pass import ScenePass, TransparentPass, bind_scene, scene_inputs, scene_resources

_TILE = glsl_ids("lib/deferred.glsl", "TILE_")
TILE_W, TILE_H = _TILE["width"], _TILE["height"]  # lighting tiles are TILE_W × TILE_H pixels
TILE_GROUP = glsl_ids("lib/deferred.glsl", "TILES_")["per_group"]  # tiles a listing group


@dataclass(frozen=True)
class GBufferTarget:
    """One colour target of the G-buffer: its attachment (the G-buffer fragment shaders'
    output location is its place in `GBUFFER_TARGETS`), the sampler through which the
    lighting passes read it (glsl/lib/gbuffer_read.glsl) and the material maps that need
    it (0: every scene has it)."""

    attachment: Attachment
    sampler: str
    maps: int = 0


GBUFFER_TARGETS = (
    GBufferTarget(Attachment("albedo", vk.VK_FORMAT_R8G8B8A8_UNORM, then="sample"), "g_albedo"),
    GBufferTarget(Attachment("normal", vk.VK_FORMAT_R16G16_SNORM, then="sample"), "g_normal"),
    GBufferTarget(Attachment("instance", vk.VK_FORMAT_R16_UINT, then="sample"), "g_instance"),
    GBufferTarget(
        Attachment("roughness_metallic", vk.VK_FORMAT_R16G16_UNORM, then="sample"),
        "g_roughness_metallic",
        ROUGHNESS_METALLIC_MAP,
    ),
    GBufferTarget(
        Attachment("emissive", vk.VK_FORMAT_R16G16B16A16_SFLOAT, then="sample"),
        "g_emissive",
        EMISSIVE_MAP,
    ),
    GBufferTarget(
        Attachment("occlusion", vk.VK_FORMAT_R8_UNORM, then="sample"),
        "g_occlusion",
        OCCLUSION_MAP,
    ),
)
GBUFFER = tuple(t.attachment for t in GBUFFER_TARGETS if not t.maps)  # every scene's
# Maps with targets of their own.
MATERIAL_TARGET_MAPS = ROUGHNESS_METALLIC_MAP | EMISSIVE_MAP | OCCLUSION_MAP


def gbuffer_colors(mask: int) -> list[Attachment | None]:
    """The G-buffer's colour attachments, in output-location order, for a scene using the
    material maps ``mask``: the three of every scene, and with roughness-metallic, emissive
    or occlusion maps one location per target of `GBUFFER_TARGETS`, ``None`` (no
    attachment) where the scene lacks the maps."""
    if not mask & MATERIAL_TARGET_MAPS:
        return list(GBUFFER)
    return [t.attachment if not t.maps or mask & t.maps else None for t in GBUFFER_TARGETS]


DEPTH = Attachment("depth", vk.VK_FORMAT_D32_SFLOAT, clear=1.0, then="sample")
# The full-screen lighting pass tests against the G-buffer's depth without writing it.
DEPTH_TESTED = Attachment(
    "depth", vk.VK_FORMAT_D32_SFLOAT, clear=1.0, then="sample", load="keep", read_only=True
)
LINEAR_FORMAT = vk.VK_FORMAT_R32G32B32A32_SFLOAT
LIGHT_COUNT_FORMAT = vk.VK_FORMAT_R16_UINT
MAX_INSTANCES = 65535  # R16_UINT instance ids


def culling_mode(name: str) -> int:
    """1 for tiled light culling, 0 for none; a ValueError for another name."""
    check_choice(name, CULLING_MODES, "light culling")
    return int(name == "tiled")


class DeferredBinding:
    """One scene seen from one view in the deferred pass: descriptor sets and the
    frame-graph passes (G-buffer, tile list, background, lighting; with transparent
    materials their draws and the display encode after)."""

    def __init__(
        self,
        pass_: DeferredPass,
        buffers: PreparedScene,
        view: ViewBuffer,
        culling: str,
        extras: bool,
        ao: AmbientOcclusionPass | None = None,
    ) -> None:
        if buffers.instance_count > MAX_INSTANCES:
            raise ValueError(
                f"deferred shading stores instance ids in 16 bits: at most "
                f"{MAX_INSTANCES} instances, the scene has {buffers.instance_count}"
            )
        self.pass_ = pass_
        self.buffers = buffers
        self.view = view
        self.culling = culling
        # Transparent draws blend into the lit linear target: the lighting writes it.
        self.extras = extras or buffers.transparent
        # Culling per tile pays only when some light has a range (the others reach everywhere).
        self.cull = culling == "tiled" and bool(
            int(buffers.features["LIGHT_FEATURES"]) & LIGHT_FEATURE_RANGE
        )
        self._pipelines: PipelineCache = pass_.tiled_lighting if self.cull else pass_.lighting
        # WRITE_EXTRAS: also write linear radiance and light counts (when they are read back).
        # The lighting pass reads maps only through the G-buffer: MATERIAL_MAPS and
        # ALPHA_MASK are not its, GBUFFER_MAPS (which material targets the G-buffer has) is.
        mask = buffers.maps.mask if buffers.maps is not None else 0
        features = {k: v for k, v in buffers.features.items() if k not in MAP_FEATURES}
        if mask & MATERIAL_TARGET_MAPS:
            features["GBUFFER_MAPS"] = mask & MATERIAL_TARGET_MAPS
        if self.cull:  # the fragment pass has a stage file of its own for the extras
            features["WRITE_EXTRAS"] = int(self.extras)
        # Screen-space AO between the G-buffer and the lighting (passes/ambient_occlusion.py).
        self._ao_pass = ao
        self.ao: AmbientOcclusionBinding | None = None
        if ao is not None:
            features["AO"] = ao.options.lighting_mode
        self._key = PipelineCache.key("extras" if self.extras else "color", features)
        self._sets: list[DescriptorSet] = []
        self.lighting: ComputePipeline | GraphicsPipeline | None = None
        self.transparent: TransparentDraws | None = None
        # Texture maps: the textured G-buffer pipeline of the scene's maps, and the G-buffer
        # with the material targets those maps need.
        self.gbuffer_pipeline = pass_.gbuffer_pipeline
        self.framebuffer = pass_.gbuffer(mask)
        self._gbuffer_key: tuple | None = None
        if buffers.maps is not None:
            map_features = {k: v for k, v in buffers.features.items() if k in MAP_FEATURES}
            self._gbuffer_key = PipelineCache.key("textured", map_features)
            self.gbuffer_pipeline = pass_.gbuffer_textured.acquire(self._gbuffer_key)
        try:
            self._bind()
        except BaseException:
            self.close()
            raise

    def material_outputs(self) -> list[Image]:
        """The material targets this scene's G-buffer has (roughness_metallic, emissive,
        occlusion: those its maps need), for a full readback."""
        images = self.framebuffer.images
        return [
            images[t.attachment.name]
            for t in GBUFFER_TARGETS
            if t.maps and t.attachment.name in images
        ]

    def _bind(self) -> None:
        pass_, buffers = self.pass_, self.buffers
        lighting = self.lighting = self._pipelines.acquire(self._key)
        self.gbuffer_set = self._set(self.gbuffer_pipeline)
        bind_scene(self.gbuffer_set, buffers, self.view)
        self.map_sets = (
            buffers.maps.descriptor_sets(self.gbuffer_pipeline.layout)
            if buffers.maps is not None
            else []
        )
        self._sets += self.map_sets
        self.light_set = self._set(lighting)
        bind_scene(self.light_set, buffers, self.view)
        images = self.framebuffer.images
        smp = pass_.sampler.handle
        if self._ao_pass is not None:
            self.ao = self._ao_pass.bind(self.view, images["depth"], images["normal"])
        # Without AO the AO binding holds the albedo too, never read (AO compiled out).
        ao_image = self.ao.image if self.ao is not None else images["albedo"]
        self.light_set.write_image("g_ao", ao_image.view, layout_of("sampled", ao_image), smp)
        for target in (*GBUFFER_TARGETS, GBufferTarget(DEPTH, "g_depth")):
            # A target the scene lacks: its binding holds the albedo, never read.
            img = images.get(target.attachment.name, images["albedo"])
            self.light_set.write_image(target.sampler, img.view, layout_of("sampled", img), smp)
        after = self._transparent_passes() if buffers.transparent else []
        ao_passes = self.ao.passes() if self.ao is not None else []
        if not self.cull:
            self._graph_passes: list[Pass] = [
                self._gbuffer_pass(),
                *ao_passes,
                self._fullscreen_lighting(),
                *after,
            ]
            return
        self.light_set.write_buffer("tile_list", pass_.tile_list)
        self.tiles_set = self._set(pass_.tiles_pipeline)
        self.tiles_set.write_buffer("view", self.view.buffer)
        self.tiles_set.write_buffer("tile_list", pass_.tile_list)
        self.tiles_set.write_image(
            "g_depth", images["depth"].view, layout_of("sampled", images["depth"]), smp
        )
        for img in pass_.storage_outputs():
            self.light_set.write_image(f"out_{img.name}", img.view, layout_of("storage_write", img))
        assert isinstance(lighting, ComputePipeline)
        self._graph_passes = [
            self._gbuffer_pass(),
            *ao_passes,
            *self._tiled_lighting(lighting),
            *after,
        ]

    def _transparent_passes(self) -> list[Pass]:
        """After the lighting: the transparent instances drawn over the lit linear target
        (depth-tested read-only against the G-buffer's), then the display encode."""
        p = self.pass_
        self.transparent = TransparentDraws(
            p.device,
            p.transparent_pipelines,
            self.buffers,
            self.view,
            p.encode_pass(),
            p.linear,
            label="transparent",
        )
        pipeline, scene_set, map_sets = self.transparent.draws()
        draw = TransparentPass(
            "transparent",
            p.transparent_framebuffer(self.framebuffer),
            pipeline,
            scene_set,
            self.buffers,
            self.view,
            map_sets=map_sets,
        )
        assert self.transparent.encode is not None  # deferred is never multisampled
        return [draw, self.transparent.encode]

    def _set(self, pipeline: GraphicsPipeline | ComputePipeline) -> DescriptorSet:
        ds = DescriptorSet(pipeline.layout)
        self._sets.append(ds)
        return ds

    def _gbuffer_pass(self) -> ScenePass:
        return ScenePass(
            "gbuffer",
            self.framebuffer,
            self.gbuffer_pipeline,
            self.gbuffer_set,
            self.buffers,
            self.view,
            map_sets=self.map_sets,
        )

    def _gbuffer_reads(self) -> list[Use]:
        """The lighting pass's reads: the G-buffer, its depth, the AO image when on, the
        scene's and view's buffers."""
        fb = self.framebuffer
        return [
            *(
                Use(fb.images[a.name], "sampled", format=a.format)
                for a in fb.render_pass.attachments
            ),
            *([Use(self.ao.image, "sampled")] if self.ao is not None else []),
            *scene_resources(self.buffers, self.view).values(),
        ]

    def _fullscreen_lighting(self) -> FullscreenPass:
        assert isinstance(self.lighting, GraphicsPipeline)
        clears = self.pass_.display.clears(self.buffers.scene.background)
        return FullscreenPass(
            "lighting",
            self.pass_.light_framebuffers[self.extras],
            self.lighting,
            self.light_set,
            self._gbuffer_reads(),
            clears={**clears, "light_count": (0.0, 0.0, 0.0, 0.0)},
        )

    def _tiled_lighting(self, lighting: ComputePipeline) -> list[Pass]:
        pass_, b = self.pass_, self.buffers
        depth = pass_.framebuffer.images[DEPTH.name]
        written = pass_.storage_outputs() if self.extras else pass_.storage_outputs()[:1]
        clears = pass_.display.clears(b.scene.background)
        clear_values = {
            "color": vk.VkClearColorValue(float32=list(clears["color"])),
            "linear": vk.VkClearColorValue(float32=list(clears["linear"])),
            "light_count": vk.VkClearColorValue(uint32=[0, 0, 0, 0]),
        }
        return [
            # List the tiles that show a surface: the count is zeroed, then appended to.
            FillPass("tile_reset", pass_.tile_list, 0, 4, 0, label="tiles"),
            ComputePass(
                "tile_list",
                pass_.tiles_pipeline,
                self.tiles_set,
                [
                    Use(depth, "sampled", format=DEPTH.format),
                    Use(self.view.buffer, "uniform"),
                    Use(pass_.tile_list, "storage"),
                ],
                groups=(-(-pass_.tile_count // TILE_GROUP), 1, 1),
                label="tiles",
            ),
            # Background everywhere first; the lighting pass overwrites the listed tiles.
            ClearPass(
                "background", [(img, clear_values[img.name]) for img in written], label="tiles"
            ),
            ComputePass(
                "lighting",
                lighting,
                self.light_set,
                [
                    *self._gbuffer_reads(),
                    Use(pass_.tile_list, "storage_read"),
                    # All three are bound (the unwritten ones compiled out, but
                    # still declared, so in the storage layout).
                    *(
                        Use(img, "storage_write", discard=img not in written)
                        for img in pass_.storage_outputs()
                    ),
                ],
                indirect=pass_.tile_list,
            ),
        ]

    def passes(self, backdrop: Sequence[Pass] = ()) -> list[Pass]:
        """The frame-graph passes of this technique, in order, then the ``backdrop``
        passes (the sky; frames with transparency have none)."""
        return [*self._graph_passes, *backdrop]

    def inputs(self) -> list[Resource]:
        """What the host writes for these passes: the scene's and the view's buffers."""
        return scene_inputs(self.buffers, self.view)

    def close(self) -> None:
        """Free what was made, newest first (also after a failed construction)."""
        if self.transparent is not None:
            self.transparent.close()
            self.transparent = None
        for ds in reversed(self._sets):
            ds.close()
        self._sets.clear()
        if self.ao is not None:
            self.ao.close()
            self.ao = None
        if self.lighting is not None:
            self._pipelines.release(self._key)
            self.lighting = None
        if self._gbuffer_key is not None:
            self.pass_.gbuffer_textured.release(self._gbuffer_key)
            self._gbuffer_key = None


class DeferredPass:
    """G-buffer render pass + compute lighting, at one size and output format."""

    technique = "deferred"

    def __init__(
        self,
        device: Device,
        width: int,
        height: int,
        output: FormatInfo,
        display: Display | None = None,
    ) -> None:
        storage = vk.VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT
        if not device.format_features(output.vk_format) & storage:
            raise FormatError(
                f"attachment 'color': format {format_name(output.vk_format)} "
                f"cannot be written by the deferred lighting pass (no storage-"
                f"image support on {device.info.name}); use rgba8, rgba16, "
                "rgba16f or rgba32f"
            )
        if not device.features["shaderStorageImageWriteWithoutFormat"]:
            raise FormatError(
                f"{device.info.name} lacks shaderStorageImageWriteWithoutFormat, "
                "which the deferred lighting pass needs to write its output"
            )
        self.device = device
        self.width, self.height = width, height
        self.output = output
        self.display = display or Display.of(output)
        self.render_pass = RenderPass(device, colors=GBUFFER, depth=DEPTH)
        self.framebuffer = Framebuffer(self.render_pass, width, height)
        # Written by either lighting pass: a storage image or a colour attachment.
        usage = (
            vk.VK_IMAGE_USAGE_STORAGE_BIT
            | vk.VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT
            | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT
            | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT
        )
        self.color = Image(device, width, height, output.vk_format, usage, name="color")
        # linear: sampled too, by the display encode of frames with transparent materials.
        sampled = vk.VK_IMAGE_USAGE_SAMPLED_BIT
        self.linear = Image(device, width, height, LINEAR_FORMAT, usage | sampled, name="linear")
        self.light_count = Image(
            device, width, height, LIGHT_COUNT_FORMAT, usage, name="light_count"
        )
        # The full-screen lighting pass: colour only, or with the extras (read back).
        outputs = [
            Attachment("color", output.vk_format),
            Attachment("linear", LINEAR_FORMAT),
            Attachment("light_count", LIGHT_COUNT_FORMAT),
        ]
        self.light_passes = {
            extras: RenderPass(device, outputs if extras else outputs[:1], depth=DEPTH_TESTED)
            for extras in (False, True)
        }
        self.light_framebuffers = {
            extras: Framebuffer(
                rp,
                width,
                height,
                borrow={
                    "depth": self.framebuffer.images["depth"],
                    **{img.name: img for img in self.storage_outputs()[: len(rp.colors)]},
                },
            )
            for extras, rp in self.light_passes.items()
        }
        self.sampler = Sampler(device, "nearest")
        self.tile_count = (-(-width // TILE_W)) * (-(-height // TILE_H))
        self.tile_list = Buffer(
            device,
            16 + 4 * self.tile_count,
            vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
            | vk.VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT
            | vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT,
            name="tile_list",
        )
        self._tile_header = self.tile_list.view(np.uint32, (4,))
        self._tile_header[:] = (0, 1, 1, 0)  # x: zeroed and counted each frame; y = z = 1
        self.tiles_pipeline = ComputePipeline(device, "deferred_tiles.comp")
        self.gbuffer_pipeline = GraphicsPipeline(
            device,
            ["gbuffer.vert", "gbuffer.frag"],
            self.render_pass.handle,
            GraphicsState(vertex=VERTEX_LAYOUT_WITH_ALBEDO, color_count=len(GBUFFER)),
        )
        self.lighting: PipelineCache[GraphicsPipeline] = PipelineCache(self._build_lighting)
        self.tiled_lighting: PipelineCache[ComputePipeline] = PipelineCache(self._build_tiled)
        # Scenes with texture maps: their G-buffer pipelines, by the maps in use.
        self.gbuffer_textured: PipelineCache[GraphicsPipeline] = PipelineCache(
            self._build_gbuffer_textured
        )
        # Scenes with roughness-metallic, emissive or occlusion maps: G-buffers with their
        # material targets (by the maps with targets), made on first use.
        self._material_gbuffers: dict[int, tuple[RenderPass, Framebuffer]] = {}
        # Scenes with transparent materials: forward's transparent pipelines for a render
        # pass over the lit colour and linear targets and the G-buffer's depth (read-only),
        # and the display encode after them; made on first use.
        self.transparent_pipelines: PipelineCache[GraphicsPipeline] = PipelineCache(
            self._build_transparent
        )
        self._transparent: tuple[RenderPass, Framebuffer] | None = None
        self._encode: DisplayEncode | None = None

    def gbuffer(self, mask: int) -> Framebuffer:
        """The G-buffer of a scene using the material maps ``mask``: the three targets of
        every scene (and depth), plus the material targets of its maps (`gbuffer_colors`);
        all variants share the three and the depth."""
        targets = mask & MATERIAL_TARGET_MAPS
        if not targets:
            return self.framebuffer
        if targets not in self._material_gbuffers:
            rp = RenderPass(self.device, colors=gbuffer_colors(targets), depth=DEPTH)
            try:
                fb = Framebuffer(rp, self.width, self.height, borrow=self.framebuffer.images)
            except BaseException:
                rp.close()
                raise
            self._material_gbuffers[targets] = (rp, fb)
        return self._material_gbuffers[targets][1]

    def _build_gbuffer_textured(self, key: tuple) -> GraphicsPipeline:
        mask = int(dict(key[1])["MATERIAL_MAPS"])
        stages = textured_stages("gbuffer", mask)
        if mask & MATERIAL_TARGET_MAPS:  # the fragment stage that writes material targets
            stages[1] = stages[1].replace(".frag", "_material.frag")
        render_pass = self.gbuffer(mask).render_pass
        return GraphicsPipeline(
            self.device,
            stages,
            render_pass.handle,
            GraphicsState(
                vertex=textured_vertex_layout(
                    bool(mask & NORMAL_MAP), "VERTEX_COLORS" in dict(key[1]), albedo=True
                ),
                color_count=len(render_pass.colors),
                spec=dict(key[1]),
            ),
        )

    def transparent_framebuffer(self, gbuffer: Framebuffer) -> Framebuffer:
        """The framebuffer of the transparent draws: the lit ``color`` (not written: the
        encode writes it) and ``linear`` (blended into), both kept, and ``gbuffer``'s depth
        tested read-only (every G-buffer variant shares the one depth image)."""
        if self._transparent is None:
            rp = self._transparent_render_pass()
            try:
                fb = Framebuffer(
                    rp,
                    self.width,
                    self.height,
                    borrow={
                        "color": self.color,
                        "linear": self.linear,
                        "depth": gbuffer.images[DEPTH.name],
                    },
                )
            except BaseException:
                rp.close()
                raise
            self._transparent = (rp, fb)
        return self._transparent[1]

    def _transparent_render_pass(self) -> RenderPass:
        return RenderPass(
            self.device,
            colors=[
                Attachment("color", self.output.vk_format, load="keep"),
                Attachment("linear", LINEAR_FORMAT, load="keep", then="sample"),
            ],
            depth=DEPTH_TESTED,
        )

    def _build_transparent(self, key: tuple) -> GraphicsPipeline:
        # Forward's render pass has the same formats in the same order: a compatible one.
        self.transparent_framebuffer(self.framebuffer)
        assert self._transparent is not None
        return forward_pipeline(self.device, self._transparent[0], key, self.display)

    def encode_pass(self) -> DisplayEncode:
        """The display encode of frames with transparent materials (made on first use)."""
        if self._encode is None:
            self._encode = DisplayEncode(self.device, self.color, self.display)
        return self._encode

    def _build_lighting(self, key: tuple) -> GraphicsPipeline:
        extras, spec = key[0] == "extras", {**self.display.spec(), **dict(key[1])}
        return GraphicsPipeline(
            self.device,
            [
                "fullscreen.vert",
                "deferred_light_extras.frag" if extras else "deferred_light.frag",
            ],
            self.light_passes[extras].handle,
            GraphicsState(
                cull_back=False,
                depth_write=False,
                depth_compare=vk.VK_COMPARE_OP_GREATER,
                color_count=3 if extras else 1,
                spec=spec,
            ),
        )

    def _build_tiled(self, key: tuple) -> ComputePipeline:
        # WRITE_EXTRAS is in the key's constants.
        return ComputePipeline(
            self.device,
            "deferred_light.comp",
            {**self.display.spec(), **dict(key[1])},
        )

    def bind(
        self,
        buffers: PreparedScene,
        view: ViewBuffer,
        culling: str = "tiled",
        extras: bool = True,
        ao: AmbientOcclusionPass | None = None,
    ) -> DeferredBinding:
        """``buffers`` seen through ``view``; ``extras`` writes linear radiance and light
        counts too; ``ao``: screen-space AO of the indirect light."""
        return DeferredBinding(self, buffers, view, culling, extras, ao)

    def lit_tiles(self) -> int:
        """How many tiles (TILE_W × TILE_H) the last frame lit (the others are pure background)."""
        return int(self._tile_header[0])

    def backdrop_targets(self) -> dict[str, Image]:
        """What a pass drawing behind the surfaces (the sky) draws into, by name."""
        return {image.name: image for image in self.outputs()[:3]}

    def outputs(self) -> list[Image]:
        imgs = self.framebuffer.images
        return [
            self.color,
            self.linear,
            imgs["depth"],
            imgs["albedo"],
            imgs["normal"],
            imgs["instance"],
            self.light_count,
        ]

    def storage_outputs(self) -> tuple[Image, Image, Image]:
        """What the lighting pass writes: display colour, linear radiance, lights per pixel."""
        return self.color, self.linear, self.light_count

    def close(self) -> None:
        if self._encode is not None:
            self._encode.close()
            self._encode = None
        self.transparent_pipelines.close()
        if self._transparent is not None:
            for obj in reversed(self._transparent):
                obj.close()
            self._transparent = None
        self.gbuffer_textured.close()
        for rp, fb in reversed(list(self._material_gbuffers.values())):
            fb.close()
            rp.close()
        self._material_gbuffers.clear()
        self.tiled_lighting.close()
        self.lighting.close()
        self.tiles_pipeline.close()
        del self._tile_header
        self.tile_list.close()
        self.gbuffer_pipeline.close()
        self.sampler.close()
        for fb in self.light_framebuffers.values():
            fb.close()
        for rp in self.light_passes.values():
            rp.close()
        self.light_count.close()
        self.linear.close()
        self.color.close()
        self.framebuffer.close()
        self.render_pass.close()
