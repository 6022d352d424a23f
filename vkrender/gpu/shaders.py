"""SPIR-V modules: loading (with a staleness check), GLSL compilation, and reflection.

In a source checkout the SPIR-V of every shader is built from ``glsl/`` into
``spirv/<name>.spv`` by the Makefile (``make shaders``); an installed wheel carries it inside
the package, or compiles it on first use (`vkrender.package_data`). Descriptor bindings and
push-constant sizes are read from the SPIR-V itself (`reflect`), so binding numbers are written
once, in GLSL.
"""

from __future__ import annotations

import os
import shutil
import struct
import subprocess
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from .. import package_data
from ..errors import ShaderError
from ._vk import vk
from .device import Device
from .ownership import Owner

ROOT = package_data.CHECKOUT
GLSL_DIR = package_data.glsl_dir()
SPIRV_DIR = package_data.spirv_dir()
TARGET_ENV = "vulkan1.2"


def compile_glsl(source: Path | str, output: Path | str | None = None) -> bytes:
    """Compile one GLSL file to SPIR-V with glslangValidator; errors keep its file:line text."""
    source = Path(source)
    exe = shutil.which("glslangValidator")
    if exe is None:
        raise ShaderError("glslangValidator not found: install the Debian package glslang-tools")
    if not source.is_file():
        raise ShaderError(f"{source}: GLSL source not found")
    out = Path(output) if output is not None else source.with_name(source.name + ".spv.tmp")
    proc = subprocess.run(
        [exe, "-V", "--target-env", TARGET_ENV, "-I" + str(GLSL_DIR), "-o", str(out), str(source)],
        capture_output=True,
        text=True,
    )
    if proc.returncode != 0:
        lines = [
            ln
            for ln in (proc.stdout + proc.stderr).splitlines()
            if ln.startswith("ERROR:") or "error" in ln.lower()
        ]
        raise ShaderError(f"{source}: GLSL compile failed:\n" + "\n".join(lines or [proc.stdout]))
    code = out.read_bytes()
    if output is None:
        out.unlink()
    return code


def _depfile_sources(spv: Path) -> list[Path]:
    dep = spv.with_suffix(".d")
    if not dep.is_file():
        return []
    text = dep.read_text().replace("\\\n", " ")
    _, _, deps = text.partition(":")
    return [Path(p) if Path(p).is_absolute() else ROOT / p for p in deps.split()]


def stale_sources(name: str) -> list[Path]:
    """The GLSL files (source and includes) newer than ``spirv/<name>.spv``."""
    spv = SPIRV_DIR / f"{name}.spv"
    # The depfile lists the source itself too; keep each path once, in order.
    sources = list(dict.fromkeys([GLSL_DIR / name] + _depfile_sources(spv)))
    built = spv.stat().st_mtime
    return [s for s in sources if s.is_file() and s.stat().st_mtime > built]


def load_spirv(name: str) -> bytes:
    """The SPIR-V of ``glsl/<name>``.

    In a checkout it fails clearly if missing or older than its sources (run ``make
    shaders``). An installed package reads what it ships, or compiles the stage once into
    the per-user cache when the wheel was built without glslangValidator.
    """
    spv = SPIRV_DIR / f"{name}.spv"
    if package_data.installed():
        if spv.is_file():
            return spv.read_bytes()
        return _cached_spirv(name)
    if not spv.is_file():
        raise ShaderError(f"{spv}: SPIR-V not built; run 'make shaders'")
    stale = stale_sources(name)
    if stale:
        raise ShaderError(f"{spv} is older than {', '.join(map(str, stale))}; run 'make shaders'")
    return spv.read_bytes()


def _cached_spirv(name: str) -> bytes:
    """``name`` compiled once into the per-user cache (a wheel that shipped GLSL only)."""
    cached = package_data.spirv_cache_dir(GLSL_DIR) / f"{name}.spv"
    if cached.is_file():
        return cached.read_bytes()
    if shutil.which("glslangValidator") is None:
        raise ShaderError(
            f"{SPIRV_DIR / (name + '.spv')}: this vkrender was installed without "
            "compiled shaders and glslangValidator is not on PATH to compile them; "
            "install the Debian package glslang-tools"
        )
    cached.parent.mkdir(parents=True, exist_ok=True)
    tmp = cached.with_name(f"{cached.name}.{os.getpid()}.tmp")
    code = compile_glsl(GLSL_DIR / name, tmp)
    tmp.replace(cached)  # atomic: a concurrent first use never reads half a module
    return code


