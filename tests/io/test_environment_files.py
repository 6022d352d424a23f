"""Environment images from .hdr (Radiance RGBE, flat and run-length encoded, encoded here
from the format's definition), .exr (as vkrender writes it) and .npy; bad files refused."""

from __future__ import annotations

import numpy as np
import pytest

from vkrender.errors import SceneFileError
from vkrender.io.environment_files import read_environment_image
from vkrender.io.linear_files import save_exr


def rgbe(rgb: np.ndarray) -> np.ndarray:
    """Radiance's encoding: e = ceil(log2 max) + 128, mantissas floor(c · 256 / 2^(e−128))."""
    peak = rgb.max(axis=-1)
    e = np.where(peak > 1e-32, np.floor(np.log2(np.maximum(peak, 1e-32))) + 1, 0)
    scale = 256.0 / np.exp2(e)
    out = np.zeros(rgb.shape[:-1] + (4,), np.uint8)
    out[..., :3] = np.clip(np.floor(rgb * scale[..., None]), 0, 255)
    out[..., 3] = np.where(peak > 1e-32, e + 128, 0)
    return out


def decoded(q: np.ndarray) -> np.ndarray:
    e = q[..., 3:].astype(np.float64)
    return np.where(e > 0, (q[..., :3] + 0.5) * np.exp2(e - 128 - 8), 0.0)


def hdr_bytes(q: np.ndarray, rle: bool) -> bytes:
    h, w, _ = q.shape
    head = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n" + f"-Y {h} +X {w}\n".encode()
    rows = []
    for y in range(h):
        if not rle:
            rows.append(q[y].tobytes())
            continue
        row = bytearray([2, 2, w >> 8, w & 255])
        for c in range(4):
            chan = q[y, :, c]
            x = 0
            while x < w:  # a run of equal bytes (> 2) or a literal stretch, each <= 127
                run = 1
                while x + run < w and run < 127 and chan[x + run] == chan[x]:
                    run += 1
                if run > 2:
                    row += bytes([128 + run, chan[x]])
                    x += run
                else:
                    n = min(127, w - x)
                    row += bytes([n]) + chan[x : x + n].tobytes()
                    x += n
        rows.append(bytes(row))
    return head + b"".join(rows)


@pytest.mark.parametrize("rle", [False, True])
def test_hdr_decodes_to_the_rgbe_values(tmp_path, rle):
    rng = np.random.default_rng(5)
    rgb = rng.uniform(0.0, 40.0, (6, 20, 3))
    rgb[2, :] = (1.0, 2.0, 3.0)  # a row of runs
    rgb[3, 4] = 0.0
    q = rgbe(rgb)
    path = tmp_path / "sky.hdr"
    path.write_bytes(hdr_bytes(q, rle))
    got = read_environment_image(path)
    np.testing.assert_allclose(got, decoded(q), rtol=1e-6)
    # RGBE's shared exponent: each channel within one mantissa step of the pixel's peak.
    assert np.all(np.abs(got - rgb) <= rgb.max(axis=-1, keepdims=True) / 128 + 1e-30)


def test_exr_and_npy_round_trip(tmp_path):
    image = np.random.default_rng(2).uniform(0, 8, (5, 10, 4)).astype(np.float32)
    save_exr(image, tmp_path / "env.exr", "float")
    np.testing.assert_array_equal(read_environment_image(tmp_path / "env.exr"), image[..., :3])
    np.save(tmp_path / "env.npy", image[..., :3])
    np.testing.assert_array_equal(read_environment_image(tmp_path / "env.npy"), image[..., :3])


@pytest.mark.parametrize(
    "name, data, problem",
    [
        ("a.hdr", b"P6\n", "not a Radiance .hdr file"),
        ("a.hdr", b"#?RADIANCE\n\n+Y 2 +X 2\n", "top-down"),
        ("a.png", b"", "an environment image is"),
        ("a.npy", None, "float H × W × 3 or 4"),
    ],
)
def test_bad_environment_files(tmp_path, name, data, problem):
    path = tmp_path / name
    if data is None:
        np.save(path, np.zeros((4, 4), np.float32))
    else:
        path.write_bytes(data)
    with pytest.raises(SceneFileError, match=problem) as err:
        read_environment_image(path)
    assert name in str(err.value)
