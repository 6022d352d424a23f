"""What one render may ask of the device and of the host, checked before anything is
allocated, so that a size the device cannot hold is refused with its numbers instead of
failing inside Vulkan (or paging the machine to death).

The estimate counts every image a technique renders into and the mapped buffer its
readback copies them to (SPEC §6: forward colour + linear + depth; deferred also the
G-buffer's albedo, normal, instance and the lights-per-pixel count), plus the host copy
`PreparedFrame.frame` makes; a frame with surface AOVs is checked again with their buffer,
targets and copies (`check_memory`'s ``aovs``). Scene buffers are not counted: they grow with the
scene, not the size, and their allocations are checked (and named) as they are made.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

from .errors import LimitError
from .gpu.device import Device
from .gpu.formats import FormatInfo
from .options import Technique

# Bytes per pixel of the images each technique owns besides the display colour.
_LINEAR, _DEPTH = 16, 4  # RGBA32F linear radiance, D32F depth
_GBUFFER = (4, 4, 2)  # albedo RGBA8, normal RG16_SNORM, instance R16_UINT
_LIGHT_COUNT = 2  # R16_UINT
_READBACK_ALIGN = 256  # each image's copy starts at a multiple (vkrender.gpu.readback)
HOST_FRACTION = 0.75
"""A render may take at most this share of the machine's physical memory."""


def _texel_bytes(output: FormatInfo, technique: Technique) -> list[int]:
    """Bytes per pixel of each image ``technique`` renders into (and reads back)."""
    sizes = [output.texel_bytes, _LINEAR, _DEPTH]
    if technique == "deferred":
        sizes += [*_GBUFFER, _LIGHT_COUNT]
    return sizes


def attachment_bytes(
    width: int, height: int, output: FormatInfo, technique: Technique, samples: int = 1
) -> int:
    """Device memory of the images ``technique`` renders into at ``width``×``height``;
    with ``samples`` > 1 (forward MSAA) also the multisampled linear and depth images."""
    multisampled = (_LINEAR + _DEPTH) * samples if samples > 1 and technique == "forward" else 0
    return sum(width * height * b for b in _texel_bytes(output, technique)) + (
        width * height * multisampled
    )


def render_bytes(
    width: int, height: int, output: FormatInfo, technique: Technique, samples: int = 1
) -> int:
    """Device memory one prepared frame with a full readback needs: the images, and the
    readback buffer that holds a copy of each output (each copy aligned to 256 bytes)."""
    align = _READBACK_ALIGN
    readback = sum(
        (width * height * b + align - 1) // align * align for b in _texel_bytes(output, technique)
    )
    return attachment_bytes(width, height, output, technique, samples) + readback


def host_limit() -> int | None:
    """HOST_FRACTION of the machine's physical memory, or None where it cannot be read."""
    try:
        return int(HOST_FRACTION * os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def check_size(device: Device, width: int, height: int) -> None:
    """Refuse a size beyond the device's 2-D image and framebuffer limits."""
    limits = device.limits
    max_w = min(int(limits.maxImageDimension2D), int(limits.maxFramebufferWidth))
    max_h = min(int(limits.maxImageDimension2D), int(limits.maxFramebufferHeight))
    if width > max_w or height > max_h:
        raise LimitError(
            f"render size {width}x{height} exceeds {device.info.name}'s limit of "
            f"{max_w}x{max_h} (maxImageDimension2D / maxFramebufferWidth, Height)"
        )


# Bytes per pixel the AOVs add (vkrender.techniques.aovs): the surface pass's host buffer
# (4-byte words: z_depth 1, normals 3, instance ids 1) and the frame's copies of them; and
# the targets forward draws them into: its two AOV targets (RG16 normal, R16 instance), or
# with MSAA a one-sample G-buffer pass (albedo, normal, instance, depth): the larger counted.
_AOV_WORDS = {"z_depth": 1, "normals": 3, "instance_ids": 1}
_FORWARD_AOV_TARGETS = sum(_GBUFFER) + _DEPTH


def aov_bytes(width: int, height: int, technique: Technique, aovs: Sequence[str]) -> int:
    """Device memory the surface AOVs among ``aovs`` add to a frame: their buffer, and
    forward's targets for normals or ids (0 without surface AOVs)."""
    words = sum(_AOV_WORDS.get(a, 0) for a in aovs)
    targets = _FORWARD_AOV_TARGETS if technique == "forward" and words > 1 else 0
    return width * height * (4 * words + targets) if words else 0


def check_memory(
    device: Device,
    width: int,
    height: int,
    output: FormatInfo,
    technique: Technique,
    held: int = 0,
    what: str | None = None,
    samples: int = 1,
    aovs: Sequence[str] = (),
) -> int:
    """Refuse a render of ``technique`` whose images and readback, with the buffer and
    targets of its surface ``aovs`` (plus ``held`` bytes the renderer already holds),
    exceed the device heap, its largest allocation or the host limit; returns the bytes it
    needs. ``what`` names the render in the error (default: the technique, size and AOVs)."""
    extra = aov_bytes(width, height, technique, aovs)
    need = render_bytes(width, height, output, technique, samples) + extra
    size = what or f"{technique} render of {width}x{height} {output.name}" + (
        f" with AOVs {', '.join(aovs)}" if extra else ""
    )
    total = need + held
    if total > device.heap_bytes:
        parts = "images, readback and the AOVs' buffer" if extra else "images and readback"
        raise LimitError(
            f"{size} needs {_mib(total)} of device memory ({parts}"
            f"{', with what the renderer holds' if held else ''}); "
            f"{device.info.name}'s heap holds {_mib(device.heap_bytes)}"
        )
    # The linear radiance image (multisampled with MSAA), and its readback.
    largest = width * height * _LINEAR * (samples if technique == "forward" else 1)
    if largest > device.max_allocation_bytes:
        raise LimitError(
            f"{size} needs one allocation of {_mib(largest)} (the linear image); "
            f"{device.info.name} allows at most {_mib(device.max_allocation_bytes)}"
        )
    host = host_limit()
    # On a CPU device the images live in host memory too; the frame's copy comes on top
    # (the one-sample outputs, and each AOV's array: as many bytes as its buffer's words).
    words = sum(_AOV_WORDS.get(a, 0) for a in aovs)
    copy = attachment_bytes(width, height, output, technique) + width * height * 4 * words
    host_need = total + copy if device.info.device_type == "cpu" else copy
    if host is not None and host_need > host:
        raise LimitError(
            f"{size} needs {_mib(host_need)} of host memory (images, readback and the "
            f"frame's copy); the limit is {_mib(host)} ({HOST_FRACTION:.0%} of this machine's)"
        )
    return need


def _mib(n: int) -> str:
    return f"{n / 2**20:.1f} MiB"
