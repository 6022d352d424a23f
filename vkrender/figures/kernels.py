"""The GPU side of `vkrender.figures`: one compute kernel per figure
(``glsl/figure_<name>.comp``) writing packed 8-bit sRGB RGBA into a storage buffer, read back
as an (H, W, 4) uint8 array. The push-constant dtypes below are checked against each
kernel's SPIR-V reflection when its pipeline is built; the pipelines are built once per
device (`Device.shared`).
"""

from __future__ import annotations

import numpy as np

from .. import colorimetry as cm
from ..gpu import layouts
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.graph import Use, run_once
from ..gpu.memory import Buffer
from ..gpu.ownership import Owner
from ..gpu.passes import ComputePass, LeavePass, workgroups
from ..gpu.pipelines import ComputePipeline, DescriptorSet
from . import fields as fg

_LOCAL = 8
_BACKGROUND = [("background_r", "<f4"), ("background_g", "<f4"), ("background_b", "<f4")]
PUSH_DTYPES: dict[str, np.dtype] = {
    "spectrum": np.dtype(
        [("width", "<u4"), ("height", "<u4")]
        + [(k, "<i4") for k in ("left", "right", "top", "middle", "bottom")]
        + [
            ("table_rows", "<u4"),
            ("table_first_nm", "<f4"),
            ("nm_min", "<f4"),
            ("nm_max", "<f4"),
            ("power_scale", "<f4"),
        ]
        + _BACKGROUND
    ),
    "chromaticity": np.dtype(
        [
            ("width", "<u4"),
            ("height", "<u4"),
            ("locus_count", "<u4"),
            ("window", "<u4"),
            ("white_x", "<f4"),
            ("white_y", "<f4"),
            ("x0", "<f4"),
            ("y_top", "<f4"),
            ("step", "<f4"),
        ]
        + _BACKGROUND
    ),
    "response": np.dtype(
        [("width", "<u4"), ("height", "<u4")]
        + [
            (k, "<i4")
            for k in (
                "left",
                "right",
                "linear_top",
                "linear_bottom",
                "srgb_top",
                "srgb_bottom",
                "plot_left",
                "plot_right",
                "plot_top",
                "plot_bottom",
            )
        ]
        + [("half_width", "<f4")]
        + _BACKGROUND
        + [(f"{c}_{k}", "<f4") for c in ("plot", "lightness", "srgb") for k in "rgb"]
    ),
}
for _name, _dtype in PUSH_DTYPES.items():  # checked against each kernel's SPIR-V at build
    layouts.register_push(
        f"figure_{_name}.comp", _dtype, f"PUSH_DTYPES[{_name!r}] (vkrender.figures.kernels)"
    )
_COLOURS = {"plot": fg.PLOT_SRGB8, "lightness": fg.LIGHTNESS_SRGB8, "srgb": fg.SRGB_CURVE_SRGB8}


class FigureKernels(Owner):
    """The three figure pipelines on one device (checked against PUSH_DTYPES)."""

    def __init__(self, device: Device) -> None:
        self.device = device
        self.pipelines: dict[str, ComputePipeline] = {}
        for name in fg.FIGURES:
            self.pipelines[name] = self.own(ComputePipeline(device, f"figure_{name}.comp"))


def _push(name: str, lay: object) -> tuple[np.ndarray, np.ndarray | None]:
    """The kernel's push constants for ``lay``, and its input array (None: no input)."""
    push = np.zeros((), PUSH_DTYPES[name])
    for field in PUSH_DTYPES[name].names or ():
        if hasattr(lay, field):
            push[field] = getattr(lay, field)
    for k, value in zip("rgb", fg._linear(fg.BACKGROUND_SRGB8), strict=True):
        push[f"background_{k}"] = value
    data: np.ndarray | None = None
    if name == "spectrum":
        wavelengths, cmf = cm.cmf_table("1931")
        push["table_rows"], push["table_first_nm"] = len(wavelengths), wavelengths[0]
        push["nm_min"], push["nm_max"] = fg.SPECTRUM_NM
        push["power_scale"] = fg.spectrum_power_scale()
        data = cmf.astype(np.float32)
    elif name == "chromaticity":
        polygon = fg.locus_polygon()
        closed = np.vstack([polygon, polygon[:1]])
        data = np.zeros((len(closed), 4), np.float32)
        data[:, :2], data[:, 2] = closed, fg.locus_angles(polygon)
        push["locus_count"], push["window"] = len(polygon), fg.LOCUS_WINDOW
        push["white_x"], push["white_y"] = cm.D65_XY
    else:
        for colour, srgb8 in _COLOURS.items():
            for k, value in zip("rgb", fg._linear(srgb8), strict=True):
                push[f"{colour}_{k}"] = value
    return push, data


def render_field(device: object, name: str, lay: object) -> np.ndarray:
    """Run figure ``name``'s kernel for layout ``lay``: (H, W, 4) uint8 sRGB RGBA."""
    assert isinstance(device, Device)
    kernels = device.shared("figure_kernels", lambda: FigureKernels(device))
    pipeline = kernels.pipelines[name]
    width, height = lay.width, lay.height  # type: ignore[attr-defined]
    push, data = _push(name, lay)
    storage = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
    with Owner() as made:  # what the call makes, closed newest first when it returns
        pixels = made.own(Buffer(device, 4 * width * height, storage, name=f"figure_{name}"))
        ds = made.own(DescriptorSet(pipeline.layout))
        ds.write_buffer("pixels", pixels)
        uses = [Use(pixels, "storage_write")]
        inputs: list[Buffer] = []
        if data is not None:
            table = made.own(Buffer.from_array(device, data, storage, name=f"figure_{name}_input"))
            ds.write_buffer("cmf" if name == "spectrum" else "locus", table)
            uses.append(Use(table, "storage_read"))
            inputs.append(table)
        groups = workgroups(width, height, _LOCAL)
        run_once(
            device,
            [
                ComputePass(f"figure_{name}", pipeline, ds, uses, groups, push=push.tobytes()),
                LeavePass("to_host", [Use(pixels, "host_read")]),
            ],
            inputs=inputs,
        )
        packed = pixels.view(np.uint32, (height, width)).copy()
    return packed.view(np.uint8).reshape(height, width, 4)
