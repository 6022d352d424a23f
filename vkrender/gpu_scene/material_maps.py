"""A scene's material texture maps on the GPU: uploaded once with the scene, bound per
group of draws (glsl/lib/material_maps.glsl).

lavapipe offers no descriptor indexing (``descriptorIndexing``, ``runtimeDescriptorArray``
and even ``shaderSampledImageArrayDynamicIndexing`` are absent), so a texture cannot be
picked per instance from an array. Instead instances are drawn in groups that share one set
of maps (`SceneBuffers` sorts them by mesh, then by group), and each group binds its own
descriptor set (set 1: albedo, normal, roughness-metallic, emissive, occlusion, each with
the material's sampler) and pushes which maps it has, its alpha cutoff and its occlusion
strength (a group is one set of maps, one sampler and those two values). An atlas
(`vkrender.atlas`) puts many materials' images into one texture, so they share one group.
Absent maps are bound to a 1×1 placeholder that the shader does not read.
"""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import ExitStack
from dataclasses import replace

import numpy as np

from ..glsl_constants import checked_ids
from ..gpu import layouts
from ..gpu.commands import CommandBuffer
from ..gpu.device import Device
from ..gpu.graph import Pass, Resource, Use, layout_of, submit_once
from ..gpu.memory import Image
from ..gpu.ownership import Owner
from ..gpu.pipelines import DescriptorSet, PipelineLayout
from ..gpu.samplers import Sampler as VkSampler
from ..scene.materials import TEXTURE_SLOTS, Material
from ..scene.texture import Sampler, Texture
from .textures import GpuTexture, TextureKernels

# The map slots (bit i of DrawMaps.maps), as lib/material_maps.glsl numbers them: slot i is
# Material.textures[i] (TEXTURE_SLOTS[i]) and the sampler MAP_BINDINGS[i].
MAP_SLOTS = checked_ids(
    "lib/material_maps.glsl",
    "MAP_",
    [slot.removesuffix("_texture") for slot in TEXTURE_SLOTS],
    "material texture slots (vkrender.scene.materials.TEXTURE_SLOTS)",
    ordered=True,
)
MAP_BINDINGS = tuple(f"{name}_map" for name in MAP_SLOTS)
MAP_SET = 1  # the descriptor set of a group's maps
NORMAL_MAP = 1 << MAP_SLOTS["normal"]  # scenes with it take the *_normal_mapped stages
# Maps with G-buffer targets of their own (gbuffer.GBUFFER_TARGETS; the G-buffer stores the
# sampled albedo and the mapped normal in the targets every scene has).
ROUGHNESS_METALLIC_MAP = 1 << MAP_SLOTS["roughness_metallic"]
EMISSIVE_MAP = 1 << MAP_SLOTS["emissive"]
OCCLUSION_MAP = 1 << MAP_SLOTS["occlusion"]
# The specialisation constants of the stages that read maps (lib/material_maps.glsl), among
# a scene's features: passes that read the maps only through the G-buffer leave them out.
MAP_FEATURES = ("MATERIAL_MAPS", "ALPHA_MASK", "VERTEX_COLORS")
# DrawMaps (lib/material_maps.glsl), a draw's push constants: which maps it has, its alpha
# cutoff (0: no test) and its occlusion strength.
# Checked against every stage that includes the file when its pipeline is built.
DRAW_MAPS = layouts.register(
    "DrawMaps",
    np.dtype([("maps", "<u4"), ("alpha_cutoff", "<f4"), ("occlusion_strength", "<f4")]),
    "DRAW_MAPS (vkrender.gpu_scene.material_maps)",
)


def textured_stages(pass_name: str, mask: int) -> list[str]:
    """The stage files of ``pass_name`` (forward, gbuffer) for a scene using maps ``mask``:
    with a normal map the variant that carries tangents, else the one without (one varying
    and one attribute fewer: ~5 % of a textured G-buffer pass on lavapipe)."""
    kind = "normal_mapped" if mask & NORMAL_MAP else "textured"
    return [f"{pass_name}_{kind}.vert", f"{pass_name}_{kind}.frag"]


def device_texture(texture: Texture) -> Texture:
    """The texture as a scene's maps hold it on the device: 8-bit sRGB maps as 16-bit
    linear texels (``rgba16``, decoded once on upload, mips averaged in linear space as
    before), the others as they are. lavapipe filters an sRGB image in floating point after
    decoding each texel it reads (eight a trilinear sample), where 16-bit linear texels need
    no decode: ~20 % of the extra cost of a textured G-buffer pass on spheres-1080p, for
    twice the memory. The samples stay within 1/131070 of the decoded bytes."""
    return replace(texture, format="rgba16") if texture.format == "rgba8_srgb" else texture


def draw_constants(material: Material) -> bytes:
    """``material``'s DrawMaps push constants: bit i = it has map i; its alpha cutoff where
    it can cut out (else 0, which tests nothing); its occlusion strength where it has an
    occlusion map (else 0, unread). Materials that differ only in unread values share them."""
    bits = sum(1 << i for i, t in enumerate(material.textures) if t is not None)
    cutoff = float(material.alpha_cutoff or 0.0) if material.cuts_out else 0.0
    strength = material.occlusion_strength if material.occlusion_texture is not None else 0.0
    return layouts.push_bytes(
        DRAW_MAPS, maps=bits, alpha_cutoff=cutoff, occlusion_strength=strength
    )


