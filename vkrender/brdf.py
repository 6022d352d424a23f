"""BRDFs evaluated on the GPU by the very GLSL the renderer shades with (SPEC §2).

`evaluate` runs ``glsl/brdf_eval.comp`` — which calls ``material_brdf`` of
``glsl/lib/material.glsl``, as the passes do — over arrays of unit vectors and returns
f_r (N×3 float32, without the cosine). `evaluate_term` does the same for the building blocks
of ``glsl/lib/brdf.glsl`` and ``glsl/lib/fresnel.glsl``. Tests compare both with independent
numpy references, so what is tested is what renders. Formulas: ``docs/brdf.md``.

Models, ``evaluate(name, n, l, v, **params)``:

==========================  ==========================================================
name                        parameters
==========================  ==========================================================
``lambert``                 kd
``phong``                   kd, ks, shininess — k_d/π + k_s (r·v)^s, not normalised
``blinn_phong``             kd, ks, shininess — k_d/π + k_s (n·h)^s, not normalised
``blinn_phong_normalized``  kd, f0, shininess — the lecture's model: k_d/π + k_n F (n·h)^s
``cook_torrance``           kd, f0, shininess — Blinn-Phong D, V-cavity G, Schlick F
``ggx``                     kd, f0, roughness — GGX D, height-correlated Smith G
``ggx_anisotropic``         kd, f0, roughness, anisotropy, tangent (optional)
``metallic_roughness``      base_color, metallic, roughness — glTF: k_d = base(1−m),
                            F0 = mix(0.04, base, m), GGX + Lambert
==========================  ==========================================================

Terms, ``evaluate_term(name, **inputs)`` (D and G at h = normalize(l + v)):

==============================  ==================================================  ======
name                            inputs                                              result
==============================  ==================================================  ======
``D_ggx``                       n, l, v, roughness                                  (N,)
``G_smith_ggx``                 n, l, v, roughness (height-correlated G, not V)     (N,)
``D_ggx_anisotropic``           n, l, v, roughness, anisotropy, tangent (optional)  (N,)
``G_smith_ggx_anisotropic``     n, l, v, roughness, anisotropy, tangent (optional)  (N,)
``F_schlick``                   cos_theta, f0                                       (N, 3)
``F_dielectric``                cos_theta, eta — exact, unpolarised (R_s + R_p)/2   (N,)
``F_dielectric_s``              cos_theta, eta — s-polarised R_s                    (N,)
``F_dielectric_p``              cos_theta, eta — p-polarised R_p                    (N,)
``blinn_phong_inverse_square``  n, v, offset, kd, f0, shininess — the lecture's     (N, 3)
                                model under a light at ``offset`` from the point
                                with 1/d² falloff: f_r max(n·l, 0) / |offset|²
                                (the passes' term for plain point lights)
==============================  ==================================================  ======

Parameters:

- ``n``, ``l``, ``v``: (N, 3) unit vectors — normal, toward the light, toward the eye.
- ``offset``: (N, 3) non-zero vectors from the point to the light.
- ``tangent``: (N, 3) or (3,), made orthogonal to n in the shader; omitted, the renderer's
  rule is used: normalize(Y × n), or X × n where |n_y| > 0.999.
- colours ``kd``, ``ks``, ``f0``, ``base_color``: scalar (grey), (3,) (one colour), (N,)
  (grey per sample) or (N, 3); linear RGB.
- scalars ``shininess`` (s >= 0), ``roughness`` (in [0, 1]; α = max(roughness², 1e-3)),
  ``metallic`` (in [0, 1]), ``anisotropy`` (a in [-1, 1]; α_t = α(1+a), α_b = α(1−a), each
  >= 1e-3), ``cos_theta`` (cos of the angle of incidence, in [0, 1]), ``eta`` (relative index
  of refraction n_t/n_i > 0; below 1 total internal reflection occurs): scalar or (N,).

Bad names, shapes or values raise ValueError naming the parameter. Without ``device=``, one
lazily created module-level `Device` is used (closed at exit); with one, a temporary
`BrdfEvaluator` is made per call — hold a `BrdfEvaluator` for repeated calls on your device.
"""

