"""Pipeline layouts derived from shader reflection, descriptor sets, and pipelines.

Binding numbers live in GLSL only: `PipelineLayout` merges what every stage declares.
"""

from __future__ import annotations

import struct
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Generic, Protocol, TypeVar

import numpy as np

from ..errors import ShaderError
from . import layouts
from ._vk import vk
from .device import Device
from .memory import Buffer
from .ownership import Owner
from .shaders import ShaderModule
from .vertex_input import check_vertex_input

SpecValues = dict[str, "int | float | bool"]


class PipelineLayout(Owner):
    """Descriptor-set layouts and push-constant range of a set of shader stages.

    Before any Vulkan object is made, every numpy dtype registered in `layouts` for a
    struct these stages declare is checked against their SPIR-V.
    """

    def __init__(self, device: Device, modules: Sequence[ShaderModule]) -> None:
        device.check_open()
        self.device = device
        self.modules = list(modules)
        merged: dict[tuple[int, int], list] = {}
        names: dict[str, set[tuple[int, int]]] = {}
        push_size, push_stages = 0, 0
        for m in modules:
            r = m.reflection
            layouts.check_registered(m.name, r)
            for b in r.bindings:
                key = (b.set, b.binding)
                if key in merged and merged[key][:2] != [b.type, b.count]:
                    raise ShaderError(
                        f"{m.name}: set {b.set} binding {b.binding} ({b.name}) "
                        "disagrees with another stage's declaration"
                    )
                entry = merged.setdefault(key, [b.type, b.count, 0, b.name])
                entry[2] |= r.stage
                for n in (b.name, *b.aliases):
                    if n:
                        names.setdefault(n, set()).add(key)
            if r.push_constant_size:
                push_size = max(push_size, r.push_constant_size)
                push_stages |= r.stage
        self.bindings = merged
        self._names = names
        self.push_constant_size, self.push_stages = push_size, push_stages
        n_sets = 1 + max((s for s, _ in merged), default=-1)
        self.set_layouts = []
        for s in range(n_sets):
            entries = [
                vk.VkDescriptorSetLayoutBinding(
                    binding=b, descriptorType=t, descriptorCount=c, stageFlags=st
                )
                for (ss, b), (t, c, st, _) in sorted(merged.items())
                if ss == s
            ]
            set_layout = vk.vkCreateDescriptorSetLayout(
                device.device,
                vk.VkDescriptorSetLayoutCreateInfo(
                    bindingCount=len(entries), pBindings=entries or None
                ),
                None,
            )
            self.defer(device.undo(vk.vkDestroyDescriptorSetLayout, set_layout))
            self.set_layouts.append(set_layout)
        ranges = (
            [vk.VkPushConstantRange(stageFlags=push_stages, offset=0, size=push_size)]
            if push_size
            else []
        )
        self.handle = vk.vkCreatePipelineLayout(
            device.device,
            vk.VkPipelineLayoutCreateInfo(
                setLayoutCount=len(self.set_layouts),
                pSetLayouts=self.set_layouts or None,
                pushConstantRangeCount=len(ranges),
                pPushConstantRanges=ranges or None,
            ),
            None,
        )
        self.defer(device.undo(vk.vkDestroyPipelineLayout, self.handle))

    def _stage_names(self) -> str:
        return ", ".join(m.name for m in self.modules)

    def binding_names(self, set_index: int = 0) -> dict[str, int]:
        """``{name: binding}`` of set ``set_index``: each binding's GLSL name (``frame``,
        ``lights``, ``g_albedo``) and aliases (block type names such as ``FrameBlock``)."""
        return {
            n: b
            for n, keys in sorted(self._names.items())
            if len(keys) == 1
            for s, b in keys
            if s == set_index
        }

    def binding(self, name_or_number: str | int, set_index: int = 0) -> int:
        """The binding number of ``name_or_number`` in set ``set_index``: a number is
        returned as is; a name is the GLSL variable or block instance name (see
        `binding_names`). ShaderError listing the known names otherwise."""
        if isinstance(name_or_number, int):
            return name_or_number
        keys = self._names.get(name_or_number, set())
        if len(keys) > 1:
            raise ShaderError(
                f"{self._stage_names()}: binding name {name_or_number!r} names "
                f"several bindings {sorted(keys)}; use the GLSL instance name or "
                "the binding number"
            )
        if keys:
            ((s, b),) = keys
            if s == set_index:
                return b
            raise ShaderError(
                f"{self._stage_names()}: {name_or_number!r} is in set {s}, not "
                f"set {set_index}: write it through a DescriptorSet of set {s}"
            )
        known = ", ".join(self.binding_names(set_index)) or "none"
        raise ShaderError(
            f"{self._stage_names()}: no binding named {name_or_number!r} in set "
            f"{set_index}; known names: {known}"
        )

    def check_block(
        self, name: str, dtype: np.dtype | type | str, label: str | None = None
    ) -> None:
        """Check numpy ``dtype`` against layout ``name`` (a block name such as ``pc`` or
        ``data``, a struct name, or ``Block.member``; see `vkrender.gpu.layouts`) in every
        stage that declares it; ShaderError naming shader, struct and member on a
        mismatch, or if no stage declares ``name``."""
        declaring = [m for m in self.modules if layouts.declares(m.reflection, name)]
        if not declaring:
            raise ShaderError(
                f"{self._stage_names()}: no stage declares a block or struct "
                f"{name!r} to check {label or 'the dtype'} against"
            )
        for m in declaring:
            layouts.check(m.name, m.reflection, name, dtype, label)


