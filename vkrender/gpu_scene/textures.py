"""Textures on the GPU (SPEC §5): upload with the host layout converted on the GPU, mip
generation on the GPU, and the frame-graph passes that do both.

Upload: the GPU reads the host array's bytes from its own pages, imported as a buffer
(`vkrender.gpu.host_memory.HostBuffer`, VK_EXT_external_memory_host), or where the device or
the array does not allow that from a staging copy. Where they already are the device
format's texels (RGBA of the format's own type, no sRGB conversion) one
``vkCmdCopyBufferToImage`` writes mip 0 (`UploadPass`); otherwise ``texture_convert.comp``
reads the staging buffer and writes mip 0 (unsigned normalised integers, float16/32, 1-4
channels, sRGB decode or encode), except for 8-bit texels, which a byte table converts on
the host straight into the staging buffer (`host_tables`: RGB into RGBA, sRGB into 16-bit
linear; one copy then writes mip 0, in half the kernel's time on lavapipe). Mips:
``texture_mip.comp`` once per level, each level the area-weighted mean of the level above
(`vkrender.scene.texture` for the rule); sRGB levels are averaged in linear space. An
``rgba8_srgb`` image is made ``MUTABLE_FORMAT`` with ``EXTENDED_USAGE`` so that the
conversion and the mip passes read and write it through ``rgba8`` (UNORM) views: sRGB
formats have no storage support.

Mips where both axes halve exactly (every level of a power-of-two texture) are linear
``vkCmdBlitImage`` calls instead of the kernel (the 2×2 mean, in linear space for sRGB;
~10× faster on lavapipe), where the format can be blitted and filtered.

Layouts: every pass declares its uses and the frame graph derives the barriers. Each mip
level is a resource of its own (`vkrender.gpu.memory.ImageLevel`): level k - 1 is read
(transfer source, or sampled by the kernel) while level k is written (transfer destination,
or storage), each in its own layout; a final `LeavePass` makes every level ``sampled``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..color import srgb_to_linear
from ..glsl_constants import checked_ids, glsl_ids
from ..gpu import layouts
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.formats import format_info
from ..gpu.graph import Pass, PassTimer, Use, layout_of, run_once
from ..gpu.host_memory import HostBuffer, advise_device_memory, advise_huge_pages
from ..gpu.memory import Buffer, Image, ImageLevel, buffer_image_copy
from ..gpu.ownership import Owner, closed_on_error
from ..gpu.passes import ComputePass, LeavePass, MipBlitPass, UploadPass, workgroups
from ..gpu.pipelines import ComputePipeline, DescriptorSet
from ..gpu.samplers import Sampler
from ..scene.texture import HOST_DTYPES, Texture, mip_size

_HOST_TYPES = checked_ids(
    "texture_convert.comp", "HOST_", [np.dtype(t).name for t in HOST_DTYPES], "host dtypes"
)
_TRANSFERS = glsl_ids("texture_convert.comp", "TRANSFER_")
# The kernels' push constants, checked against their SPIR-V when each pipeline is built.
_CONVERT_PUSH = layouts.register_push(
    "texture_convert.comp",
    [("host_type", "<i4"), ("channels", "<i4"), ("transfer", "<i4"), ("first_word", "<i4")],
    "_CONVERT_PUSH (vkrender.gpu_scene.textures)",
)
_MIP_PUSH = layouts.register_push(
    "texture_mip.comp", [("srgb", "<i4")], "_MIP_PUSH (vkrender.gpu_scene.textures)"
)
_GROUP = 8  # texture_convert.comp and texture_mip.comp: 8×8 invocations a workgroup
_UNORM_VIEW = {vk.VK_FORMAT_R8G8B8A8_SRGB: vk.VK_FORMAT_R8G8B8A8_UNORM}
_MUTABLE = vk.VK_IMAGE_CREATE_MUTABLE_FORMAT_BIT | 0x100  # | EXTENDED_USAGE (Vulkan 1.1)
TRANSFER_NONE = _TRANSFERS["none"]
TRANSFER_DECODE_SRGB = _TRANSFERS["decode_srgb"]
TRANSFER_ENCODE_SRGB = _TRANSFERS["encode_srgb"]


class TextureKernels(Owner):
    """The compute pipelines textures need (conversion, mip levels) and the sampler the mip
    kernel fetches with. They are built once per device, on first use, and shared by every
    `TextureKernels` of that device until the device closes (`Device.shared`): an upload
    or a scene's maps never compile them again (~30 ms on lavapipe). This handle borrows
    them and owns nothing: ``close`` frees nothing."""

    def __init__(self, device: Device) -> None:
        self.device = device
        shared = device.shared("texture_kernels", lambda: _Kernels(device))
        self.convert, self.mip, self.fetch = shared.convert, shared.mip, shared.fetch


class _Kernels(Owner):
    """What `TextureKernels` shares: built once per device, closed by it."""

    def __init__(self, device: Device) -> None:
        self.convert = self.own(ComputePipeline(device, "texture_convert.comp"))
        self.mip = self.own(ComputePipeline(device, "texture_mip.comp"))
        self.fetch = self.own(Sampler(device, "nearest"))  # texelFetch in texture_mip.comp


def transfer_of(texture: Texture) -> int:
    """How colour is converted on upload: sRGB-encoded data into a linear format is decoded,
    linear data into ``rgba8_srgb`` encoded."""
    srgb_format = format_info(texture.format).srgb
    if texture.srgb and not srgb_format:
        return TRANSFER_DECODE_SRGB
    if srgb_format and not texture.srgb:
        return TRANSFER_ENCODE_SRGB
    return TRANSFER_NONE


def host_tables(texture: Texture) -> tuple[np.ndarray, np.ndarray] | None:
    """For 8-bit pixels whose device texels are 8- or 16-bit unsigned normalised RGBA (no
    sRGB encode), the tables from a byte to the device value of a colour channel and of
    alpha: `write_texels` then makes the texels on the host, straight into the staging
    buffer, and one copy writes mip 0. A table lookup costs a fraction of
    ``texture_convert.comp`` on a CPU driver (~100 ms for a 2048² RGB map on lavapipe),
    and gives the same values: the kernel's float32 decode rounded as the table's float64
    one, within a step of the format. None: the kernel converts."""
    info = format_info(texture.format)
    transfer = transfer_of(texture)
    if texture.pixels.dtype != np.uint8 or transfer == TRANSFER_ENCODE_SRGB:
        return None
    codes = np.arange(256)
    if info.dtype == np.uint8:
        if transfer != TRANSFER_NONE:
            return None
        same = codes.astype(np.uint8)
        return same, same
    if info.dtype != np.uint16 or info.srgb:
        return None
    alpha = (codes * 257).astype(np.uint16)  # exactly round(c / 255 · 65535)
    if transfer == TRANSFER_NONE:
        return alpha, alpha
    return np.round(srgb_to_linear(codes / 255.0) * 65535.0).astype(np.uint16), alpha


def write_texels(
    out: np.ndarray, pixels: np.ndarray, colour: np.ndarray, alpha: np.ndarray
) -> None:
    """``out`` (H, W, 4): the device texels of 8-bit ``pixels`` (H, W, 1-4) through the
    tables of `host_tables`, with the kernel's rules (1 channel grey, 2 grey and alpha, 3
    RGB, a missing alpha 1)."""
    channels = pixels.shape[2]
    identity = colour.dtype == np.uint8
    # Bands of rows: a lookup's index array (intp) stays small, in the cache.
    step = max(1, (1 << 16) // max(1, pixels.shape[1]))
    for y in range(0, pixels.shape[0], step):
        band, dst = pixels[y : y + step], out[y : y + step]
        rgb = band[..., :3] if channels >= 3 else band[..., :1]
        dst[..., :3] = rgb if identity else colour[rgb]
        if channels in (2, 4):
            a = band[..., channels - 1]
            dst[..., 3] = a if identity else alpha[a]
        else:
            dst[..., 3] = alpha[255]


class GpuTexture(Owner):
    """A `Texture` as a sampled, mipmapped device image: ``image`` (its ``view`` covers every
    level) and ``level_views`` (one per level, UNORM for an sRGB image).

    `upload_passes` gives the frame-graph passes that fill it (with `inputs` for the frame);
    `upload` runs them once. Made empty: nothing is on the GPU until they run.
    """

    def __init__(
        self,
        device: Device,
        texture: Texture,
        kernels: TextureKernels,
        blit: bool = True,
        import_host: bool = True,
        host_convert: bool = True,
    ) -> None:
        """``blit``: halve levels by a linear blit where both axes halve exactly (where the
        format allows it), the compute kernel otherwise (False: the kernel always).
        ``import_host``: read the texture's pixels in place where the device can import
        host memory (`HostBuffer`; the pixels must not change until the upload has run),
        else through a staging copy (False: always the copy). ``host_convert``: 8-bit
        pixels that need converting are converted on the host, into the staging buffer
        (`host_tables`; False: by ``texture_convert.comp``)."""
        self.device = device
        self.import_host = import_host
        self.texture = texture
        self.kernels = kernels
        info = format_info(texture.format)
        need = vk.VK_FORMAT_FEATURE_BLIT_SRC_BIT | vk.VK_FORMAT_FEATURE_BLIT_DST_BIT
        need |= vk.VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT
        self.blit = blit and device.format_features(info.vk_format) & need == need
        self.levels = texture.levels
        # What only the upload reads (the staging buffer, the upload's descriptor sets).
        self._upload_only = Owner()
        self.staging: Buffer | None = None
        usage = (
            vk.VK_IMAGE_USAGE_SAMPLED_BIT
            | vk.VK_IMAGE_USAGE_STORAGE_BIT
            | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT
            | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT
        )
        storage_format = _UNORM_VIEW.get(info.vk_format, info.vk_format)
        self.image: Image | None = self.own(
            Image(
                device,
                texture.width,
                texture.height,
                info.vk_format,
                usage,
                mip_levels=self.levels,
                name=texture.name or "texture",
                flags=_MUTABLE if storage_format != info.vk_format else 0,
                # The view of every level samples; only the UNORM level views are storage.
                view_usage=vk.VK_IMAGE_USAGE_SAMPLED_BIT | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
            )
        )
        # The staging buffer and the upload's sets go early (`release_staging`), else first.
        self.defer(self.release_staging)
        image = self.image
        self.level_views = [
            image.create_view(vk.VK_IMAGE_VIEW_TYPE_2D, k, 1, fmt=storage_format)
            for k in range(self.levels)
        ]
        # The image's pages are new: huge pages make their first write (the copy or
        # conversion, then each level) cheap under a CPU driver (host_memory).
        req = vk.vkGetImageMemoryRequirements(device.device, image.image)
        advise_device_memory(device, image.memory, int(req.size), req.memoryTypeBits)
        self.host_converted = False  # the device texels made on the host (`host_tables`)
        self._stage(np.ascontiguousarray(texture.pixels), f"{image.name} staging", host_convert)

    def _stage(self, host: np.ndarray, name: str, host_convert: bool) -> None:
        """``staging``: the host texels as a buffer the upload reads, the array's own pages
        where the device can import them (no copy), else a new buffer holding a copy, or
        the device texels written straight into it (`host_tables`)."""
        usage = vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT | vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
        tables = host_tables(self.texture) if host_convert and not self.direct else None
        if tables is None and self.import_host and HostBuffer.importable(self.device, host):
            self.staging = self._upload_only.own(HostBuffer(self.device, host, usage, name=name))
            return
        info = format_info(self.texture.format)
        t = self.texture
        size = t.width * t.height * info.texel_bytes if tables is not None else host.nbytes
        staging = self.staging = self._upload_only.own(
            Buffer(self.device, (size + 3) // 4 * 4, usage, name=name)
        )
        if self.device.info.device_type == "cpu":  # malloc'd pages (host_memory)
            advise_huge_pages(staging.bytes.ctypes.data, staging.size)
        if tables is None:
            staging.write(host)
            return
        texels = staging.view(info.dtype, (t.height, t.width, 4))
        write_texels(texels, host, *tables)
        self.host_converted = True

    @property
    def staging_offset(self) -> int:
        """Where the texels start in the staging buffer (bytes)."""
        return self.staging.offset if isinstance(self.staging, HostBuffer) else 0

    @property
    def direct(self) -> bool:
        """Whether the host bytes are the device texels (one copy, no conversion pass)."""
        t = self.texture
        return self.host_converted or (
            t.channels == 4
            and t.pixels.dtype == format_info(t.format).dtype
            and transfer_of(t) == TRANSFER_NONE
        )

    def upload_passes(self) -> list[Pass]:
        """Fill mip 0 (copy or conversion), generate the other levels, leave it sampled.

        Each level is a graph resource of its own (`ImageLevel`), so a level being written
        (transfer or storage) and the level above being read (transfer source or sampled)
        are each in their own layout, and every barrier covers one level."""
        img, k = self.image, self.kernels
        assert img is not None and self.staging is not None
        levels = [ImageLevel(img, level) for level in range(self.levels)]
        name = img.name
        passes: list[Pass] = []
        if self.direct:
            passes.append(
                UploadPass(
                    f"{name}: upload",
                    self.staging,
                    levels[0],
                    label="upload",
                    offset=self.staging_offset,
                )
            )
        else:
            ds = self._set(k.convert)
            ds.write_buffer("host_words", self.staging)
            ds.write_image("level0", self.level_views[0], layout_of("storage_write", img))
            t = self.texture
            push = layouts.push_bytes(
                _CONVERT_PUSH,
                host_type=_HOST_TYPES[t.pixels.dtype.name],
                channels=t.channels,
                transfer=transfer_of(t),
                first_word=self.staging_offset // 4,
            )
            passes.append(
                ComputePass(
                    f"{name}: convert",
                    k.convert,
                    ds,
                    [
                        Use(self.staging, "storage_read"),
                        Use(levels[0], "storage_write", discard=True),
                    ],
                    groups=workgroups(t.width, t.height, _GROUP),
                    label="upload",
                    push=push,
                )
            )
        srgb = layouts.push_bytes(_MIP_PUSH, srgb=int(format_info(self.texture.format).srgb))
        for level in range(1, self.levels):
            above, this = levels[level - 1], levels[level]
            if (above.width, above.height) == (2 * this.width, 2 * this.height) and self.blit:
                # An exact halving: a linear blit samples at the corner of each 2×2 block,
                # the 2×2 mean (in linear space for sRGB), ~10× faster than the kernel.
                passes.append(MipBlitPass(f"{name}: mip {level}", above, this, label="mipmaps"))
                continue
            ds = self._set(k.mip)
            ds.write_image(
                "src", self.level_views[level - 1], layout_of("sampled", above), k.fetch.handle
            )
            ds.write_image("dst", self.level_views[level], layout_of("storage_write", this))
            passes.append(
                ComputePass(
                    f"{name}: mip {level}",
                    k.mip,
                    ds,
                    [Use(above, "sampled"), Use(this, "storage_write", discard=True)],
                    groups=workgroups(this.width, this.height, _GROUP),
                    label="mipmaps",
                    push=srgb,
                )
            )
        passes.append(
            LeavePass(f"{name}: to shaders", [Use(lv, "sampled") for lv in levels], label="mipmaps")
        )
        return passes

    def inputs(self) -> list[Buffer]:
        """What the host wrote for the upload: the staging buffer."""
        assert self.staging is not None
        return [self.staging]

    def upload(self, timer: PassTimer | None = None) -> None:
        """Run the upload passes once and free the staging buffer (``timer``: GPU
        timestamps of the labels ``upload`` and ``mipmaps``)."""
        run_once(self.device, self.upload_passes(), self.inputs(), timer)
        self.release_staging()

    def release_staging(self) -> None:
        """Free the staging buffer and the upload's descriptor sets (after the upload ran)."""
        self._upload_only.close()
        self.staging = None

    def _set(self, pipeline: ComputePipeline) -> DescriptorSet:
        return self._upload_only.own(DescriptorSet(pipeline.layout))


