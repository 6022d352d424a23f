"""The depth pyramid built on the GPU from a depth image (SPEC §7), and its readback.

`DepthPyramidPass` owns an RG32F image with one mip per pyramid level (sizes and footprints
of `vkrender.hiz`), one storage view per mip, the pipelines and their descriptor sets, and
gives the frame graph its passes. Two methods:

- ``"levels"``: the lecture's level-by-level reduction, one dispatch per level:
  ``hiz_reduce_depth.comp`` level 1 from the depth (storing level 0 as it reads it),
  ``hiz_reduce.comp`` each next level (``hiz_seed.comp`` copies a 1×1 depth).
- ``"single"``: few dispatches (``hiz_spd_depth.comp``, then ``hiz_spd.comp``): an 8×8
  workgroup reduces a 64×64 tile of a level into the four levels below it through shared
  memory, in the manner of AMD's single-pass downsampler; one dispatch per four levels
  (3 for 4096²).

Both make the levels that a reduction of the level above cannot give exactly (those
below an odd level: `vkrender.hiz.level_plan`) straight from level 0, in two dispatches
per such level (``hiz_direct_rows.comp`` along x into a scratch image of level-0 rows, from
level 0 or from an earlier such level's columns where those tile it exactly;
``hiz_direct_cols.comp`` along y); a run of "single" levels stops before each.

The whole pyramid stays in GENERAL while it is built (the graph tracks layouts per image,
not per mip); consecutive dispatches are ordered by the graph's barriers.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import Protocol, TypeVar

import numpy as np

from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.graph import Pass, Use, layout_of
from ..gpu.memory import Buffer, Image
from ..gpu.passes import ComputePass, LeavePass
from ..gpu.pipelines import ComputePipeline, DescriptorSet, SpecValues
from ..gpu.samplers import Sampler
from ..hiz import DepthPyramid, level_plan, level_shapes, rows_sources
from ..options import PYRAMID_METHODS, PyramidMethod, check_choice

PYRAMID_FORMAT = vk.VK_FORMAT_R32G32_SFLOAT
METHODS = PYRAMID_METHODS
# On lavapipe one dispatch per level is the faster (BENCHMARKS.md: its threads pay for
# shared memory and barriers); a GPU favours "single".
DEFAULT_METHOD: PyramidMethod = "levels"
GROUP = 8  # hiz_seed / hiz_reduce workgroups are GROUP × GROUP
SPD_LEVELS = 4  # levels per hiz_spd dispatch (SPD_MAX_LEVELS in glsl/lib/hiz_spd.glsl)
SPD_TILE = 4  # texels per axis of its last level a hiz_spd workgroup owns (SPD_TILE)


class _Closable(Protocol):
    def close(self) -> None: ...


C = TypeVar("C", bound=_Closable)


def pyramid_method(name: str) -> str:
    check_choice(name, METHODS, "depth pyramid method")
    return name


class DepthPyramidPass:
    """The pyramid of ``depth`` (a D32F image a shader may sample), built by ``method``."""

    label = "depth_pyramid"

    def __init__(self, device: Device, depth: Image, method: str = "levels") -> None:
        self.device = device
        self.depth = depth
        self.method = pyramid_method(method)
        self.shapes = level_shapes(depth.height, depth.width)
        self.plan = level_plan(depth.height, depth.width)
        self._sources = rows_sources(depth.height, depth.width)  # direct level → its source
        # Each direct level's first column in the rows image: the levels side by side.
        self._columns: dict[int, int] = {}
        for k in self._sources:
            self._columns[k] = sum(self.shapes[m][1] for m in self._columns)
        self._closables: list[_Closable] = []
        self._direct: tuple[ComputePipeline, ComputePipeline] | None = None
        self._rows: Image | None = None
        try:
            self.image = self._own(
                Image(
                    device,
                    depth.width,
                    depth.height,
                    PYRAMID_FORMAT,
                    vk.VK_IMAGE_USAGE_STORAGE_BIT
                    | vk.VK_IMAGE_USAGE_SAMPLED_BIT
                    | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                    mip_levels=len(self.shapes),
                    name="depth_pyramid",
                )
            )
            self.mip_views = [
                self.image.create_view(vk.VK_IMAGE_VIEW_TYPE_2D, base_mip=k, mip_count=1)
                for k in range(len(self.shapes))
            ]
            self.sampler = self._own(Sampler(device, "nearest"))
            self._passes = (
                self._levels_passes() if self.method == "levels" else self._single_passes()
            )
        except BaseException:
            self.close()
            raise

    def _own(self, obj: C) -> C:
        """Keep ``obj`` to close with the pass (in reverse order)."""
        self._closables.append(obj)
        return obj

    def _set(self, pipeline: ComputePipeline) -> DescriptorSet:
        return self._own(DescriptorSet(pipeline.layout))

    def _direct_passes(self, k: int) -> list[Pass]:
        """Level ``k`` straight from level 0: its columns of the rows image along x (from
        level 0 or an earlier direct level's columns, `vkrender.hiz.rows_sources`), then
        the level along y."""
        if self._direct is None or self._rows is None:
            self._rows = self._own(
                Image(
                    self.device,
                    sum(self.shapes[m][1] for m in self._sources),
                    self.depth.height,
                    PYRAMID_FORMAT,
                    vk.VK_IMAGE_USAGE_STORAGE_BIT,
                    name="depth_pyramid_rows",
                )
            )
            self._direct = (
                self._own(ComputePipeline(self.device, "hiz_direct_rows.comp")),
                self._own(ComputePipeline(self.device, "hiz_direct_cols.comp")),
            )
        rows_pipeline, cols_pipeline = self._direct
        rows, general = self._rows, layout_of("storage", self.image)
        h, w = self.shapes[k]
        source = self._sources[k]
        src_width = self.shapes[source][1]
        src_column = self._columns[source] if source else -1
        rows_set = self._set(rows_pipeline)
        rows_set.write_image("base", self.mip_views[0], general)
        rows_set.write_image("rows", rows.view, layout_of("storage", rows))
        cols_set = self._set(cols_pipeline)
        cols_set.write_image("rows", rows.view, layout_of("storage", rows))
        cols_set.write_image("dst", self.mip_views[k], general)
        first = k == next(iter(self._sources))  # nothing in the rows image to keep yet
        return [
            ComputePass(
                f"hiz_direct_rows_{k}",
                rows_pipeline,
                rows_set,
                [
                    Use(self.image, "storage"),
                    Use(rows, "storage_write", discard=True) if first else Use(rows, "storage"),
                ],
                groups=(-(-w // GROUP), -(-self.depth.height // GROUP), 1),
                label=self.label,
                push=struct.pack("<4i", w, src_width, src_column, self._columns[k]),
            ),
            ComputePass(
                f"hiz_direct_cols_{k}",
                cols_pipeline,
                cols_set,
                [Use(rows, "storage"), Use(self.image, "storage")],
                groups=(-(-w // GROUP), -(-h // GROUP), 1),
                label=self.label,
                push=struct.pack("<i", self._columns[k]),
            ),
        ]

    def _levels_passes(self) -> list[Pass]:
        """Level 1 (and level 0) from the depth, then one dispatch per level from the one
        above; a 1×1 depth is only copied."""
        img, general = self.image, layout_of("storage", self.image)
        first = "hiz_reduce_depth.comp" if len(self.shapes) > 1 else "hiz_seed.comp"
        seed = self._own(ComputePipeline(self.device, first))
        ds = self._set(seed)
        ds.write_image(
            "depth", self.depth.view, layout_of("sampled", self.depth), self.sampler.handle
        )
        ds.write_image("dst0" if len(self.shapes) > 1 else "dst", self.mip_views[0], general)
        if len(self.shapes) > 1:
            ds.write_image("dst1", self.mip_views[1], general)
        h, w = self.shapes[min(1, len(self.shapes) - 1)]
        passes: list[Pass] = [
            ComputePass(
                "hiz_level_1",
                seed,
                ds,
                [Use(self.depth, "sampled"), Use(img, "storage_write", discard=True)],
                groups=(-(-w // GROUP), -(-h // GROUP), 1),
                label=self.label,
            )
        ]
        reduce = self._own(ComputePipeline(self.device, "hiz_reduce.comp"))
        for k in range(2, len(self.shapes)):
            if self.plan[k] == "direct":
                passes += self._direct_passes(k)
                continue
            ds = self._set(reduce)
            ds.write_image("src", self.mip_views[k - 1], general)
            ds.write_image("dst", self.mip_views[k], general)
            h, w = self.shapes[k]
            passes.append(
                ComputePass(
                    f"hiz_level_{k}",
                    reduce,
                    ds,
                    [Use(img, "storage")],
                    groups=(-(-w // GROUP), -(-h // GROUP), 1),
                    label=self.label,
                )
            )
        return passes

    def _single_passes(self) -> list[Pass]:
        """Level 0 and up to SPD_LEVELS levels from the depth in one dispatch, then up to
        SPD_LEVELS levels per dispatch from the last level written."""
        img, general = self.image, layout_of("storage", self.image)
        passes: list[Pass] = []
        pipelines: dict[tuple[bool, int], ComputePipeline] = {}
        src, last = 0, len(self.shapes) - 1
        while True:
            count = 0
            while count < min(SPD_LEVELS, last - src) and self.plan[src + count + 1] == "reduce":
                count += 1
            if count == 0 and passes:  # the next level from level 0 (level 1 never is)
                passes += self._direct_passes(src + 1)
                src += 1
                if src == last:
                    return passes
                continue
            first = not passes
            key = (first, count)
            if key not in pipelines:
                stage = "hiz_spd_depth.comp" if first else "hiz_spd.comp"
                spec: SpecValues = {"SPD_LEVELS": count}
                pipelines[key] = self._own(ComputePipeline(self.device, stage, spec))
            ds = self._set(pipelines[key])
            if first:
                sampled = layout_of("sampled", self.depth)
                ds.write_image("depth", self.depth.view, sampled, self.sampler.handle)
                ds.write_image("dst0", self.mip_views[0], general)
            else:
                ds.write_image("src", self.mip_views[src], general)
            for m in range(1, SPD_LEVELS + 1):  # unused ones alias the last level written
                ds.write_image(f"dst{m}", self.mip_views[src + min(m, count)], general)
            groups = [1, 1]
            for m in range(count + 1):
                size = self.shapes[src + m]
                owned = SPD_TILE << (count - m)
                for axis in (0, 1):
                    groups[axis] = max(groups[axis], -(-size[1 - axis] // owned))
            uses = (
                [Use(self.depth, "sampled"), Use(img, "storage_write", discard=True)]
                if first
                else [Use(img, "storage")]
            )
            passes.append(
                ComputePass(
                    f"hiz_spd_{src}",
                    pipelines[key],
                    ds,
                    uses,
                    groups=(groups[0], groups[1], 1),
                    label=self.label,
                )
            )
            src += count
            if src == last:
                return passes

    def passes(self) -> list[Pass]:
        """The dispatches that build every level, in order."""
        return list(self._passes)

    def close(self) -> None:
        for obj in reversed(self._closables):
            obj.close()
        self._closables.clear()


class PyramidReadback:
    """A mapped buffer holding every level of a pyramid image, and the pass copying them."""

    name = label = "depth_pyramid_readback"
    queue = "compute"

    def __init__(self, device: Device, image: Image, shapes: Sequence[tuple[int, int]]) -> None:
        self.image = image
        self.shapes = list(shapes)
        self.offsets = []
        offset = 0
        for h, w in self.shapes:
            self.offsets.append(offset)
            offset += (h * w * 8 + 255) // 256 * 256
        self.buffer = Buffer(
            device, offset, vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT, name="depth_pyramid_readback"
        )

    def passes(self) -> list[Pass]:
        return [self, LeavePass("pyramid_host", [Use(self.buffer, "host_read")], label=self.label)]

    def uses(self) -> list[Use]:
        return [Use(self.image, "transfer_src"), Use(self.buffer, "transfer_dst")]

    def record(self, cmd: object) -> None:
        regions = [
            vk.VkBufferImageCopy(
                bufferOffset=off,
                imageSubresource=vk.VkImageSubresourceLayers(
                    aspectMask=vk.VK_IMAGE_ASPECT_COLOR_BIT,
                    mipLevel=k,
                    baseArrayLayer=0,
                    layerCount=1,
                ),
                imageOffset=vk.VkOffset3D(x=0, y=0, z=0),
                imageExtent=vk.VkExtent3D(width=w, height=h, depth=1),
            )
            for k, ((h, w), off) in enumerate(zip(self.shapes, self.offsets, strict=True))
        ]
        vk.vkCmdCopyImageToBuffer(
            cmd,
            self.image.image,
            layout_of("transfer_src", self.image),
            self.buffer.buffer,
            len(regions),
            regions,
        )

    def pyramid(self) -> DepthPyramid:
        """A copy of every level, as a `DepthPyramid`."""
        return DepthPyramid(
            [
                self.buffer.view(np.float32, (h, w, 2), offset=off).copy()
                for (h, w), off in zip(self.shapes, self.offsets, strict=True)
            ]
        )

    def close(self) -> None:
        self.buffer.close()