class DescriptorSet(Owner):
    """One descriptor set of a layout, with its own pool; ``write_*`` binds resources."""

    def __init__(self, layout: PipelineLayout, set_index: int = 0) -> None:
        self.device = layout.device
        self.layout = layout
        self.set_index = set_index
        counts: dict[int, int] = {}
        for (s, _), (t, c, _, _) in layout.bindings.items():
            if s == set_index:
                counts[t] = counts.get(t, 0) + c
        sizes = [vk.VkDescriptorPoolSize(type=t, descriptorCount=c) for t, c in counts.items()]
        self.pool = vk.vkCreateDescriptorPool(
            self.device.device,
            vk.VkDescriptorPoolCreateInfo(
                maxSets=1, poolSizeCount=len(sizes), pPoolSizes=sizes or None
            ),
            None,
        )
        self.defer(self.device.undo(vk.vkDestroyDescriptorPool, self.pool))  # frees the set
        self.handle = vk.vkAllocateDescriptorSets(
            self.device.device,
            vk.VkDescriptorSetAllocateInfo(
                descriptorPool=self.pool,
                descriptorSetCount=1,
                pSetLayouts=[layout.set_layouts[set_index]],
            ),
        )[0]

    def _type(self, binding: int) -> int:
        try:
            return self.layout.bindings[(self.set_index, binding)][0]
        except KeyError:
            raise ShaderError(
                f"no shader declares set {self.set_index} binding {binding}"
            ) from None

    def write_buffer(
        self, binding: str | int, buffer: Buffer, offset: int = 0, size: int | None = None
    ) -> None:
        """Bind ``buffer`` (from ``offset``, ``size`` bytes or the rest) to ``binding``: the
        GLSL block name (``"frame"``, ``"lights"``) or its number."""
        number = self.layout.binding(binding, self.set_index)
        info = vk.VkDescriptorBufferInfo(
            buffer=buffer.buffer,
            offset=offset,
            range=buffer.size - offset if size is None else size,
        )
        vk.vkUpdateDescriptorSets(
            self.device.device,
            1,
            [
                vk.VkWriteDescriptorSet(
                    dstSet=self.handle,
                    dstBinding=number,
                    descriptorCount=1,
                    descriptorType=self._type(number),
                    pBufferInfo=[info],
                )
            ],
            0,
            None,
        )

    def write_image(
        self,
        binding: str | int,
        view: object,
        layout: int,
        sampler: object | None = None,
        element: int = 0,
    ) -> None:
        """Bind an image view (in ``layout``, with ``sampler`` for a combined image sampler)
        to ``binding``: the GLSL variable name (``"g_albedo"``) or its number."""
        number = self.layout.binding(binding, self.set_index)
        info = vk.VkDescriptorImageInfo(sampler=sampler, imageView=view, imageLayout=layout)
        vk.vkUpdateDescriptorSets(
            self.device.device,
            1,
            [
                vk.VkWriteDescriptorSet(
                    dstSet=self.handle,
                    dstBinding=number,
                    dstArrayElement=element,
                    descriptorCount=1,
                    descriptorType=self._type(number),
                    pImageInfo=[info],
                )
            ],
            0,
            None,
        )


