"""The frame graph: a frame is an ordered list of passes, and synchronisation is derived.

Each pass states what it touches (`Use`: a resource and how, e.g. ``"color"``,
``"sampled"``, ``"storage_write"``, ``"transfer_src"``, ``"indirect"``) and records only its
own work. `FrameGraph` checks the declarations before anything is recorded (a read of what
no earlier pass wrote, formats that disagree), then records the passes with every pipeline
barrier and image layout transition in between, derived from the uses: images know their
layout and each resource its last write and the reads since. This is the one module that
writes barriers or layout transitions.

Render passes need no subpass dependencies: their attachments stay in the attachment layout
from ``initialLayout`` to ``finalLayout``, and the barriers the graph records before
``vkCmdBeginRenderPass`` and before the next user synchronise with the attachment writes.

A recorded frame is submitted again and again, so the state at its start is the state at its
end: each resource's first use waits for (and transitions from) its last use in the frame.
A first use that overwrites the whole resource (``discard``: a cleared attachment, a full
write) starts from ``UNDEFINED`` instead; an image whose first use keeps its contents is
put into its end-of-frame layout once, when the graph is made.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Protocol

from ..errors import GraphError
from ._vk import vk
from .commands import CommandBuffer, TimestampQueries, one_shot
from .device import Device
from .formats import format_name
from .memory import Buffer, Image
from .ownership import Owner, closed_on_error

Resource = Image | Buffer

_SHADER = {
    "graphics": (
        vk.VK_PIPELINE_STAGE_VERTEX_SHADER_BIT
        | vk.VK_PIPELINE_STAGE_GEOMETRY_SHADER_BIT
        | vk.VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT
    ),
    "compute": vk.VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
}
_FRAGMENT_TESTS = (
    vk.VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT | vk.VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT
)
_READ_ACCESS = (
    vk.VK_ACCESS_INDIRECT_COMMAND_READ_BIT
    | vk.VK_ACCESS_UNIFORM_READ_BIT
    | vk.VK_ACCESS_SHADER_READ_BIT
    | vk.VK_ACCESS_COLOR_ATTACHMENT_READ_BIT
    | vk.VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT
    | vk.VK_ACCESS_TRANSFER_READ_BIT
    | vk.VK_ACCESS_HOST_READ_BIT
    | vk.VK_ACCESS_INPUT_ATTACHMENT_READ_BIT
)


@dataclass(frozen=True)
class Usage:
    """What one way of using a resource means to Vulkan."""

    stages: int  # pipeline stages that touch it (0: the pass's shader stages)
    access: int  # access types
    layout: int | None  # image layout it needs (None: buffers only)
    writes: bool
    images: bool = True  # allowed on images
    buffers: bool = False  # allowed on buffers


_G = vk.VK_IMAGE_LAYOUT_GENERAL
USAGES: dict[str, Usage] = {
    "color": Usage(
        vk.VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT,
        vk.VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | vk.VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT,
        vk.VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
        True,
    ),
    "depth": Usage(
        _FRAGMENT_TESTS,
        vk.VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT
        | vk.VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
        vk.VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
        True,
    ),
    # A depth attachment tested against but not written: shaders may sample it meanwhile.
    "depth_read": Usage(
        _FRAGMENT_TESTS,
        vk.VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT,
        vk.VK_IMAGE_LAYOUT_DEPTH_STENCIL_READ_ONLY_OPTIMAL,
        False,
    ),
    "sampled": Usage(
        0, vk.VK_ACCESS_SHADER_READ_BIT, vk.VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, False
    ),
    "storage_read": Usage(0, vk.VK_ACCESS_SHADER_READ_BIT, _G, False, buffers=True),
    "storage_write": Usage(0, vk.VK_ACCESS_SHADER_WRITE_BIT, _G, True, buffers=True),
    "storage": Usage(
        0, vk.VK_ACCESS_SHADER_READ_BIT | vk.VK_ACCESS_SHADER_WRITE_BIT, _G, True, buffers=True
    ),
    "uniform": Usage(0, vk.VK_ACCESS_UNIFORM_READ_BIT, None, False, images=False, buffers=True),
    "vertex": Usage(
        vk.VK_PIPELINE_STAGE_VERTEX_INPUT_BIT,
        vk.VK_ACCESS_VERTEX_ATTRIBUTE_READ_BIT | vk.VK_ACCESS_INDEX_READ_BIT,
        None,
        False,
        images=False,
        buffers=True,
    ),
    "indirect": Usage(
        vk.VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT,
        vk.VK_ACCESS_INDIRECT_COMMAND_READ_BIT,
        None,
        False,
        images=False,
        buffers=True,
    ),
    "transfer_src": Usage(
        vk.VK_PIPELINE_STAGE_TRANSFER_BIT,
        vk.VK_ACCESS_TRANSFER_READ_BIT,
        vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
        False,
        buffers=True,
    ),
    "transfer_dst": Usage(
        vk.VK_PIPELINE_STAGE_TRANSFER_BIT,
        vk.VK_ACCESS_TRANSFER_WRITE_BIT,
        vk.VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
        True,
        buffers=True,
    ),
    "host_read": Usage(
        vk.VK_PIPELINE_STAGE_HOST_BIT,
        vk.VK_ACCESS_HOST_READ_BIT,
        None,
        False,
        images=False,
        buffers=True,
    ),
}
# A depth image sampled by a shader stays in a depth layout.
_DEPTH_SAMPLED = vk.VK_IMAGE_LAYOUT_DEPTH_STENCIL_READ_ONLY_OPTIMAL


@dataclass(frozen=True)
class Use:
    """One resource a pass touches, and how (a key of `USAGES`).

    ``format``: the format the pass was built for (its render pass or shader), checked
    against the image. ``discard``: the pass overwrites all of it, so nothing earlier is
    kept (no wait for older contents' layout).
    """

    resource: Resource
    how: str
    format: int | None = None
    discard: bool = False


class Pass(Protocol):
    """What the graph needs of a pass: a name, what it touches, and its commands."""

    name: str  # in errors
    label: str  # GPU-timer label; consecutive passes with one label share a timestamp
    queue: str  # "graphics" or "compute": the shader stages of "sampled"/"storage" uses

    def uses(self) -> Sequence[Use]: ...

    def record(self, cmd: object) -> None: ...


def layout_of(how: str, image: Image) -> int:
    """The layout the graph keeps ``image`` in while a pass uses it as ``how``: what a
    descriptor of it, or a command that names a layout, must state."""
    if how == "sampled" and image.aspect & vk.VK_IMAGE_ASPECT_DEPTH_BIT:
        return _DEPTH_SAMPLED
    layout = USAGES[how].layout
    if layout is None:
        raise GraphError(f"'{image.name}': {how!r} is not a use of images")
    return layout


def _name(resource: Resource) -> str:
    return getattr(resource, "name", type(resource).__name__)


@dataclass
class _State:
    """What the graph knows of one resource while it walks the frame."""

    layout: int = vk.VK_IMAGE_LAYOUT_UNDEFINED
    write_stages: int = 0
    write_access: int = 0
    read_stages: int = 0  # reads since the last write (a later write waits for them)
    visible: dict[int, int] = field(default_factory=dict)  # stage → accesses made visible


@dataclass
class _Access:
    """Everything one pass does to one resource (its uses merged)."""

    resource: Resource
    layout: int | None
    stages: int
    access: int
    writes: bool
    discard: bool
    how: str  # the first use's name, for errors


@dataclass
class _Barrier:
    src_stages: int = 0
    dst_stages: int = 0
    src_access: int = 0
    dst_access: int = 0
    images: list[tuple[Image, int, int, int, int]] = field(default_factory=list)

    def empty(self) -> bool:
        return not (self.src_stages or self.images)


class FrameGraph:
    """An ordered list of passes, checked, then recorded with derived synchronisation.

    ``inputs``: resources that the host or an earlier submission wrote (uniform buffers,
    uploaded textures); they may be read without an earlier pass writing them, and an input
    image is expected, and left, in the layout its ``layout`` attribute names (`run_once`
    sets it; default ``SHADER_READ_ONLY_OPTIMAL``). ``carried``: resources whose contents
    carry over from the frame's previous submission (a GPU-written list a later frame
    reads back, e.g. last frame's visible instances): they may be read before the frame
    writes them, and that read waits for the previous submission's last use, like any
    resource's first use. ``timer``: write a GPU timestamp after each label.
    """

    def __init__(
        self,
        device: Device,
        passes: Sequence[Pass],
        inputs: Sequence[Resource] = (),
        timer: PassTimer | None = None,
        carried: Sequence[Resource] = (),
    ) -> None:
        self.device = device
        self.passes = list(passes)
        self.inputs = list(inputs)
        self.carried = list(carried)
        self.timer = timer
        # Each pass's uses, asked once: every check and walk below reads the same list.
        self._uses = [list(p.uses()) for p in self.passes]
        self._input_ids = {id(r) for r in self.inputs}
        overlap = [_name(r) for r in self.carried if id(r) in self._input_ids]
        if overlap:
            raise GraphError(f"{', '.join(overlap)}: both an input and carried; choose one")
        self._check()
        self._barriers, self._restore, self._prime, self.final_layouts = self._plan()
        if self._prime:
            self._prime_layouts()

    # -- checks ---------------------------------------------------------------------------
    def _check(self) -> None:
        """Every read has an earlier writer (or is an input), and every use fits its
        resource and agrees with the others on the format."""
        written = self._input_ids | {id(r) for r in self.carried}
        formats: dict[int, tuple[int, str]] = {}
        for p, uses in zip(self.passes, self._uses, strict=True):
            for u in uses:
                self._check_use(p, u, formats)
                if USAGES[u.how].writes or id(u.resource) in written:
                    continue
                raise GraphError(
                    f"pass '{p.name}' reads '{_name(u.resource)}' ({u.how}), which no earlier "
                    "pass writes; write it in an earlier pass or give it to the frame as an "
                    "input (or as carried, written by the previous submission)"
                )
            written |= {id(u.resource) for u in uses if USAGES[u.how].writes}

    @staticmethod
    def _check_use(p: Pass, u: Use, formats: dict[int, tuple[int, str]]) -> None:
        if u.how not in USAGES:
            raise GraphError(
                f"pass '{p.name}': unknown use {u.how!r} of '{_name(u.resource)}'; "
                f"choose one of {', '.join(USAGES)}"
            )
        usage = USAGES[u.how]
        is_image = isinstance(u.resource, Image)
        if (is_image and not usage.images) or (not is_image and not usage.buffers):
            kind = "an image" if is_image else "a buffer"
            raise GraphError(
                f"pass '{p.name}': '{_name(u.resource)}' is {kind}, which cannot "
                f"be used as {u.how!r}"
            )
        if not is_image:
            return
        img = u.resource
        assert isinstance(img, Image)
        if u.format is None:
            return
        seen = formats.get(id(img))
        if seen is not None and seen[0] != u.format:
            raise GraphError(
                f"passes '{seen[1]}' and '{p.name}' disagree on the format of "
                f"'{img.name}': {format_name(seen[0])} and "
                f"{format_name(u.format)}"
            )
        if u.format != img.format:
            raise GraphError(
                f"pass '{p.name}' expects '{img.name}' as {format_name(u.format)}, "
                f"but it is {format_name(img.format)}"
            )
        formats[id(img)] = (u.format, p.name)

    # -- planning -------------------------------------------------------------------------
    def _layout(self, u: Use) -> int | None:
        if not isinstance(u.resource, Image):
            return None
        return layout_of(u.how, u.resource)

    def _stages(self, p: Pass, u: Use) -> int:
        return USAGES[u.how].stages or _SHADER[p.queue]

    def _walk(self, start: dict[int, _State]) -> tuple[list[_Barrier], dict[int, _State]]:
        """Barriers before each pass, given each resource's state at the frame's start."""
        states = {k: replace(v, visible=dict(v.visible)) for k, v in start.items()}
        first_use: set[int] = set()
        out = []
        for p, uses in zip(self.passes, self._uses, strict=True):
            b = _Barrier()
            for a in self._accesses(p, uses):
                key = id(a.resource)
                self._sync(b, a, states.setdefault(key, _State()), first=key not in first_use)
                first_use.add(key)
            out.append(b)
        return out, states

    def _accesses(self, p: Pass, uses: Sequence[Use]) -> list[_Access]:
        """A pass's uses, one per resource: a depth image both tested and sampled is one
        access of both stages and kinds, in the one layout both need."""
        merged: dict[int, _Access] = {}
        for u in uses:
            usage = USAGES[u.how]
            a = _Access(
                u.resource,
                self._layout(u),
                self._stages(p, u),
                usage.access,
                usage.writes,
                u.discard,
                u.how,
            )
            seen = merged.get(id(u.resource))
            if seen is None:
                merged[id(u.resource)] = a
                continue
            if seen.layout != a.layout:
                raise GraphError(
                    f"pass '{p.name}' uses '{_name(u.resource)}' as {seen.how!r} and {u.how!r}, "
                    "which need different layouts"
                )
            seen.stages |= a.stages
            seen.access |= a.access
            seen.writes |= a.writes
            seen.discard &= a.discard
        return list(merged.values())

    def _sync(self, b: _Barrier, a: _Access, s: _State, first: bool) -> None:
        """Add to ``b`` what access ``a`` needs after the uses ``s`` sums up; update ``s``."""
        stages, access, layout = a.stages, a.access, a.layout
        # A first use that discards starts from UNDEFINED: true on the first submission too.
        transition = layout is not None and (layout != s.layout or (first and a.discard))
        if a.writes or transition:
            # Write after read: wait for the reads; after a write: make it available.
            src_stages, src_access = s.read_stages | s.write_stages, s.write_access
        elif s.write_stages and access & ~s.visible.get(stages, 0):
            src_stages, src_access = s.write_stages, s.write_access  # read after write
        else:
            src_stages = src_access = 0
        if transition:
            assert isinstance(a.resource, Image) and layout is not None
            old = vk.VK_IMAGE_LAYOUT_UNDEFINED if first and a.discard else s.layout
            b.images.append((a.resource, old, layout, src_access, access))
            b.src_stages |= src_stages
            b.dst_stages |= stages
        elif src_stages:
            b.src_stages |= src_stages
            b.dst_stages |= stages
            b.src_access |= src_access
            b.dst_access |= access
        if layout is not None:
            s.layout = layout
        if a.writes:
            s.write_stages, s.write_access = stages, access & ~_READ_ACCESS
            s.read_stages, s.visible = 0, {}
        elif transition:
            # The transition is a write that this barrier made visible to ``stages`` only.
            s.write_stages, s.write_access = stages, 0
            s.read_stages, s.visible = stages, {stages: access}
        else:
            s.read_stages |= stages
            s.visible[stages] = s.visible.get(stages, 0) | access

    def _plan(self) -> tuple[list[_Barrier], _Barrier, list[tuple[Image, int]], dict[int, int]]:
        start: dict[int, _State] = {}
        for r in self.inputs:
            start[id(r)] = _State(
                layout=getattr(r, "layout", vk.VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL)
                if isinstance(r, Image)
                else vk.VK_IMAGE_LAYOUT_UNDEFINED
            )
        # Walk once to learn the end-of-frame state, then again from it (resubmission).
        _, end = self._walk(start)
        restore = _Barrier()
        for r in self.inputs:
            s = end.get(id(r))
            if isinstance(r, Image) and s is not None and s.layout != start[id(r)].layout:
                restore.src_stages |= s.read_stages | s.write_stages
                restore.dst_stages |= vk.VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT
                restore.images.append((r, s.layout, start[id(r)].layout, s.write_access, 0))
                end[id(r)] = _State(
                    layout=start[id(r)].layout, write_stages=vk.VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT
                )
        cyclic = {k: v for k, v in end.items() if k not in self._input_ids}
        cyclic.update(start)
        barriers, _ = self._walk(cyclic)
        # Resources whose first use keeps old contents must be in their end layout before
        # the first submission.
        prime: list[tuple[Image, int]] = []
        seen: set[int] = set()
        for u in (u for uses in self._uses for u in uses):
            r = u.resource
            if id(r) in seen:
                continue
            seen.add(id(r))
            if isinstance(r, Image) and id(r) not in self._input_ids and not u.discard:
                prime.append((r, end[id(r)].layout))
        return barriers, restore, prime, {k: v.layout for k, v in end.items()}

    def _prime_layouts(self) -> None:
        with one_shot(self.device) as cmd:
            b = _Barrier(
                dst_stages=vk.VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT,
                src_stages=vk.VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT,
            )
            b.images = [
                (img, vk.VK_IMAGE_LAYOUT_UNDEFINED, layout, 0, 0) for img, layout in self._prime
            ]
            _emit(cmd, b)

    # -- recording ------------------------------------------------------------------------
    def record(self, cmd: object) -> None:
        """Record every pass, with its barriers, into ``cmd`` (between begin and end)."""
        timer = self.timer
        if timer is not None:
            timer.start(cmd)
        for i, (p, b) in enumerate(zip(self.passes, self._barriers, strict=True)):
            if not b.empty():
                _emit(cmd, b)
            p.record(cmd)
            last = i + 1 == len(self.passes) or self.passes[i + 1].label != p.label
            if timer is not None and last:
                timer.mark(cmd, p.label)
        if not self._restore.empty():
            _emit(cmd, self._restore)


def run_once(
    device: Device,
    passes: Sequence[Pass],
    inputs: Sequence[Resource] = (),
    timer: PassTimer | None = None,
) -> None:
    """Record ``passes`` as a frame, submit it once and wait (uploads, set-up work). Each
    image is left in the layout of its last use, and its ``layout`` attribute says which,
    so a later frame may take it as an input. ``timer``: GPU timestamps per label, read
    with ``timer.read_ms()`` afterwards."""
    with submit_once(device, passes, inputs, timer):
        pass  # closing the command buffer waits for it


def submit_once(
    device: Device,
    passes: Sequence[Pass],
    inputs: Sequence[Resource] = (),
    timer: PassTimer | None = None,
) -> CommandBuffer:
    """`run_once` without the wait: the frame is recorded and submitted, and its command
    buffer returned still running, so the host can work (compile pipelines) meanwhile.
    Closing the buffer waits for it; until then the passes' resources must stay alive
    and a frame that reads what they write must be submitted after it (one queue)."""
    graph = FrameGraph(device, passes, inputs, timer=timer)
    with closed_on_error(CommandBuffer(device)) as commands:
        graph.record(commands.begin(one_time=True))
        commands.end()
        commands.submit()
    for u in (u for uses in graph._uses for u in uses):
        if isinstance(u.resource, Image) and id(u.resource) not in graph._input_ids:
            u.resource.layout = graph.final_layouts[id(u.resource)]
    return commands


def _emit(cmd: object, b: _Barrier) -> None:
    """One vkCmdPipelineBarrier: a global memory barrier and the image transitions."""
    memory = (
        [vk.VkMemoryBarrier(srcAccessMask=b.src_access, dstAccessMask=b.dst_access)]
        if b.src_access or b.dst_access
        else []
    )
    images = [
        vk.VkImageMemoryBarrier(
            srcAccessMask=src_access,
            dstAccessMask=dst_access,
            oldLayout=old,
            newLayout=new,
            srcQueueFamilyIndex=vk.VK_QUEUE_FAMILY_IGNORED,
            dstQueueFamilyIndex=vk.VK_QUEUE_FAMILY_IGNORED,
            image=img.image,
            subresourceRange=img.subresource_range(),
        )
        for img, old, new, src_access, dst_access in b.images
    ]
    vk.vkCmdPipelineBarrier(
        cmd,
        b.src_stages or vk.VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT,
        b.dst_stages or vk.VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT,
        0,
        len(memory),
        memory or None,
        0,
        None,
        len(images),
        images or None,
    )


class PassTimer(Owner):
    """GPU timestamps after each label of a recorded frame, reported in ms per label."""

    MAX_MARKS = 16

    def __init__(self, device: Device) -> None:
        self.queries = self.own(TimestampQueries(device, self.MAX_MARKS))
        self.labels: list[str] = []

    def start(self, cmd: object) -> None:
        self.labels = []
        self.queries.reset(cmd)
        self.queries.write(cmd, 0, vk.VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT)

    def mark(self, cmd: object, label: str) -> None:
        """Close ``label``: the time since the previous mark is charged to it."""
        if len(self.labels) + 1 >= self.MAX_MARKS:
            raise GraphError(f"more than {self.MAX_MARKS - 1} timed labels in one frame")
        self.labels.append(label)
        self.queries.write(cmd, len(self.labels), vk.VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT)

    def read_ms(self) -> dict[str, float]:
        t = self.queries.read_ms(len(self.labels) + 1)
        return {label: t[i + 1] - t[i] for i, label in enumerate(self.labels)}