from __future__ import annotations

import atexit
import functools
from collections.abc import Iterator, Mapping
from contextlib import contextmanager

import numpy as np
from numpy.typing import ArrayLike

from .glsl_constants import glsl_ids
from .gpu._vk import ffi, vk
from .gpu.device import Device
from .gpu.graph import Use, run_once
from .gpu.memory import Buffer
from .gpu.ownership import Owner
from .gpu.passes import LeavePass
from .gpu.pipelines import ComputePipeline, DescriptorSet
from .scene.materials import BRDF_MODELS

KERNEL = "brdf_eval.comp"
_FIELDS = {k: v for k, v in glsl_ids(KERNEL, "FIELD_").items() if k != "count"}
_TERM_IDS = glsl_ids(KERNEL, "TERM_")
_LOCAL_SIZE = 64
_MAX_GROUPS = 65535
# The kernel's push constants (``Push pc``) and buffer elements (``data``, ``result``),
# checked against its SPIR-V when a BrdfEvaluator builds the pipeline.
PUSH_DTYPE = np.dtype(
    [
        ("base", "<u4"),
        ("count", "<u4"),
        ("model", "<i4"),
        ("term", "<i4"),
        ("broadcast", "<u4"),
        ("offset", "<u4", len(_FIELDS)),
    ]
)
DATA_DTYPE = RESULT_DTYPE = np.dtype("<f4")

# Parameter name → (kernel field, components). Models share fields as Material packs them:
# ks and f0 are F0, base_color is the albedo.
_PARAM_FIELDS: dict[str, tuple[str, int]] = {
    "n": ("n", 3),
    "l": ("l", 3),
    "v": ("v", 3),
    "tangent": ("tangent", 3),
    "offset": ("l", 3),
    "kd": ("kd", 3),
    "base_color": ("kd", 3),
    "ks": ("f0", 3),
    "f0": ("f0", 3),
    "shininess": ("shininess", 1),
    "roughness": ("roughness", 1),
    "metallic": ("metallic", 1),
    "anisotropy": ("anisotropy", 1),
    "cos_theta": ("cos_theta", 1),
    "eta": ("eta", 1),
}
_RANGES: dict[str, tuple[float, float]] = {
    "shininess": (0.0, np.inf),
    "roughness": (0.0, 1.0),
    "metallic": (0.0, 1.0),
    "anisotropy": (-1.0, 1.0),
    "cos_theta": (0.0, 1.0),
    "kd": (0.0, np.inf),
    "base_color": (0.0, np.inf),
    "ks": (0.0, np.inf),
    "f0": (0.0, np.inf),
}
_VECTORS = ("n", "l", "v")

# name → (required parameters, optional parameters) besides n, l, v.
MODELS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "lambert": (("kd",), ()),
    "phong": (("kd", "ks", "shininess"), ()),
    "blinn_phong": (("kd", "ks", "shininess"), ()),
    "blinn_phong_normalized": (("kd", "f0", "shininess"), ()),
    "cook_torrance": (("kd", "f0", "shininess"), ()),
    "ggx": (("kd", "f0", "roughness"), ()),
    "ggx_anisotropic": (("kd", "f0", "roughness", "anisotropy"), ("tangent",)),
    "metallic_roughness": (("base_color", "metallic", "roughness"), ()),
}
# name → (required inputs, optional inputs, result components).
TERMS: dict[str, tuple[tuple[str, ...], tuple[str, ...], int]] = {
    "D_ggx": (("n", "l", "v", "roughness"), (), 1),
    "G_smith_ggx": (("n", "l", "v", "roughness"), (), 1),
    "D_ggx_anisotropic": (("n", "l", "v", "roughness", "anisotropy"), ("tangent",), 1),
    "G_smith_ggx_anisotropic": (("n", "l", "v", "roughness", "anisotropy"), ("tangent",), 1),
    "F_schlick": (("cos_theta", "f0"), (), 3),
    "F_dielectric": (("cos_theta", "eta"), (), 1),
    "F_dielectric_s": (("cos_theta", "eta"), (), 1),
    "F_dielectric_p": (("cos_theta", "eta"), (), 1),
    "blinn_phong_inverse_square": (("n", "v", "offset", "kd", "f0", "shininess"), (), 3),
}