# -- reflection ----------------------------------------------------------------------------
_STAGES = {
    0: vk.VK_SHADER_STAGE_VERTEX_BIT,
    3: vk.VK_SHADER_STAGE_GEOMETRY_BIT,
    4: vk.VK_SHADER_STAGE_FRAGMENT_BIT,
    5: vk.VK_SHADER_STAGE_COMPUTE_BIT,
}
# SPIR-V storage classes and decorations that reflection reads.
_UNIFORM_CONSTANT, _INPUT, _UNIFORM, _OUTPUT, _PUSH_CONSTANT, _STORAGE_BUFFER = 0, 1, 2, 3, 9, 12
_SPEC_ID, _BUFFER_BLOCK, _ROW_MAJOR, _ARRAY_STRIDE, _MATRIX_STRIDE = 1, 3, 4, 6, 7
_LOCATION, _BINDING, _SET, _OFFSET = 30, 33, 34, 35


@dataclass(frozen=True)
class Scalar:
    """A scalar member type: ``kind`` is "float", "int", "uint" or "bool"; ``width`` bytes."""

    kind: str
    width: int

    @property
    def size(self) -> int:
        return self.width

    def glsl(self) -> str:
        return "double" if (self.kind, self.width) == ("float", 8) else self.kind


@dataclass(frozen=True)
class Vector:
    """``count`` consecutive scalars (vec2..vec4, uvec4, ...)."""

    component: Scalar
    count: int

    @property
    def size(self) -> int:
        return self.component.width * self.count

    def glsl(self) -> str:
        prefix = {"float": "", "int": "i", "uint": "u", "bool": "b"}[self.component.kind]
        return f"{'d' if self.component.width == 8 else prefix}vec{self.count}"


@dataclass(frozen=True)
class Matrix:
    """``columns`` column vectors ``stride`` bytes apart (MatrixStride); row-major blocks
    store rows ``stride`` bytes apart instead."""

    column: Vector
    columns: int
    stride: int
    row_major: bool = False

    @property
    def size(self) -> int:
        return (self.column.count if self.row_major else self.columns) * self.stride

    def glsl(self) -> str:
        c, r = self.columns, self.column.count
        return f"mat{c}" if c == r else f"mat{c}x{r}"


@dataclass(frozen=True)
class Array:
    """``length`` elements (None: a runtime-sized array) ``stride`` bytes apart (ArrayStride)."""

    element: Type
    length: int | None
    stride: int

    @property
    def size(self) -> int:
        return self.stride * (self.length or 0)

    def glsl(self) -> str:
        return f"{self.element.glsl()}[{'' if self.length is None else self.length}]"


@dataclass(frozen=True)
class Member:
    """One member of a struct: its GLSL name (OpMemberName), byte offset and type."""

    name: str
    offset: int
    type: Type


@dataclass(frozen=True)
class Struct:
    """A struct or block type with explicit layout (std140/std430 as the GLSL declares)."""

    name: str
    members: tuple[Member, ...]

    @property
    def size(self) -> int:
        """Bytes up to the end of the last member (a runtime array counts as empty)."""
        return max((m.offset + m.type.size for m in self.members), default=0)

    def glsl(self) -> str:
        return self.name

    def member(self, name: str) -> Member:
        for m in self.members:
            if m.name == name:
                return m
        raise KeyError(name)


Type = Scalar | Vector | Matrix | Array | Struct


@dataclass(frozen=True)
class Block:
    """A uniform, storage or push-constant block as declared in GLSL.

    ``name`` is the name GLSL code reads it by: the instance name (``frame`` of
    ``uniform FrameBlock {...} frame;``), else, for an anonymous block, its only member's
    name (``lights``), else the block's type name. ``storage``: "uniform", "storage" or
    "push_constant"; ``set``/``binding`` are None for push constants.
    """

    name: str
    struct: Struct
    storage: str
    set: int | None = None
    binding: int | None = None

    @property
    def size(self) -> int:
        return self.struct.size


