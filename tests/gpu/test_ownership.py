"""`Owner`, the one ownership idiom of every object holding GPU resources: what it owns is
released once, newest first, by `close` or by the base when a constructor raises; and a
check that the package keeps to it (no hand-written undo blocks, no part lists)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import vkrender
from vkrender import Camera, Material, PointLight, Renderer, Scene, uv_sphere
from vkrender.errors import ClosedError, LimitError
from vkrender.gpu._vk import vk
from vkrender.gpu.device import PROCESS_LOG, Device
from vkrender.gpu.memory import Buffer, Image
from vkrender.gpu.ownership import Owner, closed_on_error
from vkrender.gpu.renderpass import Attachment, Framebuffer, RenderPass


class Fake:
    """Something with a ``close`` that records, in ``log``, that it closed."""

    def __init__(self, name: str, log: list[str]) -> None:
        self.name, self.log = name, log

    def close(self) -> None:
        self.log.append(self.name)


class Two(Owner):
    """Owns two fakes and defers a step between them."""

    def __init__(self, log: list[str], fail: bool = False) -> None:
        self.a = self.own(Fake("a", log))
        self.defer(lambda: log.append("step"))
        self.b = self.own(Fake("b", log))
        if fail:
            raise RuntimeError("half built")


class Three(Two):
    """A subclass of an owner that owns one more after its base's constructor."""

    def __init__(self, log: list[str], fail_in: str = "") -> None:
        super().__init__(log, fail=fail_in == "base")
        self.c = self.own(Fake("c", log))
        if fail_in == "sub":
            raise RuntimeError("half built")


def test_close_releases_in_reverse_once() -> None:
    log: list[str] = []
    two = Two(log)
    assert not two.closed and log == []
    two.close()
    assert two.closed and log == ["b", "step", "a"]
    two.close()  # once only
    assert log == ["b", "step", "a"]


def test_a_context_closes_on_exit() -> None:
    log: list[str] = []
    with Two(log) as two:
        assert isinstance(two, Two)
    assert two.closed and log == ["b", "step", "a"]


def test_a_constructor_that_raises_is_undone_in_reverse() -> None:
    """Both fakes owned before the failure are closed, newest first, exactly once."""
    log: list[str] = []
    with pytest.raises(RuntimeError, match="half built"):
        Two(log, fail=True)
    assert log == ["b", "step", "a"]


@pytest.mark.parametrize(
    ("fail_in", "expected"),
    [("", []), ("base", ["b", "step", "a"]), ("sub", ["c", "b", "step", "a"])],
)
def test_nested_subclasses_undo_once(fail_in: str, expected: list[str]) -> None:
    """A failure in the base's constructor or after it undoes everything made so far,
    once (the base's undo and the subclass's do not both run)."""
    log: list[str] = []
    if not fail_in:
        three = Three(log)
        three.close()
        assert log == ["c", "b", "step", "a"]
        return
    with pytest.raises(RuntimeError):
        Three(log, fail_in=fail_in)
    assert log == expected


def test_an_undo_step_that_raises_still_runs_the_others() -> None:
    log: list[str] = []

    class Faulty(Owner):
        def __init__(self) -> None:
            self.own(Fake("first", log))
            self.defer(lambda: 1 / 0)
            self.own(Fake("last", log))

    faulty = Faulty()
    with pytest.raises(ZeroDivisionError):
        faulty.close()
    assert log == ["last", "first"] and faulty.closed


class _BufferThenImage(Owner):
    """A real Buffer, then an Image the device refuses (wider than its largest image)."""

    made: list[Buffer] = []

    def __init__(self, device: Device) -> None:
        usage = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
        self.buffer = self.own(Buffer(device, 256, usage, name="first"))
        _BufferThenImage.made.append(self.buffer)
        width = int(device.limits.maxImageDimension2D) * 4
        self.image = self.own(
            Image(device, width, 1, vk.VK_FORMAT_R8G8B8A8_UNORM, vk.VK_IMAGE_USAGE_SAMPLED_BIT)
        )


def test_a_gpu_constructor_failing_midway_frees_what_it_made() -> None:
    """The buffer made before the refused image is destroyed with its memory: the
    validation layer, which reports every object still alive when the device is
    destroyed, says nothing (the suite's fixture checks)."""
    _BufferThenImage.made.clear()
    with Device(validation=True) as dev:
        with pytest.raises(LimitError, match="largest image"):
            _BufferThenImage(dev)
        (buffer,) = _BufferThenImage.made
        assert buffer.closed
        dev.check_validation()


def test_a_framebuffer_refusing_a_borrowed_image_frees_the_images_it_made() -> None:
    """`Framebuffer` makes its own colour image, then refuses a borrowed depth of the
    wrong size: the colour image and its view are destroyed by the base's undo (a leak
    would be reported when the device closes)."""
    with Device(validation=True) as dev:
        depth = Attachment("depth", vk.VK_FORMAT_D32_SFLOAT, clear=1.0, then="sample")
        with RenderPass(dev, [Attachment("color", vk.VK_FORMAT_R8G8B8A8_UNORM)], depth) as rp:
            usage = vk.VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT
            with Image(dev, 4, 4, vk.VK_FORMAT_D32_SFLOAT, usage, name="small depth") as small:
                with pytest.raises(ValueError, match="cannot be attachment 'depth'"):
                    Framebuffer(rp, 8, 8, borrow={"depth": small})
        dev.check_validation()


