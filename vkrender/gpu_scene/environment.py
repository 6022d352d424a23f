"""Image-based lighting on the GPU: a scene's environment as a cube map, prefiltered once
per prepared scene, and the split-sum BRDF table once per device (Karis 2013, as
glTF-Sample-Viewer does).

`EnvironmentMaps` runs, as one frame-graph submission when a scene is prepared:

1. ``environment_source.comp``: the environment (`vkrender.scene.environment`) into level 0
   of a cube map (RGBA16F): a constant, the analytic sky, or an equirectangular float image
   (uploaded by `UploadPass`) sampled along each texel's direction: the conversion happens
   on the GPU. Linear blits (`MipBlitPass`) make its mip chain.
2. ``environment_specular.comp`` once per level of the prefiltered specular cube: level k
   is roughness k / (levels − 1), GGX importance sampling with Hammersley points and
   filtered importance sampling (each sample reads the mip that matches its solid angle).
3. ``environment_irradiance.comp``: diffuse irradiance as nine spherical-harmonic
   coefficients (Ramamoorthi & Hanrahan 2001) in a uniform buffer.

Every pass declares its uses (each mip level an `ImageLevel` of its own); the frame graph
derives the barriers. The source cube is freed afterwards: level 0 of the prefiltered cube
is the mirror's, the environment itself. ``environment_brdf_lut.comp`` fills the RG16F
table of (A, B) over (n·v, roughness) once per device (`EnvironmentKernels`, with the
pipelines). Shading reads all three through glsl/lib/ibl.glsl; a scene without an
environment binds 1-texel placeholders (shared per device) and compiles IBL out
(``IBL`` = 0), so its images are byte-identical to a renderer without IBL.
"""

from __future__ import annotations

import time

import numpy as np

from ..glsl_constants import checked_ids
from ..gpu import layouts
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.graph import Pass, Resource, Use, layout_of, run_once
from ..gpu.memory import Buffer, Image, ImageLevel
from ..gpu.ownership import Owner
from ..gpu.passes import ClearPass, ComputePass, LeavePass, MipBlitPass, UploadPass, workgroups
from ..gpu.pipelines import ComputePipeline, DescriptorSet
from ..gpu.samplers import Sampler
from ..scene.environment import KINDS, Environment
from ..scene.texture import Sampler as SamplerSettings

CUBE_FORMAT = vk.VK_FORMAT_R16G16B16A16_SFLOAT
LUT_FORMAT = vk.VK_FORMAT_R16G16_SFLOAT
EQUIRECT_FORMAT = vk.VK_FORMAT_R32G32B32A32_SFLOAT
LUT_SIZE = 128  # the BRDF table is LUT_SIZE² texels: n·v along x, roughness along y
LUT_SAMPLES = 4096  # GGX samples per table texel (fewer leave ~0.03 errors at grazing n·v)
# GGX samples per prefiltered texel at level 1, doubled each level: rougher lobes are wider
# and their levels have a quarter of the texels (128 at roughness 1 left 15 % errors).
SPECULAR_SAMPLES = 128
IRRADIANCE_SIZE = 32  # the spherical harmonics read the first mip level this small
SH_DTYPE = np.dtype([("coefficients", "<f4", (9, 4))])  # lib/ibl.glsl IblIrradianceBlock
# What environment_source.comp makes level 0 from (a "cube" environment is uploaded as is).
_KINDS = checked_ids(
    "environment_source.comp",
    "SOURCE_",
    [k for k in KINDS if k != "cube"],
    "environment kinds made by a kernel (vkrender.scene.environment.KINDS)",
)
# The kernels' push constants, checked against their SPIR-V when each pipeline is built.
_SOURCE_PUSH = layouts.register_push(
    "environment_source.comp",
    [("kind_size", "<i4", 4)]
    + [(n, "<f4", 4) for n in ("radiance", "zenith", "horizon", "ground", "sun", "sun_dir_cos")],
    "_SOURCE_PUSH (vkrender.gpu_scene.environment)",
)
_PREFILTER_PUSH = layouts.register_push(
    "environment_specular.comp",
    [("roughness", "<f4"), ("size", "<i4"), ("samples", "<i4"), ("source_size", "<i4")],
    "_PREFILTER_PUSH (vkrender.gpu_scene.environment)",
)
_PROJECTION_PUSH = layouts.register_push(
    "environment_irradiance.comp",
    [("size", "<i4"), ("lod", "<f4")],
    "_PROJECTION_PUSH (vkrender.gpu_scene.environment)",
)
_TABLE_PUSH = layouts.register_push(
    "environment_brdf_lut.comp",
    [("size", "<i4"), ("samples", "<i4")],
    "_TABLE_PUSH (vkrender.gpu_scene.environment)",
)
_GROUP = 8  # 8×8 invocations a workgroup (source, specular, table)
_SAMPLED = vk.VK_IMAGE_USAGE_SAMPLED_BIT
_STORAGE = vk.VK_IMAGE_USAGE_STORAGE_BIT
_TRANSFER = vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT


