"""`GltfWriter`: a glTF document built with pygltflib (arrays into one buffer, meshes,
materials, images, nodes) and saved as ``.gltf`` or ``.glb``; the test assets of
`vkrender.io.gltf_assets` are written with it."""

from __future__ import annotations

import base64
import io
from pathlib import Path
from typing import Any

import numpy as np

from ..scene.geometry import Mesh


class GltfWriter:
    """Builds a glTF document with pygltflib: arrays into one buffer, meshes, materials,
    images, nodes; `save` writes ``.gltf`` (buffer beside it or embedded) or ``.glb``."""

    def __init__(self) -> None:
        import pygltflib

        self.lib = pygltflib
        self.gltf = pygltflib.GLTF2(asset=pygltflib.Asset(version="2.0"), scene=0)
        self.gltf.scenes.append(pygltflib.Scene(nodes=[]))
        self.data = bytearray()

    def view(self, raw: bytes, target: int | None = None) -> int:
        """A bufferView of ``raw`` (4-byte aligned in the buffer)."""
        self.data.extend(b"\0" * (-len(self.data) % 4))
        self.gltf.bufferViews.append(
            self.lib.BufferView(
                buffer=0, byteOffset=len(self.data), byteLength=len(raw), target=target
            )
        )
        self.data.extend(raw)
        return len(self.gltf.bufferViews) - 1

    def accessor(
        self, array: np.ndarray, kind: str, target: int | None = None, normalized: bool = False
    ) -> int:
        a = np.ascontiguousarray(array)
        names = {"float32": 5126, "uint32": 5125, "uint16": 5123, "uint8": 5121}
        component = names[a.dtype.name]
        view = self.view(a.tobytes(), target)
        rows = a.reshape(a.shape[0], -1)
        acc = self.lib.Accessor(
            bufferView=view, componentType=component, count=int(a.shape[0]), type=kind
        )
        if normalized:
            acc.normalized = True
        if kind == "VEC3" and a.dtype == np.float32:
            acc.min = [float(v) for v in rows.min(axis=0)]
            acc.max = [float(v) for v in rows.max(axis=0)]
        self.gltf.accessors.append(acc)
        return len(self.gltf.accessors) - 1

    def mesh(
        self,
        mesh: Mesh,
        material: int | None = None,
        name: str = "",
        colors: np.ndarray | None = None,
    ) -> int:
        """A one-primitive glTF mesh of ``mesh`` (its UVs turned to glTF's v-down);
        ``colors``: its COLOR_0 as given (float32, or uint8 / uint16 written normalised)."""
        uv = np.stack([mesh.uvs[:, 0], 1.0 - mesh.uvs[:, 1]], axis=1).astype(np.float32)
        attrs = self.lib.Attributes(
            POSITION=self.accessor(mesh.positions, "VEC3", 34962),
            NORMAL=self.accessor(mesh.normals, "VEC3", 34962),
            TEXCOORD_0=self.accessor(uv, "VEC2", 34962),
        )
        if colors is not None:
            kind = f"VEC{colors.shape[1]}"
            attrs.COLOR_0 = self.accessor(colors, kind, 34962, colors.dtype.kind == "u")
        indices = self.accessor(mesh.indices.reshape(-1), "SCALAR", 34963)
        prim = self.lib.Primitive(attributes=attrs, indices=indices, material=material)
        self.gltf.meshes.append(self.lib.Mesh(primitives=[prim], name=name or mesh.name))
        return len(self.gltf.meshes) - 1

    def image_png(self, pixels: np.ndarray, uri: str | None = None) -> int:
        """A PNG image: in the buffer (``uri`` None), or a file of that name beside the
        document (written by `save`)."""
        from PIL import Image

        out = io.BytesIO()
        Image.fromarray(pixels).save(out, format="PNG")
        if uri is None:
            image = self.lib.Image(bufferView=self.view(out.getvalue()), mimeType="image/png")
        else:
            image = self.lib.Image(uri=uri)
            self.files = {**getattr(self, "files", {}), uri: out.getvalue()}
        self.gltf.images.append(image)
        return len(self.gltf.images) - 1

    def texture(self, image: int, sampler: dict[str, int] | None = None) -> int:
        s = None
        if sampler is not None:
            self.gltf.samplers.append(self.lib.Sampler(**sampler))
            s = len(self.gltf.samplers) - 1
        self.gltf.textures.append(self.lib.Texture(source=image, sampler=s))
        return len(self.gltf.textures) - 1

    def material(self, **fields: Any) -> int:
        self.gltf.materials.append(self.lib.Material(**fields))
        return len(self.gltf.materials) - 1

    def node(self, root: bool = True, **fields: Any) -> int:
        self.gltf.nodes.append(self.lib.Node(**fields))
        index = len(self.gltf.nodes) - 1
        if root:
            self.gltf.scenes[0].nodes.append(index)
        return index

    def lights(self, *lights: dict[str, Any]) -> None:
        """KHR_lights_punctual's light list (nodes refer to them by index)."""
        self.gltf.extensions = {**(self.gltf.extensions or {}), "KHR_lights_punctual": {}}
        self.gltf.extensions["KHR_lights_punctual"]["lights"] = list(lights)
        self.gltf.extensionsUsed = sorted({*self.gltf.extensionsUsed, "KHR_lights_punctual"})

    def save(self, path: str | Path, embed: bool = False) -> Path:
        """Write ``path``: ``.glb`` (one file), ``.gltf`` with ``NAME.bin`` beside it, or with
        ``embed`` the buffer as a base64 data URI."""
        file = Path(path)
        data = bytes(self.data) + b"\0" * (-len(self.data) % 4)
        buffer = self.lib.Buffer(byteLength=len(data))
        self.gltf.buffers = [buffer]
        for uri, raw in getattr(self, "files", {}).items():
            (file.parent / uri).write_bytes(raw)
        if file.suffix.lower() == ".glb":
            self.gltf.set_binary_blob(data)
            self.gltf.save_binary(str(file))
            return file
        if embed:
            buffer.uri = "data:application/octet-stream;base64," + base64.b64encode(data).decode()
        else:
            buffer.uri = file.with_suffix(".bin").name
            file.with_suffix(".bin").write_bytes(data)
        file.write_text(self.gltf.gltf_to_json())
        return file
