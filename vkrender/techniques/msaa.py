"""Multisample anti-aliasing of the forward technique: the sample counts a device offers,
and the resolve pass.

With N samples per pixel the forward pass rasterises coverage, depth and blending at N
sample positions (Vulkan's standard locations) but runs the fragment shader once per
pixel, so a fully covered pixel holds N copies of the one-sample value. `MsaaResolve` then
writes the frame's single-sample ``color``, ``linear`` and ``depth`` from the multisampled
``linear`` and ``depth`` (glsl/msaa_resolve.frag): the mean of the samples' radiance, in
linear space, tone mapped and encoded for display only after that; and the nearest of the
samples' depths. The display colour is never multisampled: it is made once, from the
resolved radiance.

Deferred shading does not multisample: its G-buffer holds one surface per pixel, and
averaging normals or depths before lighting does not give the lit average. A deferred
frame with ``msaa`` > 1 is refused (`check_technique`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

from ..errors import FormatError
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.graph import Use, layout_of
from ..gpu.memory import Image
from ..gpu.ownership import Owner
from ..gpu.passes import FullscreenPass
from ..gpu.pipelines import DescriptorSet, GraphicsPipeline, GraphicsState
from ..gpu.renderpass import Attachment, Framebuffer, RenderPass
from ..gpu.samplers import Sampler
from ..options import SAMPLE_COUNTS as OPTION_SAMPLE_COUNTS
from ..options import SampleCount, Technique
from .display import Display

Attachments = tuple[list[Attachment | None], Attachment]
"""A render pass's colour attachments (in output-location order) and depth attachment."""
SAMPLE_COUNTS = OPTION_SAMPLE_COUNTS
"""The sample counts Vulkan defines (VK_SAMPLE_COUNT_n_BIT = n); a device offers a subset."""


def device_sample_counts(device: Device) -> tuple[int, ...]:
    """The sample counts this device can multisample the forward pass with: those its
    framebuffers allow for colour and depth, and that its sampled colour and depth images
    allow (the resolve reads both through ``sampler2DMS``)."""
    lim = device.limits
    mask = (
        int(lim.framebufferColorSampleCounts)
        & int(lim.framebufferDepthSampleCounts)
        & int(lim.sampledImageColorSampleCounts)
        & int(lim.sampledImageDepthSampleCounts)
    )
    return tuple(n for n in SAMPLE_COUNTS if mask & n)


def check_samples(device: Device, msaa: object) -> SampleCount:
    """``msaa`` as an int, or an error naming the value and what this device offers."""
    if isinstance(msaa, bool) or not isinstance(msaa, int) or msaa not in SAMPLE_COUNTS:
        raise ValueError(
            f"msaa must be one of {', '.join(map(str, SAMPLE_COUNTS))} samples per pixel, "
            f"got {msaa!r}"
        )
    offered = device_sample_counts(device)
    if msaa not in offered:
        raise FormatError(
            f"msaa={msaa}: {device.info.name} offers {', '.join(map(str, offered))} samples "
            "per pixel for a colour + depth framebuffer that is resolved by sampling"
        )
    return msaa


def check_technique(technique: Technique, msaa: int) -> None:
    """Refuse a multisampled technique other than forward, saying why and what to use."""
    if msaa > 1 and technique != "forward":
        raise ValueError(
            f"msaa={msaa} anti-aliases the forward technique only; {technique!r} shades a "
            "G-buffer of one surface per pixel, which cannot be averaged before lighting "
            "(use technique='forward', or msaa=1)"
        )


def multisampled_attachments(outputs: Attachments, samples: int) -> Attachments:
    """The forward pass's attachments at ``samples`` per pixel, from its one-sample
    ``outputs`` (display colour, linear radiance, depth): no display colour (location 0
    unused: its writes are discarded), the linear radiance and depth, both sampled by the
    resolve."""
    (_, linear), depth = outputs
    assert linear is not None and linear.then == depth.then == "sample"
    return [None, replace(linear, samples=samples)], replace(depth, samples=samples)


class MsaaResolve(Owner):
    """The resolve of a multisampled forward frame: owns the single-sample ``color``,
    ``linear`` and ``depth`` images (the frame's outputs, as the forward pass's one-sample
    attachments ``outputs`` declare them) and the pass writing them from ``samples`` (the
    multisampled ``linear`` and ``depth`` images)."""

    def __init__(
        self,
        device: Device,
        samples: Mapping[str, Image],
        outputs: Attachments,
        display: Display,
    ) -> None:
        linear, depth = samples["linear"], samples["depth"]
        colors, depth_attachment = outputs
        self.render_pass = self.own(RenderPass(device, colors=colors, depth=depth_attachment))
        self.framebuffer = self.own(Framebuffer(self.render_pass, linear.width, linear.height))
        self.pipeline = self.own(
            GraphicsPipeline(
                device,
                ["fullscreen.vert", "msaa_resolve.frag"],
                self.render_pass.handle,
                GraphicsState(
                    cull_back=False,
                    depth_compare=vk.VK_COMPARE_OP_ALWAYS,  # writes gl_FragDepth everywhere
                    color_count=2,
                    spec={**display.spec(), "MSAA_SAMPLES": linear.samples},
                ),
            )
        )
        self.sampler = self.own(Sampler(device, "nearest"))
        self.descriptors = self.own(DescriptorSet(self.pipeline.layout))
        for binding, image in (("linear_samples", linear), ("depth_samples", depth)):
            self.descriptors.write_image(
                binding, image.view, layout_of("sampled", image), self.sampler.handle
            )
        self.pass_ = FullscreenPass(
            "msaa_resolve",
            self.framebuffer,
            self.pipeline,
            self.descriptors,
            [Use(linear, "sampled"), Use(depth, "sampled")],
        )

    def outputs(self) -> list[Image]:
        """The resolved images, as the forward pass's outputs: color, linear, depth."""
        imgs = self.framebuffer.images
        return [imgs["color"], imgs["linear"], imgs["depth"]]