class _EvaluatePass:
    """The kernel over ``count`` samples, in dispatches of at most _MAX_GROUPS groups (each
    with its first sample in the push constants); they write disjoint parts of ``outputs``."""

    name = label = "brdf_eval"
    queue = "compute"

    def __init__(
        self,
        pipeline: ComputePipeline,
        descriptors: DescriptorSet,
        inputs: Buffer,
        outputs: Buffer,
        push: np.ndarray,
        count: int,
    ) -> None:
        self.pipeline, self.descriptors = pipeline, descriptors
        self.inputs, self.outputs = inputs, outputs
        self.push, self.count = push, count

    def uses(self) -> list[Use]:
        return [Use(self.inputs, "storage_read"), Use(self.outputs, "storage_write")]

    def record(self, cmd: object) -> None:
        layout, push = self.pipeline.layout, self.push
        self.pipeline.bind(cmd, self.descriptors)
        per_dispatch = _LOCAL_SIZE * _MAX_GROUPS
        for base in range(0, self.count, per_dispatch):
            push["base"] = base
            vk.vkCmdPushConstants(
                cmd,
                layout.handle,
                layout.push_stages,
                0,
                PUSH_DTYPE.itemsize,
                ffi.from_buffer(push.tobytes()),
            )
            groups = -(-min(per_dispatch, self.count - base) // _LOCAL_SIZE)
            vk.vkCmdDispatch(cmd, groups, 1, 1)


class BrdfEvaluator(Owner):
    """The ``brdf_eval.comp`` pipeline on one device, with buffers that grow as needed
    (a buffer outgrown is closed then; the current ones when the evaluator closes)."""

    def __init__(self, device: Device) -> None:
        self.device = device
        self.pipeline = self.own(ComputePipeline(device, KERNEL))
        layout = self.pipeline.layout
        layout.check_block("pc", PUSH_DTYPE, "PUSH_DTYPE (vkrender.brdf)")
        layout.check_block("data", DATA_DTYPE, "DATA_DTYPE (vkrender.brdf)")
        layout.check_block("result", RESULT_DTYPE, "RESULT_DTYPE (vkrender.brdf)")
        self.descriptors = self.own(DescriptorSet(self.pipeline.layout))
        self._inputs: Buffer | None = None
        self._outputs: Buffer | None = None
        self.defer(self._close_buffers)

    def _buffers(self, in_bytes: int, out_bytes: int) -> tuple[Buffer, Buffer]:
        usage = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
        if self._inputs is None or self._inputs.size < in_bytes:
            if self._inputs is not None:
                self._inputs.close()
            self._inputs = Buffer(self.device, in_bytes, usage, name="brdf_inputs")
            self.descriptors.write_buffer("data", self._inputs)
        if self._outputs is None or self._outputs.size < out_bytes:
            if self._outputs is not None:
                self._outputs.close()
            self._outputs = Buffer(self.device, out_bytes, usage, name="brdf_outputs")
            self.descriptors.write_buffer("result", self._outputs)
        return self._inputs, self._outputs

    def run(
        self, count: int, fields: dict[str, np.ndarray], model: int = -1, term: int = -1
    ) -> np.ndarray:
        """Evaluate ``count`` samples; ``fields`` maps field name → flat float32 values
        (one value or vector for all samples, or one per sample). Returns (count, 3)."""
        push = np.zeros((), PUSH_DTYPE)
        push["count"], push["model"], push["term"] = count, model, term
        offsets = push["offset"]  # fields not given: the zeros at offset 0
        broadcast = (1 << len(_FIELDS)) - 1
        chunks = [np.zeros(4, np.float32)]
        size = 4
        for name, values in fields.items():
            index = _FIELDS[name]
            width = _PARAM_FIELDS[name][1]
            if values.size != width:
                broadcast &= ~(1 << index)
            offsets[index] = size
            chunks.append(values)
            size += values.size
        push["broadcast"] = broadcast
        data = np.concatenate(chunks).astype(DATA_DTYPE, copy=False)
        inputs, outputs = self._buffers(data.nbytes, 12 * count)
        inputs.write(data)
        evaluate = _EvaluatePass(self.pipeline, self.descriptors, inputs, outputs, push, count)
        run_once(
            self.device,
            [evaluate, LeavePass("to_host", [Use(outputs, "host_read")])],
            inputs=[inputs],
        )
        return outputs.view(RESULT_DTYPE, (count, 3)).copy()

    def _close_buffers(self) -> None:
        for b in (self._outputs, self._inputs):
            if b is not None:
                b.close()
        self._inputs = self._outputs = None


class _SharedEvaluator(Owner):
    """The evaluator, on a device of its own, that calls without a ``device`` share."""

    def __init__(self) -> None:
        self.device = self.own(Device())
        self.evaluator = self.own(BrdfEvaluator(self.device))


@functools.cache
def _shared_evaluator() -> BrdfEvaluator:
    """The one `_SharedEvaluator`'s evaluator, made on first use and closed at exit."""
    shared = _SharedEvaluator()
    atexit.register(shared.close)
    return shared.evaluator


@contextmanager
def _evaluator(device: Device | None) -> Iterator[BrdfEvaluator]:
    if device is None:
        yield _shared_evaluator()
        return
    with BrdfEvaluator(device) as ev:
        yield ev


def _sample_count(inputs: Mapping[str, object]) -> int:
    """N: the leading size of the vector inputs, else of any per-sample array; 1 if none.

    A (3,) colour is one colour for every sample."""
    for name in _VECTORS:
        if name in inputs:
            arr = np.asarray(inputs[name])
            if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] == 0:
                raise ValueError(
                    f"{name} must be an (N, 3) array of unit vectors with N >= 1, "
                    f"got shape {arr.shape}"
                )
            return int(arr.shape[0])
    for name, value in inputs.items():
        arr = np.asarray(value)
        per_sample = arr.ndim == 2 or (
            arr.ndim == 1 and (_PARAM_FIELDS[name][1] == 1 or arr.shape[0] != 3)
        )
        if per_sample and arr.shape[0] > 1:
            return int(arr.shape[0])
    return 1


