"""The depth pyramid on the GPU, both methods, bit for bit against the numpy reference
(tests/reference/hiz.py, from the overlap definition), from an uploaded D32F depth image
and from a rendered frame's depth attachment."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from reference import hiz as ref
from reference.hiz import depth_image, random_rects
from vkrender import Camera, Material, PointLight, Scene, uv_sphere
from vkrender import hiz as hiz_host
from vkrender.gpu._vk import vk
from vkrender.gpu.device import Device
from vkrender.gpu.graph import Use, layout_of, run_once
from vkrender.gpu.memory import Buffer, Image
from vkrender.gpu.passes import ComputePass, LeavePass, UploadPass
from vkrender.gpu.pipelines import ComputePipeline, DescriptorSet
from vkrender.techniques.depth_pyramid import METHODS, DepthPyramidPass, PyramidReadback

KERNELS = Path(__file__).resolve().parents[1] / "glsl"
SIZES = [
    (1, 1),
    (1, 77),
    (53, 1),
    (7, 5),
    (5, 7),
    (67, 1001),
    (480, 640),
    (720, 1280),
    (1080, 1920),
    (2048, 2048),
]


@pytest.fixture(scope="module")
def device() -> Iterator[Device]:
    with Device(validation=True) as dev:
        yield dev


_REFERENCES: dict[tuple, tuple[np.ndarray, list[np.ndarray]]] = {}


def case(size: tuple[int, int], background: bool) -> tuple[np.ndarray, list[np.ndarray]]:
    """Depth and reference levels, built once per module for both methods."""
    key = (size, background)
    if key not in _REFERENCES:
        d = depth_image(*size, seed=size[0] + 7 * size[1], background=background)
        d = np.maximum(d, np.float32(1e-6))  # no denormals, which a depth copy may flush
        _REFERENCES[key] = (d, ref.build(d))
    return _REFERENCES[key]


def gpu_pyramid(device: Device, depth: np.ndarray, method: str) -> list[np.ndarray]:
    h, w = depth.shape
    usage = (
        vk.VK_IMAGE_USAGE_SAMPLED_BIT
        | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT
        | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT
        | vk.VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT
    )
    with (
        Image(device, w, h, vk.VK_FORMAT_D32_SFLOAT, usage, name="depth") as img,
        Buffer.from_array(device, depth, vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT) as staging,
    ):
        hiz = DepthPyramidPass(device, img, method)
        rb = PyramidReadback(device, hiz.images, hiz.shapes)
        try:
            run_once(
                device,
                [UploadPass("upload", staging, img), *hiz.passes(), *rb.passes()],
                inputs=[staging],
            )
            return list(rb.pyramid())
        finally:
            rb.close()
            hiz.close()


@pytest.mark.parametrize("method", list(METHODS))
@pytest.mark.parametrize("background", [False, True], ids=["random", "cleared"])
@pytest.mark.parametrize("size", SIZES, ids=[f"{h}x{w}" for h, w in SIZES])
def test_gpu_pyramid_equals_reference_bit_for_bit(device, size, background, method) -> None:
    depth, want = case(size, background)
    got = gpu_pyramid(device, depth, method)
    assert len(got) == len(want)
    for k, (g, w) in enumerate(zip(got, want, strict=True)):
        assert g.shape == w.shape, k
        np.testing.assert_array_equal(g, w, err_msg=f"level {k} of {size} ({method})")


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_render_builds_the_pyramid_of_its_depth_attachment(renderer, technique) -> None:
    """`render(depth_pyramid=True)`: built on the GPU in the frame, from the depth
    attachment; every level equals the reference pyramid of the frame's depth."""
    r = renderer(97, 61)
    scene = Scene(background=(0.1, 0.1, 0.1))
    scene.add(uv_sphere(0.8), Material(albedo=(0.5, 0.5, 0.5)))
    scene.add_light(PointLight((2.0, 2.0, 2.0), intensity=5.0))
    camera = Camera(eye=(0.4, 0.3, 3.0), target=(0.0, 0.0, 0.0))
    for method in METHODS:
        frame = r.render(scene, camera, technique=technique, depth_pyramid=method)
        assert frame.depth is not None and (frame.depth < 1).any() and (frame.depth == 1).any()
        want = ref.build(frame.depth)
        assert frame.depth_pyramid is not None and len(frame.depth_pyramid) == len(want)
        for k, (g, w) in enumerate(zip(frame.depth_pyramid, want, strict=True)):
            np.testing.assert_array_equal(g, w, err_msg=f"level {k} ({method})")
        assert "depth_pyramid" in frame.gpu_ms
    with pytest.raises(ValueError, match="unknown depth pyramid method 'fast'"):
        r.render(scene, camera, technique=technique, depth_pyramid="fast")


