"""Stencil attachments: depth-stencil formats checked up front, the stencil test and update
in a pipeline, the stencil as a frame-graph resource kept between passes and read back."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from vkrender.errors import FormatError
from vkrender.gpu._vk import vk
from vkrender.gpu.commands import CommandBuffer
from vkrender.gpu.device import Device
from vkrender.gpu.formats import FORMATS, STENCIL_FORMATS, depth_stencil_format
from vkrender.gpu.graph import FrameGraph
from vkrender.gpu.passes import FullscreenPass
from vkrender.gpu.pipelines import GraphicsPipeline, GraphicsState, StencilState
from vkrender.gpu.readback import Readback
from vkrender.gpu.renderpass import Attachment, Framebuffer, RenderPass

KERNELS = Path(__file__).resolve().parents[1] / "glsl"
W, H = 37, 24  # no pixel centre on the triangle's diagonal (24(2j+1) + 37(2i+1) is odd)
R32F = vk.VK_FORMAT_R32_SFLOAT
REF = 7


@pytest.fixture(scope="module")
def device() -> Iterator[Device]:
    with Device(validation=True) as dev:
        yield dev


def supports_depth_stencil(device: Device, fmt: int) -> bool:
    return bool(device.format_features(fmt) & vk.VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT)


def triangle_coverage() -> np.ndarray:
    """Pixels whose centre lies inside the test triangle: x + y < 0 in NDC."""
    x = (np.arange(W) + 0.5) / W * 2.0 - 1.0
    y = (np.arange(H) + 0.5) / H * 2.0 - 1.0
    s = x[None, :] + y[:, None]
    assert np.abs(s).min() > 1e-6  # no pixel centre on the edge: coverage is unambiguous
    return s < 0


@pytest.mark.parametrize("name", STENCIL_FORMATS)
def test_stencil_marks_then_masks(device: Device, name: str) -> None:
    """Pass 1 writes REF into the stencil where the triangle covers; pass 2 draws over the
    whole view with the stencil test EQUAL REF (the depth-stencil kept, read-only): its
    output is 1 exactly on the triangle's pixels, the stencil read back is REF there, 0
    elsewhere, the depth 0.5 there, 1 elsewhere. A format the device lacks is refused."""
    fmt = FORMATS[name].vk_format
    if not supports_depth_stencil(device, fmt):
        with pytest.raises(FormatError, match=name):
            depth_stencil_format(lambda f: supports_depth_stencil(device, f), "device", name)
        return
    assert depth_stencil_format(lambda f: supports_depth_stencil(device, f), "device", name) == fmt
    marked = Attachment("ds", fmt, (1.0, 0.0), "copy")
    rp_mark = RenderPass(device, [], depth=marked)
    fb_mark = Framebuffer(rp_mark, W, H)
    kept = Attachment("ds", fmt, then="copy", load="keep", read_only=True)
    rp_mask = RenderPass(device, [Attachment("out", R32F)], depth=kept)
    fb_mask = Framebuffer(rp_mask, W, H, borrow={"ds": fb_mark.images["ds"]})
    mark = GraphicsPipeline(
        device,
        [KERNELS / "stencil_triangle.vert"],
        rp_mark.handle,
        GraphicsState(
            cull_back=False,
            color_count=0,
            stencil=StencilState(pass_op=vk.VK_STENCIL_OP_REPLACE, reference=REF),
        ),
    )
    mask = GraphicsPipeline(
        device,
        [KERNELS / "depth_ramp.vert", KERNELS / "stencil_one.frag"],
        rp_mask.handle,
        GraphicsState(
            cull_back=False,
            depth_test=False,
            depth_write=False,
            stencil=StencilState(compare=vk.VK_COMPARE_OP_EQUAL, reference=REF, write_mask=0),
        ),
    )
    ds = fb_mark.images["ds"]
    rb = Readback(device, [fb_mask.images["out"], ds], stencil=[ds])
    passes = [
        FullscreenPass("mark", fb_mark, mark),
        FullscreenPass("mask", fb_mask, mask),
        *rb.passes(),
    ]
    with CommandBuffer(device) as cb:
        FrameGraph(device, passes).record(cb.begin())
        cb.end()
        cb.run()
        inside = triangle_coverage()
        np.testing.assert_array_equal(rb.stencil_of("ds"), np.where(inside, REF, 0))
        np.testing.assert_array_equal(rb.view("out")[..., 0], inside.astype(np.float32))
        if name == "d32f_s8":
            np.testing.assert_array_equal(rb.view("ds")[..., 0], np.where(inside, 0.5, 1.0))
    for obj in (rb, mask, mark, fb_mask, rp_mask, fb_mark, rp_mark):
        obj.close()


def test_a_device_without_stencil_formats_is_refused_before_any_image(device, monkeypatch):
    """No depth-stencil format: depth_stencil_format and the render pass both say so."""
    with pytest.raises(FormatError, match="d32f_s8, d24_s8"):
        depth_stencil_format(lambda f: False, "a device", None)
    with pytest.raises(FormatError, match="'d16'"):
        depth_stencil_format(lambda f: True, "a device", "d16")
    monkeypatch.setattr(device, "format_features", lambda fmt: 0)
    fmt = FORMATS["d32f_s8"].vk_format
    with pytest.raises(FormatError, match="attachment 'ds'.*depth/stencil attachment"):
        RenderPass(device, [], depth=Attachment("ds", fmt, (1.0, 0.0), "copy"))


def test_stencil_state_values_are_checked() -> None:
    with pytest.raises(ValueError, match="reference"):
        StencilState(reference=256)
    with pytest.raises(ValueError, match="write_mask"):
        StencilState(write_mask=-1)
