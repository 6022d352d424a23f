"""The G-buffer of deferred shading (SPEC §6): its targets, the render passes and images
at one size, its pipelines, and the pass that draws a scene into it (the lighting that
reads it: `vkrender.techniques.deferred`).

Layout (chosen for precision per byte, 10 bytes a pixel with depth):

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
"""

from __future__ import annotations

from dataclasses import dataclass

from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.graph import Use
from ..gpu.memory import Image
from ..gpu.ownership import Owner
from ..gpu.pipelines import DescriptorSet, GraphicsPipeline, GraphicsState, PipelineCache
from ..gpu.renderpass import Attachment, Framebuffer, RenderPass
from ..gpu_scene.material_maps import (
    EMISSIVE_MAP,
    MAP_FEATURES,
    NORMAL_MAP,
    OCCLUSION_MAP,
    ROUGHNESS_METALLIC_MAP,
    textured_stages,
)
from ..gpu_scene.prepared import PreparedScene
from ..gpu_scene.scene_buffers import VERTEX_LAYOUT_WITH_ALBEDO, textured_vertex_layout
from ..gpu_scene.view import ViewBuffer
from .scene_pass import ScenePass, bind_scene, scene_resources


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
MAX_INSTANCES = 65535  # R16_UINT instance ids


class GBuffer(Owner):
    """The G-buffer at one size: the render pass and images of every scene's targets and
    depth, the untextured pipeline, the textured ones by the maps in use, and the variants
    with material targets (`framebuffer_for`, made on first use, sharing the three
    targets and the depth)."""

    def __init__(self, device: Device, width: int, height: int) -> None:
        self.device = device
        self.width, self.height = width, height
        self.render_pass = self.own(RenderPass(device, colors=GBUFFER, depth=DEPTH))
        self.framebuffer = self.own(Framebuffer(self.render_pass, width, height))
        self.pipeline = self.own(
            GraphicsPipeline(
                device,
                ["gbuffer.vert", "gbuffer.frag"],
                self.render_pass.handle,
                GraphicsState(vertex=VERTEX_LAYOUT_WITH_ALBEDO, color_count=len(GBUFFER)),
            )
        )
        self.textured: PipelineCache[GraphicsPipeline] = self.own(
            PipelineCache(self._build_textured)
        )
        self._variants: dict[int, Framebuffer] = {}

    def framebuffer_for(self, mask: int) -> Framebuffer:
        """The G-buffer of a scene using the material maps ``mask``: the three targets of
        every scene (and depth), plus the material targets of its maps (`gbuffer_colors`)."""
        targets = mask & MATERIAL_TARGET_MAPS
        if not targets:
            return self.framebuffer
        if targets not in self._variants:
            rp = self.own(RenderPass(self.device, colors=gbuffer_colors(targets), depth=DEPTH))
            self._variants[targets] = self.own(
                Framebuffer(rp, self.width, self.height, borrow=self.framebuffer.images)
            )
        return self._variants[targets]

    def _build_textured(self, key: tuple) -> GraphicsPipeline:
        mask = int(dict(key[1])["MATERIAL_MAPS"])
        stages = textured_stages("gbuffer", mask)
        if mask & MATERIAL_TARGET_MAPS:  # the fragment stage that writes material targets
            stages[1] = stages[1].replace(".frag", "_material.frag")
        render_pass = self.framebuffer_for(mask).render_pass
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


class GBufferDraws(Owner):
    """One scene seen from one view drawn into the G-buffer: the G-buffer variant and the
    pipeline its maps need (borrowed from the `GBuffer`), its descriptor sets, the pass."""

    def __init__(self, gbuffer: GBuffer, buffers: PreparedScene, view: ViewBuffer) -> None:
        if buffers.instance_count > MAX_INSTANCES:
            raise ValueError(
                f"deferred shading stores instance ids in 16 bits: at most "
                f"{MAX_INSTANCES} instances, the scene has {buffers.instance_count}"
            )
        self.buffers, self.view = buffers, view
        maps = buffers.maps
        self.framebuffer = gbuffer.framebuffer_for(maps.mask if maps is not None else 0)
        self.pipeline = gbuffer.pipeline
        self.map_sets: list[DescriptorSet] = []
        if maps is not None:
            map_features = {k: v for k, v in buffers.features.items() if k in MAP_FEATURES}
            key = PipelineCache.key("textured", map_features)
            self.pipeline = gbuffer.textured.borrow(self, key)
        self.scene_set = self.own(DescriptorSet(self.pipeline.layout))
        bind_scene(self.scene_set, buffers, view)
        if maps is not None:
            self.map_sets = [self.own(ds) for ds in maps.descriptor_sets(self.pipeline.layout)]

    def pass_(self) -> ScenePass:
        return ScenePass(
            "gbuffer",
            self.framebuffer,
            self.pipeline,
            self.scene_set,
            self.buffers,
            self.view,
            map_sets=self.map_sets,
        )

    def material_outputs(self) -> list[Image]:
        """The material targets this scene's G-buffer has (roughness_metallic, emissive,
        occlusion: those its maps need), for a full readback."""
        images = self.framebuffer.images
        return [
            images[t.attachment.name]
            for t in GBUFFER_TARGETS
            if t.maps and t.attachment.name in images
        ]

    def reads(self) -> list[Use]:
        """A lighting pass's reads: the G-buffer, its depth, the scene's and view's buffers."""
        fb = self.framebuffer
        return [
            *(
                Use(fb.images[a.name], "sampled", format=a.format)
                for a in fb.render_pass.attachments
            ),
            *scene_resources(self.buffers, self.view).values(),
        ]