def _field_values(name: str, value: object, count: int) -> np.ndarray:
    """``value`` checked and flattened to float32: one value/colour, or one per sample."""
    width = _PARAM_FIELDS[name][1]
    try:
        arr = np.asarray(value, dtype=np.float32)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numeric, got {value!r}") from None
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite")
    if name in _VECTORS:
        if arr.shape != (count, 3):
            raise ValueError(f"{name} must have shape ({count}, 3), got {arr.shape}")
        length2 = np.einsum("ij,ij->i", arr, arr)  # squared lengths, cheaper than norm
        if np.any(np.abs(length2 - 1.0) > 2e-3):
            length = np.sqrt(length2)
            raise ValueError(
                f"{name} must be unit vectors (|{name}| = 1 within 1e-3); "
                f"lengths range {length.min():.4g}..{length.max():.4g}"
            )
    elif name == "offset":
        if arr.shape != (count, 3):
            raise ValueError(f"offset must have shape ({count}, 3), got {arr.shape}")
        if np.any(np.einsum("ij,ij->i", arr, arr) < 1e-12):
            raise ValueError("offset must be non-zero (the light is not at the point)")
    elif name == "tangent":
        if arr.shape not in ((3,), (count, 3)):
            raise ValueError(f"tangent must have shape (3,) or ({count}, 3), got {arr.shape}")
    elif width == 3:
        if arr.shape in ((), (count,)) and not (arr.shape == (3,) and count == 3):
            arr = np.repeat(arr[..., None], 3, axis=-1)
        if arr.shape not in ((3,), (count, 3)):
            raise ValueError(
                f"{name} must be a scalar, (3,), ({count},) or ({count}, 3), got shape {arr.shape}"
            )
    elif arr.shape not in ((), (count,), (1,)):
        raise ValueError(f"{name} must be a scalar or have shape ({count},), got {arr.shape}")
    if name in _RANGES:
        lo, hi = _RANGES[name]
        if np.any(arr < lo) or np.any(arr > hi):
            raise ValueError(
                f"{name} must lie in [{lo}, {hi}], got values in [{arr.min():.4g}, {arr.max():.4g}]"
            )
    if name == "eta" and np.any(arr <= 0):
        raise ValueError("eta (relative index of refraction n_t/n_i) must be > 0")
    return arr.reshape(-1)


