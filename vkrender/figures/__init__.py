"""The lecture's colour slides as exact figures: the visible spectrum, the CIE 1931 xy
chromaticity diagram and the eye's logarithmic response beside sRGB.

Each figure's *field* (every pixel colour) is computed on the GPU by a compute kernel
(``glsl/figure_<name>.comp``, fed by the CIE table or the spectral locus in a storage
buffer, `vkrender.figures.kernels`) and exactly sRGB-encoded there; `figure_numpy`
computes the same field in float64 numpy from the formulas (`vkrender.figures.fields`).
The labels (axes, ticks, band names, marks) are drawn afterwards on the host by
`vkrender.figures.labels`, the same for both. Gamut mapping and sources: ``docs/colour.md``.

``render_figure(name, width, height)`` → (H, W, 4) uint8 sRGB RGBA; ``labels=False`` gives
the field alone. Without ``device=``, one lazily created module-level `Device` is used
(closed at exit).
"""

from __future__ import annotations

import atexit
from pathlib import Path

import numpy as np

from ..gpu.device import Device
from ..io.images import save_png
from . import fields
from .fields import (
    DEFAULT_SIZES,
    FIGURES,
    MIN_SIZE,
    FigureName,
    check,
    figure_size,
    layout,
)
from .kernels import render_field
from .labels import label

__all__ = [
    "DEFAULT_SIZES",
    "FIGURES",
    "MIN_SIZE",
    "FigureName",
    "check",
    "figure_numpy",
    "layout",
    "render_figure",
    "save_figure",
]


def figure_numpy(
    name: FigureName, width: int | None = None, height: int | None = None, labels: bool = True
) -> np.ndarray:
    """The figure computed in numpy (float64, from the formulas): (H, W, 4) uint8 sRGB."""
    width, height = figure_size(name, width, height)
    lay = layout(name, width, height)
    make = {
        "spectrum": fields._spectrum_numpy,
        "chromaticity": fields._chromaticity_numpy,
        "response": fields._response_numpy,
    }[name]
    field = make(lay)  # type: ignore[operator]
    return label(name, field, lay) if labels else field


# --- the GPU ------------------------------------------------------------------------------

_default: dict[str, object] = {}


def _close_default() -> None:
    device = _default.pop("device", None)
    if device is not None:
        device.close()  # type: ignore[attr-defined]


def render_figure(
    name: FigureName,
    width: int | None = None,
    height: int | None = None,
    *,
    labels: bool = True,
    device: object | None = None,
) -> np.ndarray:
    """The figure's field computed on the GPU, then labelled: (H, W, 4) uint8 sRGB RGBA."""
    width, height = figure_size(name, width, height)
    lay = layout(name, width, height)
    if device is None:
        if "device" not in _default:
            _default["device"] = Device()
            atexit.register(_close_default)
        device = _default["device"]
    field = render_field(device, name, lay)
    return label(name, field, lay) if labels else field


def save_figure(
    name: FigureName,
    path: str | Path,
    width: int | None = None,
    height: int | None = None,
    device: str | int | None = None,
) -> Path:
    """Render the labelled figure on the device ``device`` selects and write it as PNG,
    atomically (`vkrender.io.images.save_png`)."""
    width, height = figure_size(name, width, height)
    check(name, width, height)
    with Device(device) as dev:
        image = render_figure(name, width, height, device=dev)
    return save_png(image, path)
