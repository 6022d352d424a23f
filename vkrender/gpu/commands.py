"""Command buffers, fences and timestamp queries (barriers: `vkrender.gpu.graph`).

A `CommandBuffer` is recorded once and may be submitted many times (``submit``); `one_shot`
records, submits and waits in a ``with`` block for uploads and set-up work.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from ..errors import ClosedError
from ._vk import vk
from .device import Device
from .ownership import Owner

_FENCE_TIMEOUT_NS = 120 * 10**9


class CommandBuffer(Owner):
    """A primary command buffer with its own fence; record with ``begin``/``end``."""

    def __init__(self, device: Device) -> None:
        device.check_open()
        self.device = device
        dev, pool = device.device, device.command_pool
        handle = self.handle = vk.vkAllocateCommandBuffers(
            dev,
            vk.VkCommandBufferAllocateInfo(
                commandPool=pool,
                level=vk.VK_COMMAND_BUFFER_LEVEL_PRIMARY,
                commandBufferCount=1,
            ),
        )[0]
        self.defer(device.while_open(lambda: vk.vkFreeCommandBuffers(dev, pool, 1, [handle])))
        self.fence = vk.vkCreateFence(dev, vk.VkFenceCreateInfo(), None)
        self.defer(device.undo(vk.vkDestroyFence, self.fence))
        self._pending = False
        self.defer(self.wait)  # the last submission finishes before anything is freed
        self._submit_info = vk.VkSubmitInfo(commandBufferCount=1, pCommandBuffers=[self.handle])

    def _check_open(self) -> None:
        if self.closed or self.device.closed:
            raise ClosedError("this command buffer is closed (or its device is)")

    def begin(self, one_time: bool = False) -> object:
        """Start recording (resets the buffer); returns the raw handle for vkCmd* calls."""
        self._check_open()
        self.wait()
        vk.vkResetCommandBuffer(self.handle, 0)
        flags = vk.VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT if one_time else 0
        vk.vkBeginCommandBuffer(self.handle, vk.VkCommandBufferBeginInfo(flags=flags))
        return self.handle

    def end(self) -> None:
        vk.vkEndCommandBuffer(self.handle)

    def submit(self) -> None:
        """Queue the recorded commands; call ``wait`` before reading results."""
        self._check_open()
        self.wait()
        vk.vkResetFences(self.device.device, 1, [self.fence])
        vk.vkQueueSubmit(self.device.queue, 1, [self._submit_info], self.fence)
        self._pending = True

    def wait(self) -> None:
        if self._pending and not self.device.closed:
            vk.vkWaitForFences(self.device.device, 1, [self.fence], vk.VK_TRUE, _FENCE_TIMEOUT_NS)
            self._pending = False

    def run(self) -> None:
        """Submit and wait."""
        self.submit()
        self.wait()


@contextmanager
def one_shot(device: Device) -> Iterator[object]:
    """Record commands in the block; they are submitted and waited for on exit."""
    with CommandBuffer(device) as cb:
        cmd = cb.begin(one_time=True)
        yield cmd
        cb.end()
        cb.run()


class TimestampQueries(Owner):
    """A pool of GPU timestamps, for the time each pass of a frame takes."""

    def __init__(self, device: Device, count: int) -> None:
        device.check_open()
        self.device = device
        self.count = count
        self.pool = vk.vkCreateQueryPool(
            device.device,
            vk.VkQueryPoolCreateInfo(queryType=vk.VK_QUERY_TYPE_TIMESTAMP, queryCount=count),
            None,
        )
        self.defer(device.undo(vk.vkDestroyQueryPool, self.pool))
        self.period_ns = device.info.timestamp_period_ns

    def reset(self, cmd: object) -> None:
        vk.vkCmdResetQueryPool(cmd, self.pool, 0, self.count)

    def write(
        self, cmd: object, index: int, stage: int = vk.VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT
    ) -> None:
        vk.vkCmdWriteTimestamp(cmd, stage, self.pool, index)

    def read_ms(self, count: int | None = None) -> list[float]:
        """The first ``count`` timestamps (all by default), in ms since the first one."""
        if self.closed or self.device.closed:
            raise ClosedError("these timestamp queries are closed (or their device is)")
        n = self.count if count is None else count
        data = vk.ffi.new(f"uint64_t[{n}]")
        vk.vkGetQueryPoolResults(
            self.device.device,
            self.pool,
            0,
            n,
            8 * n,
            data,
            8,
            vk.VK_QUERY_RESULT_64_BIT | vk.VK_QUERY_RESULT_WAIT_BIT,
        )
        t0 = data[0]
        return [(data[i] - t0) * self.period_ns * 1e-6 for i in range(n)]