def test_glsl_is_occluded_is_conservative_and_agrees_with_the_host(device) -> None:
    """lib/hiz.glsl's hiz_is_occluded over a GPU-built pyramid: thousands of random
    rectangles and depths, never "occluded" where brute force over the base depth finds a
    covered texel farther than the object; and the host `is_occluded` answers the same."""
    h, w = 61, 97
    d = depth_image(h, w, seed=5, background=True)
    d[5:50, 10:80] = np.random.default_rng(4).uniform(0.1, 0.3, (45, 70)).astype(np.float32)
    rng = np.random.default_rng(12)
    rects = random_rects(rng, 4000, w, h).astype(np.float32)
    depths = rng.uniform(0.0, 1.0, len(rects)).astype(np.float32)
    usage = (
        vk.VK_IMAGE_USAGE_SAMPLED_BIT
        | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT
        | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT
        | vk.VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT
    )
    storage = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
    with (
        Image(device, w, h, vk.VK_FORMAT_D32_SFLOAT, usage, name="depth") as img,
        Buffer.from_array(device, d, vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT) as staging,
        Buffer.from_array(device, rects, storage, name="rects") as rect_buf,
        Buffer.from_array(device, depths, storage, name="depths") as depth_buf,
        Buffer(device, 4 * len(rects), storage, name="answers") as answers,
    ):
        kernel = ComputePipeline(device, KERNELS / "hiz_occlusion.comp")
        hiz = DepthPyramidPass(device, img, "single")
        ds = DescriptorSet(kernel.layout)
        try:
            ds.write_image(
                "pyramid",
                hiz.max_image.view,
                layout_of("sampled", hiz.max_image),
                hiz.sampler.handle,
            )
            ds.write_buffer("Queries", rect_buf)
            ds.write_buffer("Depths", depth_buf)
            ds.write_buffer("Answers", answers)
            query = ComputePass(
                "query",
                kernel,
                ds,
                [
                    Use(hiz.max_image, "sampled"),
                    Use(rect_buf, "storage_read"),
                    Use(depth_buf, "storage_read"),
                    Use(answers, "storage_write"),
                ],
                groups=(-(-len(rects) // 64), 1, 1),
            )
            run_once(
                device,
                [
                    UploadPass("upload", staging, img),
                    *hiz.passes(),
                    query,
                    LeavePass("to_host", [Use(answers, "host_read")]),
                ],
                inputs=[staging, rect_buf, depth_buf],
            )
            got = answers.view(np.uint32).copy()
        finally:
            ds.close()
            hiz.close()
            kernel.close()
    host = hiz_host.build(d)
    agree = culled = 0
    for rect, z, occluded in zip(rects, depths, got, strict=True):
        farthest = ref.covered_max(d, tuple(rect.astype(np.float64)))
        if occluded:
            culled += 1
            assert farthest is None or farthest < z, (rect, z, farthest)
        agree += bool(occluded) == host.is_occluded(tuple(rect.astype(np.float64)), float(z))
    assert culled > 200
    assert agree >= 0.99 * len(rects), agree


def test_glsl_div_is_floor_division(device) -> None:
    """lib/hiz.glsl's hiz_div (a float quotient, corrected by a step) against integer floor
    division, over its domain (numerators below 2^31, quotients below 2^22; the pyramid's
    are below 16384): random remainders, and the remainders 0 and b - 1 either side of a
    multiple of the divisor, where a float quotient rounds across an integer."""
    rng = np.random.default_rng(3)
    b = rng.integers(1, 16385, 60000)
    q = rng.integers(0, np.minimum(1 << 22, (2**31 - 1) // b - 1))
    r = np.concatenate([rng.integers(0, b[:20000]), np.zeros(20000, int), b[40000:] - 1])
    a = q * b + r
    pairs = np.stack([a, b], axis=-1).astype(np.int32)
    storage = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
    with (
        Buffer.from_array(device, pairs, storage, name="pairs") as pair_buf,
        Buffer(device, 4 * len(pairs), storage, name="quotients") as out,
        ComputePipeline(device, KERNELS / "hiz_div.comp") as kernel,
        DescriptorSet(kernel.layout) as ds,
    ):
        ds.write_buffer("Pairs", pair_buf)
        ds.write_buffer("Quotients", out)
        run_once(
            device,
            [
                ComputePass(
                    "div",
                    kernel,
                    ds,
                    [Use(pair_buf, "storage_read"), Use(out, "storage_write")],
                    groups=(-(-len(pairs) // 64), 1, 1),
                ),
                LeavePass("to_host", [Use(out, "host_read")]),
            ],
            inputs=[pair_buf],
        )
        got = out.view(np.int32).copy()
    np.testing.assert_array_equal(got, pairs[:, 0] // pairs[:, 1])