@dataclass(frozen=True)
class Binding:
    """One descriptor binding a shader declares; ``name`` as GLSL code reads it (see
    `Block`), ``aliases`` other names that identify it (block type name, the members of an
    anonymous block)."""

    set: int
    binding: int
    type: int
    count: int
    name: str
    aliases: tuple[str, ...] = ()
    block: Block | None = None


@dataclass
class Reflection:
    """What a SPIR-V module needs from its pipeline layout, and its blocks' layouts."""

    stage: int
    bindings: list[Binding] = field(default_factory=list)
    push_constant_size: int = 0
    spec_ids: dict[str, int] = field(default_factory=dict)
    blocks: list[Block] = field(default_factory=list)
    push_constants: Block | None = None
    outputs: dict[str, int] = field(default_factory=dict)  # stage output name → location
    # located stage inputs: name → (location, type); a vertex shader's are its attributes
    inputs: dict[str, tuple[int, Type]] = field(default_factory=dict)

    def block(self, name: str) -> Block:
        """The uniform/storage/push-constant block ``name`` (a binding name or alias, or the
        block's type name); ShaderError listing the blocks otherwise."""
        every = self.blocks + ([self.push_constants] if self.push_constants else [])
        for b in every:
            if name in (b.name, b.struct.name):
                return b
        known = ", ".join(f"{b.name} ({b.struct.name})" for b in every) or "none"
        raise ShaderError(f"no block {name!r} in this shader; its blocks: {known}")


def _string(args: tuple[int, ...]) -> str:
    return struct.pack(f"<{len(args)}I", *args).split(b"\0")[0].decode()


