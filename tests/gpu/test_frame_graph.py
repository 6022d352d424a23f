"""The frame graph: passes state their uses; barriers and layouts are derived and checked.

The Khronos validation layer with synchronisation validation is on: a missing or wrong
barrier in what the graph derives fails these tests.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from vkrender import Camera, Material, PointLight, Scene, uv_sphere
from vkrender.color import encode_srgb8
from vkrender.errors import GraphError
from vkrender.gpu._vk import vk
from vkrender.gpu.commands import CommandBuffer
from vkrender.gpu.device import Device
from vkrender.gpu.graph import FrameGraph, Use, layout_of, run_once
from vkrender.gpu.memory import Buffer, Image
from vkrender.gpu.passes import ComputePass, FillPass, FullscreenPass, LeavePass, UploadPass
from vkrender.gpu.pipelines import ComputePipeline, DescriptorSet, GraphicsPipeline, GraphicsState
from vkrender.gpu.readback import Readback
from vkrender.gpu.renderpass import Attachment, Framebuffer, RenderPass
from vkrender.gpu.samplers import Sampler

KERNELS = Path(__file__).resolve().parents[1] / "glsl"
W, H = 37, 23  # not a multiple of the 8×8 workgroup
R32F = vk.VK_FORMAT_R32_SFLOAT
USAGE = vk.VK_IMAGE_USAGE_STORAGE_BIT | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT


@pytest.fixture(scope="module")
def device() -> Iterator[Device]:
    with Device(validation=True) as dev:
        yield dev


class _Square:
    """The test kernel depth_square.comp over ``depth``: 1 - d² into the R32F ``result``."""

    def __init__(self, device: Device, depth: Image) -> None:
        self.depth = depth
        self.pipeline = ComputePipeline(device, KERNELS / "depth_square.comp")
        self.result = Image(device, W, H, R32F, USAGE, name="result")
        self.sampler = Sampler(device, "nearest")
        self.ds = DescriptorSet(self.pipeline.layout)
        self.ds.write_image("depth", depth.view, layout_of("sampled", depth), self.sampler.handle)
        self.ds.write_image("result", self.result.view, layout_of("storage_write", self.result))

    def pass_(self, discard: bool = True) -> ComputePass:
        return ComputePass(
            "square",
            self.pipeline,
            self.ds,
            [Use(self.depth, "sampled"), Use(self.result, "storage_write", discard=discard)],
            groups=(-(-W // 8), -(-H // 8), 1),
        )

    def close(self) -> None:
        for obj in (self.ds, self.sampler, self.result, self.pipeline):
            obj.close()


@pytest.mark.parametrize("discard", [True, False], ids=["discard", "keep"])
def test_depth_then_sample_then_copy_built_from_the_protocol(device: Device, discard) -> None:
    """Three passes no technique has: draw a depth ramp, sample it in a compute pass, copy
    the result back; recorded once, submitted twice, against 1 - d² of the ramp in numpy.
    With ``keep`` the compute pass's first use of its output keeps old contents, so the
    graph puts it into its end-of-frame layout before the first submission."""
    rp = RenderPass(device, [], depth=Attachment("depth", vk.VK_FORMAT_D32_SFLOAT, 1.0, "sample"))
    fb = Framebuffer(rp, W, H)
    ramp = GraphicsPipeline(
        device,
        [KERNELS / "depth_ramp.vert"],
        rp.handle,
        GraphicsState(cull_back=False, depth_compare=vk.VK_COMPARE_OP_ALWAYS, color_count=0),
    )
    square = _Square(device, fb.images["depth"])
    rb = Readback(device, [square.result])
    passes = [FullscreenPass("ramp", fb, ramp), square.pass_(discard), *rb.passes()]
    with CommandBuffer(device) as cb:
        FrameGraph(device, passes).record(cb.begin())
        cb.end()
        for _ in range(2):
            cb.run()
            got = rb.view("result")[..., 0].astype(np.float64)
            d = 0.3 + 0.2 * ((np.arange(W) + 0.5) * 2.0 / W - 1.0)
            np.testing.assert_allclose(got, np.broadcast_to(1.0 - d * d, (H, W)), atol=1e-6)
    for obj in (rb, square, ramp, fb, rp):
        obj.close()


def test_an_input_image_is_left_in_its_layout_for_the_next_frame(device: Device) -> None:
    """An uploaded image (left sampled) is copied back by one frame, which moves it to a
    transfer layout, then sampled by another: the first frame restores its layout at its
    end, or validation rejects the second."""
    values = np.linspace(0.0, 1.0, W * H, dtype=np.float32).reshape(H, W)
    sampled = vk.VK_IMAGE_USAGE_SAMPLED_BIT | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT | USAGE
    src = Image(device, W, H, R32F, sampled, name="uploaded")
    staging = Buffer.from_array(device, values, vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT)
    run_once(
        device,
        [UploadPass("upload", staging, src), LeavePass("to_shaders", [Use(src, "sampled")])],
        inputs=[staging],
    )
    assert src.layout == layout_of("sampled", src)
    copy = Readback(device, [src])
    run_once(device, copy.passes(), inputs=[src])
    np.testing.assert_array_equal(copy.view("uploaded")[..., 0], values)
    square = _Square(device, src)
    rb = Readback(device, [square.result])
    run_once(device, [square.pass_(discard=False), *rb.passes()], inputs=[src])
    np.testing.assert_allclose(rb.view("result")[..., 0], 1.0 - values * values, atol=1e-6)
    for obj in (rb, square, copy, staging, src):
        obj.close()


class _Touch:
    """A pass that records nothing and states the given uses (for the graph's checks)."""

    queue = "compute"

    def __init__(self, name: str, *uses: Use) -> None:
        self.name = self.label = name
        self._uses = list(uses)

    def uses(self) -> list[Use]:
        return self._uses

    def record(self, cmd: object) -> None:
        raise AssertionError("a rejected frame must not be recorded")


def test_read_of_what_no_earlier_pass_wrote_fails_naming_pass_and_resource(device) -> None:
    with Image(device, 4, 4, R32F, USAGE, name="never_written") as img:
        with pytest.raises(GraphError, match="pass 'reader' reads 'never_written'"):
            FrameGraph(
                device,
                [
                    _Touch("reader", Use(img, "storage_read")),
                    _Touch("writer", Use(img, "storage_write")),
                ],
            )


def test_passes_that_disagree_on_a_format_fail_naming_both(device) -> None:
    with Image(device, 4, 4, R32F, USAGE, name="shared") as img:
        with pytest.raises(
            GraphError, match="'first' and 'second' disagree on the format of 'shared'"
        ):
            FrameGraph(
                device,
                [
                    _Touch("first", Use(img, "storage_write", format=R32F)),
                    _Touch("second", Use(img, "storage_read", format=vk.VK_FORMAT_R16_SFLOAT)),
                ],
            )
        with pytest.raises(GraphError, match="pass 'one' expects 'shared' as"):
            FrameGraph(
                device,
                [_Touch("one", Use(img, "storage_write", format=vk.VK_FORMAT_R8G8B8A8_UNORM))],
            )


def test_a_use_the_resource_cannot_have_fails(device) -> None:
    with Image(device, 4, 4, R32F, USAGE, name="img") as img:
        with pytest.raises(
            GraphError, match="'img' is an image, which cannot be used as 'indirect'"
        ):
            FrameGraph(device, [_Touch("p", Use(img, "indirect"))])
        with pytest.raises(GraphError, match="unknown use 'sampeld'"):
            FrameGraph(device, [_Touch("p", Use(img, "sampeld"))])


def test_a_new_background_reuses_the_pass_and_is_cleared_per_frame(renderer) -> None:
    """The clear colour is a value of the recorded frame: two backgrounds, one pass (no
    new framebuffer), each frame's corner pixel is its own background, sRGB-encoded."""
    r = renderer(64, 48)
    camera = Camera(eye=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0))
    for technique in ("forward", "deferred"):
        before = dict(r._passes)
        for bg in ((0.2, 0.4, 0.6), (0.9, 0.1, 0.05)):
            scene = Scene(background=bg)
            scene.add(uv_sphere(0.5), Material(albedo=(0.5, 0.5, 0.5)))
            scene.add_light(PointLight((2.0, 2.0, 2.0), intensity=5.0))
            frame = r.render(scene, camera, technique=technique)
            assert tuple(frame.color[0, 0, :3]) == tuple(encode_srgb8(np.array(bg))), bg
        grown = set(r._passes) - set(before)
        assert len(grown) <= 1 and all(r._passes[k] is v for k, v in before.items())


