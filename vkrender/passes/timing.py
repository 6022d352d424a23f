"""GPU timestamps around the passes of a recorded frame, reported per pass in ms."""
from __future__ import annotations

from ..gpu._vk import vk
from ..gpu.commands import TimestampQueries
from ..gpu.device import Device

MAX_MARKS = 16


class PassTimer:
    """Records a timestamp after each pass (``mark``) and reports the time between marks."""

    def __init__(self, device: Device) -> None:
        self.queries = TimestampQueries(device, MAX_MARKS)
        self.labels: list[str] = []

    def start(self, cmd: object) -> None:
        self.labels = []
        self.queries.reset(cmd)
        self.queries.write(cmd, 0, vk.VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT)

    def mark(self, cmd: object, label: str) -> None:
        """Close the pass ``label``: the time since the previous mark is charged to it."""
        self.labels.append(label)
        self.queries.write(cmd, len(self.labels), vk.VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT)

    def read_ms(self) -> dict[str, float]:
        t = self.queries.read_ms(len(self.labels) + 1)
        return {label: t[i + 1] - t[i] for i, label in enumerate(self.labels)}

    def close(self) -> None:
        self.queries.close()
