"""The depth pyramid built on the GPU from a depth image (SPEC §7), and its readback.

`DepthPyramidPass` owns two R32F images with one mip per pyramid level (sizes and
footprints of `vkrender.hiz`): the min pyramid and the max pyramid (the occlusion test reads
only the max), one storage view per mip, the pipelines and their descriptor sets, and gives
the frame graph its passes. Level 0 of both is the depth itself, copied (depth → a buffer →
mip 0 of each: lavapipe's copies are memcpy, while a shader storing the 1080p level 0 took
longer than the rest of the pyramid). Then one of two methods:

- ``"levels"``: the lecture's level-by-level reduction, one dispatch per level:
  ``hiz_reduce_depth.comp`` level 1 from the depth, ``hiz_reduce.comp`` each next level.
- ``"single"``: few dispatches (``hiz_spd_depth.comp``, then ``hiz_spd.comp``): an 8×8
  workgroup reduces a 64×64 tile of a level into the four levels below it through shared
  memory, in the manner of AMD's single-pass downsampler; one dispatch per four levels
  (3 for 4096²).

Both make the levels that a reduction of the level above cannot give exactly (those
below an odd level: `vkrender.hiz.level_plan`) straight from level 0, reading it through
the (min, max) of each run of 8 depths of each row (``hiz_direct_blocks.comp``, once for
all of them): a level with small footprints in one pass (``hiz_direct_tile.comp``, one
invocation a texel), a larger one in two (``hiz_direct_rows.comp`` along x into a scratch
image of level-0 rows, from the runs or from an earlier such level's columns where those
tile it exactly; ``hiz_direct_cols.comp`` along y); a run of "single" levels stops before
each.

The pyramids stay in GENERAL while they are built (the graph tracks layouts per image,
not per mip); consecutive dispatches are ordered by the graph's barriers.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..glsl_constants import glsl_ids
from ..gpu import layouts
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.graph import Pass, Use, layout_of
from ..gpu.memory import Buffer, Image, buffer_image_copy
from ..gpu.ownership import Owner
from ..gpu.passes import ComputePass, LeavePass, workgroups
from ..gpu.pipelines import ComputePipeline, DescriptorSet, SpecValues
from ..gpu.samplers import Sampler
from ..hiz import DepthPyramid, level_plan, level_shapes, rows_sources
from ..options import PYRAMID_METHODS, PyramidMethod, check_choice

PYRAMID_FORMAT = vk.VK_FORMAT_R32_SFLOAT  # of the min and the max pyramid
ROWS_FORMAT = vk.VK_FORMAT_R32G32_SFLOAT  # the direct levels' scratch image: (min, max)
METHODS = PYRAMID_METHODS
# On lavapipe one dispatch per level is the faster (BENCHMARKS.md: its threads pay for
# shared memory and barriers); a GPU favours "single".
DEFAULT_METHOD: PyramidMethod = "levels"
GROUP = 8  # hiz_reduce workgroups are GROUP × GROUP
ROW_BLOCK = glsl_ids("lib/hiz.glsl", "HIZ_")["row_block"]  # depths a run of a row holds
# A direct level whose invocations would read at most this many texels each is made in one
# pass (hiz_direct_tile.comp, one invocation a texel), a larger one along x and then y
# (1080p: levels 4 and 5 in one pass each; measured, three alternated runs: 58-64 ms
# median against 71-73 with none in one pass and 60-74 with all five).
TILE_READS = 1 << 10
SPD_LEVELS = 4  # levels per hiz_spd dispatch (SPD_MAX_LEVELS in glsl/lib/hiz_spd.glsl)
SPD_TILE = 4  # texels per axis of its last level a hiz_spd workgroup owns (SPD_TILE)
# The direct levels' push constants (``Level``), checked against each kernel's SPIR-V.
_ROWS_PUSH = layouts.register_push(
    "hiz_direct_rows.comp",
    [("width", "<i4"), ("src_width", "<i4"), ("src_column", "<i4"), ("column", "<i4")],
    "_ROWS_PUSH (vkrender.techniques.depth_pyramid)",
)
_COLS_PUSH = layouts.register_push(
    "hiz_direct_cols.comp", [("column", "<i4")], "_COLS_PUSH (vkrender.techniques.depth_pyramid)"
)


def pyramid_method(name: str) -> PyramidMethod:
    check_choice(name, METHODS, "depth pyramid method")
    return name  # type: ignore[return-value]  # one of METHODS, checked above


def _taps(shape: tuple[int, int]) -> SpecValues:
    """The footprint of a reduction of a level of ``shape`` (h, w), per axis: 1 texel on an
    axis 1 wide, 3 on an odd one, else 2 (hiz_taps in glsl/lib/hiz.glsl)."""
    h, w = shape
    return {
        "HIZ_TAPS_X": 1 if w == 1 else 2 + w % 2,
        "HIZ_TAPS_Y": 1 if h == 1 else 2 + h % 2,
    }


def _tile_reads(base: tuple[int, int], shape: tuple[int, int]) -> int:
    """At most how many texels one invocation of hiz_direct_tile.comp reads for a level of
    ``shape`` over a level 0 of ``base``: its footprint's rows times the runs and the
    depths at both ends of a row."""
    rows = -(-base[0] // shape[0]) + 1
    across = -(-base[1] // shape[1]) + 1
    return rows * (across // ROW_BLOCK + 2 * (ROW_BLOCK - 1))


class _DepthToBuffer:
    """The depth image's texels into a buffer (vkCmdCopyImageToBuffer, tightly packed)."""

    label = "depth_pyramid"
    queue = "compute"

    def __init__(self, depth: Image, buffer: Buffer) -> None:
        self.name = "hiz_level_0_read"
        self.depth, self.buffer = depth, buffer

    def uses(self) -> list[Use]:
        return [Use(self.depth, "transfer_src"), Use(self.buffer, "transfer_dst")]

    def record(self, cmd: object) -> None:
        region = buffer_image_copy(
            vk.VK_IMAGE_ASPECT_DEPTH_BIT, self.depth.width, self.depth.height
        )
        layout = layout_of("transfer_src", self.depth)
        vk.vkCmdCopyImageToBuffer(
            cmd, self.depth.image, layout, self.buffer.buffer, 1, [region]
        )  # fmt: skip


