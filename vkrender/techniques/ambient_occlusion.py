"""Screen-space ambient occlusion over the deferred G-buffer (docs/ambient_occlusion.md).

Compute passes after the G-buffer, before the lighting, at 1/f of the frame's width and
height (f: `AO.divisor`, 4 from 1080p by default), AO pixel q standing for frame pixel
q·f + f/2: ``glsl/ao_position.comp`` writes each AO pixel's world position from the depth
(``ao_position``, what the methods' taps read); the method's (``glsl/ao_gtao.comp`` or
``glsl/ao_ssao.comp``) writes its raw visibility from those and the octahedral normals
into ``ao_raw`` (RGBA32F: beside it the position, so later passes read one texel a tap),
each pixel's samples rotated by its place in a 4×4 pattern; the blur
(``glsl/lib/ao_blur.glsl``, along x then along y) averages that over the 4×4 window that
holds every rotation once, weighted by the distance from the pixel's tangent plane, and
raises it to the intensity into ``ao_low``. The low-resolution images are storage images
that the next pass reads with imageLoad (on lavapipe about half the cost of a texelFetch
through a sampler). The lighting passes read ``ao_low`` (binding ``g_ao``), upsample it
depth-aware as they shade (lib/ao_upsample.glsl) and scale only the
indirect light by it (lib/gbuffer_read.glsl, SPEC_AO); without AO that constant compiles
it out. Only when it is read back does ``glsl/ao_upsample.comp`` write the frame-sized
``ao`` (R32F, ``frame.ao``), with the same upsample.

`AmbientOcclusionPass` owns the images and pipelines at one size (the Renderer's);
`AmbientOcclusionBinding` is one view's descriptor sets and frame-graph passes.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..ao import AO
from ..gpu import layouts
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.graph import Pass, Use, layout_of
from ..gpu.memory import Image
from ..gpu.ownership import Owner
from ..gpu.passes import ComputePass, workgroups
from ..gpu.pipelines import ComputePipeline, DescriptorSet
from ..gpu.samplers import Sampler
from ..gpu_scene.view import ViewBuffer

AO_FORMAT = vk.VK_FORMAT_R32_SFLOAT
# The low-resolution images: world position and AO (raw, blurred; −1: the sky).
LOW_FORMAT = vk.VK_FORMAT_R32G32B32A32_SFLOAT
GROUP = 8  # the AO shaders' workgroups are GROUP × GROUP pixels
# lib/ao.glsl's AoParams, pushed to each AO kernel and checked against its SPIR-V.
_AO_PARAMS = [("radius", "<f4"), ("samples", "<i4"), ("intensity", "<f4"), ("downsample", "<i4")]
_PUSH = {
    name: layouts.register_push(
        name, _AO_PARAMS, "_AO_PARAMS (vkrender.techniques.ambient_occlusion)"
    )
    for name in (
        "ao_position.comp",
        "ao_ssao.comp",
        "ao_gtao.comp",
        "ao_blur_x.comp",
        "ao_blur_y.comp",
        "ao_upsample.comp",
    )
}


class AmbientOcclusionPass(Owner):
    """The AO images (raw and blurred at the method's resolution, the frame's) and the
    method's, the blur's and the upsample's pipelines for ``width`` × ``height`` frames."""

    def __init__(self, device: Device, width: int, height: int, options: AO) -> None:
        self.device, self.options = device, options
        self.width, self.height = width, height
        self.divisor = f = options.divisor(height)
        low = (-(-width // f), -(-height // f))
        # Storage images, read with imageLoad too (lib/ao.glsl: half a texelFetch's cost).
        usage = vk.VK_IMAGE_USAGE_STORAGE_BIT
        # The surface the methods tap, at their resolution (ao_position.comp).
        self.position = self.own(Image(device, *low, LOW_FORMAT, usage, name="ao_position"))
        self.raw = self.own(Image(device, *low, LOW_FORMAT, usage, name="ao_raw"))
        self.blurred_x = self.own(Image(device, *low, LOW_FORMAT, usage, name="ao_blur_x"))
        self.low = self.own(Image(device, *low, LOW_FORMAT, usage, name="ao_low"))
        self.image = self.own(
            Image(
                device,
                width,
                height,
                AO_FORMAT,
                usage | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT | vk.VK_IMAGE_USAGE_SAMPLED_BIT,
                name="ao",
            )
        )
        self.sampler = self.own(Sampler(device, "nearest"))
        self.method = self.own(ComputePipeline(device, f"ao_{options.method}.comp"))
        self.positions = self.own(ComputePipeline(device, "ao_position.comp"))
        # The blur in two passes: along x, then along y (lib/ao_blur.glsl).
        self.blur_x = self.own(ComputePipeline(device, "ao_blur_x.comp"))
        self.blur_y = self.own(ComputePipeline(device, "ao_blur_y.comp"))
        self.upsample = self.own(ComputePipeline(device, "ao_upsample.comp"))
        self.push = layouts.push_bytes(
            _PUSH["ao_position.comp"],
            radius=options.radius,
            samples=options.samples,
            intensity=options.intensity,
            downsample=f,
        )
        self.low_groups = workgroups(*low, GROUP)
        self.groups = workgroups(width, height, GROUP)

    def bind(
        self, view: ViewBuffer, depth: Image, normal: Image, upsample: bool
    ) -> AmbientOcclusionBinding:
        """The passes of one view over a G-buffer's ``depth`` and ``normal`` targets;
        ``upsample``: also write the frame-sized ``ao`` image (when it is read back)."""
        return AmbientOcclusionBinding(self, view, depth, normal, upsample)


@dataclass(frozen=True)
class _Stage:
    """One AO pass: its pipeline, the low-resolution image it reads besides the G-buffer and
    the taps' positions (``source``, by its binding name; None: none), the image it writes,
    its dispatch and its GPU-timer label ("": its name)."""

    name: str
    pipeline: ComputePipeline
    source: tuple[str, Image] | None
    out: Image
    groups: tuple[int, int, int]
    label: str
    taps: bool = True  # reads the taps' ao_position (all but the pass that writes it)


class AmbientOcclusionBinding(Owner):
    """One view's AO: the descriptor sets and passes of its stages, the positions, the
    method, the blur along x then y, and, when the frame-sized image is read back, the
    upsample."""

    def __init__(
        self,
        pass_: AmbientOcclusionPass,
        view: ViewBuffer,
        depth: Image,
        normal: Image,
        upsample: bool,
    ) -> None:
        self.pass_, self.view = pass_, view
        self.depth, self.normal = depth, normal
        self.image, self.low = pass_.image, pass_.low
        p, low = pass_, pass_.low_groups
        self.stages = [
            _Stage("ao_position", p.positions, None, p.position, low, "ao", taps=False),
            _Stage(f"ao_{p.options.method}", p.method, None, p.raw, low, "ao"),
            _Stage("ao_blur_x", p.blur_x, ("ao_raw", p.raw), p.blurred_x, low, "ao_blur"),
            _Stage("ao_blur_y", p.blur_y, ("ao_raw", p.blurred_x), p.low, low, "ao_blur"),
        ]
        if upsample:
            up = _Stage("ao_upsample", p.upsample, ("g_ao", p.low), p.image, p.groups, "")
            self.stages.append(up)
        self.sets = [self._set(stage) for stage in self.stages]

    def _set(self, stage: _Stage) -> DescriptorSet:
        """The descriptor set of ``stage``: the view, the G-buffer's depth and normals, the
        taps' positions, its source and its output."""
        ds = self.own(DescriptorSet(stage.pipeline.layout))
        smp = self.pass_.sampler.handle
        ds.write_buffer("view", self.view.buffer)
        for name, img in (("g_depth", self.depth), ("g_normal", self.normal)):
            ds.write_image(name, img.view, layout_of("sampled", img), smp)
        reads = [("ao_position", self.pass_.position)] if stage.taps else []
        for name, img in [*reads, *([stage.source] if stage.source else [])]:
            ds.write_image(name, img.view, layout_of("storage_read", img))
        ds.write_image("ao_out", stage.out.view, layout_of("storage_write", stage.out))
        return ds

    def passes(self) -> list[Pass]:
        """The stages' passes (GPU-timer labels ``ao``, ``ao_blur`` and ``ao_upsample``)."""
        p = self.pass_
        reads = [
            Use(self.depth, "sampled", format=vk.VK_FORMAT_D32_SFLOAT),
            Use(self.normal, "sampled"),
            Use(self.view.buffer, "uniform"),
        ]
        passes: list[Pass] = []
        for stage, ds in zip(self.stages, self.sets, strict=True):
            uses = [*reads, Use(stage.out, "storage_write", discard=True)]
            if stage.taps:
                uses.append(Use(p.position, "storage_read"))
            if stage.source is not None:
                uses.append(Use(stage.source[1], "storage_read"))
            passes.append(
                ComputePass(
                    stage.name,
                    stage.pipeline,
                    ds,
                    uses,
                    groups=stage.groups,
                    label=stage.label,
                    push=p.push,
                )
            )
        return passes