def _specialization(module: ShaderModule, values: SpecValues) -> object | None:
    ids = module.reflection.spec_ids
    used = [(ids[k], v) for k, v in values.items() if k in ids]
    if not used:
        return None
    entries, data = [], b""
    for i, (spec_id, value) in enumerate(used):
        if isinstance(value, bool) or isinstance(value, int):
            data += struct.pack("<i", int(value))
        else:
            data += struct.pack("<f", float(value))
        entries.append(vk.VkSpecializationMapEntry(constantID=spec_id, offset=4 * i, size=4))
    return vk.VkSpecializationInfo(
        mapEntryCount=len(entries),
        pMapEntries=entries,
        dataSize=len(data),
        pData=vk.ffi.from_buffer(data),
    )


def _check_spec(modules: Sequence[ShaderModule], values: SpecValues) -> None:
    known = set().union(*(m.reflection.spec_ids for m in modules))
    unknown = set(values) - known
    if unknown:
        names = ", ".join(m.name for m in modules)
        raise ShaderError(f"specialisation constant(s) {sorted(unknown)} not declared in {names}")


def _check_vertex(modules: Sequence[ShaderModule], layout: VertexLayout | None) -> None:
    """The vertex stage's reflected inputs against ``layout`` (`vkrender.gpu.vertex_input`);
    without a layout the stage must read no attributes."""
    for m in modules:
        if m.stage == vk.VK_SHADER_STAGE_VERTEX_BIT:
            attributes = () if layout is None else layout.attributes + layout.instance_attributes
            check_vertex_input(m.name, m.reflection, attributes)


class _Pipeline(Owner):
    """What compute and graphics pipelines share: binding them for later commands."""

    BIND_POINT: int
    handle: object
    layout: PipelineLayout

    def bind(self, cmd: object, descriptors: DescriptorSet | None = None) -> None:
        """Bind the pipeline and, if given, ``descriptors`` as set 0, for the commands that
        follow in ``cmd``."""
        vk.vkCmdBindPipeline(cmd, self.BIND_POINT, self.handle)
        if descriptors is not None:
            vk.vkCmdBindDescriptorSets(
                cmd, self.BIND_POINT, self.layout.handle, 0, 1, [descriptors.handle], 0, None
            )


class ComputePipeline(_Pipeline):
    """A compute pipeline and its reflected layout, from ``spirv/<name>.spv``."""

    BIND_POINT = vk.VK_PIPELINE_BIND_POINT_COMPUTE

    def __init__(self, device: Device, name: str | Path, spec: SpecValues | None = None) -> None:
        self.device = device
        self.module = self.own(ShaderModule(device, name))
        spec = spec or {}
        _check_spec([self.module], spec)
        self.layout = self.own(PipelineLayout(device, [self.module]))
        spec_info = _specialization(self.module, spec)
        stage = vk.VkPipelineShaderStageCreateInfo(
            stage=vk.VK_SHADER_STAGE_COMPUTE_BIT,
            module=self.module.handle,
            pName="main",
            pSpecializationInfo=spec_info,
        )
        info = vk.VkComputePipelineCreateInfo(stage=stage, layout=self.layout.handle)
        self.handle = vk.vkCreateComputePipelines(device.device, None, 1, [info], None)[0]
        self.defer(device.undo(vk.vkDestroyPipeline, self.handle))
        del stage, spec_info


