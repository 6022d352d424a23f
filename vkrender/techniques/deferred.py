"""Deferred shading (SPEC §6): a G-buffer render pass (`vkrender.techniques.gbuffer`: its
targets, images and pipelines), then a lighting pass over it.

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

import numpy as np

from ..errors import FormatError
from ..glsl_constants import glsl_ids
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.formats import FormatInfo, format_name
from ..gpu.graph import Pass, Resource, Use, layout_of, run_once
from ..gpu.memory import Buffer, Image
from ..gpu.ownership import Owner
from ..gpu.passes import ClearPass, ComputePass, FillPass, FullscreenPass, LeavePass
from ..gpu.pipelines import (
    ComputePipeline,
    DescriptorSet,
    GraphicsPipeline,
    GraphicsState,
    PipelineCache,
)
from ..gpu.renderpass import Attachment, Framebuffer, RenderPass
from ..gpu.samplers import Sampler
from ..gpu_scene.material_maps import MAP_FEATURES
from ..gpu_scene.prepared import PreparedScene
from ..gpu_scene.scene_buffers import LIGHT_FEATURE_RANGE
from ..gpu_scene.view import ViewBuffer
from ..options import CULLING_MODES, DEFERRED_OUTPUT_FORMATS, check_choice
from .ambient_occlusion import LOW_FORMAT as AO_LOW_FORMAT
from .ambient_occlusion import AmbientOcclusionBinding, AmbientOcclusionPass
from .display import Display
from .forward import DisplayEncode, TransparentDraws, forward_pipeline
from .gbuffer import (
    DEPTH,
    DEPTH_TESTED,
    GBUFFER_TARGETS,
    MATERIAL_TARGET_MAPS,
    GBuffer,
    GBufferDraws,
    GBufferTarget,
)
from .scene_pass import TransparentPass, bind_scene, scene_inputs

_TILE = glsl_ids("lib/deferred.glsl", "TILE_")
TILE_W, TILE_H = _TILE["width"], _TILE["height"]  # lighting tiles are TILE_W × TILE_H pixels
TILE_GROUP = glsl_ids("lib/deferred.glsl", "TILES_")["per_group"]  # tiles a listing group
LINEAR_FORMAT = vk.VK_FORMAT_R32G32B32A32_SFLOAT
LIGHT_COUNT_FORMAT = vk.VK_FORMAT_R16_UINT


def culling_mode(name: str) -> int:
    """1 for tiled light culling, 0 for none; a ValueError for another name."""
    check_choice(name, CULLING_MODES, "light culling")
    return int(name == "tiled")


class DeferredBinding(Owner):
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
        self.pass_ = pass_
        self.buffers = buffers
        self.view = view
        self.culling = culling
        self.gbuffer = self.own(GBufferDraws(pass_.gbuffer, buffers, view))
        self.framebuffer = self.gbuffer.framebuffer
        # Transparent draws blend into the lit linear target: the lighting writes it.
        self.extras = extras or buffers.transparent
        # Culling per tile pays only when some light has a range (the others reach everywhere).
        self.cull = culling == "tiled" and bool(
            int(buffers.features["LIGHT_FEATURES"]) & LIGHT_FEATURE_RANGE
        )
        pipelines: PipelineCache = pass_.tiled_lighting if self.cull else pass_.lighting
        # WRITE_EXTRAS: also write linear radiance and light counts (when they are read back).
        # The lighting pass reads maps only through the G-buffer: MATERIAL_MAPS and
        # ALPHA_MASK are not its, GBUFFER_MAPS (which material targets the G-buffer has) is.
        mask = buffers.maps.mask if buffers.maps is not None else 0
        features = {k: v for k, v in buffers.features.items() if k not in MAP_FEATURES}
        if mask & MATERIAL_TARGET_MAPS:
            features["GBUFFER_MAPS"] = mask & MATERIAL_TARGET_MAPS
        if self.cull:  # the fragment pass has a stage file of its own for the extras
            features["WRITE_EXTRAS"] = int(self.extras)
        # Screen-space AO between the G-buffer and the lighting (ambient_occlusion.py).
        self.ao: AmbientOcclusionBinding | None = None
        if ao is not None:
            features["AO"] = ao.options.lighting_mode
            features["AO_DOWNSAMPLE"] = ao.divisor
            features["AO_RADIUS"] = float(ao.options.radius)
        key = PipelineCache.key("extras" if self.extras else "color", features)
        self.lighting: ComputePipeline | GraphicsPipeline = pipelines.borrow(self, key)
        self.transparent: TransparentDraws | None = None
        self._bind(ao, read_ao=extras)

    def material_outputs(self) -> list[Image]:
        """The material targets this scene's G-buffer has (roughness_metallic, emissive,
        occlusion: those its maps need), for a full readback."""
        return self.gbuffer.material_outputs()

    def _bind(self, ao: AmbientOcclusionPass | None, read_ao: bool) -> None:
        pass_, buffers = self.pass_, self.buffers
        lighting = self.lighting
        self.light_set = self.own(DescriptorSet(lighting.layout))
        bind_scene(self.light_set, buffers, self.view)
        images = self.framebuffer.images
        smp = pass_.sampler.handle
        if ao is not None:
            self.ao = self.own(
                ao.bind(self.view, images["depth"], images["normal"], upsample=read_ao)
            )
        # The lighting reads the blurred low-resolution AO and upsamples it itself; without
        # AO the binding holds the pass's stand-in, never read (AO compiled out).
        self.ao_image = self.ao.low if self.ao is not None else pass_.no_ao
        self.light_set.write_image(
            "g_ao", self.ao_image.view, layout_of("storage_read", self.ao_image)
        )
        for target in (*GBUFFER_TARGETS, GBufferTarget(DEPTH, "g_depth")):
            # A target the scene lacks: its binding holds the albedo, never read.
            img = images.get(target.attachment.name, images["albedo"])
            self.light_set.write_image(target.sampler, img.view, layout_of("sampled", img), smp)
        after = self._transparent_passes() if buffers.transparent else []
        ao_passes = self.ao.passes() if self.ao is not None else []
        if not self.cull:
            self._graph_passes: list[Pass] = [
                self.gbuffer.pass_(),
                *ao_passes,
                self._fullscreen_lighting(),
                *after,
            ]
            return
        self.light_set.write_buffer("tile_list", pass_.tile_list)
        self.tiles_set = self.own(DescriptorSet(pass_.tiles_pipeline.layout))
        self.tiles_set.write_buffer("view", self.view.buffer)
        self.tiles_set.write_buffer("tile_list", pass_.tile_list)
        self.tiles_set.write_image(
            "g_depth", images["depth"].view, layout_of("sampled", images["depth"]), smp
        )
        for img in pass_.storage_outputs():
            self.light_set.write_image(f"out_{img.name}", img.view, layout_of("storage_write", img))
        assert isinstance(lighting, ComputePipeline)
        self._graph_passes = [
            self.gbuffer.pass_(),
            *ao_passes,
            *self._tiled_lighting(lighting),
            *after,
        ]

    def _transparent_passes(self) -> list[Pass]:
        """After the lighting: the transparent instances drawn over the lit linear target
        (depth-tested read-only against the G-buffer's), then the display encode."""
        p = self.pass_
        self.transparent = self.own(
            TransparentDraws(
                p.device,
                p.transparent_pipelines,
                self.buffers,
                self.view,
                p.encode_pass(),
                p.linear,
                label="transparent",
            )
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

    def _lighting_reads(self) -> list[Use]:
        """The lighting pass's reads: the G-buffer's (`GBufferDraws.reads`) and the AO
        image (its stand-in without AO)."""
        return [*self.gbuffer.reads(), Use(self.ao_image, "storage_read")]

    def _fullscreen_lighting(self) -> FullscreenPass:
        assert isinstance(self.lighting, GraphicsPipeline)
        clears = self.pass_.display.clears(self.buffers.scene.background)
        return FullscreenPass(
            "lighting",
            self.pass_.light_framebuffers[self.extras],
            self.lighting,
            self.light_set,
            self._lighting_reads(),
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
                    *self._lighting_reads(),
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
        """What the host writes for these passes: the scene's and the view's buffers (and
        the AO binding's stand-in, in frames without AO)."""
        stand_in = [self.ao_image] if self.ao is None else []
        return [*scene_inputs(self.buffers, self.view), *stand_in]


class DeferredPass(Owner):
    """The G-buffer (`GBuffer`) + the lighting passes over it, at one size and output
    format."""

    technique = "deferred"

    def __init__(
        self,
        device: Device,
        width: int,
        height: int,
        output: FormatInfo,
        display: Display | None = None,
    ) -> None:
        _check_storage_output(device, output)
        self.device = device
        self.width, self.height = width, height
        self.output = output
        self.display = display or Display.of(output)
        self.gbuffer = self.own(GBuffer(device, width, height))
        self.framebuffer = self.gbuffer.framebuffer
        # Written by either lighting pass: a storage image or a colour attachment.
        usage = (
            vk.VK_IMAGE_USAGE_STORAGE_BIT
            | vk.VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT
            | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT
            | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT
        )
        self.color = self.own(Image(device, width, height, output.vk_format, usage, name="color"))
        # linear: sampled too, by the display encode of frames with transparent materials.
        sampled = vk.VK_IMAGE_USAGE_SAMPLED_BIT
        self.linear = self.own(
            Image(device, width, height, LINEAR_FORMAT, usage | sampled, name="linear")
        )
        self.light_count = self.own(
            Image(device, width, height, LIGHT_COUNT_FORMAT, usage, name="light_count")
        )
        self._fullscreen_targets()
        self.sampler = self.own(Sampler(device, "nearest"))
        # What the lighting's g_ao binding (a storage image) holds in frames without AO:
        # never read (AO compiled out), but the binding must hold an image of its kind, in
        # its layout (cleared once; those frames take it as an input).
        stand_in = vk.VK_IMAGE_USAGE_STORAGE_BIT | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT
        self.no_ao = self.own(Image(device, 1, 1, AO_LOW_FORMAT, stand_in, name="no_ao"))
        clear = vk.VkClearColorValue(float32=[1.0, 1.0, 1.0, 1.0])
        run_once(
            device,
            [
                ClearPass("no_ao", [(self.no_ao, clear)]),
                LeavePass("to_lighting", [Use(self.no_ao, "storage_read")]),
            ],
        )
        self.tile_count = (-(-width // TILE_W)) * (-(-height // TILE_H))
        self.tile_list = self.own(
            Buffer(
                device,
                16 + 4 * self.tile_count,
                vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
                | vk.VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT
                | vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                name="tile_list",
            )
        )
        self._tile_header = self.tile_list.view(np.uint32, (4,))
        self._tile_header[:] = (0, 1, 1, 0)  # x: zeroed and counted each frame; y = z = 1
        self.defer(lambda: delattr(self, "_tile_header"))  # no view outlives the buffer
        self.tiles_pipeline = self.own(ComputePipeline(device, "deferred_tiles.comp"))
        self.lighting: PipelineCache[GraphicsPipeline] = self.own(
            PipelineCache(self._build_lighting)
        )
        self.tiled_lighting: PipelineCache[ComputePipeline] = self.own(
            PipelineCache(self._build_tiled)
        )
        # Scenes with transparent materials: forward's transparent pipelines for a render
        # pass over the lit colour and linear targets and the G-buffer's depth (read-only),
        # and the display encode after them; made on first use.
        self.transparent_pipelines: PipelineCache[GraphicsPipeline] = self.own(
            PipelineCache(self._build_transparent)
        )
        self._transparent: tuple[RenderPass, Framebuffer] | None = None
        self._encode: DisplayEncode | None = None

    def _fullscreen_targets(self) -> None:
        """The render passes and framebuffers of the full-screen lighting pass, colour only
        or with the extras (read back), tested against the G-buffer's depth."""
        outputs = [
            Attachment("color", self.output.vk_format),
            Attachment("linear", LINEAR_FORMAT),
            Attachment("light_count", LIGHT_COUNT_FORMAT),
        ]
        self.light_passes = {
            extras: self.own(
                RenderPass(self.device, outputs if extras else outputs[:1], depth=DEPTH_TESTED)
            )
            for extras in (False, True)
        }
        self.light_framebuffers = {
            extras: self.own(
                Framebuffer(
                    rp,
                    self.width,
                    self.height,
                    borrow={
                        "depth": self.framebuffer.images["depth"],
                        **{img.name: img for img in self.storage_outputs()[: len(rp.colors)]},
                    },
                )
            )
            for extras, rp in self.light_passes.items()
        }

    def transparent_framebuffer(self, gbuffer: Framebuffer) -> Framebuffer:
        """The framebuffer of the transparent draws: the lit ``color`` (not written: the
        encode writes it) and ``linear`` (blended into), both kept, and ``gbuffer``'s depth
        tested read-only (every G-buffer variant shares the one depth image)."""
        if self._transparent is None:
            rp = self.own(self._transparent_render_pass())
            fb = self.own(
                Framebuffer(
                    rp,
                    self.width,
                    self.height,
                    borrow={
                        "color": self.color,
                        "linear": self.linear,
                        "depth": gbuffer.images[DEPTH.name],
                    },
                )
            )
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
            self._encode = self.own(DisplayEncode(self.device, self.color, self.display))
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


def _check_storage_output(device: Device, output: FormatInfo) -> None:
    """FormatError unless the lighting passes can write ``output`` as a storage image."""
    storage = vk.VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT
    if not device.format_features(output.vk_format) & storage:
        raise FormatError(
            f"attachment 'color': format {format_name(output.vk_format)} "
            f"cannot be written by the deferred lighting pass (no storage-"
            f"image support on {device.info.name}); use "
            f"{', '.join(DEFERRED_OUTPUT_FORMATS[:-1])} or {DEFERRED_OUTPUT_FORMATS[-1]}, or "
            "the forward technique"
        )
    if not device.features["shaderStorageImageWriteWithoutFormat"]:
        raise FormatError(
            f"{device.info.name} lacks shaderStorageImageWriteWithoutFormat, "
            "which the deferred lighting pass needs to write its output"
        )
