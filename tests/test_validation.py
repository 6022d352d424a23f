"""The validation layer is really on in tests, and a message would be caught."""

from __future__ import annotations

from vkrender.gpu._vk import vk
from vkrender.gpu.device import PROCESS_LOG, Device


def test_validation_layer_reports_misuse():
    with Device(validation=True) as dev:
        assert dev.validation
        # An invalid call on purpose: a buffer of size 0 (VUID-VkBufferCreateInfo-size-00912).
        try:
            buf = vk.vkCreateBuffer(
                dev.device,
                vk.VkBufferCreateInfo(
                    size=0,
                    usage=vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                    sharingMode=vk.VK_SHARING_MODE_EXCLUSIVE,
                ),
                None,
            )
            vk.vkDestroyBuffer(dev.device, buf, None)
        except vk.VkError:
            pass
        messages = dev.log.take()
    assert any("size-00912" in m for m in messages), messages
    PROCESS_LOG.take()  # this test's own messages were expected


def test_device_reports_lavapipe_by_default():
    with Device(validation=True) as dev:
        assert dev.info.device_type == "cpu"
        assert dev.info.driver_name == "llvmpipe"
        assert dev.features["geometryShader"]