def _trilinear(device: Device) -> Sampler:
    return Sampler(
        device,
        SamplerSettings(
            mag="linear",
            min="linear",
            mipmap="linear",
            wrap_u="clamp_to_edge",
            wrap_v="clamp_to_edge",
        ),
    )


def _source_push(s: Environment) -> bytes:
    """environment_source.comp's push constants: kind and size, then the colours and the
    sun (the cosine of its radius; 2: no sun disc)."""
    cos_radius = float(np.cos(np.radians(s.sun_radius_deg))) if s.sun_radius_deg > 0 else 2.0
    return layouts.push_bytes(
        _SOURCE_PUSH,
        kind_size=(_KINDS[s.kind], s.size, 0, 0),
        radiance=(*s.radiance, 0.0),
        zenith=(*s.zenith, 0.0),
        horizon=(*s.horizon, 0.0),
        ground=(*s.ground, 0.0),
        sun=(*s.sun, 0.0),
        sun_dir_cos=(*s.sun_direction, cos_radius),
    )


class EnvironmentPlaceholders(Owner):
    """What scenes without an environment bind on one device: a black 1-texel cube and
    table and zero irradiance coefficients (IBL = 0 never reads them)."""

    def __init__(self, device: Device) -> None:
        self.device = device
        self.sampler = self.own(_trilinear(device))
        usage = _SAMPLED | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT
        self.cube = self.own(
            Image(device, 1, 1, CUBE_FORMAT, usage, layers=6, cube=True, name="ibl placeholder")
        )
        self.lut = self.own(Image(device, 1, 1, LUT_FORMAT, usage, name="ibl table placeholder"))
        self.sh = self.own(
            Buffer.from_array(
                device,
                np.zeros(1, SH_DTYPE),
                vk.VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT,
                name="ibl irradiance placeholder",
            )
        )
        black = vk.VkClearColorValue(float32=[0.0] * 4)
        run_once(
            device,
            [
                ClearPass("ibl_placeholders", [(self.cube, black), (self.lut, black)]),
                LeavePass("to_shaders", [Use(self.cube, "sampled"), Use(self.lut, "sampled")]),
            ],
        )


class EnvironmentKernels(Owner):
    """The prefilter pipelines and the split-sum BRDF table of one device (made the first
    time a scene with an environment is prepared on it, `Device.shared`)."""

    def __init__(self, device: Device) -> None:
        self.device = device
        self.sampler = self.own(_trilinear(device))
        self.source = self.own(ComputePipeline(device, "environment_source.comp"))
        self.specular = self.own(ComputePipeline(device, "environment_specular.comp"))
        self.irradiance = self.own(ComputePipeline(device, "environment_irradiance.comp"))
        table = self.own(ComputePipeline(device, "environment_brdf_lut.comp"))
        self.lut = self.own(
            Image(
                device,
                LUT_SIZE,
                LUT_SIZE,
                LUT_FORMAT,
                _SAMPLED | _STORAGE | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                name="ibl table",
            )
        )
        with DescriptorSet(table.layout) as ds:
            ds.write_image("lut", self.lut.view, layout_of("storage_write", self.lut))
            fill = ComputePass(
                "ibl_brdf_table",
                table,
                ds,
                [Use(self.lut, "storage_write", discard=True)],
                groups=workgroups(LUT_SIZE, LUT_SIZE, _GROUP),
                push=layouts.push_bytes(_TABLE_PUSH, size=LUT_SIZE, samples=LUT_SAMPLES),
            )
            run_once(device, [fill, LeavePass("to_shaders", [Use(self.lut, "sampled")])])


