"""A parsed glTF document's data: buffers (the .glb BIN chunk, data URIs, files beside the
document), buffer views and accessors, read into numpy with every length checked.

`GltfDocument` is what the other glTF readers share: the file's path (for errors), the
pygltflib document, its notes and its buffers. Two functions hold the checks the rest
relies on, so they have one home: `GltfDocument.uri_bytes` (every URI a buffer or image
names is resolved there) and `GltfDocument.view_elements` (every byte range an accessor
reads is checked there against its buffer view and buffer).
"""

from __future__ import annotations

import base64
import binascii
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SceneFileError
from .resources import ResourcePolicy

COMPONENT_DTYPES: dict[int, np.dtype[Any]] = {
    5120: np.dtype("i1"),
    5121: np.dtype("u1"),
    5122: np.dtype("<i2"),
    5123: np.dtype("<u2"),
    5125: np.dtype("<u4"),
    5126: np.dtype("<f4"),
}
TYPE_SIZES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
MAX_ACCESSOR_BYTES = 1 << 30  # one accessor's decoded elements: 1 GiB (checked before reading)
MAX_DECODED_BYTES = 1 << 31
"""What one load may decode in all, 2 GiB: accessors (counted each time a mesh of its own
reads one again, at 8 bytes a component), buffers, images, and the arrays derived from
them per vertex (morph deltas, skin joints and weights, joint matrices), each counted
before it is allocated where its size is known beforehand (`GltfDocument.charge`)."""


