"""Misuse, limits and extreme values: each failure found by trying vkrender as a new user and
a tester would (a segfault, a raw Vulkan error, a silent NaN, a traceback) reproduced, and
answered now by a clear `VkRenderError` / ``ValueError`` before anything reaches Vulkan."""

from __future__ import annotations

import errno
import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image as PILImage

from reference import color as ref_color
from vkrender import (
    Camera,
    DirectionalLight,
    Material,
    PointLight,
    Renderer,
    Scene,
    SpotLight,
    default_scene,
    limits,
    uv_sphere,
)
from vkrender.app.cli import main as cli_main
from vkrender.errors import (
    AllocationError,
    ClosedError,
    InputTypeError,
    LimitError,
    VkRenderError,
)
from vkrender.gpu._vk import vk
from vkrender.gpu.device import Device
from vkrender.gpu.formats import format_info
from vkrender.gpu.memory import Buffer, Image
from vkrender.io import files as files_module
from vkrender.io import images as images_module
from vkrender.scene import plane
from vkrender.scene.geometry import MAX_SPHERE_VERTICES, load_obj
from vkrender.scene.lights import MAX_RADIANCE, MIN_RANGE
from vkrender.scene.materials import MAX_SHININESS
from vkrender.scene.transforms import translate

ROOT = Path(__file__).resolve().parents[2]


# -- 1. use after close ---------------------------------------------------------------------
def test_renderer_calls_after_close_raise_instead_of_crashing():
    """Before: render/prepare after close() segfaulted in vkGetPhysicalDeviceFormatProperties;
    gpu_ms() of a closed prepared frame segfaulted or aborted."""
    scene, camera = default_scene()
    r = Renderer(32, 24)
    prepared = r.prepare(scene, camera)
    prepared.run()
    assert prepared.gpu_ms()  # open: the timestamps are there
    r.close()
    calls = {
        "render": lambda: r.render(scene, camera),
        "prepare": lambda: r.prepare(scene, camera),
        "targets": lambda: r.targets("deferred"),
        "gpu_ms": prepared.gpu_ms,
        "frame": prepared.frame,
        "run": prepared.run,
        "set_camera": lambda: prepared.set_camera(camera),
    }
    for name, call in calls.items():
        with pytest.raises(ClosedError, match="closed"):
            call()
        assert name  # every call was refused
    r.close()  # closing again is harmless


def test_prepared_frame_closed_by_itself_refuses_gpu_ms(renderer):
    scene, camera = default_scene()
    prepared = renderer(32, 24).prepare(scene, camera)
    prepared.run()
    prepared.close()
    with pytest.raises(ClosedError):
        prepared.gpu_ms()


def test_device_wrappers_refuse_a_closed_device():
    dev = Device()
    buf = Buffer(dev, 64, vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, name="probe")
    buf.close()
    with pytest.raises(ClosedError, match="probe"):
        buf.view(np.uint8)
    dev.close()
    with pytest.raises(ClosedError, match="device is closed"):
        Buffer(dev, 64, vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT)
    with pytest.raises(ClosedError):
        dev.format_features(vk.VK_FORMAT_R8G8B8A8_UNORM)


def test_frame_before_run_says_to_run_first(renderer):
    """Before: VkNotReady from vkGetQueryPoolResults."""
    scene, camera = default_scene()
    with renderer(32, 24).prepare(scene, camera) as prepared:
        for call in (prepared.frame, prepared.gpu_ms):
            with pytest.raises(VkRenderError, match=r"call run\(\) first"):
                call()
        prepared.run()
        assert prepared.frame().color.shape == (24, 32, 4)


# -- 2. limits before allocation -------------------------------------------------------------
@pytest.mark.parametrize("size", [(16384, 16384), (16384, 8192)])
def test_sizes_beyond_the_heap_are_refused_before_allocating(size):
    """Before: 16384² failed in vkBindImageMemory with a message-less error; 16384×8192
    rendered but took 9.4 GB of RSS (lavapipe's heap is 2 GiB)."""
    w, h = size
    need = limits.render_bytes(w, h, format_info("rgba8"), "forward")
    with pytest.raises(LimitError) as info:
        Renderer(w, h)
    text = str(info.value)
    assert f"{w}x{h}" in text and f"{need / 2**20:.1f} MiB" in text and "heap holds" in text


