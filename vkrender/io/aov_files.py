"""A frame's AOVs as files beside its image, and its camera as JSON.

Beside ``out.png`` (or ``.jpg`` / ``.npy``) each AOV goes to ``out.<aov>.npy``: ``z_depth``
(H×W float32, scene units, 0 where no surface), ``normals`` (H×W×3 float32), ``instance_ids``
(H×W int32, −1 where no surface), ``alpha`` (H×W float32). An ``.exr`` output is one
multi-layer OpenEXR file instead: the linear radiance R, G, B, A and a layer per AOV with
named channels, ``z_depth.Z``, ``normals.X`` / ``.Y`` / ``.Z``, ``instance_ids.id`` and
``alpha.A``, all float32 (ids are exact as float32 up to 2²⁴); ``--exr-type half`` rounds
only the radiance. The camera file holds K, the camera-to-world pose in OpenCV and OpenGL
axes, the image size, near and far (`camera_record`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Protocol

import numpy as np

from ..options import OutputFormat
from ..scene.camera import Camera
from .files import output_type, write_atomic, write_atomic_named
from .linear_files import EXR_TYPES, HALF_MAX

EXR_CHANNELS = {
    "z_depth": ("Z",),
    "normals": ("X", "Y", "Z"),
    "instance_ids": ("id",),
    "alpha": ("A",),
}
"""Each AOV's channel names in a multi-layer EXR (``<aov>.<channel>``)."""


class Frame(Protocol):
    """What these writers need of a `vkrender.Frame` (a protocol: files sit below frames)."""

    linear: np.ndarray | None

    def save(
        self, path: str | Path, output_format: OutputFormat = ..., exr_type: str = ...
    ) -> Path: ...


def aov_paths(out: str | Path, aovs: tuple[str, ...]) -> dict[str, Path]:
    """Where each AOV of an image written to ``out`` goes: ``<stem>.<aov>.npy`` beside it."""
    out = Path(out)
    return {a: out.with_name(f"{out.stem}.{a}.npy") for a in aovs}


def aov_arrays(frame: Frame, aovs: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The frame's arrays of ``aovs``, or a ValueError naming one it was not rendered with."""
    out = {}
    for a in aovs:
        value = getattr(frame, a, None)
        if value is None:
            raise ValueError(f"this frame has no {a!r} AOV (render with aovs=({a!r},))")
        out[a] = value
    return out


def save_with_aovs(
    frame: Frame,
    out: str | Path,
    aovs: tuple[str, ...],
    output_format: OutputFormat = "rgba8",
    exr_type: str = "half",
) -> list[Path]:
    """Write the frame to ``out`` (by extension, `Frame.save`) and its ``aovs``: into the
    same file for ``.exr``, else as ``.npy`` files beside it. Returns every path written."""
    arrays = aov_arrays(frame, aovs)
    if output_type(out) == "EXR" and aovs:
        return [save_layered_exr(frame, arrays, out, exr_type)]
    written = [frame.save(out, output_format, exr_type)]
    for a, path in aov_paths(out, aovs).items():
        written.append(_save_npy(np.ascontiguousarray(arrays[a]), path))
    return written


def _save_npy(value: np.ndarray, path: Path) -> Path:
    return write_atomic(path, lambda f: np.save(f, value, allow_pickle=False))


def save_layered_exr(
    frame: Frame, arrays: dict[str, np.ndarray], path: str | Path, exr_type: str = "half"
) -> Path:
    """One OpenEXR file: the linear RGBA (``exr_type``) and each AOV's named channels
    (float32)."""
    import OpenEXR

    if exr_type not in EXR_TYPES:
        raise ValueError(f"EXR pixel type {exr_type!r}: use one of {', '.join(EXR_TYPES)}")
    if frame.linear is None:
        raise ValueError(f"output file {str(path)!r}: this frame has no linear image")
    linear = np.ascontiguousarray(frame.linear, dtype=np.float32)
    if exr_type == "half":
        finite = np.abs(linear[np.isfinite(linear)])
        if finite.size and float(finite.max()) > HALF_MAX:
            raise ValueError(
                f"output file {str(path)!r}: linear values beyond half float's {HALF_MAX:g}; "
                "write float pixels (--exr-type float)"
            )
        linear = linear.astype(np.float16)
    channels: dict[str, np.ndarray] = {"RGBA": linear}
    for a, value in arrays.items():
        v = np.asarray(value, dtype=np.float32)
        planes = v[..., None] if v.ndim == 2 else v
        for k, name in enumerate(EXR_CHANNELS[a]):
            channels[f"{a}.{name}"] = np.ascontiguousarray(planes[..., k])
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    exr = OpenEXR.File(header, channels)
    return write_atomic_named(path, lambda name: exr.write(name))


def camera_record(camera: Camera, width: int, height: int) -> dict[str, object]:
    """The camera as plain data: ``K`` (3×3, OpenCV pixels; None for an orthographic
    camera, which has ``ortho_height``), ``pose`` (camera-to-world 4×4, OpenCV axes),
    ``pose_opengl``, ``width``, ``height``, ``near``, ``far``."""
    ortho = camera.ortho_height is not None
    return {
        "width": width,
        "height": height,
        "K": None if ortho else camera.intrinsics(width, height).tolist(),
        "pose": camera.pose("opencv").tolist(),
        "pose_convention": "opencv",
        "pose_opengl": camera.pose("opengl").tolist(),
        "near": camera.near,
        "far": camera.far,
        "ortho_height": camera.ortho_height,
    }


def save_camera_json(camera: Camera, width: int, height: int, path: str | Path) -> Path:
    """Write `camera_record` as JSON (floats at full precision)."""
    text = json.dumps(camera_record(camera, width, height), indent=1) + "\n"
    return write_atomic(path, lambda f: f.write(text.encode()))