def test_no_barrier_or_layout_transition_is_written_outside_the_graph() -> None:
    """Synchronisation is derived in one place: no other module or test writes a pipeline
    barrier, an image layout transition or a subpass dependency."""
    root = Path(__file__).resolve().parents[2]
    words = (
        "vkCmdPipelineBarrier",
        "VkImageMemoryBarrier",
        "VkMemoryBarrier",
        "VkBufferMemoryBarrier",
        "VkSubpassDependency",
        "oldLayout",
        "vkCmdPipelineBarrier2",
    )
    graph = root / "vkrender" / "gpu" / "graph.py"
    offenders = [
        f"{path.relative_to(root)}: {word}"
        for path in [*(root / "vkrender").rglob("*.py"), *(root / "tests").rglob("*.py")]
        if path != graph and path != Path(__file__).resolve()
        for word in words
        if word in path.read_text()
    ]
    assert not offenders, offenders
    assert "vkCmdPipelineBarrier" in graph.read_text()


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_prepare_records_passes_before_and_after_the_technique(renderer, technique) -> None:
    """`Renderer.prepare(before=..., after=...)`: a fill before the technique and a compute
    pass after it over the technique's own depth, recorded in one frame and resubmitted;
    the compute result is 1 - d² of the frame's read-back depth."""
    r = renderer(W, H)
    scene = Scene(background=(0.1, 0.2, 0.3))
    scene.add(uv_sphere(0.8), Material(albedo=(0.5, 0.5, 0.5)))
    scene.add_light(PointLight((2.0, 2.0, 2.0), intensity=5.0))
    camera = Camera(eye=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0))
    device = r.device
    square = _Square(device, r.targets(technique)["depth"])
    marker = Buffer(device, 64, vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT, name="marker")
    rb = Readback(device, [square.result])
    before = [
        FillPass("mark", marker, value=0x3F800000),
        LeavePass("to_host", [Use(marker, "host_read")]),
    ]
    after = [square.pass_(), *rb.passes()]
    with r.prepare(scene, camera, technique=technique, before=before, after=after) as prepared:
        for _ in range(2):
            prepared.run()
            frame = prepared.frame()
            assert (
                frame.depth is not None and (frame.depth < 1.0).any() and (frame.depth == 1.0).any()
            )
            expect = 1.0 - frame.depth.astype(np.float64) ** 2
            np.testing.assert_allclose(rb.view("result")[..., 0], expect, atol=1e-6)
            np.testing.assert_array_equal(marker.view(np.float32), np.ones(16, np.float32))
        assert {"mark", "square"} <= set(frame.gpu_ms)
    for obj in (rb, marker, square):
        obj.close()