class EnvironmentMaps(Owner):
    """A scene's environment on the GPU (``environment`` None: the device's placeholders):
    the prefiltered specular cube ``specular`` (``levels`` mip levels), the irradiance
    coefficients ``sh`` and the device's BRDF table ``lut``. ``prefilter_s``: the wall
    time the prefiltering took (0 without an environment)."""

    def __init__(self, device: Device, environment: Environment | None) -> None:
        self.device = device
        self.environment = environment
        self.levels = 1
        self.prefilter_s = 0.0
        placeholders = device.shared(
            "environment placeholders", lambda: EnvironmentPlaceholders(device)
        )
        self.sampler = placeholders.sampler
        if environment is None:
            self.specular, self.lut, self.sh = placeholders.cube, placeholders.lut, placeholders.sh
            return
        kernels = device.shared("environment kernels", lambda: EnvironmentKernels(device))
        self.lut = kernels.lut
        start = time.perf_counter()
        self._prefilter(kernels, environment)
        self.prefilter_s = time.perf_counter() - start

    def _prefilter(self, k: EnvironmentKernels, env: Environment) -> None:
        device, size = self.device, env.size
        self.levels = env.levels
        self.specular = self.own(
            Image(
                device,
                size,
                size,
                CUBE_FORMAT,
                _SAMPLED | _STORAGE,
                layers=6,
                mip_levels=self.levels,
                cube=True,
                name="environment specular",
            )
        )
        usage = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | vk.VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT
        self.sh = self.own(Buffer(device, SH_DTYPE.itemsize, usage, name="environment irradiance"))
        with Owner() as temporary:  # what only the prefilter reads, closed once it ran
            passes, inputs = self._passes(k, env, temporary)
            run_once(device, passes, inputs)

    def _passes(
        self, k: EnvironmentKernels, env: Environment, temporary: Owner
    ) -> tuple[list[Pass], list[Resource]]:
        """The passes that fill the specular levels and the irradiance coefficients from
        ``env``, and what the host wrote for them (what they make, ``temporary`` owns)."""
        size = env.size
        source_levels = int(np.log2(size)) + 1
        source = temporary.own(
            Image(
                self.device,
                size,
                size,
                CUBE_FORMAT,
                _SAMPLED | _STORAGE | _TRANSFER,
                layers=6,
                mip_levels=source_levels,
                cube=True,
                name="environment",
            )
        )
        src = [ImageLevel(source, level) for level in range(source_levels)]
        inputs: list[Resource] = []
        # 1. The environment into level 0, then its mip chain.
        passes = self._level0_passes(k, env, src[0], source, temporary, inputs)
        passes += [
            MipBlitPass(f"environment mip {level}", src[level - 1], src[level], label="environment")
            for level in range(1, source_levels)
        ]
        every_source_level = [Use(lv, "sampled") for lv in src]
        # 2. The prefiltered specular levels (one resource per level, as the graph tracks).
        dst = [ImageLevel(self.specular, level) for level in range(self.levels)]
        passes += self._specular_passes(k, source, every_source_level, dst, size, temporary)
        # 3. The irradiance coefficients, from the first level of at most IRRADIANCE_SIZE.
        passes.append(self._irradiance_pass(k, source, every_source_level, size, temporary))
        passes.append(
            LeavePass(
                "environment to shaders",
                [*(Use(lv, "sampled") for lv in dst), Use(self.sh, "uniform")],
                label="environment",
            )
        )
        return passes, inputs

    def _level0_passes(
        self,
        k: EnvironmentKernels,
        env: Environment,
        level0: ImageLevel,
        source: Image,
        temporary: Owner,
        inputs: list[Resource],
    ) -> list[Pass]:
        """``env`` into the source's level 0: cube faces uploaded, any other kind made by
        environment_source.comp."""
        if env.kind != "cube":
            return self._source_passes(k, env, level0, source, temporary, inputs)
        assert env.image is not None
        staging = temporary.own(
            Buffer.from_array(
                self.device,
                env.image.astype(np.float16),
                vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                name="cube faces staging",
            )
        )
        inputs.append(staging)
        return [UploadPass("cube faces upload", staging, level0, label="environment")]

    def _specular_passes(
        self,
        k: EnvironmentKernels,
        source: Image,
        every_source_level: list[Use],
        dst: list[ImageLevel],
        size: int,
        temporary: Owner,
    ) -> list[Pass]:
        """One pass per specular level (``dst``): roughness level / (levels − 1), the source
        importance-sampled with more samples the rougher the level."""
        passes: list[Pass] = []
        for level in range(self.levels):
            ds = temporary.own(DescriptorSet(k.specular.layout))
            ds.write_image(
                "environment", source.view, layout_of("sampled", source), k.sampler.handle
            )
            view = self.specular.create_view(vk.VK_IMAGE_VIEW_TYPE_2D_ARRAY, level, 1)
            ds.write_image("level", view, layout_of("storage_write", self.specular))
            roughness = level / (self.levels - 1)
            samples = 1 if level == 0 else SPECULAR_SAMPLES << (level - 1)
            level_size = max(1, size >> level)
            written = Use(dst[level], "storage_write", discard=True)
            passes.append(
                ComputePass(
                    f"environment specular {level}",
                    k.specular,
                    ds,
                    [*every_source_level, written],
                    groups=workgroups(level_size, level_size, _GROUP, 6),
                    label="environment",
                    push=layouts.push_bytes(
                        _PREFILTER_PUSH,
                        roughness=roughness,
                        size=level_size,
                        samples=samples,
                        source_size=size,
                    ),
                )
            )
        return passes

    def _irradiance_pass(
        self,
        k: EnvironmentKernels,
        source: Image,
        every_source_level: list[Use],
        size: int,
        temporary: Owner,
    ) -> Pass:
        """The irradiance SH coefficients, from the first source level of at most
        IRRADIANCE_SIZE."""
        lod = max(0, int(np.log2(size)) - int(np.log2(IRRADIANCE_SIZE)))
        ds = temporary.own(DescriptorSet(k.irradiance.layout))
        ds.write_image("environment", source.view, layout_of("sampled", source), k.sampler.handle)
        ds.write_buffer("IrradianceSH", self.sh)
        return ComputePass(
            "environment irradiance",
            k.irradiance,
            ds,
            [*every_source_level, Use(self.sh, "storage_write")],
            label="environment",
            push=layouts.push_bytes(_PROJECTION_PUSH, size=size >> lod, lod=float(lod)),
        )

    def _source_passes(
        self,
        k: EnvironmentKernels,
        env: Environment,
        level0_resource: ImageLevel,
        source: Image,
        temporary: Owner,
        inputs: list[Resource],
    ) -> list[Pass]:
        """environment_source.comp writing ``env`` into level 0, after the upload of an
        equirectangular image (what it makes, ``temporary`` owns; what the host wrote goes
        into ``inputs``)."""
        passes: list[Pass] = []
        ds = temporary.own(DescriptorSet(k.source.layout))
        level0 = source.create_view(vk.VK_IMAGE_VIEW_TYPE_2D_ARRAY, 0, 1)
        ds.write_image("cube", level0, layout_of("storage_write", source))
        source_uses = [Use(level0_resource, "storage_write", discard=True)]
        if env.kind == "equirect":
            equirect, wrap, upload = self._equirect(env, temporary, inputs)
            passes.append(upload)
            source_uses.append(Use(equirect, "sampled"))
            ds.write_image("equirect", equirect.view, layout_of("sampled", equirect), wrap.handle)
        else:  # never read: any sampled image will do
            ds.write_image(
                "equirect", self.lut.view, layout_of("sampled", self.lut), k.sampler.handle
            )
            source_uses.append(Use(self.lut, "sampled"))
            inputs.append(self.lut)
        passes.append(
            ComputePass(
                "environment source",
                k.source,
                ds,
                source_uses,
                groups=workgroups(env.size, env.size, _GROUP, 6),
                label="environment",
                push=_source_push(env),
            )
        )
        return passes

    def _equirect(
        self, env: Environment, temporary: Owner, inputs: list[Resource]
    ) -> tuple[Image, Sampler, Pass]:
        """An equirectangular ``env`` as a sampled image (wrapping around in u), and the
        pass that uploads it."""
        device = self.device
        assert env.image is not None
        h, w = env.image.shape[:2]
        staging = temporary.own(
            Buffer.from_array(
                device, env.image, vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT, name="equirect staging"
            )
        )
        usage = _SAMPLED | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT
        equirect = temporary.own(Image(device, w, h, EQUIRECT_FORMAT, usage, name="equirect"))
        settings = SamplerSettings(
            mag="linear", min="linear", mipmap="none", wrap_u="repeat", wrap_v="clamp_to_edge"
        )
        wrap = temporary.own(Sampler(device, settings))
        inputs.append(staging)
        return equirect, wrap, UploadPass("equirect upload", staging, equirect, label="environment")

    def features(self) -> dict[str, int]:
        """The specialisation constants of lib/ibl.glsl (none without an environment)."""
        return {"IBL": 1, "IBL_LEVELS": self.levels} if self.environment is not None else {}

    def resources(self) -> dict[str, Use]:
        """What the shading passes bind, by GLSL name, and how they read it."""
        return {
            "ibl_specular": Use(self.specular, "sampled", format=CUBE_FORMAT),
            "ibl_brdf": Use(self.lut, "sampled", format=LUT_FORMAT),
            "ibl_irradiance": Use(self.sh, "uniform"),
        }

    def inputs(self) -> list[Resource]:
        """All of them: written before any frame (prefiltering, placeholders)."""
        return [self.specular, self.lut, self.sh]

    def bind(self, descriptors: DescriptorSet) -> None:
        """Write them into ``descriptors``' bindings of those names, where it has them."""
        names = descriptors.layout.binding_names()
        for image, name in ((self.specular, "ibl_specular"), (self.lut, "ibl_brdf")):
            if name in names:
                descriptors.write_image(
                    name, image.view, layout_of("sampled", image), self.sampler.handle
                )
        if "ibl_irradiance" in names:
            descriptors.write_buffer("ibl_irradiance", self.sh)
