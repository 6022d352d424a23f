"""SPIR-V modules: loading (with a staleness check), GLSL compilation, and reflection.

In a source checkout the SPIR-V of every shader is built from ``glsl/`` into
``spirv/<name>.spv`` by the Makefile (``make shaders``); an installed wheel carries it inside
the package, or compiles it on first use (`vkrender.package_data`). Descriptor bindings and push-constant sizes are read from the SPIR-V
itself (`reflect`), so binding numbers are written once, in GLSL.
"""
from __future__ import annotations

import os
import shutil
import struct
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

from .. import package_data
from ..errors import ShaderError
from ._vk import vk
from .device import Device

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
        [exe, "-V", "--target-env", TARGET_ENV, "-I" + str(GLSL_DIR), "-o", str(out),
         str(source)], capture_output=True, text=True)
    if proc.returncode != 0:
        lines = [ln for ln in (proc.stdout + proc.stderr).splitlines()
                 if ln.startswith("ERROR:") or "error" in ln.lower()]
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
        raise ShaderError(f"{spv} is older than {', '.join(map(str, stale))}; "
                          "run 'make shaders'")
    return spv.read_bytes()


def _cached_spirv(name: str) -> bytes:
    """``name`` compiled once into the per-user cache (a wheel that shipped GLSL only)."""
    cached = package_data.spirv_cache_dir(GLSL_DIR) / f"{name}.spv"
    if cached.is_file():
        return cached.read_bytes()
    if shutil.which("glslangValidator") is None:
        raise ShaderError(f"{SPIRV_DIR / (name + '.spv')}: this vkrender was installed without "
                          "compiled shaders and glslangValidator is not on PATH to compile them; "
                          "install the Debian package glslang-tools")
    cached.parent.mkdir(parents=True, exist_ok=True)
    tmp = cached.with_name(f"{cached.name}.{os.getpid()}.tmp")
    code = compile_glsl(GLSL_DIR / name, tmp)
    tmp.replace(cached)  # atomic: a concurrent first use never reads half a module
    return code


# -- reflection ----------------------------------------------------------------------------
_STAGES = {0: vk.VK_SHADER_STAGE_VERTEX_BIT, 3: vk.VK_SHADER_STAGE_GEOMETRY_BIT,
           4: vk.VK_SHADER_STAGE_FRAGMENT_BIT, 5: vk.VK_SHADER_STAGE_COMPUTE_BIT}


@dataclass(frozen=True)
class Binding:
    """One descriptor binding a shader declares."""

    set: int
    binding: int
    type: int
    count: int
    name: str


@dataclass
class Reflection:
    """What a SPIR-V module needs from its pipeline layout."""

    stage: int
    bindings: list[Binding] = field(default_factory=list)
    push_constant_size: int = 0
    spec_ids: dict[str, int] = field(default_factory=dict)