def test_an_after_pass_reading_what_nothing_wrote_fails_at_prepare(renderer) -> None:
    r = renderer(W, H)
    scene = Scene()
    scene.add(uv_sphere(0.8), Material())
    camera = Camera(eye=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0))
    with Image(r.device, W, H, R32F, USAGE, name="stray") as stray:
        with pytest.raises(GraphError, match="pass 'late' reads 'stray'"):
            r.prepare(scene, camera, after=[_Touch("late", Use(stray, "storage_read"))])


class _CopyBuffer:
    """A test pass: copy one buffer into another of the same size."""

    queue = "compute"

    def __init__(self, name: str, src: Buffer, dst: Buffer) -> None:
        self.name = self.label = name
        self.src, self.dst = src, dst

    def uses(self) -> list[Use]:
        return [Use(self.src, "transfer_src"), Use(self.dst, "transfer_dst")]

    def record(self, cmd: object) -> None:
        region = vk.VkBufferCopy(srcOffset=0, dstOffset=0, size=self.src.size)
        vk.vkCmdCopyBuffer(cmd, self.src.buffer, self.dst.buffer, 1, [region])


def test_a_carried_buffer_is_read_before_it_is_written_and_keeps_the_last_frame(device) -> None:
    """A frame reads what its previous submission wrote (copy out, then fill): the first
    run copies the host's contents, the second what the first run's fill wrote; without
    ``carried`` the read of what nothing wrote earlier is refused."""
    usage = vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT | vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT
    with (
        Buffer.from_array(device, np.arange(16, dtype=np.uint32), usage, name="state") as state,
        Buffer(device, 64, usage, name="snapshot") as snapshot,
    ):
        passes = [
            _CopyBuffer("copy_out", state, snapshot),
            FillPass("overwrite", state, value=7),
            LeavePass("to_host", [Use(snapshot, "host_read")]),
        ]
        with pytest.raises(GraphError, match="pass 'copy_out' reads 'state'.*carried"):
            FrameGraph(device, passes)
        with pytest.raises(GraphError, match="both an input and carried"):
            FrameGraph(device, passes, inputs=[state], carried=[state])
        with CommandBuffer(device) as cb:
            FrameGraph(device, passes, carried=[state]).record(cb.begin())
            cb.end()
            cb.run()
            np.testing.assert_array_equal(snapshot.view(np.uint32), np.arange(16))
            cb.run()
            np.testing.assert_array_equal(snapshot.view(np.uint32), np.full(16, 7))