def test_dimension_limit_is_the_devices():
    with Device() as dev:
        limit = int(dev.limits.maxImageDimension2D)
        limits.check_size(dev, limit, 1)
        with pytest.raises(LimitError, match=f"limit of {limit}x"):
            limits.check_size(dev, limit + 1, 1)


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_memory_estimate_counts_every_image_and_the_readback(renderer, technique):
    """The estimate equals the bytes of the technique's images plus the readback buffer,
    counted from the objects a render really makes (texel sizes from the formats)."""
    scene, camera = default_scene()
    r = renderer(40, 24)
    with r.prepare(scene, camera, technique=technique) as prepared:
        images = r.targets(technique).values()
        image_bytes = sum(i.width * i.height * format_info(i.format).texel_bytes for i in images)
        assert prepared.readback is not None
        actual = image_bytes + prepared.readback.buffer.size
    assert limits.render_bytes(40, 24, r.output, technique) == actual


def test_an_image_beyond_the_device_is_refused_before_vulkan():
    """A 4 GiB image: before, vkCreateImage passed and vkBindImageMemory failed with a bare
    VkErrorOutOfDeviceMemory (and validation flagged the size); now a LimitError naming the
    image and the bytes comes first."""
    with Device() as dev:
        with pytest.raises(LimitError, match=r"image 'huge' \(16384x16384.*4294967296 bytes"):
            Image(dev, 16384, 16384, vk.VK_FORMAT_R32G32B32A32_SFLOAT, 0x8, name="huge")
        with pytest.raises(LimitError, match="largest image"):
            Image(dev, 16385, 4, vk.VK_FORMAT_R8G8B8A8_UNORM, 0x8, name="wide")


def test_a_vulkan_allocation_failure_names_what_was_allocated(monkeypatch):
    """The driver may still refuse (other processes, fragmentation): its message-less
    VkErrorOutOfDeviceMemory becomes an AllocationError naming the object and its bytes,
    and the half-made image is destroyed (validation reports any leaked object)."""

    def refuse(*args):
        raise vk.VkErrorOutOfDeviceMemory()

    with Device() as dev:
        monkeypatch.setattr(vk, "vkAllocateMemory", refuse)
        with pytest.raises(AllocationError, match=r"image 'target' \(64x32\)"):
            Image(dev, 64, 32, vk.VK_FORMAT_R8G8B8A8_UNORM, 0x8, name="target")
        with pytest.raises(AllocationError, match="buffer 'vertices'"):
            Buffer(dev, 4096, vk.VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, name="vertices")


# -- 3. values float32 cannot shade alike ------------------------------------------------------
@pytest.mark.parametrize("shininess", [1e20, 3e38, 1e39, MAX_SHININESS * 1.01])
def test_shininess_beyond_the_limit_is_refused(shininess):
    """Before: 1e20..3e38 rendered black (NaN), 1e39 raised OverflowError in struct.pack."""
    with pytest.raises(ValueError, match="shininess"):
        Material(shininess=shininess)


@pytest.mark.parametrize(
    "make",
    [
        lambda: PointLight((0, 1, 0), intensity=3.4e38),
        lambda: DirectionalLight((0, -1, 0), color=(2.0, 1, 1), intensity=MAX_RADIANCE),
        lambda: PointLight((0, 1, 0), range=1e-30),
        lambda: PointLight((0, 1, 0), range=1e-40),
        lambda: SpotLight((0, 1, 0), (0, -1, 0), range=MIN_RANGE / 2),
        lambda: SpotLight((0, 1, 0), (0, -1, 0), inner_deg=29.99999, outer_deg=30.0),
        lambda: PointLight((1e30, 1, 0)),
        lambda: Camera((0, 1, 5), (0, 0, 0), near=1e-9, far=1e9),
    ],
    ids=[
        "intensity-3.4e38",
        "radiance-over",
        "range-1e-30",
        "range-1e-40",
        "range-half-min",
        "cone-edge",
        "position",
        "depth-ratio",
    ],
)
def test_values_beyond_float32_shading_are_refused(make):
    """Before: intensity 3.4e38 gave inf/NaN; range 1e-30 rendered differently on each path,
    1e-40 as if unbounded."""
    with pytest.raises(ValueError):
        make()


