"""Textures, the user-facing side (SPEC §5): probing a sampler on the GPU, and `Atlas`
(`vkrender.scene.atlas`) packing several images into one texture.

`sample(texture, uv, sampler, lod)` uploads ``texture`` (converted and mipmapped on the GPU,
`vkrender.gpu_scene.textures`) and returns what ``textureLod`` reads at each coordinate: the
same sampler hardware the passes use, for tests and for anyone who wants to see what a
filter or wrap mode does. Coordinates are Vulkan's: ``(0, 0)`` is the corner of the first
texel of the first row of the array (`vkrender.scene.texture` for the conventions).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .gpu.ownership import Owner
from .scene.atlas import Atlas
from .scene.texture import Sampler, Texture

__all__ = ["Atlas", "Sampler", "Texture", "TextureProbe", "sample"]


class TextureProbe(Owner):
    """The sampling kernel (``texture_sample.comp``) and the upload kernels on one device."""

    def __init__(self, device: object) -> None:
        from .gpu.device import Device
        from .gpu.pipelines import ComputePipeline
        from .gpu_scene.textures import TextureKernels

        assert isinstance(device, Device)
        self.device = device
        self.kernels = self.own(TextureKernels(device))
        self.pipeline = self.own(ComputePipeline(device, "texture_sample.comp"))

    def upload(self, texture: Texture, blit: bool = True) -> object:
        """``texture`` as a `GpuTexture` (the caller closes it); ``blit=False`` makes every
        mip level with the compute kernel."""
        from .gpu_scene.textures import upload

        return upload(self.device, texture, self.kernels, blit)

    def sample(
        self,
        texture: Texture | object,
        uv: ArrayLike,
        sampler: Sampler | None = None,
        lod: ArrayLike = 0.0,
    ) -> np.ndarray:
        """(N, 4) float32: ``textureLod(texture, uv[i], lod[i])`` through ``sampler``."""
        from .gpu._vk import vk
        from .gpu.graph import Use, layout_of, run_once
        from .gpu.memory import Buffer
        from .gpu.passes import ComputePass, LeavePass
        from .gpu.pipelines import DescriptorSet
        from .gpu.samplers import Sampler as VkSampler
        from .gpu_scene.textures import GpuTexture

        coords = _coords(uv, lod)
        n = coords.shape[0]
        storage = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
        with Owner() as made:  # what the call makes, closed newest first when it returns
            if isinstance(texture, GpuTexture):
                gpu = texture
            else:
                gpu = made.own(self.upload(texture))  # type: ignore[arg-type]
            assert isinstance(gpu, GpuTexture) and gpu.image is not None
            smp = made.own(VkSampler(self.device, sampler or Sampler()))
            cbuf = made.own(Buffer.from_array(self.device, coords, storage, name="coords"))
            out = made.own(Buffer(self.device, 16 * n, storage, name="samples"))
            ds = made.own(DescriptorSet(self.pipeline.layout))
            img = gpu.image
            ds.write_image("probed", img.view, layout_of("sampled", img), smp.handle)
            ds.write_buffer("coords", cbuf)
            ds.write_buffer("samples", out)
            run_once(
                self.device,
                [
                    ComputePass(
                        "sample",
                        self.pipeline,
                        ds,
                        [
                            Use(img, "sampled"),
                            Use(cbuf, "storage_read"),
                            Use(out, "storage_write"),
                        ],
                        groups=(-(-n // 64), 1, 1),
                    ),
                    LeavePass("samples_host", [Use(out, "host_read")]),
                ],
                inputs=[img, cbuf],
            )
            return out.view(np.float32, (n, 4)).copy()


def _coords(uv: ArrayLike, lod: ArrayLike) -> np.ndarray:
    a = np.asarray(uv, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 2 or a.shape[0] == 0:
        raise ValueError(f"uv must have shape (N, 2) with N >= 1, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("uv holds a non-finite coordinate")
    lods = np.broadcast_to(np.asarray(lod, dtype=np.float64), (a.shape[0],))
    if not np.all(np.isfinite(lods)):
        raise ValueError("lod holds a non-finite value")
    out = np.zeros((a.shape[0], 4), dtype=np.float32)
    out[:, :2], out[:, 2] = a, lods
    return out


def sample(
    texture: Texture,
    uv: ArrayLike,
    sampler: Sampler | None = None,
    lod: ArrayLike = 0.0,
    device: object | None = None,
) -> np.ndarray:
    """(N, 4) float32: the GPU's ``textureLod`` of ``texture`` at each of the N coordinates
    ``uv`` (N, 2) (outside [0, 1] too: the sampler's wrap modes apply), at level of detail
    ``lod`` (scalar or (N,)), through ``sampler`` (default `Sampler()`: trilinear, repeat).
    ``device``: a `vkrender.gpu.device.Device` to use; by default one is opened for the call.
    Colours come back linear (an sRGB texture is decoded by the sampler).
    """
    from .gpu.device import Device

    if not isinstance(texture, Texture):
        raise TypeError(f"texture must be a vkrender.Texture, got {type(texture).__name__}")
    _coords(uv, lod)  # bad input fails before the device opens
    own = device is None
    dev = Device() if own else device
    try:
        with TextureProbe(dev) as probe:
            return probe.sample(texture, uv, sampler, lod)
    finally:
        if own:
            assert isinstance(dev, Device)
            dev.close()