def reflect(code: bytes) -> Reflection:
    """Read entry-point stage, descriptor bindings, push-constant size and spec ids."""
    words = struct.unpack(f"<{len(code) // 4}I", code)
    if words[0] != 0x07230203:
        raise ShaderError("not a SPIR-V module (bad magic number)")
    names: dict[int, str] = {}
    decos: dict[int, dict[int, int]] = {}
    member_offsets: dict[int, dict[int, int]] = {}
    types: dict[int, tuple] = {}
    constants: dict[int, int] = {}
    variables: list[tuple[int, int, int]] = []
    stage = None
    i = 5
    while i < len(words):
        count, op = words[i] >> 16, words[i] & 0xFFFF
        args = words[i + 1:i + count]
        if op == 15 and stage is None:  # OpEntryPoint
            stage = _STAGES.get(args[0])
        elif op == 5:  # OpName
            names[args[0]] = struct.pack(f"<{len(args) - 1}I", *args[1:]).split(b"\0")[0].decode()
        elif op == 71:  # OpDecorate
            decos.setdefault(args[0], {})[args[1]] = args[2] if len(args) > 2 else 1
        elif op == 72 and args[2] == 35:  # OpMemberDecorate Offset
            member_offsets.setdefault(args[0], {})[args[1]] = args[3]
        elif op in (21, 22):  # OpTypeInt / OpTypeFloat
            types[args[0]] = ("scalar", args[1] // 8)
        elif op == 23:  # OpTypeVector
            types[args[0]] = ("vector", args[1], args[2])
        elif op == 24:  # OpTypeMatrix
            types[args[0]] = ("matrix", args[1], args[2])
        elif op == 25:  # OpTypeImage
            types[args[0]] = ("image", args[2], args[6])
        elif op == 26:
            types[args[0]] = ("sampler",)
        elif op == 27:
            types[args[0]] = ("sampled_image",)
        elif op == 28:  # OpTypeArray
            types[args[0]] = ("array", args[1], args[2])
        elif op == 29:
            types[args[0]] = ("runtime_array", args[1])
        elif op == 30:
            types[args[0]] = ("struct", tuple(args[1:]))
        elif op == 32:  # OpTypePointer
            types[args[0]] = ("pointer", args[1], args[2])
        elif op == 43:  # OpConstant
            constants[args[1]] = args[2]
        elif op == 59:  # OpVariable
            variables.append((args[0], args[1], args[2]))
        i += count
    if stage is None:
        raise ShaderError("SPIR-V module has no supported entry point")

    def size_of(tid: int) -> int:
        t = types[tid]
        if t[0] == "scalar":
            return t[1]
        if t[0] == "vector":
            return size_of(t[1]) * t[2]
        if t[0] == "matrix":
            return decos.get(tid, {}).get(7, 16) * t[2]
        if t[0] == "array":
            return decos.get(tid, {}).get(6, size_of(t[1])) * constants[t[2]]
        if t[0] == "struct":
            offs = member_offsets.get(tid, {})
            return max(offs.get(m, 0) + size_of(mt) for m, mt in enumerate(t[1]))
        raise ShaderError(f"cannot size SPIR-V type {t[0]}")

    out = Reflection(stage=stage)
    for id_, deco in decos.items():
        if 1 in deco and id_ in names:  # SpecId
            out.spec_ids[names[id_]] = deco[1]
    for ptr_type, var, storage in variables:
        pointee = types[ptr_type][2]
        if storage == 9:  # PushConstant
            out.push_constant_size = size_of(pointee)
            continue
        if storage not in (0, 2, 12) or 33 not in decos.get(var, {}):
            continue
        count = 1
        t = types[pointee]
        if t[0] == "array":
            count, t = constants[t[2]], types[t[1]]
            base = types[pointee][1]
        else:
            base = pointee
        if storage == 12 or (storage == 2 and 3 in decos.get(base, {})):
            dtype = vk.VK_DESCRIPTOR_TYPE_STORAGE_BUFFER
        elif storage == 2:
            dtype = vk.VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER
        elif t[0] == "sampled_image":
            dtype = vk.VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER
        elif t[0] == "sampler":
            dtype = vk.VK_DESCRIPTOR_TYPE_SAMPLER
        elif t[0] == "image":
            buffer_dim = t[1] == 5
            if t[2] == 2:
                dtype = (vk.VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER if buffer_dim
                         else vk.VK_DESCRIPTOR_TYPE_STORAGE_IMAGE)
            else:
                dtype = (vk.VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER if buffer_dim
                         else vk.VK_DESCRIPTOR_TYPE_SAMPLED_IMAGE)
        else:
            continue
        d = decos[var]
        out.bindings.append(Binding(set=d.get(34, 0), binding=d[33], type=dtype, count=count,
                                    name=names.get(var, "") or names.get(base, "")))
    return out


class ShaderModule:
    """A VkShaderModule made from ``spirv/<name>.spv`` and its reflection."""

    def __init__(self, device: Device, name: str, code: bytes | None = None) -> None:
        self.device = device
        self.name = name
        self.code = load_spirv(name) if code is None else code
        self.reflection = reflect(self.code)
        self.handle = vk.vkCreateShaderModule(device.device, vk.VkShaderModuleCreateInfo(
            codeSize=len(self.code), pCode=self.code), None)

    @property
    def stage(self) -> int:
        return self.reflection.stage

    def close(self) -> None:
        if self.handle is not None:
            vk.vkDestroyShaderModule(self.device.device, self.handle, None)
            self.handle = None