def _extreme_scene() -> tuple[Scene, Camera]:
    scene = Scene(ambient=(0.05, 0.05, 0.05))
    scene.add(plane(6.0), Material(albedo=(0.6, 0.6, 0.6), shininess=MAX_SHININESS))
    scene.add(
        uv_sphere(1.0, 24, 12),
        Material(albedo=(0.7, 0.2, 0.1), shininess=0.0),
        translate((0.0, 1.0, 0.0)),
    )
    scene.add_light(PointLight((1.0, 2.5, 1.0), intensity=MAX_RADIANCE, range=MIN_RANGE))
    scene.add_light(PointLight((-1.5, 2.0, 1.5), intensity=8.0, range=4.0))
    scene.add_light(
        SpotLight((0, 4, 0), (0, -1, 0), intensity=MAX_RADIANCE, inner_deg=1.0, outer_deg=1.1)
    )
    return scene, Camera(eye=(0.0, 3.0, 6.0), target=(0.0, 0.8, 0.0))


def test_the_limits_themselves_render_finite_and_alike(renderer):
    """At the bounds (MAX_SHININESS, MAX_RADIANCE, MIN_RANGE, the narrowest cone edge): no
    inf/NaN in the linear radiance, and the four shading paths agree within 1 LSB. The
    lit plane far from the tiny-range light shows the 8-intensity light's 1/d² term."""
    scene, camera = _extreme_scene()
    r = renderer(64, 48)
    frames = {
        "baked": r.render(scene, camera, bake_lights=True),
        "unbaked": r.render(scene, camera, bake_lights=False),
        "tiled": r.render(scene, camera, technique="deferred", culling="tiled"),
        "none": r.render(scene, camera, technique="deferred", culling="none"),
    }
    for name, f in frames.items():
        assert np.isfinite(f.linear).all(), name
    for a, b in (("baked", "unbaked"), ("tiled", "none")):
        diff = np.abs(frames[a].color.astype(int) - frames[b].color.astype(int))
        assert diff.max() <= 1, (a, b, diff.max())
    # Something besides the ambient floor is lit (the scene is not all black).
    assert frames["baked"].color[..., :3].max() > 200


# -- 4. the command line ---------------------------------------------------------------------
def _cli(args: list[str], capsys) -> tuple[int, str, str]:
    rc = cli_main(args)
    out, err = capsys.readouterr()
    return rc, out, err


def _one_line_error(rc: int, err: str) -> None:
    assert rc == 2
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err
    assert err.startswith("vkrender: error: ")


SMALL = ["--width", "40", "--height", "24"]


@pytest.mark.parametrize("fmt", Renderer.OUTPUT_FORMATS)
def test_every_format_saves_a_displayable_png(tmp_path, capsys, fmt):
    """Before: --format rgb565 rendered, then failed to save with a traceback. Each format's
    PNG is the rgba8 one within its quantisation: 5-6 bit channels within one 5-bit step
    (255/31 ≈ 8.2 codes: the driver's float-to-5-bit conversion may round either way;
    measured max 7), float and 16-bit formats (encoded in numpy) ±1."""
    out = tmp_path / f"{fmt}.png"
    forward = ["--technique", "forward"]  # every format (deferred writes four of them)
    rc, _, err = _cli(["render", "--out", str(out), "--format", fmt, *forward, *SMALL], capsys)
    assert rc == 0, err
    ref_out = tmp_path / "ref.png"
    assert _cli(["render", "--out", str(ref_out), *forward, *SMALL], capsys)[0] == 0
    got = np.asarray(PILImage.open(out)).astype(int)
    ref = np.asarray(PILImage.open(ref_out)).astype(int)
    assert got.shape == ref.shape == (24, 40, 4)
    tol = 9 if fmt == "rgb565" else 1
    assert np.abs(got - ref).max() <= tol