def _fields(
    kind: str,
    name: str,
    required: tuple[str, ...],
    optional: tuple[str, ...],
    given: Mapping[str, object],
) -> tuple[int, dict[str, np.ndarray]]:
    unknown = sorted(set(given) - set(required) - set(optional))
    if unknown:
        raise ValueError(
            f"{kind} {name!r} takes no parameter {unknown[0]!r}; it takes "
            f"{', '.join(required + optional)}"
        )
    missing = [p for p in required if p not in given]
    if missing:
        raise ValueError(
            f"{kind} {name!r} needs parameter {missing[0]!r} "
            f"(it takes {', '.join(required + optional)})"
        )
    count = _sample_count(given)
    fields: dict[str, np.ndarray] = {}
    for param, value in given.items():
        fields[_PARAM_FIELDS[param][0]] = _field_values(param, value, count)
    tangent = fields.get("tangent")
    if tangent is not None:
        t = tangent.reshape(-1, 3).astype(np.float64)
        n = fields["n"].reshape(-1, 3).astype(np.float64)
        ortho = t - n * np.sum(n * t, axis=1, keepdims=True)
        if np.any(np.linalg.norm(ortho, axis=1) < 1e-4):
            raise ValueError("tangent must not be parallel to n")
    return count, fields


def evaluate(
    name: str,
    n: ArrayLike,
    l: ArrayLike,
    v: ArrayLike,
    *,
    device: Device | None = None,
    **params: ArrayLike,
) -> np.ndarray:
    """f_r(l, v) of BRDF model ``name`` for every sample: an (N, 3) float32 array."""
    if name not in MODELS:
        raise ValueError(f"unknown BRDF model name {name!r}; choose one of {', '.join(MODELS)}")
    required, optional = MODELS[name]
    count, fields = _fields(
        "model", name, ("n", "l", "v") + required, optional, {"n": n, "l": l, "v": v, **params}
    )
    with _evaluator(device) as ev:
        return ev.run(count, fields, model=BRDF_MODELS[name])


def evaluate_term(name: str, *, device: Device | None = None, **inputs: ArrayLike) -> np.ndarray:
    """One BRDF/Fresnel term for every sample: (N,) float32, or (N, 3) for ``F_schlick``."""
    if name not in TERMS:
        raise ValueError(f"unknown BRDF term name {name!r}; choose one of {', '.join(TERMS)}")
    required, optional, width = TERMS[name]
    count, fields = _fields("term", name, required, optional, inputs)
    with _evaluator(device) as ev:
        out = ev.run(count, fields, term=_TERM_IDS[name.lower()])
    return out if width == 3 else out[:, 0].copy()
