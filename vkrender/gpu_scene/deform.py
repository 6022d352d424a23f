"""The deform pre-pass: every mesh of a scene with morph targets or a skin
(`vkrender.scene.deformation.Deformation`) blended on the GPU (glsl/deform.comp) from its
rest shape into the scene's vertex buffer, as the frame's first passes, so that shadows and
the technique's draws read the posed vertices. The pose (morph weights, joint matrices)
lives in mapped buffers: `Deformers.sync` copies the meshes' current pose there before a
submission, so re-posing never re-records the frame."""

from __future__ import annotations

import numpy as np

from ..gpu import layouts
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.graph import Use
from ..gpu.layouts import gl_matrix
from ..gpu.memory import Buffer
from ..gpu.ownership import Owner
from ..gpu.passes import ComputePass
from ..gpu.pipelines import ComputePipeline, DescriptorSet
from ..scene.deformation import Deformation
from ..scene.geometry import Mesh

GROUP = 64  # deform.comp's local_size_x
# DeformParams (glsl/deform.comp), checked against its SPIR-V when the pipeline is built.
_PARAMS = layouts.register_push(
    "deform.comp",
    [
        (n, "<u4")
        for n in (
            "vertex_count",
            "first_float",
            "stride",
            "target_count",
            "tangent_offset",
            "skinned",
        )
    ],
    "_PARAMS (vkrender.gpu_scene.deform)",
)
_STORAGE = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT


class Deformers(Owner):
    """The deform passes of ``meshes`` ((mesh, first vertex) in ``vertices``, whose
    records are ``record`` with the rest shape in them, as uploaded)."""

    def __init__(
        self, device: Device, vertices: Buffer, record: np.dtype, meshes: list[tuple[Mesh, int]]
    ) -> None:
        self.vertices = vertices
        self.meshes = meshes
        self._passes: list[ComputePass] = []
        self._pose: list[tuple[Deformation, np.ndarray, np.ndarray]] = []
        if not meshes:
            return
        self.pipeline = self.own(ComputePipeline(device, "deform.comp"))
        uploaded = vertices.view(record)
        floats = record.itemsize // 4
        names = record.names or ()
        tangent = layouts.field_offset(record, "tangent") // 4 if "tangent" in names else 0
        for k, (mesh, first) in enumerate(meshes):
            d = mesh.deformation
            assert d is not None
            rows = uploaded[first : first + mesh.vertex_count]
            self._add(device, k, mesh, d, rows, first * floats, floats, tangent)

    def _buffer(self, device: Device, array: np.ndarray, name: str) -> Buffer:
        data = np.ascontiguousarray(array)
        if data.nbytes == 0:
            data = np.zeros(4, np.float32)  # an unread placeholder
        return self.own(Buffer.from_array(device, data, _STORAGE, name=name))

    def _add(
        self,
        device: Device,
        k: int,
        mesh: Mesh,
        d: Deformation,
        rows: np.ndarray,
        first_float: int,
        stride: int,
        tangent: int,
    ) -> None:
        v = mesh.vertex_count
        rest = np.zeros((v, 3, 4), np.float32)
        rest[:, 0, :3], rest[:, 0, 3] = rows["position"], 1.0
        rest[:, 1, :3] = rows["normal"]
        if tangent:
            rest[:, 2] = rows["tangent"]
        deltas = np.zeros((d.target_count, v, 2, 4), np.float32)
        deltas[:, :, 0, :3], deltas[:, :, 1, :3] = d.position_deltas, d.normal_deltas
        joints = d.joints if d.joints is not None else np.zeros((v, 8), np.uint32)
        weights = d.weights if d.weights is not None else np.zeros((v, 8), np.float32)
        morph = self._buffer(device, np.zeros(max(d.target_count, 1), np.float32), "morph")
        matrices = self._buffer(device, np.zeros((max(d.joint_count, 1), 16), np.float32), "joints")
        ds = self.own(DescriptorSet(self.pipeline.layout))
        for name, buf in (
            ("Rest", self._buffer(device, rest, "rest")),
            ("Deltas", self._buffer(device, deltas, "deltas")),
            ("Influences", self._buffer(device, joints, "joint_ids")),
            ("InfluenceWeights", self._buffer(device, weights, "joint_weights")),
            ("MorphWeights", morph),
            ("JointMatrices", matrices),
            ("Vertices", self.vertices),
        ):
            ds.write_buffer(name, buf)
        push = layouts.push_bytes(
            _PARAMS,
            vertex_count=v,
            first_float=first_float,
            stride=stride,
            target_count=d.target_count,
            tangent_offset=tangent,
            skinned=int(d.skinned),
        )
        uses = [Use(self.vertices, "storage_write")]
        groups = ((v + GROUP - 1) // GROUP, 1, 1)
        self._passes.append(
            ComputePass(f"deform_{k}", self.pipeline, ds, uses, groups, label="deform", push=push)
        )
        self._pose.append(
            (d, morph.view(np.float32, (max(d.target_count, 1),)),
             matrices.view(np.float32, (max(d.joint_count, 1), 16)))
        )  # fmt: skip

    def passes(self) -> list[ComputePass]:
        """The frame's first passes (none without deformed meshes)."""
        return list(self._passes)

    def sync(self) -> None:
        """Copy every mesh's current pose into the mapped pose buffers (between runs)."""
        for d, morph, matrices in self._pose:
            if d.target_count:
                morph[: d.target_count] = d.morph_weights
            for j in range(d.joint_count):
                matrices[j] = gl_matrix(d.joint_matrices[j])

    def close(self) -> None:
        self._pose.clear()
        super().close()