def test_rgb565_unpacks_each_field():
    """R in bits 15-11, G 10-5, B 4-0 (VK_FORMAT_R5G6B5_UNORM_PACK16), scaled to 0..255."""
    texels = np.array([[[0xF800], [0x07E0], [0x001F], [0x8410]]], dtype=np.uint16)
    rgba = images_module.display_rgba8(texels, "rgb565")
    assert rgba[0, :, :3].tolist() == [[255, 0, 0], [0, 255, 0], [0, 0, 255], [132, 130, 132]]


def test_float_formats_are_srgb_encoded_for_display():
    linear = np.array([[[0.0, 0.5, 1.0, 1.0]]], dtype=np.float32)
    rgba = images_module.display_rgba8(linear, "rgba32f")
    assert rgba[0, 0, :3].tolist() == ref_color.encode_srgb8([0.0, 0.5, 1.0]).tolist()


def test_jpeg_is_written_without_alpha(tmp_path, capsys):
    """Before: -o x.jpg raised 'cannot write mode RGBA as JPEG' with a traceback."""
    out = tmp_path / "x.jpg"
    rc, _, err = _cli(["render", "--out", str(out), *SMALL], capsys)
    assert rc == 0, err
    img = PILImage.open(out)
    assert img.format == "JPEG" and img.mode == "RGB" and img.size == (40, 24)


@pytest.mark.parametrize(
    "args, words",
    [
        (["render", "--out", "{tmp}"], ["is a folder"]),
        (["render", "--out", "{tmp}/x.bmp"], ["unsupported extension '.bmp'"]),
        (["render", "--out", "/proc/vkrender/x.png", *SMALL], ["/proc/vkrender/x.png"]),
        (["render", "--out", "{tmp}/x.png", "--width", "20000"], ["20000"]),
        (
            ["render", "--out", "{tmp}/x.png", "--technique", "forward", "--debug-views"],
            ["--technique deferred"],
        ),
        (["render", "--format", "rgb999"], ["rgb999"]),
        (
            ["render", "--out", "{tmp}/x.png", "--technique", "deferred", "--format", "rgb565"],
            ["rgb565", "deferred lighting pass"],
        ),
        (["--device", "99", "bench", "--frames", "1"], ["'99'", "matches no Vulkan device"]),
        (["bench", "--device", "99", "--frames", "1"], ["'99'"]),
        (["info", "--device", "99"], ["'99'"]),
        (["render", "--device", "99", "--out", "{tmp}/x.png"], ["'99'"]),
        (["gallery", "--device", "99", "--out", "{tmp}/g"], ["'99'"]),
    ],
)
def test_cli_errors_are_one_line_exit_2(tmp_path, capsys, args, words):
    """Before: a folder as --out said 'unknown file extension: '; a read-only place, JPEG and
    rgb565 ended in tracebacks; `vkrender --device 0 bench` did nothing; `--device` was
    accepted only before the subcommand. Nothing is rendered for a refused output."""
    argv = [a.replace("{tmp}", str(tmp_path)) for a in args]
    rc, out, err = _cli(argv, capsys)
    _one_line_error(rc, err)
    for word in words:
        assert word in err, err
    assert not out and not list(tmp_path.glob("**/*.png"))


def test_cli_device_after_the_subcommand_is_used(tmp_path, capsys):
    rc, out, err = _cli(
        ["render", "--device", "llvmpipe", "--out", str(tmp_path / "d.png"), *SMALL], capsys
    )
    assert rc == 0 and "llvmpipe" in out, err


