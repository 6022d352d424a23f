"""Screen-space ambient occlusion over the deferred G-buffer (docs/ambient_occlusion.md).

Two compute passes after the G-buffer, before the lighting: the method's
(``glsl/ao_gtao.comp`` or ``glsl/ao_ssao.comp``) writes the raw visibility of each pixel from
the depth and octahedral normal targets into ``ao_raw`` (RGBA32F: beside it the pixel's
world position, so the blur reads one texel a tap), each pixel's samples rotated by its
place in a 4×4 pattern; ``glsl/ao_blur.comp`` averages that over the 4×4 window
that holds every rotation once, weighted by the distance from the pixel's tangent plane (a
bilateral blur), and raises
it to the intensity into ``ao`` (R32F, the image ``frame.ao`` reads back). The lighting
passes read ``ao`` (binding ``g_ao``) and scale only the indirect light by it
(lib/gbuffer_read.glsl, SPEC_AO); without AO that constant compiles it out.

`AmbientOcclusionPass` owns the images and pipelines at one size (the Renderer's);
`AmbientOcclusionBinding` is one view's descriptor sets and frame-graph passes.
"""

from __future__ import annotations

import struct
from typing import TypeVar

from ..ao import AO
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.graph import Pass, Use, layout_of
from ..gpu.memory import Image
from ..gpu.passes import ComputePass
from ..gpu.pipelines import ComputePipeline, DescriptorSet
from ..gpu.samplers import Sampler
from ..gpu_scene.view import ViewBuffer

AO_FORMAT = vk.VK_FORMAT_R32_SFLOAT
RAW_FORMAT = vk.VK_FORMAT_R32G32B32A32_SFLOAT  # world position, raw AO (−1: the sky)
GROUP = 8  # the AO shaders' workgroups are GROUP × GROUP pixels
_C = TypeVar("_C", Image, Sampler, ComputePipeline)


class AmbientOcclusionPass:
    """The AO images (raw and blurred) and the method's and the blur's pipelines for
    ``width`` × ``height`` frames."""

    def __init__(self, device: Device, width: int, height: int, options: AO) -> None:
        self.device, self.options = device, options
        self.width, self.height = width, height
        self._closables: list[Image | Sampler | ComputePipeline] = []
        try:
            usage = vk.VK_IMAGE_USAGE_STORAGE_BIT | vk.VK_IMAGE_USAGE_SAMPLED_BIT
            self.raw = self._keep(Image(device, width, height, RAW_FORMAT, usage, name="ao_raw"))
            self.image = self._keep(
                Image(
                    device,
                    width,
                    height,
                    AO_FORMAT,
                    usage | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                    name="ao",
                )
            )
            self.sampler = self._keep(Sampler(device, "nearest"))
            self.method = self._keep(ComputePipeline(device, f"ao_{options.method}.comp"))
            self.blur = self._keep(ComputePipeline(device, "ao_blur.comp"))
        except BaseException:
            self.close()
            raise
        # lib/ao.glsl's AoParams: radius, samples, intensity.
        self.push = struct.pack("<fif", options.radius, options.samples, options.intensity)
        self.groups = (-(-width // GROUP), -(-height // GROUP), 1)

    def _keep(self, obj: _C) -> _C:
        self._closables.append(obj)
        return obj

    def bind(self, view: ViewBuffer, depth: Image, normal: Image) -> AmbientOcclusionBinding:
        """The passes of one view over a G-buffer's ``depth`` and ``normal`` targets."""
        return AmbientOcclusionBinding(self, view, depth, normal)

    def close(self) -> None:
        for obj in reversed(self._closables):
            obj.close()
        self._closables.clear()


class AmbientOcclusionBinding:
    """One view's AO: the method's and the blur's descriptor sets and their passes."""

    def __init__(
        self, pass_: AmbientOcclusionPass, view: ViewBuffer, depth: Image, normal: Image
    ) -> None:
        self.pass_, self.view = pass_, view
        self.depth, self.normal = depth, normal
        self.image = pass_.image
        self._sets: list[DescriptorSet] = []
        try:
            self.method_set = self._set(pass_.method, pass_.raw)
            self.blur_set = self._set(pass_.blur, pass_.image)
            self.blur_set.write_image(
                "ao_raw",
                pass_.raw.view,
                layout_of("sampled", pass_.raw),
                pass_.sampler.handle,
            )
        except BaseException:
            self.close()
            raise

    def _set(self, pipeline: ComputePipeline, out: Image) -> DescriptorSet:
        ds = DescriptorSet(pipeline.layout)
        self._sets.append(ds)
        smp = self.pass_.sampler.handle
        ds.write_buffer("view", self.view.buffer)
        for name, img in (("g_depth", self.depth), ("g_normal", self.normal)):
            ds.write_image(name, img.view, layout_of("sampled", img), smp)
        ds.write_image("ao_out", out.view, layout_of("storage_write", out))
        return ds

    def passes(self) -> list[Pass]:
        """The method's pass, then the blur's: both under the GPU-timer label ``ao``."""
        p = self.pass_
        reads = [
            Use(self.depth, "sampled", format=vk.VK_FORMAT_D32_SFLOAT),
            Use(self.normal, "sampled"),
            Use(self.view.buffer, "uniform"),
        ]
        return [
            ComputePass(
                f"ao_{p.options.method}",
                p.method,
                self.method_set,
                [*reads, Use(p.raw, "storage_write", discard=True)],
                groups=p.groups,
                label="ao",
                push=p.push,
            ),
            ComputePass(
                "ao_blur",
                p.blur,
                self.blur_set,
                [*reads, Use(p.raw, "sampled"), Use(p.image, "storage_write", discard=True)],
                groups=p.groups,
                label="ao",
                push=p.push,
            ),
        ]

    def close(self) -> None:
        for ds in reversed(self._sets):
            ds.close()
        self._sets.clear()
