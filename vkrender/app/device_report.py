"""What the Vulkan device offers that vkrender uses: `vkrender info` as a dict and as text.

`report(device)` gathers, from the open `Device`: the device and driver (name, type, driver
name and info, Vulkan API and driver versions, vendor and device ids); the limits that
bound a render (largest 2D and cube image, framebuffer size, image array layers, colour
attachments, the MSAA sample counts ``Renderer(msaa=...)`` can use (a colour + depth
framebuffer whose samples the resolve reads: `vkrender.techniques.msaa`), storage and
uniform buffer ranges, push constants, anisotropy, compute work-group limits, the
timestamp period, the largest memory heap and allocation); the renderer's output formats
and what the device can do with each (render to, blend into, write as a storage image, as
`vkrender.Renderer(output_format=...)` needs them); the file types `-o` writes; and the
optional features vkrender enables when present (geometry shader, independentBlend,
samplerAnisotropy, ...). `text(report)` lays the same out for a terminal.
"""

from __future__ import annotations

from typing import Any

from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.formats import FORMATS
from ..options import SAMPLE_COUNTS
from ..techniques.msaa import device_sample_counts

SAMPLE_BITS = SAMPLE_COUNTS  # VK_SAMPLE_COUNT_n_BIT == n


def sample_counts(bits: int) -> list[int]:
    """The sample counts set in a VkSampleCountFlags value (bit n means 2^n samples)."""
    return [n for n in SAMPLE_BITS if bits & n]


def _version(v: int) -> str:
    return f"{v >> 22}.{(v >> 12) & 0x3FF}.{v & 0xFFF}"


def report(device: Device) -> dict[str, Any]:
    """The device, its limits, formats and features as a JSON-ready dict."""
    from ..io.files import OUTPUT_TYPES
    from ..renderer import Renderer

    info = device.info
    props = vk.vkGetPhysicalDeviceProperties(device.physical_device)
    lim = props.limits
    limits = {
        "maxImageDimension2D": int(lim.maxImageDimension2D),
        "maxImageDimensionCube": int(lim.maxImageDimensionCube),
        "maxImageArrayLayers": int(lim.maxImageArrayLayers),
        "maxFramebufferWidth": int(lim.maxFramebufferWidth),
        "maxFramebufferHeight": int(lim.maxFramebufferHeight),
        "maxColorAttachments": int(lim.maxColorAttachments),
        "msaaSampleCounts": list(device_sample_counts(device)),
        "framebufferColorSampleCounts": sample_counts(int(lim.framebufferColorSampleCounts)),
        "framebufferDepthSampleCounts": sample_counts(int(lim.framebufferDepthSampleCounts)),
        "maxStorageBufferRange": int(lim.maxStorageBufferRange),
        "maxUniformBufferRange": int(lim.maxUniformBufferRange),
        "maxPushConstantsSize": int(lim.maxPushConstantsSize),
        "maxBoundDescriptorSets": int(lim.maxBoundDescriptorSets),
        "maxSamplerAnisotropy": float(lim.maxSamplerAnisotropy),
        "maxComputeWorkGroupInvocations": int(lim.maxComputeWorkGroupInvocations),
        "maxComputeWorkGroupSize": [int(lim.maxComputeWorkGroupSize[i]) for i in range(3)],
        "maxComputeSharedMemorySize": int(lim.maxComputeSharedMemorySize),
        "timestampPeriodNs": float(lim.timestampPeriod),
        "largestHeapBytes": int(device.heap_bytes),
        "maxMemoryAllocationSize": int(device.max_allocation_bytes),
    }
    formats = {}
    for name in Renderer.OUTPUT_FORMATS:
        bits = device.format_features(FORMATS[name].vk_format)
        formats[name] = {
            "colorAttachment": bool(bits & vk.VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT),
            "blend": bool(bits & vk.VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BLEND_BIT),
            "storageImage": bool(bits & vk.VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT),
        }
    return {
        "device": {
            "name": info.name,
            "type": info.device_type,
            "driverName": info.driver_name,
            "driverInfo": info.driver_info,
            "apiVersion": info.api_version,
            "driverVersion": _version(int(props.driverVersion)),
            "vendorID": int(props.vendorID),
            "deviceID": int(props.deviceID),
        },
        "limits": limits,
        "outputFormats": formats,
        "fileTypes": list(OUTPUT_TYPES),
        "features": dict(device.features),
    }


def text(r: dict[str, Any]) -> str:
    """`report`'s dict as aligned ``key: value`` lines under section headings."""
    d = r["device"]
    lines = [
        f"device: {d['name']} ({d['type']}, vendor 0x{d['vendorID']:04x}, "
        f"device 0x{d['deviceID']:04x})",
        f"driver: {d['driverName']} {d['driverInfo']} (driver version {d['driverVersion']})",
        f"api: {d['apiVersion']}",
        "limits:",
    ]
    width = max(len(k) for part in ("limits", "outputFormats", "features") for k in r[part])
    for key, value in r["limits"].items():
        shown = ", ".join(map(str, value)) if isinstance(value, list) else value
        lines.append(f"  {key:<{width}}  {shown}")
    lines.append("output formats (render to / blend / storage image):")
    for name, caps in r["outputFormats"].items():
        marks = " / ".join("yes" if caps[k] else "no" for k in caps)
        lines.append(f"  {name:<{width}}  {marks}")
    lines.append("file types: " + ", ".join(r["fileTypes"]))
    lines.append("features:")
    for name, present in r["features"].items():
        lines.append(f"  {name:<{width}}  {'yes' if present else 'no'}")
    return "\n".join(lines)