def upload(
    device: Device, texture: Texture, kernels: TextureKernels, blit: bool = True
) -> GpuTexture:
    """``texture`` uploaded and mipmapped now (one submission); ``blit`` as `GpuTexture`."""
    with closed_on_error(GpuTexture(device, texture, kernels, blit)) as gpu:
        gpu.upload()
    return gpu


class LevelReadback(Owner):
    """Copies every mip level of an image into one mapped buffer (for tests and users who
    want the generated levels as numpy arrays)."""

    name = label = "level_readback"
    queue = "compute"

    def __init__(self, device: Device, image: Image) -> None:
        self.image = image
        self.info = format_info(image.format)
        self.offsets: list[int] = []
        offset = 0
        for level in range(image.mip_levels):
            w, h = mip_size(image.width, image.height, level)
            self.offsets.append(offset)
            offset += (w * h * self.info.texel_bytes + 255) // 256 * 256
        self.buffer = self.own(
            Buffer(device, offset, vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT, name="levels")
        )

    def uses(self) -> Sequence[Use]:
        return [Use(self.image, "transfer_src"), Use(self.buffer, "transfer_dst")]

    def record(self, cmd: object) -> None:
        img = self.image
        regions = []
        for level, offset in enumerate(self.offsets):
            w, h = mip_size(img.width, img.height, level)
            regions.append(buffer_image_copy(img.aspect, w, h, level, offset=offset))
        vk.vkCmdCopyImageToBuffer(
            cmd,
            img.image,
            layout_of("transfer_src", img),
            self.buffer.buffer,
            len(regions),
            regions,
        )

    def read(self, device: Device) -> list[np.ndarray]:
        """Run the copy once (the image is an input, left as it was) and return each level
        as an (H, W, 4) array of the format's texel type (copies)."""
        passes: list[Pass] = [self, LeavePass("levels_host", [Use(self.buffer, "host_read")])]
        run_once(device, passes, inputs=[self.image])
        out = []
        for level, offset in enumerate(self.offsets):
            w, h = mip_size(self.image.width, self.image.height, level)
            shape = (h, w, self.info.channels)
            out.append(self.buffer.view(self.info.dtype, shape, offset=offset).copy())
        return out