class GltfDocument:
    """One glTF file's document and data: errors and notes name ``path``."""

    def __init__(
        self,
        path: Path,
        gltf: Any,
        blob: bytes | None,
        notes: list[str],
        policy: ResourcePolicy | None = None,
    ) -> None:
        """``policy``: which files the document's URIs may name (default: its own folder
        tree, `vkrender.io.resources`)."""
        self.path = path
        self.policy = policy if policy is not None else ResourcePolicy.for_file(path, ())
        self.gltf = gltf
        self.blob = blob
        self.notes = notes
        self._buffers: dict[int, bytes] = {}
        self.decoded = 0  # bytes charged so far against MAX_DECODED_BYTES

    def charge(self, nbytes: int, what: str) -> None:
        """Count ``nbytes`` that ``what`` is about to allocate against `MAX_DECODED_BYTES`:
        a SceneFileError naming ``what`` once the load's total would pass it."""
        self.decoded += int(nbytes)
        if self.decoded > MAX_DECODED_BYTES:
            raise self.fail(
                f"{what}: decoding it brings the file's data to {self.decoded} bytes, over the "
                f"limit of {MAX_DECODED_BYTES} (data repeated by reference, such as many "
                "morph targets or one deformed mesh on many nodes, counts each time)"
            )

    def fail(self, problem: str) -> SceneFileError:
        return SceneFileError(self.path, problem)

    def note(self, text: str) -> None:
        if text not in self.notes:
            self.notes.append(text)

    def size(self, value: Any, what: str) -> int:
        """A byte offset, length or stride: an integer >= 0."""
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise self.fail(f"{what} must be an integer >= 0, got {value!r}")
        return value

    # -- buffers and URIs ----------------------------------------------------------------

    def buffer(self, index: int) -> bytes:
        if index in self._buffers:
            return self._buffers[index]
        buffers = self.gltf.buffers or []
        if not 0 <= index < len(buffers):
            raise self.fail(f"buffer {index} does not exist ({len(buffers)} buffers)")
        buf = buffers[index]
        what = f"buffer {index}"
        if buf.uri is None:
            if index != 0 or self.blob is None:
                raise self.fail(f"{what} has no uri and the file has no .glb BIN chunk")
            data = self.blob
        else:
            data = self.uri_bytes(buf.uri, what)
            self.charge(len(data), what)
        if buf.byteLength is None or len(data) < buf.byteLength:
            raise self.fail(f"{what} holds {len(data)} bytes, byteLength says {buf.byteLength}")
        self._buffers[index] = data
        return data

    def uri_file(self, uri: str, what: str, image: bool = False) -> Path:
        """The file a relative (percent-encoded) URI names, checked by the policy."""
        return self.policy.check_file(self.path, uri, what, self.path.parent, image)

    def uri_bytes(self, uri: str, what: str) -> bytes:
        """The bytes of a ``data:`` URI or of the file a URI names (``what``: for errors)."""
        if uri.startswith("data:"):
            head, _, payload = uri.partition(",")
            if not head.endswith(";base64"):
                raise self.fail(f"{what}: data URI is not base64")
            try:
                return base64.b64decode(payload, validate=True)
            except (binascii.Error, ValueError):
                raise self.fail(f"{what}: data URI is not valid base64") from None
        return self.policy.read(self.path, uri, what, self.path.parent)

    def view_bytes(self, view_index: Any, what: str) -> bytes:
        """The bytes of a whole buffer view (an embedded image)."""
        views = self.gltf.bufferViews or []
        if not isinstance(view_index, int) or not 0 <= view_index < len(views):
            raise self.fail(f"{what}: bufferView {view_index} does not exist")
        view = views[view_index]
        data = self.buffer(view.buffer)
        start, length = view.byteOffset or 0, view.byteLength or 0
        if start + length > len(data):
            raise self.fail(f"{what}: bufferView {view_index} runs past its buffer")
        return data[start : start + length]

    # -- accessors -----------------------------------------------------------------------

    def accessor(self, index: int, normalize_ints: bool = True) -> np.ndarray:
        """Accessor ``index`` as an (count, components) array: floats for float or
        normalised data, else its integer type. Sparse substitutions applied."""
        accessors = self.gltf.accessors or []
        if not isinstance(index, int) or not 0 <= index < len(accessors):
            raise self.fail(f"accessor {index} does not exist ({len(accessors)} accessors)")
        acc = accessors[index]
        what = f"accessor {index}"
        dtype = COMPONENT_DTYPES.get(acc.componentType)
        if dtype is None:
            raise self.fail(f"{what}: unknown componentType {acc.componentType}")
        width = TYPE_SIZES.get(acc.type)
        if width is None:
            raise self.fail(f"{what}: type {acc.type!r} is not read (SCALAR, VEC2-4, MAT4)")
        count = acc.count
        if not isinstance(count, int) or count < 1:
            raise self.fail(f"{what}: count must be a positive integer, got {count!r}")
        if count * width * dtype.itemsize > MAX_ACCESSOR_BYTES:
            raise self.fail(
                f"{what}: count {count} of {acc.type} {dtype.name} is "
                f"{count * width * dtype.itemsize} bytes, over the limit of {MAX_ACCESSOR_BYTES}"
            )
        self.charge(count * width * 8, what)
        if acc.bufferView is None:
            out = np.zeros((count, width), dtype=dtype)
        else:
            out = self.view_elements(acc.bufferView, acc.byteOffset or 0, dtype, width, count, what)
        if acc.sparse is not None:
            out = self._sparse(acc.sparse, out, dtype, width, what)
        if dtype.kind == "f":
            result = out.astype(np.float64)
            if not np.all(np.isfinite(result)):
                raise self.fail(f"{what}: holds a non-finite value")
            return result
        if acc.normalized and normalize_ints:
            scale = float(np.iinfo(dtype).max)
            return np.maximum(out.astype(np.float64) / scale, -1.0)
        return out

    def _sparse(
        self, sp: Any, dense: np.ndarray, dtype: np.dtype, width: int, what: str
    ) -> np.ndarray:
        """``dense`` with a sparse accessor's substitutions (indices checked)."""
        out = dense.copy()
        count = out.shape[0]
        n = sp.count
        if not isinstance(n, int) or not 1 <= n <= count:
            raise self.fail(f"{what}: sparse count {n!r} not in 1..{count}")
        idt = COMPONENT_DTYPES.get(sp.indices.componentType)
        if idt is None or idt.kind != "u":
            raise self.fail(f"{what}: sparse indices componentType {sp.indices.componentType}")
        where = self.view_elements(
            sp.indices.bufferView, sp.indices.byteOffset or 0, idt, 1, n, what + " sparse indices"
        )[:, 0].astype(np.int64)
        if where.max() >= count:
            raise self.fail(f"{what}: sparse index {int(where.max())} beyond count {count}")
        out[where] = self.view_elements(
            sp.values.bufferView,
            sp.values.byteOffset or 0,
            dtype,
            width,
            n,
            what + " sparse values",
        )
        return out

    def view_elements(
        self, view_index: Any, offset: int, dtype: np.dtype, width: int, count: int, what: str
    ) -> np.ndarray:
        """``count`` elements of ``width`` components from a buffer view (its stride
        honoured): every byte range is checked here against the view and its buffer."""
        views = self.gltf.bufferViews or []
        if not isinstance(view_index, int) or not 0 <= view_index < len(views):
            raise self.fail(f"{what}: bufferView {view_index} does not exist")
        view = views[view_index]
        if view is None or view.buffer is None:
            raise self.fail(f"{what}: bufferView {view_index} names no buffer")
        data = self.buffer(view.buffer)
        start = self.size(view.byteOffset or 0, f"bufferView {view_index} byteOffset")
        length = self.size(view.byteLength or 0, f"bufferView {view_index} byteLength")
        offset = self.size(offset, f"{what} byteOffset")
        if start + length > len(data):
            raise self.fail(
                f"{what}: bufferView {view_index} ends at byte {start + length}, "
                f"beyond its buffer's {len(data)}"
            )
        element = dtype.itemsize * width
        stride = self.size(view.byteStride or element, f"bufferView {view_index} byteStride")
        if stride < element:
            raise self.fail(f"{what}: byteStride {stride} is smaller than an element ({element})")
        need = offset + stride * (count - 1) + element
        if need > length:
            raise self.fail(
                f"{what}: needs {need} bytes of bufferView {view_index}, which has {length}"
            )
        raw = np.frombuffer(data, dtype=np.uint8, count=need, offset=start)
        rows = np.lib.stride_tricks.as_strided(
            raw[offset:], shape=(count, element), strides=(stride, 1), writeable=False
        )
        return np.ascontiguousarray(rows).view(dtype).reshape(count, width)
