"""Generic frame-graph passes: a compute dispatch, a buffer fill, an image clear, a host
read. Each states its uses and records one kind of command, never a barrier."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

from ._vk import vk
from .graph import Use, layout_of
from .memory import Buffer, Image
from .pipelines import ComputePipeline, DescriptorSet


@dataclass
class ComputePass:
    """Bind ``pipeline`` with ``descriptors`` and dispatch ``groups`` workgroups, or as
    many as ``indirect`` (a buffer whose first 12 bytes are the group counts) says."""

    name: str
    pipeline: ComputePipeline
    descriptors: DescriptorSet
    use_list: Sequence[Use]
    groups: tuple[int, int, int] = (1, 1, 1)
    indirect: Buffer | None = None
    label: str = ""
    queue: str = "compute"

    def __post_init__(self) -> None:
        self.label = self.label or self.name

    def uses(self) -> Sequence[Use]:
        extra = [Use(self.indirect, "indirect")] if self.indirect is not None else []
        return [*self.use_list, *extra]

    def record(self, cmd: object) -> None:
        vk.vkCmdBindPipeline(cmd, vk.VK_PIPELINE_BIND_POINT_COMPUTE, self.pipeline.handle)
        vk.vkCmdBindDescriptorSets(cmd, vk.VK_PIPELINE_BIND_POINT_COMPUTE,
                                   self.pipeline.layout.handle, 0, 1,
                                   [self.descriptors.handle], 0, None)
        if self.indirect is not None:
            vk.vkCmdDispatchIndirect(cmd, self.indirect.buffer, 0)
        else:
            vk.vkCmdDispatch(cmd, *self.groups)


@dataclass
class FillPass:
    """Fill ``size`` bytes of ``buffer`` from ``offset`` with the 32-bit word ``value``."""

    name: str
    buffer: Buffer
    offset: int = 0
    size: int = vk.VK_WHOLE_SIZE
    value: int = 0
    label: str = ""
    queue: str = "compute"

    def __post_init__(self) -> None:
        self.label = self.label or self.name

    def uses(self) -> Sequence[Use]:
        return [Use(self.buffer, "transfer_dst")]

    def record(self, cmd: object) -> None:
        vk.vkCmdFillBuffer(cmd, self.buffer.buffer, self.offset, self.size, self.value)


@dataclass
class ClearPass:
    """Clear whole colour images, each to its value (a VkClearColorValue)."""

    name: str
    clears: Sequence[tuple[Image, object]]
    label: str = ""
    queue: str = "compute"

    def __post_init__(self) -> None:
        self.label = self.label or self.name

    def uses(self) -> Sequence[Use]:
        return [Use(img, "transfer_dst", discard=True) for img, _ in self.clears]

    def record(self, cmd: object) -> None:
        for img, value in self.clears:
            vk.vkCmdClearColorImage(cmd, img.image, layout_of("transfer_dst", img),
                                    value, 1, [img.subresource_range()])


@dataclass
class HostReadPass:
    """No commands: the host reads ``buffers`` after the frame (the graph makes the GPU's
    writes visible to it)."""

    name: str
    buffers: Sequence[Buffer] = field(default_factory=list)
    label: str = ""
    queue: str = "compute"

    def __post_init__(self) -> None:
        self.label = self.label or self.name

    def uses(self) -> Sequence[Use]:
        return [Use(b, "host_read") for b in self.buffers]

    def record(self, cmd: object) -> None:
        """Nothing to record."""
