"""A frame's linear radiance as a file: OpenEXR (half or float) or a NumPy ``.npy`` array.

What is stored is ``Frame.linear`` as rendered: H×W×4 RGBA float32 linear radiance, before
clamping, tone mapping or the sRGB encode (the alpha channel as the technique wrote it), row
0 at the top.

* ``.exr``: one scanline part, ZIP-compressed, channels R, G, B, A, written with the
  ``OpenEXR`` package (the Academy Software Foundation's own bindings). ``half`` rounds
  each value to the nearest IEEE half float (relative error at most 2⁻¹¹ from 2⁻¹⁴ up to
  65504, absolute at most 2⁻²⁵ below it); ``float`` stores the float32 values exactly. A
  finite value beyond half's largest (65504) is refused rather than written as infinity.
* ``.npy``: the float32 array (``numpy.load`` reads it back exactly).

Both are written to a temporary file beside the target and renamed over it
(`vkrender.io.files.write_atomic`), as the PNG output is.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .files import LINEAR_TYPES, output_type, write_atomic, write_atomic_named

EXR_TYPES = ("half", "float")
HALF_MAX = float(np.finfo(np.float16).max)  # 65504


def save(linear: np.ndarray, path: str | Path, exr_type: str = "half") -> Path:
    """Write the H×W×4 linear image ``linear`` to ``path`` (``.exr`` or ``.npy``)."""
    kind = output_type(path, LINEAR_TYPES)
    image = np.ascontiguousarray(linear, dtype=np.float32)
    if image.ndim != 3 or image.shape[2] != 4:
        raise ValueError(f"a linear frame is H×W×4 float32, got shape {image.shape}")
    if kind == "NPY":
        return write_atomic(path, lambda f: np.save(f, image, allow_pickle=False))
    return save_exr(image, path, exr_type)


def save_exr(image: np.ndarray, path: str | Path, exr_type: str = "half") -> Path:
    """Write H×W×4 float32 ``image`` as an RGBA OpenEXR file of ``exr_type`` pixels."""
    import OpenEXR

    if exr_type not in EXR_TYPES:
        raise ValueError(f"EXR pixel type {exr_type!r}: use one of {', '.join(EXR_TYPES)}")
    pixels: np.ndarray = image
    if exr_type == "half":
        finite = np.abs(image[np.isfinite(image)])
        peak = float(finite.max()) if finite.size else 0.0
        if peak > HALF_MAX:
            raise ValueError(
                f"output file {str(path)!r}: linear values reach {peak:.6g}, beyond half "
                f"float's {HALF_MAX:g}; write float pixels (--exr-type float)"
            )
        pixels = image.astype(np.float16)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    exr = OpenEXR.File(header, {"RGBA": pixels})
    return write_atomic_named(path, lambda name: exr.write(name))


def load_exr(path: str | Path) -> np.ndarray:
    """The H×W×4 RGBA pixels of an EXR file `save_exr` wrote, in their stored type
    (float16 or float32)."""
    import OpenEXR

    with OpenEXR.File(str(path)) as exr:
        return np.array(exr.channels()["RGBA"].pixels)