@dataclass(frozen=True)
class VertexLayout:
    """Interleaved vertex buffers: binding 0 per vertex, optionally binding 1 per instance;
    each with a stride and (location, format, offset) attributes."""

    stride: int
    attributes: tuple[tuple[int, int, int], ...]
    instance_stride: int = 0
    instance_attributes: tuple[tuple[int, int, int], ...] = ()


@dataclass
class GraphicsState:
    """Fixed-function state of a graphics pipeline."""

    vertex: VertexLayout | None = None
    cull_back: bool = True
    depth_test: bool = True
    depth_write: bool = True
    depth_compare: int = vk.VK_COMPARE_OP_LESS
    # Clockwise front faces: for views that mirror the world (cube faces, determinant -1).
    front_face_cw: bool = False
    color_count: int = 1
    topology: int = vk.VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST
    spec: SpecValues = field(default_factory=dict)
    # Colour attachments (by index) blended "over": src α + dst (1 - α) (transparency), and
    # colour attachments this pipeline does not write.
    blend: tuple[int, ...] = ()
    masked: tuple[int, ...] = ()
    # Samples per pixel of the render pass it draws into (MSAA); the fragment shader runs
    # once per pixel, its outputs stored to the covered samples.
    samples: int = 1
    # The stencil test (both faces alike), for a depth-stencil attachment: None disables it.
    stencil: StencilState | None = None


@dataclass(frozen=True)
class StencilState:
    """The stencil test and update of a pipeline, the lecture's glStencilFunc / glStencilOp:
    a fragment passes where ``(reference & compare_mask) <compare> (stored & compare_mask)``;
    ``pass_op`` (both tests passed), ``fail_op`` (stencil failed), ``depth_fail_op`` (stencil
    passed, depth failed) update the stored value through ``write_mask``."""

    compare: int = vk.VK_COMPARE_OP_ALWAYS
    pass_op: int = vk.VK_STENCIL_OP_KEEP
    fail_op: int = vk.VK_STENCIL_OP_KEEP
    depth_fail_op: int = vk.VK_STENCIL_OP_KEEP
    reference: int = 0
    compare_mask: int = 0xFF
    write_mask: int = 0xFF

    def __post_init__(self) -> None:
        for name in ("reference", "compare_mask", "write_mask"):
            value = getattr(self, name)
            if not isinstance(value, int) or not 0 <= value <= 0xFF:
                raise ValueError(f"stencil {name} must be an integer in [0, 255], got {value!r}")

    def vk_state(self) -> object:
        """The VkStencilOpState of both faces."""
        return vk.VkStencilOpState(
            failOp=self.fail_op,
            passOp=self.pass_op,
            depthFailOp=self.depth_fail_op,
            compareOp=self.compare,
            compareMask=self.compare_mask,
            writeMask=self.write_mask,
            reference=self.reference,
        )