class _BufferToLevel0:
    """Those depths into mip 0 of the min and of the max pyramid (level 0 is (d, d))."""

    label = "depth_pyramid"
    queue = "compute"

    def __init__(self, buffer: Buffer, images: Sequence[Image]) -> None:
        self.name = "hiz_level_0"
        self.buffer, self.images = buffer, list(images)

    def uses(self) -> list[Use]:
        # Every mip of both is written by this frame's passes: nothing earlier is kept.
        dst = [Use(image, "transfer_dst", discard=True) for image in self.images]
        return [Use(self.buffer, "transfer_src"), *dst]

    def record(self, cmd: object) -> None:
        for image in self.images:
            region = buffer_image_copy(vk.VK_IMAGE_ASPECT_COLOR_BIT, image.width, image.height)
            layout = layout_of("transfer_dst", image)
            vk.vkCmdCopyBufferToImage(cmd, self.buffer.buffer, image.image, layout, 1, [region])


class DepthPyramidPass(Owner):
    """The pyramid of ``depth`` (a D32F image a shader may sample), built by ``method``:
    `min_image` and `max_image`, one mip a level."""

    label = "depth_pyramid"

    def __init__(self, device: Device, depth: Image, method: str = "levels") -> None:
        self.device = device
        self.depth = depth
        self.method = pyramid_method(method)
        need = vk.VK_IMAGE_USAGE_SAMPLED_BIT | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT
        if depth.usage & need != need:
            raise ValueError(
                f"depth pyramid: the depth image {depth.name!r} must be made with SAMPLED and "
                "TRANSFER_SRC usage (level 0 is copied from it, level 1 sampled)"
            )
        self.shapes = level_shapes(depth.height, depth.width)
        self.plan = level_plan(depth.height, depth.width)
        self._sources = rows_sources(depth.height, depth.width)  # direct level → its source
        # Each direct level's first column in the rows image: the levels side by side, after
        # the runs of ROW_BLOCK depths of each row (hiz_direct_blocks.comp).
        self._columns: dict[int, int] = {}
        for k in self._sources:
            self._columns[k] = -(-depth.width // ROW_BLOCK) + sum(
                self.shapes[m][1] for m in self._columns
            )
        self._direct: tuple[ComputePipeline, ...] | None = None
        self._rows: Image | None = None
        self._reduce: dict[tuple[str, int, int], ComputePipeline] = {}
        self._tiled: set[int] = set()  # direct levels made in one pass (hiz_direct_tile)
        usage = (
            vk.VK_IMAGE_USAGE_STORAGE_BIT
            | vk.VK_IMAGE_USAGE_SAMPLED_BIT
            | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT
            | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT
        )
        self.min_image, self.max_image = (
            self.own(
                Image(
                    device,
                    depth.width,
                    depth.height,
                    PYRAMID_FORMAT,
                    usage,
                    mip_levels=len(self.shapes),
                    name=f"depth_pyramid_{which}",
                )
            )
            for which in ("min", "max")
        )
        self.images = (self.min_image, self.max_image)
        self.min_views, self.max_views = (
            [image.create_view(vk.VK_IMAGE_VIEW_TYPE_2D, base_mip=k, mip_count=1)
             for k in range(len(self.shapes))]
            for image in self.images
        )  # fmt: skip
        self._level0 = self.own(
            Buffer(
                device,
                depth.width * depth.height * 4,
                vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT | vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                name="depth_pyramid_level0",
            )
        )
        self.sampler = self.own(Sampler(device, "nearest"))
        copies: list[Pass] = [
            _DepthToBuffer(depth, self._level0),
            _BufferToLevel0(self._level0, self.images),
        ]
        built = self._levels_passes() if self.method == "levels" else self._single_passes()
        self._passes = copies + built

    def _reduce_pipeline(self, stage: str, source: tuple[int, int]) -> ComputePipeline:
        """``stage`` specialised to the taps of a reduction of a level of ``source``'s shape."""
        spec = _taps(source)
        key = (stage, int(spec["HIZ_TAPS_X"]), int(spec["HIZ_TAPS_Y"]))
        if key not in self._reduce:
            self._reduce[key] = self.own(ComputePipeline(self.device, stage, spec))
        return self._reduce[key]

    def _set(self, pipeline: ComputePipeline) -> DescriptorSet:
        return self.own(DescriptorSet(pipeline.layout))

    def _direct_set(
        self, pipeline: ComputePipeline, rows: Image, base: bool = True
    ) -> DescriptorSet:
        """A set of a direct level's kernel: the rows image, and with ``base`` level 0."""
        ds = self._set(pipeline)
        if base:
            ds.write_image("base", self.min_views[0], layout_of("storage", self.min_image))
        ds.write_image("rows", rows.view, layout_of("storage", rows))
        return ds

    def _write_level(self, ds: DescriptorSet, prefix: str, k: int, suffix: str = "") -> None:
        """Mip ``k`` of both pyramids to ``{prefix}_min{suffix}`` / ``{prefix}_max{suffix}``."""
        general = layout_of("storage", self.min_image)
        ds.write_image(f"{prefix}_min{suffix}", self.min_views[k], general)
        ds.write_image(f"{prefix}_max{suffix}", self.max_views[k], general)

    def _storage(self) -> list[Use]:
        return [Use(image, "storage") for image in self.images]

    def _tile_pass(self, pipeline: ComputePipeline, rows: Image, k: int) -> Pass:
        """Level ``k`` from the runs and level 0 in one pass (hiz_direct_tile.comp)."""
        ds = self._direct_set(pipeline, rows)
        self._write_level(ds, "dst", k)
        h, w = self.shapes[k]
        return ComputePass(
            f"hiz_direct_tile_{k}",
            pipeline,
            ds,
            [Use(rows, "storage"), *self._storage()],
            groups=workgroups(w, h, GROUP),
            label=self.label,
        )

    def _blocks_pass(self, pipeline: ComputePipeline, rows: Image) -> Pass:
        """The (min, max) of each run of ROW_BLOCK depths of each level-0 row, into the
        first columns of ``rows``: what the direct levels read instead of most of level 0."""
        ds = self._direct_set(pipeline, rows)
        return ComputePass(
            "hiz_direct_blocks",
            pipeline,
            ds,
            [Use(self.min_image, "storage"), Use(rows, "storage_write", discard=True)],
            groups=(
                -(-self.depth.width // (ROW_BLOCK * GROUP)),
                -(-self.depth.height // GROUP),
                1,
            ),
            label=self.label,
        )

    def _direct_passes(self, k: int) -> list[Pass]:
        """Level ``k`` straight from level 0: its columns of the rows image along x (from
        level 0 or an earlier direct level's columns, `vkrender.hiz.rows_sources`), then
        the level along y."""
        blocks: list[Pass] = []
        if self._direct is None or self._rows is None:
            self._rows = self.own(
                Image(
                    self.device,
                    -(-self.depth.width // ROW_BLOCK)
                    + sum(self.shapes[m][1] for m in self._sources),
                    self.depth.height,
                    ROWS_FORMAT,
                    vk.VK_IMAGE_USAGE_STORAGE_BIT,
                    name="depth_pyramid_rows",
                )
            )
            self._direct = tuple(
                self.own(ComputePipeline(self.device, f"hiz_direct_{stage}.comp"))
                for stage in ("blocks", "rows", "cols", "tile")
            )
            blocks = [self._blocks_pass(self._direct[0], self._rows)]
        _, rows_pipeline, cols_pipeline, tile_pipeline = self._direct
        rows = self._rows
        h, w = self.shapes[k]
        if _tile_reads(self.shapes[0], (h, w)) <= TILE_READS:
            self._tiled.add(k)
            return [*blocks, self._tile_pass(tile_pipeline, rows, k)]
        source = self._sources[k]
        if source in self._tiled:  # its columns are not in the rows image: from level 0
            source = 0
        src_width = self.shapes[source][1]
        src_column = self._columns[source] if source else -1
        rows_set = self._direct_set(rows_pipeline, rows)
        cols_set = self._direct_set(cols_pipeline, rows, base=False)
        self._write_level(cols_set, "dst", k)
        return [
            *blocks,
            ComputePass(
                f"hiz_direct_rows_{k}",
                rows_pipeline,
                rows_set,
                [Use(self.min_image, "storage"), Use(rows, "storage")],
                groups=workgroups(w, self.depth.height, GROUP),
                label=self.label,
                push=layouts.push_bytes(
                    _ROWS_PUSH,
                    width=w,
                    src_width=src_width,
                    src_column=src_column,
                    column=self._columns[k],
                ),
            ),
            ComputePass(
                f"hiz_direct_cols_{k}",
                cols_pipeline,
                cols_set,
                [Use(rows, "storage"), *self._storage()],
                groups=workgroups(w, h, GROUP),
                label=self.label,
                push=layouts.push_bytes(_COLS_PUSH, column=self._columns[k]),
            ),
        ]

    def _levels_passes(self) -> list[Pass]:
        """Level 1 from the depth, then one dispatch per level from the one above."""
        if len(self.shapes) == 1:
            return []
        first = self._reduce_pipeline("hiz_reduce_depth.comp", self.shapes[0])
        ds = self._set(first)
        ds.write_image(
            "depth", self.depth.view, layout_of("sampled", self.depth), self.sampler.handle
        )
        self._write_level(ds, "dst", 1)
        h, w = self.shapes[1]
        passes: list[Pass] = [
            ComputePass(
                "hiz_level_1",
                first,
                ds,
                [Use(self.depth, "sampled"), *self._storage()],
                groups=workgroups(w, h, GROUP),
                label=self.label,
            )
        ]
        for k in range(2, len(self.shapes)):
            if self.plan[k] == "direct":
                passes += self._direct_passes(k)
                continue
            reduce = self._reduce_pipeline("hiz_reduce.comp", self.shapes[k - 1])
            ds = self._set(reduce)
            self._write_level(ds, "src", k - 1)
            self._write_level(ds, "dst", k)
            h, w = self.shapes[k]
            passes.append(
                ComputePass(
                    f"hiz_level_{k}",
                    reduce,
                    ds,
                    self._storage(),
                    groups=workgroups(w, h, GROUP),
                    label=self.label,
                )
            )
        return passes

    # Long on purpose: one loop walks the plan, grouping "reduce" levels into dispatches of
    # up to SPD_LEVELS and sending each "direct" level to its own two passes.
    def _single_passes(self) -> list[Pass]:
        """Up to SPD_LEVELS levels from the depth in one dispatch, then up to SPD_LEVELS
        levels per dispatch from the last level written."""
        passes: list[Pass] = []
        pipelines: dict[tuple[bool, int], ComputePipeline] = {}
        src, last = 0, len(self.shapes) - 1
        while src < last:
            count = 0
            while count < min(SPD_LEVELS, last - src) and self.plan[src + count + 1] == "reduce":
                count += 1
            if count == 0:  # the next level from level 0 (level 1 never is)
                passes += self._direct_passes(src + 1)
                src += 1
                continue
            first = src == 0
            key = (first, count)
            if key not in pipelines:
                stage = "hiz_spd_depth.comp" if first else "hiz_spd.comp"
                spec: SpecValues = {"SPD_LEVELS": count}
                pipelines[key] = self.own(ComputePipeline(self.device, stage, spec))
            ds = self._set(pipelines[key])
            if first:
                sampled = layout_of("sampled", self.depth)
                ds.write_image("depth", self.depth.view, sampled, self.sampler.handle)
            else:
                self._write_level(ds, "src", src)
            for m in range(1, SPD_LEVELS + 1):  # unused ones alias the last level written
                self._write_level(ds, "dst", src + min(m, count), str(m))
            groups = [1, 1]
            for m in range(count + 1):
                size = self.shapes[src + m]
                owned = SPD_TILE << (count - m)
                for axis in (0, 1):
                    groups[axis] = max(groups[axis], -(-size[1 - axis] // owned))
            uses = [Use(self.depth, "sampled")] if first else []
            passes.append(
                ComputePass(
                    f"hiz_spd_{src}",
                    pipelines[key],
                    ds,
                    [*uses, *self._storage()],
                    groups=(groups[0], groups[1], 1),
                    label=self.label,
                )
            )
            src += count
        return passes

    def passes(self) -> list[Pass]:
        """The copies and dispatches that build every level, in order."""
        return list(self._passes)


class PyramidReadback(Owner):
    """A mapped buffer holding every level of the min and the max pyramid (``images``),
    and the pass copying them."""

    name = label = "depth_pyramid_readback"
    queue = "compute"

    def __init__(
        self, device: Device, images: Sequence[Image], shapes: Sequence[tuple[int, int]]
    ) -> None:
        self.images = list(images)
        self.shapes = list(shapes)
        self.offsets: list[list[int]] = [[] for _ in self.images]  # per image, per level
        offset = 0
        for h, w in self.shapes:
            for offsets in self.offsets:
                offsets.append(offset)
                offset += (h * w * 4 + 255) // 256 * 256
        self.buffer = self.own(
            Buffer(
                device, offset, vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT, name="depth_pyramid_readback"
            )
        )

    def passes(self) -> list[Pass]:
        return [self, LeavePass("pyramid_host", [Use(self.buffer, "host_read")], label=self.label)]

    def uses(self) -> list[Use]:
        reads = [Use(image, "transfer_src") for image in self.images]
        return [*reads, Use(self.buffer, "transfer_dst")]

    def record(self, cmd: object) -> None:
        for image, offsets in zip(self.images, self.offsets, strict=True):
            regions = [
                buffer_image_copy(vk.VK_IMAGE_ASPECT_COLOR_BIT, w, h, k, offset=off)
                for k, ((h, w), off) in enumerate(zip(self.shapes, offsets, strict=True))
            ]
            vk.vkCmdCopyImageToBuffer(
                cmd,
                image.image,
                layout_of("transfer_src", image),
                self.buffer.buffer,
                len(regions),
                regions,
            )

    def pyramid(self) -> DepthPyramid:
        """A copy of every level, as a `DepthPyramid` ((min, max) per texel)."""
        return DepthPyramid(
            [
                np.stack(
                    [self.buffer.view(np.float32, (h, w), offset=offsets[k])
                     for offsets in self.offsets],
                    axis=-1,
                )
                for k, (h, w) in enumerate(self.shapes)
            ]
        )  # fmt: skip