def test_one_image_in_two_layouts_in_one_pass_fails(device) -> None:
    usage = USAGE | vk.VK_IMAGE_USAGE_SAMPLED_BIT
    with Image(device, 4, 4, R32F, usage, name="both") as img:
        with pytest.raises(GraphError, match="'p' uses 'both' as 'storage_write' and 'sampled'"):
            FrameGraph(
                device,
                [
                    _Touch("w", Use(img, "storage_write")),
                    _Touch("p", Use(img, "storage_write"), Use(img, "sampled")),
                ],
            )


def test_a_borrowed_attachment_must_fit_the_render_pass(device) -> None:
    """A framebuffer over another pass's image checks format, size and usage first, and
    never closes what it borrowed."""
    d32 = vk.VK_FORMAT_D32_SFLOAT
    tested = Attachment("depth", d32, then="sample", load="keep", read_only=True)
    rp = RenderPass(device, [Attachment("out", R32F)], depth=tested)
    depth_usage = vk.VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | vk.VK_IMAGE_USAGE_SAMPLED_BIT
    with (
        Image(device, W, H, d32, depth_usage, name="gdepth") as depth,
        Image(device, W + 1, H, d32, depth_usage, name="wide") as wide,
        Image(device, W, H, d32, vk.VK_IMAGE_USAGE_SAMPLED_BIT, name="plain") as plain,
    ):
        with pytest.raises(ValueError, match="'wide' cannot be attachment 'depth': it is 38x23"):
            Framebuffer(rp, W, H, borrow={"depth": wide})
        with pytest.raises(ValueError, match="'plain' cannot be attachment 'depth': it was not"):
            Framebuffer(rp, W, H, borrow={"depth": plain})
        with pytest.raises(ValueError, match="no attachment 'color'"):
            Framebuffer(rp, W, H, borrow={"color": depth})
        fb = Framebuffer(rp, W, H, borrow={"depth": depth})
        assert [u.how for u in fb.uses()] == ["color", "depth_read"]
        assert [u.discard for u in fb.uses()] == [True, False]
        fb.close()
        assert depth.image is not None  # still open: the framebuffer only borrowed it
    rp.close()
    with pytest.raises(ValueError, match="only a kept depth attachment can be read-only"):
        Attachment("c", R32F, load="keep", read_only=True)
    with pytest.raises(ValueError, match="load must be 'clear' or 'keep'"):
        Attachment("c", R32F, load="load")


def test_image_levels_are_resources_with_a_layout_each(device: Device) -> None:
    """Mip levels as `ImageLevel` resources (the texture upload's mip passes): the graph keeps
    one layout per level, and each barrier names its level only, so level 0 can be read as
    a transfer source while level 1 is written as a transfer destination (a blit), then both
    be sampled. The validation layer checks every layout against the recorded commands."""
    from vkrender.gpu.memory import ImageLevel
    from vkrender.gpu.passes import MipBlitPass

    usage = (
        vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT
        | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT
        | vk.VK_IMAGE_USAGE_SAMPLED_BIT
    )
    img = Image(device, 8, 4, vk.VK_FORMAT_R32G32B32A32_SFLOAT, usage, mip_levels=2, name="mips")
    levels = [ImageLevel(img, 0), ImageLevel(img, 1)]
    texels = np.arange(8 * 4 * 4, dtype=np.float32).reshape(4, 8, 4)
    staging = Buffer.from_array(device, texels, vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT)
    passes = [
        UploadPass("upload", staging, levels[0]),
        MipBlitPass("blit", levels[0], levels[1]),
        LeavePass("sampled", [Use(lv, "sampled") for lv in levels]),
    ]
    graph = FrameGraph(device, passes, inputs=[staging])
    blit_barrier = graph._barriers[1]
    ranges = {
        (id(b[0]), b[2]): (
            b[0].subresource_range().baseMipLevel,
            b[0].subresource_range().levelCount,
        )
        for b in blit_barrier.images
    }
    assert ranges == {
        (id(levels[0]), vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL): (0, 1),
        (id(levels[1]), vk.VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL): (1, 1),
    }
    run_once(device, passes, inputs=[staging])
    rb = Readback(device, [img])  # level 0, as uploaded
    run_once(device, rb.passes(), inputs=[img])
    np.testing.assert_array_equal(rb.view("mips"), texels)
    from vkrender.gpu_scene.textures import LevelReadback

    both = LevelReadback(device, img)
    level1 = both.read(device)[1]
    want = texels.reshape(2, 2, 4, 2, 4).mean(axis=(1, 3))  # the blit: 2x2 means
    np.testing.assert_allclose(level1, want, rtol=1e-6)
    for obj in (both, rb, staging, img):
        obj.close()
