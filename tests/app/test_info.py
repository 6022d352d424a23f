"""`vkrender info [--json]` reports the device's own values: checked against what the
Vulkan API answers when asked directly through the ``vulkan`` bindings, here, without
vkrender's Device."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import vulkan as vk

ROOT = Path(__file__).resolve().parents[2]


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "vkrender", "info", *args],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
    )


def samples(bits: int) -> list[int]:
    return [1 << n for n in range(7) if bits & (1 << n)]


@pytest.fixture(scope="module")
def direct():
    """The CPU device's properties, limits, features and format support, asked of Vulkan
    directly (the device vkrender picks by default)."""
    app = vk.VkApplicationInfo(apiVersion=vk.VK_MAKE_VERSION(1, 3, 0))
    instance = vk.vkCreateInstance(vk.VkInstanceCreateInfo(pApplicationInfo=app), None)
    try:
        devices = vk.vkEnumeratePhysicalDevices(instance)
        pd = next(
            d
            for d in devices
            if vk.vkGetPhysicalDeviceProperties(d).deviceType == vk.VK_PHYSICAL_DEVICE_TYPE_CPU
        )
        props = vk.vkGetPhysicalDeviceProperties(pd)
        lim = props.limits
        v11 = vk.VkPhysicalDeviceVulkan11Features()
        v12 = vk.VkPhysicalDeviceVulkan12Features(pNext=v11)
        v13 = vk.VkPhysicalDeviceVulkan13Features(pNext=v12)
        feats = vk.VkPhysicalDeviceFeatures2(pNext=v13)
        vk.vkGetPhysicalDeviceFeatures2(pd, feats)
        base = feats.features
        heaps = vk.vkGetPhysicalDeviceMemoryProperties(pd)
        formats = {
            name: vk.vkGetPhysicalDeviceFormatProperties(pd, fmt).optimalTilingFeatures
            for name, fmt in (
                ("rgba8", vk.VK_FORMAT_R8G8B8A8_UNORM),
                ("rgba8_srgb", vk.VK_FORMAT_R8G8B8A8_SRGB),
                ("rgb565", vk.VK_FORMAT_R5G6B5_UNORM_PACK16),
                ("rgba32f", vk.VK_FORMAT_R32G32B32A32_SFLOAT),
            )
        }
        v = props.apiVersion
        yield {
            "name": props.deviceName,
            "api": f"{v >> 22}.{(v >> 12) & 0x3FF}.{v & 0xFFF}",
            "limits": {
                "maxImageDimension2D": lim.maxImageDimension2D,
                "maxImageDimensionCube": lim.maxImageDimensionCube,
                "maxFramebufferWidth": lim.maxFramebufferWidth,
                "maxFramebufferHeight": lim.maxFramebufferHeight,
                "maxStorageBufferRange": lim.maxStorageBufferRange,
                "maxUniformBufferRange": lim.maxUniformBufferRange,
                "maxColorAttachments": lim.maxColorAttachments,
                "maxSamplerAnisotropy": lim.maxSamplerAnisotropy,
                "msaaSampleCounts": samples(
                    lim.framebufferColorSampleCounts
                    & lim.framebufferDepthSampleCounts
                    & lim.sampledImageColorSampleCounts
                    & lim.sampledImageDepthSampleCounts
                ),
                "maxComputeWorkGroupSize": [lim.maxComputeWorkGroupSize[i] for i in range(3)],
                "largestHeapBytes": max(
                    heaps.memoryHeaps[i].size for i in range(heaps.memoryHeapCount)
                ),
            },
            "features": {
                "geometryShader": bool(base.geometryShader),
                "independentBlend": bool(base.independentBlend),
                "samplerAnisotropy": bool(base.samplerAnisotropy),
                "imageCubeArray": bool(base.imageCubeArray),
                "multiDrawIndirect": bool(base.multiDrawIndirect),
                "multiview": bool(v11.multiview),
                "samplerMirrorClampToEdge": bool(v12.samplerMirrorClampToEdge),
                "synchronization2": bool(v13.synchronization2),
            },
            "formats": formats,
        }
    finally:
        vk.vkDestroyInstance(instance, None)


def test_info_json_is_the_devices_values(direct):
    proc = cli("--json")
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    assert report["device"]["name"] == direct["name"]
    assert report["device"]["apiVersion"] == direct["api"]
    assert report["device"]["type"] == "cpu" and report["device"]["driverName"]
    for key, value in direct["limits"].items():
        assert report["limits"][key] == value, key
    for key, value in direct["features"].items():
        assert report["features"][key] is value, key
    for name, bits in direct["formats"].items():
        caps = report["outputFormats"][name]
        assert caps["colorAttachment"] == bool(bits & vk.VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT)
        assert caps["storageImage"] == bool(bits & vk.VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT)
        assert caps["blend"] == bool(bits & vk.VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BLEND_BIT)
    assert report["fileTypes"] == [".png", ".jpg", ".jpeg", ".exr", ".npy"]
    assert 1 in report["limits"]["msaaSampleCounts"]


def test_info_text_shows_the_same_values(direct):
    proc = cli()
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].startswith(f"device: {direct['name']} (cpu")
    assert f"api: {direct['api']}" in lines
    rows = {line.split()[0]: line.split(None, 1)[1] for line in lines if line.startswith("  ")}
    for key in ("maxImageDimension2D", "maxStorageBufferRange", "largestHeapBytes"):
        assert rows[key] == str(direct["limits"][key]), key
    assert rows["msaaSampleCounts"] == ", ".join(map(str, direct["limits"]["msaaSampleCounts"]))
    for key, value in direct["features"].items():
        assert rows[key] == ("yes" if value else "no"), key
    assert "file types: .png, .jpg, .jpeg, .exr, .npy" in lines