def test_a_failed_write_leaves_no_file_and_keeps_the_old_one(tmp_path, monkeypatch):
    """Before: a full disk left a truncated PNG. The image goes to a temporary file that is
    renamed over the target only once complete."""
    target = tmp_path / "render.png"
    target.write_bytes(b"previous image")

    def full_disk(file: io.BufferedWriter) -> None:
        file.write(b"\x89PNG half an image")
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OSError, match="No space left") as info:
        files_module.write_atomic(target, full_disk)
    assert info.value.filename == str(target)
    assert target.read_bytes() == b"previous image"
    assert [p.name for p in tmp_path.iterdir()] == ["render.png"]


def test_a_full_disk_in_the_cli_is_one_line(tmp_path, capsys, monkeypatch):
    def no_space(path, write):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(images_module, "write_atomic", no_space)
    out = tmp_path / "x.png"
    rc, _, err = _cli(["render", "--out", str(out), *SMALL], capsys)
    _one_line_error(rc, err)
    assert "No space left on device" in err and str(out) in err


def test_cli_subprocess_error_has_no_traceback(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "vkrender", "render", "--out", str(tmp_path / "x.jpeg2")],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
    )
    _one_line_error(proc.returncode, proc.stderr)


# -- 5. misuse that surfaced library internals -------------------------------------------------
def test_render_of_none_is_a_type_error_naming_the_argument(renderer):
    """Before: AttributeError from deep inside the scene upload."""
    _, camera = default_scene()
    with pytest.raises(InputTypeError, match="scene must be a vkrender Scene, got NoneType"):
        renderer(32, 24).render(None, camera)
    with pytest.raises(TypeError, match="camera"):
        renderer(32, 24).render(default_scene()[0], "camera")


def test_huge_sphere_is_refused_before_numpy_allocates():
    """Before: numpy failed to allocate 74.5 GiB."""
    with pytest.raises(ValueError, match=f"at most {MAX_SPHERE_VERTICES}"):
        uv_sphere(1.0, 100000, 100000)
    assert uv_sphere(1.0, 2047, 2047).vertex_count <= MAX_SPHERE_VERTICES


def test_obj_face_past_the_vertices_names_line_and_1_based_index(tmp_path):
    """Before: a 0-based numpy index and no line number."""
    path = tmp_path / "bad.obj"
    path.write_text("# tri\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n")
    with pytest.raises(ValueError, match=r"line 6 .*index 4 refers past the file's 3 vertices"):
        load_obj(path)
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n")
    with pytest.raises(ValueError, match="line 4 .*index -4"):
        load_obj(path)
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")
    with pytest.raises(ValueError, match="line 4 .*index 0; OBJ indices start at 1"):
        load_obj(path)


def test_obj_with_a_byte_order_mark_keeps_its_first_vertex(tmp_path):
    """Before: the BOM glued itself to the first 'v' and that vertex was lost."""
    path = tmp_path / "bom.obj"
    path.write_bytes(b"\xef\xbb\xbfv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    mesh = load_obj(path)
    assert mesh.vertex_count == 3 and mesh.triangle_count == 1
    np.testing.assert_array_equal(mesh.positions, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])


def test_aovs_beyond_the_heap_are_refused_before_allocating():
    """A forward render that fits the heap (48 bytes a pixel with its readback) but not with
    its surface AOVs (20 bytes a pixel of buffer, 14 of targets): refused by `prepare`,
    naming the AOVs, before its pass or their buffer is made."""
    w, h = 8192, 4400
    with Device() as dev:
        heap = dev.heap_bytes
    base = limits.render_bytes(w, h, format_info("rgba8"), "forward")
    assert base < heap < base + w * h * 34, "the size no longer sits between the two"
    scene, camera = default_scene()
    r = Renderer(w, h)
    try:
        with pytest.raises(LimitError, match="with AOVs z_depth, normals, instance_ids") as info:
            r.prepare(scene, camera, aovs=("z_depth", "normals", "instance_ids"))
        assert "heap holds" in str(info.value)
        assert not r._passes  # nothing of the frame was made
    finally:
        r.close()
