"""The validation layer is really on in tests, synchronisation validation included, and a
message fails the test that caused it."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from vkrender.gpu._vk import vk
from vkrender.gpu.commands import one_shot
from vkrender.gpu.device import PROCESS_LOG, Device
from vkrender.gpu.memory import Buffer


def test_validation_layer_reports_misuse():
    with Device(validation=True) as dev:
        assert dev.validation
        # An invalid call on purpose: a buffer of size 0 (VUID-VkBufferCreateInfo-size-00912).
        try:
            buf = vk.vkCreateBuffer(
                dev.device,
                vk.VkBufferCreateInfo(
                    size=0,
                    usage=vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                    sharingMode=vk.VK_SHARING_MODE_EXCLUSIVE,
                ),
                None,
            )
            vk.vkDestroyBuffer(dev.device, buf, None)
        except vk.VkError:
            pass
        messages = dev.log.take()
    assert any("size-00912" in m for m in messages), messages
    PROCESS_LOG.take()  # this test's own messages were expected


def test_device_reports_lavapipe_by_default():
    with Device(validation=True) as dev:
        assert dev.info.device_type == "cpu"
        assert dev.info.driver_name == "llvmpipe"
        assert dev.features["geometryShader"]


def write_then_read_without_sync(dev: Device) -> None:
    """A transfer write of a buffer followed by a transfer read of it in one command
    buffer, with nothing between them to order the two: a read-after-write hazard that
    only synchronisation validation reports (core validation sees valid calls)."""
    usage = vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT | vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT
    with Buffer(dev, 256, usage, "written") as src, Buffer(dev, 256, usage, "read") as dst:
        with one_shot(dev) as cmd:
            vk.vkCmdFillBuffer(cmd, src.buffer, 0, 256, 0x3F800000)
            vk.vkCmdCopyBuffer(
                cmd,
                src.buffer,
                dst.buffer,
                1,
                [vk.VkBufferCopy(srcOffset=0, dstOffset=0, size=256)],
            )


def test_synchronisation_validation_reports_a_missing_barrier():
    with Device(validation=True) as dev:
        write_then_read_without_sync(dev)
        messages = dev.log.take()
    assert any("SYNC-HAZARD-READ-AFTER-WRITE" in m for m in messages), messages
    PROCESS_LOG.take()  # this test's own messages were expected


def test_the_fixture_fails_a_test_with_a_sync_hazard(tmp_path):
    """The autouse fixture of tests/conftest.py, run by pytest itself on a test that makes
    the hazard above: that test fails, naming the SYNC-HAZARD (a copy of conftest.py in a
    folder of its own, so this suite's run is not affected)."""
    tests = Path(__file__).resolve().parent
    shutil.copy(tests.parent / "conftest.py", tmp_path / "conftest.py")
    (tmp_path / "test_hazard.py").write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(tests)!r})\n"
        "from test_validation import write_then_read_without_sync\n"
        "from vkrender.gpu.device import Device\n\n"
        "def test_hazard():\n"
        "    with Device(validation=True) as dev:\n"
        "        write_then_read_without_sync(dev)\n\n"
        "def test_clean():\n"
        "    with Device(validation=True):\n"
        "        pass\n"
    )
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(tests.parent)},
    )
    out = proc.stdout
    assert proc.returncode == 1, out
    # Both tests' bodies pass; the fixture's teardown fails test_hazard, not test_clean.
    assert "2 passed, 1 error" in out, out
    assert "ERROR test_hazard.py::test_hazard - AssertionError: 1 validation message" in out
    assert "ERROR at teardown of test_hazard" in out and "SYNC-HAZARD-READ-AFTER-WRITE" in out
    assert "test_clean -" not in out