# The type instructions reflection reads: opcode → the type tuple of its operands.
_TYPE_OPS: dict[int, Callable[[tuple[int, ...]], tuple]] = {
    20: lambda a: ("scalar", "bool", 4),  # OpTypeBool
    21: lambda a: ("scalar", "int" if a[2] else "uint", a[1] // 8),  # OpTypeInt
    22: lambda a: ("scalar", "float", a[1] // 8),  # OpTypeFloat
    23: lambda a: ("vector", a[1], a[2]),  # OpTypeVector
    24: lambda a: ("matrix", a[1], a[2]),  # OpTypeMatrix
    25: lambda a: ("image", a[2], a[6]),  # OpTypeImage: dim, sampled (2: storage)
    26: lambda a: ("sampler",),  # OpTypeSampler
    27: lambda a: ("sampled_image",),  # OpTypeSampledImage
    28: lambda a: ("array", a[1], a[2]),  # OpTypeArray: element, length id
    29: lambda a: ("runtime_array", a[1]),  # OpTypeRuntimeArray
    30: lambda a: ("struct", tuple(a[1:])),  # OpTypeStruct
    32: lambda a: ("pointer", a[1], a[2]),  # OpTypePointer: storage class, pointee
}


@dataclass
class _Module:
    """The instructions of a SPIR-V module that reflection reads, by result id."""

    stage: int | None = None
    names: dict[int, str] = field(default_factory=dict)
    member_names: dict[int, dict[int, str]] = field(default_factory=dict)
    decos: dict[int, dict[int, int]] = field(default_factory=dict)
    member_decos: dict[int, dict[int, dict[int, int]]] = field(default_factory=dict)
    types: dict[int, tuple] = field(default_factory=dict)
    constants: dict[int, int] = field(default_factory=dict)
    variables: list[tuple[int, int, int]] = field(default_factory=list)  # type, id, storage
    structs: dict[int, Struct] = field(default_factory=dict)  # made on first use

    def read(self, op: int, args: tuple[int, ...]) -> None:
        """Note one instruction (opcode ``op``, operands ``args``) if reflection reads it."""
        if op == 15 and self.stage is None:  # OpEntryPoint
            self.stage = _STAGES.get(args[0])
        elif op == 5:  # OpName
            self.names[args[0]] = _string(args[1:])
        elif op == 6:  # OpMemberName
            self.member_names.setdefault(args[0], {})[args[1]] = _string(args[2:])
        elif op == 71:  # OpDecorate
            self.decos.setdefault(args[0], {})[args[1]] = args[2] if len(args) > 2 else 1
        elif op == 72:  # OpMemberDecorate
            self.member_decos.setdefault(args[0], {}).setdefault(args[1], {})[args[2]] = (
                args[3] if len(args) > 3 else 1
            )
        elif op in _TYPE_OPS:
            self.types[args[0]] = _TYPE_OPS[op](args)
        elif op in (43, 50):  # OpConstant, OpSpecConstant (an array length's default)
            self.constants[args[1]] = args[2]
        elif op == 59:  # OpVariable
            self.variables.append((args[0], args[1], args[2]))

    def layout_type(self, tid: int, member: dict[int, int]) -> Type:
        """The explicit-layout type ``tid``; ``member``: the decorations of the struct member
        of this type (MatrixStride and RowMajor are member decorations)."""
        t = self.types[tid]
        if t[0] == "scalar":
            return Scalar(t[1], t[2])
        if t[0] == "vector":
            component = self.layout_type(t[1], member)
            assert isinstance(component, Scalar)
            return Vector(component, t[2])
        if t[0] == "matrix":
            column = self.layout_type(t[1], member)
            assert isinstance(column, Vector)
            return Matrix(column, t[2], member.get(_MATRIX_STRIDE, 0), _ROW_MAJOR in member)
        if t[0] in ("array", "runtime_array"):
            length = self.constants[t[2]] if t[0] == "array" else None
            stride = self.decos.get(tid, {}).get(_ARRAY_STRIDE, 0)
            return Array(self.layout_type(t[1], member), length, stride)
        if t[0] == "struct":
            return self.struct_type(tid)
        raise ShaderError(f"SPIR-V type {t[0]} has no memory layout")

    def struct_type(self, tid: int) -> Struct:
        if tid not in self.structs:
            mdecos = self.member_decos.get(tid, {})
            mnames = self.member_names.get(tid, {})
            self.structs[tid] = Struct(
                self.names.get(tid, ""),
                tuple(
                    Member(
                        mnames.get(k, f"member{k}"),
                        mdecos.get(k, {}).get(_OFFSET, 0),
                        self.layout_type(mt, mdecos.get(k, {})),
                    )
                    for k, mt in enumerate(self.types[tid][1])
                ),
            )
        return self.structs[tid]

    def descriptor_type(self, storage: int, base: int) -> int | None:
        """The descriptor type of a variable of ``storage`` class whose (element) type is
        ``base``; None for one that is no descriptor."""
        t = self.types[base]
        if storage == _STORAGE_BUFFER or (
            storage == _UNIFORM and _BUFFER_BLOCK in self.decos.get(base, {})
        ):
            return vk.VK_DESCRIPTOR_TYPE_STORAGE_BUFFER
        if storage == _UNIFORM:
            return vk.VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER
        if t[0] == "sampled_image":
            return vk.VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER
        if t[0] == "sampler":
            return vk.VK_DESCRIPTOR_TYPE_SAMPLER
        if t[0] != "image":
            return None
        buffer_dim, storage_image = t[1] == 5, t[2] == 2
        if storage_image:
            return (
                vk.VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER
                if buffer_dim
                else vk.VK_DESCRIPTOR_TYPE_STORAGE_IMAGE
            )
        return (
            vk.VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER
            if buffer_dim
            else vk.VK_DESCRIPTOR_TYPE_SAMPLED_IMAGE
        )

    def binding(self, var: int, storage: int, pointee: int) -> Binding | None:
        """The descriptor binding of variable ``var`` (``pointee``: its type; an array's is
        the binding's count), with its block's layout; None for a variable that is none."""
        decos = self.decos.get(var, {})
        if storage not in (_UNIFORM_CONSTANT, _UNIFORM, _STORAGE_BUFFER) or _BINDING not in decos:
            return None
        count, base = 1, pointee
        if self.types[pointee][0] == "array":
            count, base = self.constants[self.types[pointee][2]], self.types[pointee][1]
        dtype = self.descriptor_type(storage, base)
        if dtype is None:
            return None
        name, aliases, block = self.names.get(var, ""), [], None
        if self.types[base][0] == "struct":
            layout = self.struct_type(base)
            members = [m.name for m in layout.members]
            if not name:  # an anonymous block: GLSL reads its members by their own names
                name = members[0] if len(members) == 1 else layout.name
                aliases += [m for m in members if m != name]
            aliases += [layout.name] if layout.name != name else []
            kind = "storage" if dtype == vk.VK_DESCRIPTOR_TYPE_STORAGE_BUFFER else "uniform"
            block = Block(name, layout, kind, decos.get(_SET, 0), decos[_BINDING])
        return Binding(
            set=decos.get(_SET, 0),
            binding=decos[_BINDING],
            type=dtype,
            count=count,
            name=name,
            aliases=tuple(aliases),
            block=block,
        )


def _parse(code: bytes) -> _Module:
    """The instructions of SPIR-V ``code`` that reflection reads; ShaderError if it is no
    SPIR-V module or has no supported entry point."""
    if len(code) < 20 or len(code) % 4:
        raise ShaderError("not a SPIR-V module (size is not a whole number of words)")
    words = struct.unpack(f"<{len(code) // 4}I", code)
    if words[0] != 0x07230203:
        raise ShaderError("not a SPIR-V module (bad magic number)")
    module = _Module()
    i = 5  # after the header
    while i < len(words):
        count, op = words[i] >> 16, words[i] & 0xFFFF
        if count == 0:
            raise ShaderError(f"corrupt SPIR-V: zero-length instruction at word {i}")
        module.read(op, words[i + 1 : i + count])
        i += count
    if module.stage is None:
        raise ShaderError("SPIR-V module has no supported entry point")
    return module


def reflect(code: bytes) -> Reflection:
    """Read entry-point stage, descriptor bindings, block layouts, push constants, spec
    ids and located inputs and outputs from SPIR-V bytes (pure Python: no Vulkan call, no
    device)."""
    module = _parse(code)
    assert module.stage is not None
    out = Reflection(stage=module.stage)
    for id_, deco in module.decos.items():
        if _SPEC_ID in deco and id_ in module.names:
            out.spec_ids[module.names[id_]] = deco[_SPEC_ID]
    for ptr_type, var, storage in module.variables:
        pointee = module.types[ptr_type][2]
        located = _LOCATION in module.decos.get(var, {}) and var in module.names
        if storage == _OUTPUT and located:
            out.outputs[module.names[var]] = module.decos[var][_LOCATION]
        elif storage == _INPUT and _LOCATION in module.decos.get(var, {}):
            try:
                typed = module.layout_type(pointee, {})
            except (KeyError, ShaderError):  # an interface block: not a vertex attribute
                continue
            location = module.decos[var][_LOCATION]
            out.inputs[module.names.get(var, f"input{var}")] = (location, typed)
        elif storage == _PUSH_CONSTANT:
            layout = module.struct_type(pointee)
            name = module.names.get(var) or layout.name
            out.push_constants = Block(name, layout, "push_constant")
            out.push_constant_size = layout.size
        elif (binding := module.binding(var, storage, pointee)) is not None:
            if binding.block is not None:
                out.blocks.append(binding.block)
            out.bindings.append(binding)
    return out


class ShaderModule(Owner):
    """A VkShaderModule and its reflection: ``name`` is a stage the package ships
    (``"forward.frag"``, its SPIR-V from `load_spirv`), or a `Path` to a GLSL file of one's
    own, compiled now with the package's includes (test kernels, experiments)."""

    def __init__(self, device: Device, name: str | Path, code: bytes | None = None) -> None:
        device.check_open()
        self.device = device
        if isinstance(name, Path):
            code = compile_glsl(name) if code is None else code
            name = name.name
        self.name = name
        self.code = load_spirv(name) if code is None else code
        self.reflection = reflect(self.code)
        self.handle = vk.vkCreateShaderModule(
            device.device,
            vk.VkShaderModuleCreateInfo(codeSize=len(self.code), pCode=self.code),
            None,
        )
        self.defer(device.undo(vk.vkDestroyShaderModule, self.handle))

    @property
    def stage(self) -> int:
        return self.reflection.stage