def test_children_closed_after_their_device_call_no_vulkan() -> None:
    """A device closed first took its objects with it: closing them later does nothing
    (a Vulkan call on the destroyed device would crash the process)."""
    dev = Device(validation=True)
    buf = Buffer(dev, 64, vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT)
    img = Image(dev, 4, 4, vk.VK_FORMAT_R8G8B8A8_UNORM, vk.VK_IMAGE_USAGE_SAMPLED_BIT)
    dev.close()
    assert dev.closed
    img.close()
    buf.close()
    assert img.closed and buf.closed
    # The layer reported the two as alive when the device went; that is this test's point.
    leaked = PROCESS_LOG.take()
    assert leaked and all("has not been destroyed" in m or "not destroyed" in m for m in leaked)


def test_a_renderer_whose_device_closed_first_closes_its_frames_without_vulkan() -> None:
    """Renderer owns its device and passes and lists its prepared frames: with the device
    closed under it, closing the renderer closes the frame and the passes without a Vulkan
    call (the process would crash), and both then refuse to run."""
    scene = Scene()
    scene.add(uv_sphere(8, 4), Material(albedo=(0.5, 0.5, 0.5)))
    scene.add_light(PointLight((1.0, 2.0, 2.0), intensity=3.0))
    camera = Camera(eye=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0))
    renderer = Renderer(8, 8, validation=True)
    frame = renderer.prepare(scene, camera, technique="deferred")
    renderer.device.close()
    renderer.close()
    assert frame.closed and renderer.closed
    with pytest.raises(ClosedError):
        frame.run()
    with pytest.raises(ClosedError):
        renderer.render(scene, camera)
    PROCESS_LOG.take()  # the objects alive when the device went, as the layer reports


def test_a_renderer_refused_before_its_device_raises_the_refusal() -> None:
    """A constructor failing before it made anything is undone without masking its error."""
    with pytest.raises(ValueError, match="render size"):
        Renderer(0, 8)


# -- the idiom stays one -------------------------------------------------------------------
PACKAGE = Path(vkrender.__file__).parent
# ownership.py is the base, the one undo block; io/ may not import the GPU wrappers (its
# atomic writes remove a temporary file, not a resource an object holds).
_EXEMPT = (PACKAGE / "gpu" / "ownership.py", PACKAGE / "io")


def _modules() -> list[tuple[Path, ast.Module]]:
    return [
        (path, ast.parse(path.read_text(), str(path)))
        for path in sorted(PACKAGE.rglob("*.py"))
        if not any(path == e or e in path.parents for e in _EXEMPT)
    ]


def _undo_blocks(tree: ast.AST) -> list[str]:
    """``except BaseException`` handlers and ``_PARTS`` attributes in ``tree``."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ExceptHandler) and node.type is not None:
            names = node.type.elts if isinstance(node.type, ast.Tuple) else [node.type]
            if any(isinstance(n, ast.Name) and n.id == "BaseException" for n in names):
                out.append(f"line {node.lineno}: except BaseException")
        targets: list[ast.expr] = []
        if isinstance(node, ast.Assign):
            targets = list(node.targets)
        elif isinstance(node, ast.AnnAssign):
            targets = [node.target]
        for t in targets:
            name = (
                t.id if isinstance(t, ast.Name) else t.attr if isinstance(t, ast.Attribute) else ""
            )
            if name == "_PARTS":
                out.append(f"line {node.lineno}: _PARTS")
    return out


def test_no_module_writes_its_own_undo() -> None:
    """Every class and function of the package (but the base and io/) leaves undoing to
    `Owner` (or to `closed_on_error`, for an object made and worked with before it is
    returned)."""
    found = [
        f"{path.relative_to(PACKAGE)} {what}"
        for path, tree in _modules()
        for what in _undo_blocks(tree)
    ]
    assert not found, "hand-written undo (use Owner.own / Owner.defer):\n" + "\n".join(found)


def test_closed_on_error_closes_only_on_error() -> None:
    log: list[str] = []
    with closed_on_error(Fake("kept", log)) as kept:
        pass
    assert log == [] and kept.name == "kept"
    with pytest.raises(RuntimeError), closed_on_error(Fake("dropped", log)):
        raise RuntimeError("the work failed")
    assert log == ["dropped"]


def test_the_check_finds_an_undo_block() -> None:
    """The walker above sees both forms (so the test before it can fail)."""
    source = (
        "class A:\n"
        "    _PARTS = ('x',)\n"
        "    def __init__(self):\n"
        "        try:\n"
        "            pass\n"
        "        except BaseException:\n"
        "            raise\n"
    )
    assert _undo_blocks(ast.parse(source)) == ["line 2: _PARTS", "line 6: except BaseException"]