def _vertex_input(layout: VertexLayout | None) -> object:
    """The vertex input state of ``layout`` (per vertex, and per instance where it has
    instance attributes); none without a layout (positions from gl_VertexIndex)."""
    if layout is None:
        return vk.VkPipelineVertexInputStateCreateInfo()
    rates = [(layout.stride, vk.VK_VERTEX_INPUT_RATE_VERTEX, layout.attributes)]
    if layout.instance_attributes:
        rates.append(
            (
                layout.instance_stride,
                vk.VK_VERTEX_INPUT_RATE_INSTANCE,
                layout.instance_attributes,
            )
        )
    vb = [
        vk.VkVertexInputBindingDescription(binding=b, stride=stride, inputRate=rate)
        for b, (stride, rate, _) in enumerate(rates)
    ]
    va = [
        vk.VkVertexInputAttributeDescription(location=loc, binding=b, format=fmt, offset=off)
        for b, (_, _, attrs) in enumerate(rates)
        for loc, fmt, off in attrs
    ]
    return vk.VkPipelineVertexInputStateCreateInfo(
        vertexBindingDescriptionCount=len(vb),
        pVertexBindingDescriptions=vb,
        vertexAttributeDescriptionCount=len(va),
        pVertexAttributeDescriptions=va,
    )


def _blend_state(state: GraphicsState) -> object:
    """Colour blending: attachments in ``state.blend`` blended "over", those in
    ``state.masked`` not written, the others written as they are."""
    mask = (
        vk.VK_COLOR_COMPONENT_R_BIT
        | vk.VK_COLOR_COMPONENT_G_BIT
        | vk.VK_COLOR_COMPONENT_B_BIT
        | vk.VK_COLOR_COMPONENT_A_BIT
    )
    blends = [
        vk.VkPipelineColorBlendAttachmentState(
            colorWriteMask=0 if i in state.masked else mask,
            blendEnable=i in state.blend,
            srcColorBlendFactor=vk.VK_BLEND_FACTOR_SRC_ALPHA,
            dstColorBlendFactor=vk.VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA,
            colorBlendOp=vk.VK_BLEND_OP_ADD,
            srcAlphaBlendFactor=vk.VK_BLEND_FACTOR_ONE,
            dstAlphaBlendFactor=vk.VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA,
            alphaBlendOp=vk.VK_BLEND_OP_ADD,
        )
        if i in state.blend or i in state.masked
        else vk.VkPipelineColorBlendAttachmentState(colorWriteMask=mask)
        for i in range(state.color_count)
    ]
    return vk.VkPipelineColorBlendStateCreateInfo(
        attachmentCount=len(blends), pAttachments=blends or None
    )


class GraphicsPipeline(_Pipeline):
    """A graphics pipeline from named stages (``forward.vert``, ``forward.frag``, ...).

    Viewport and scissor are dynamic so one pipeline serves any framebuffer size.
    """

    BIND_POINT = vk.VK_PIPELINE_BIND_POINT_GRAPHICS

    def __init__(
        self,
        device: Device,
        stages: Sequence[str | Path],
        render_pass: object,
        state: GraphicsState,
        subpass: int = 0,
    ) -> None:
        self.device = device
        self.modules = [self.own(ShaderModule(device, s)) for s in stages]
        _check_spec(self.modules, state.spec)
        _check_vertex(self.modules, state.vertex)
        self.layout = self.own(PipelineLayout(device, self.modules))
        spec_infos = [_specialization(m, state.spec) for m in self.modules]
        stage_infos = [
            vk.VkPipelineShaderStageCreateInfo(
                stage=m.stage, module=m.handle, pName="main", pSpecializationInfo=si
            )
            for m, si in zip(self.modules, spec_infos, strict=True)
        ]
        vertex_input = _vertex_input(state.vertex)
        assembly = vk.VkPipelineInputAssemblyStateCreateInfo(topology=state.topology)
        viewport = vk.VkPipelineViewportStateCreateInfo(viewportCount=1, scissorCount=1)
        raster = vk.VkPipelineRasterizationStateCreateInfo(
            polygonMode=vk.VK_POLYGON_MODE_FILL,
            cullMode=vk.VK_CULL_MODE_BACK_BIT if state.cull_back else vk.VK_CULL_MODE_NONE,
            frontFace=vk.VK_FRONT_FACE_CLOCKWISE
            if state.front_face_cw
            else vk.VK_FRONT_FACE_COUNTER_CLOCKWISE,
            lineWidth=1.0,
        )
        multisample = vk.VkPipelineMultisampleStateCreateInfo(
            rasterizationSamples=state.samples  # VK_SAMPLE_COUNT_n_BIT == n
        )
        stencil = (state.stencil or StencilState()).vk_state()  # kept until the call
        depth = vk.VkPipelineDepthStencilStateCreateInfo(
            depthTestEnable=state.depth_test,
            depthWriteEnable=state.depth_write,
            depthCompareOp=state.depth_compare,
            stencilTestEnable=state.stencil is not None,
            front=stencil,
            back=stencil,
        )
        blend = _blend_state(state)
        dynamic = vk.VkPipelineDynamicStateCreateInfo(
            dynamicStateCount=2,
            pDynamicStates=[vk.VK_DYNAMIC_STATE_VIEWPORT, vk.VK_DYNAMIC_STATE_SCISSOR],
        )
        info = vk.VkGraphicsPipelineCreateInfo(
            stageCount=len(stage_infos),
            pStages=stage_infos,
            pVertexInputState=vertex_input,
            pInputAssemblyState=assembly,
            pViewportState=viewport,
            pRasterizationState=raster,
            pMultisampleState=multisample,
            pDepthStencilState=depth,
            pColorBlendState=blend,
            pDynamicState=dynamic,
            layout=self.layout.handle,
            renderPass=render_pass,
            subpass=subpass,
        )
        self.handle = vk.vkCreateGraphicsPipelines(device.device, None, 1, [info], None)[0]
        self.defer(device.undo(vk.vkDestroyPipeline, self.handle))
        del stage_infos, spec_infos