def scene_has_maps(materials: Sequence[Material]) -> bool:
    return any(m.textured for m in materials)


class MaterialMaps(Owner):
    """Every texture of ``materials`` uploaded (converted and mipmapped on the GPU, in one
    submission, waited for by `wait_uploaded`), one VkSampler per distinct `Sampler`, and
    the groups of materials that share maps, sampler, alpha cutoff and occlusion strength.
    ``mask``: bit i set when some material has map i; ``alpha_mask``: some material can be
    cut out (`Material.cuts_out`)."""

    def __init__(self, device: Device, materials: Sequence[Material]) -> None:
        self.device = device
        self.textures: dict[int, GpuTexture] = {}
        self.samplers: dict[Sampler, VkSampler] = {}
        self.groups: list[tuple[tuple[Texture | None, ...], Sampler, bytes]] = []
        self._group_of: dict[tuple, int] = {}
        self.mask = 0
        self.alpha_mask = any(m.cuts_out for m in materials)
        with TextureKernels(device) as kernels:
            self.placeholder = self.own(
                GpuTexture(
                    device,
                    Texture(np.full((1, 1, 4), 255, np.uint8), mipmaps=False, name="no map"),
                    kernels,
                )
            )
            passes: list[Pass] = list(self.placeholder.upload_passes())
            inputs: list[Resource] = list(self.placeholder.inputs())
            for m in materials:
                for slot, tex in enumerate(m.textures):
                    if tex is None:
                        continue
                    self.mask |= 1 << slot
                    if id(tex) not in self.textures:
                        gpu = self.own(GpuTexture(device, device_texture(tex), kernels))
                        self.textures[id(tex)] = gpu
                        passes += gpu.upload_passes()
                        inputs += gpu.inputs()
                self.group(m)
            # Recorded when submitted (`submit_upload`), not waited for: the pipelines the
            # frame needs compile on the host while lavapipe's queue converts and mipmaps.
            self._upload: tuple[list[Pass], list[Resource]] | None = (passes, inputs)
            self._uploading: CommandBuffer | None = None
            self.defer(self.wait_uploaded)  # first on close: before staging and images go

    def submit_upload(self) -> None:
        """Submit the maps' upload now without waiting for it (once). `PreparedScene` calls
        it after its other set-up work, which waits for the queue (`run_once`) and would
        wait for the upload too."""
        if self._upload is not None:
            passes, inputs = self._upload
            self._upload = None
            self._uploading = self.own(submit_once(self.device, passes, inputs))

    def wait_uploaded(self) -> None:
        """Finish the maps' upload (submitted here if it was not) and free its staging
        buffers. Every way to the maps' images (`images`, `uses`: what a frame that
        samples them takes) calls it first."""
        self.submit_upload()
        if self._uploading is None:
            return
        uploading, self._uploading = self._uploading, None
        uploading.close()
        for gpu in self._all():
            gpu.release_staging()

    def _all(self) -> list[GpuTexture]:
        return [self.placeholder, *self.textures.values()]

    def group(self, material: Material) -> int:
        """The index of ``material``'s group (made on first sight)."""
        sampler = material.sampler or Sampler()
        push = draw_constants(material)
        key = (tuple(id(t) if t is not None else None for t in material.textures), sampler, push)
        if key not in self._group_of:
            if sampler not in self.samplers:
                self.samplers[sampler] = self.own(VkSampler(self.device, sampler))
            self._group_of[key] = len(self.groups)
            self.groups.append((material.textures, sampler, push))
        return self._group_of[key]

    def group_constants(self, group: int) -> bytes:
        """The push constants of a group's draws (`DRAW_MAPS`)."""
        return self.groups[group][2]

    def images(self) -> list[Image]:
        """Every map's image (inputs of the frames that sample them), uploaded."""
        self.wait_uploaded()
        out = []
        for gpu in self._all():
            assert gpu.image is not None
            out.append(gpu.image)
        return out

    def uses(self) -> list[Use]:
        return [Use(img, "sampled") for img in self.images()]

    def descriptor_sets(self, layout: PipelineLayout) -> list[DescriptorSet]:
        """One set (``MAP_SET`` of ``layout``) per group, written; the caller closes them."""
        sets: list[DescriptorSet] = []
        with ExitStack() as undo:  # closes the sets made so far if one fails
            for textures, sampler, _ in self.groups:
                ds = DescriptorSet(layout, MAP_SET)
                undo.callback(ds.close)
                sets.append(ds)
                handle = self.samplers[sampler].handle
                for binding, tex in zip(MAP_BINDINGS, textures, strict=True):
                    gpu = self.placeholder if tex is None else self.textures[id(tex)]
                    img = gpu.image
                    assert img is not None
                    ds.write_image(binding, img.view, layout_of("sampled", img), handle)
            undo.pop_all()
        return sets