class _Closable(Protocol):
    def close(self) -> None: ...


P = TypeVar("P", bound=_Closable)


class PipelineCache(Owner, Generic[P]):
    """Pipelines by key (a pass's specialisation constants), built on first use and shared.

    Users ``acquire`` a pipeline and ``release`` it when done (or `borrow` it for an
    `Owner`, released when that closes). A scene with baked lights specialises its own
    pipeline, so keys keep coming while lights change: of the pipelines no user holds, the
    ``idle`` most recently used are kept and older ones closed. Closing the cache closes
    every pipeline, held or not (the owner of the cache closes last).
    """

    def __init__(self, build: Callable[[tuple], P], idle: int = 8) -> None:
        self._build = build
        self._idle = idle
        self._entries: OrderedDict[tuple, list] = OrderedDict()  # key -> [pipeline, users]
        self.defer(self._close_entries)

    @staticmethod
    def key(variant: str, spec: Mapping[str, int | float]) -> tuple:
        """A hashable key of a pass variant (shading or culling mode) and its
        specialisation constants; ``build`` gets it back as (variant, sorted spec items)."""
        return (variant, tuple(sorted(spec.items())))

    def acquire(self, key: tuple) -> P:
        entry = self._entries.get(key)
        if entry is None:
            entry = self._entries[key] = [self._build(key), 0]
        entry[1] += 1
        self._entries.move_to_end(key)
        return entry[0]

    def borrow(self, owner: Owner, key: tuple) -> P:
        """`acquire` ``key`` for ``owner``: released when ``owner`` closes."""
        pipeline = self.acquire(key)
        owner.defer(lambda: self.release(key))
        return pipeline

    def release(self, key: tuple) -> None:
        if self.closed:  # its pipelines went with it
            return
        self._entries[key][1] -= 1
        idle = [k for k, (_, users) in self._entries.items() if users == 0]
        for k in idle[: max(0, len(idle) - self._idle)]:
            self._entries.pop(k)[0].close()

    def __len__(self) -> int:
        return len(self._entries)

    def _close_entries(self) -> None:
        for pipeline, _ in reversed(list(self._entries.values())):
            pipeline.close()
        self._entries.clear()
