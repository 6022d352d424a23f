"""A mesh's morph targets and skin (glTF 2.0 §3.7.2.2, §3.7.3): what the GPU's deform
pre-pass (glsl/deform.comp, `vkrender.gpu_scene.deform`) blends into the vertex buffer
before each frame, and the pose it blends with.

Morphing: p = p_rest + Σ_t w_t Δp_t (normals likewise, renormalised). Skinning, after it:
p_world = Σ_i v_i · J_i · p, J_i = (joint i's world matrix) × (its inverse bind matrix),
v_i the vertex's weights (JOINTS_0/WEIGHTS_0 and _1, up to eight influences); normals by
the inverse transpose of Σ_i v_i J_i, tangents by its 3×3 part. A skinned mesh is drawn
with an identity instance transform (glTF ignores the skinned node's own transform).

The pose is mutable state (`morph_weights`, `joint_matrices`): `GltfScene.pose` writes it,
a prepared frame uploads it on its next run. `posed` is the same blend in numpy, for the
scene's bounds and the host's checks.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray


@dataclass(eq=False)
class Deformation:
    """Morph deltas (T, V, 3) for positions and normals (zeros where a target has none),
    the skin's per-vertex joints (V, 8) and weights (V, 8) with its joint count (0: not
    skinned), and the current pose: ``morph_weights`` (T,), ``joint_matrices`` (J, 4, 4)."""

    position_deltas: NDArray[np.float32]
    normal_deltas: NDArray[np.float32]
    joints: NDArray[np.uint32] | None = None
    weights: NDArray[np.float32] | None = None
    joint_count: int = 0
    morph_weights: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    joint_matrices: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 4, 4)))

    def __post_init__(self) -> None:
        self.position_deltas = np.ascontiguousarray(self.position_deltas, dtype=np.float32)
        self.normal_deltas = np.ascontiguousarray(self.normal_deltas, dtype=np.float32)
        t = self.target_count
        if self.position_deltas.ndim != 3 or self.normal_deltas.shape != self.position_deltas.shape:
            raise ValueError("morph deltas must be (targets, vertices, 3), positions and normals")
        if self.morph_weights.size == 0:
            self.morph_weights = np.zeros(t)
        if self.joint_count:
            if self.joints is None or self.weights is None:
                raise ValueError("a skin needs joints and weights per vertex")
            self.joints = np.ascontiguousarray(self.joints, dtype=np.uint32)
            self.weights = np.ascontiguousarray(self.weights, dtype=np.float32)
            if self.joint_matrices.shape[0] != self.joint_count:
                self.joint_matrices = np.tile(np.eye(4), (self.joint_count, 1, 1))

    @property
    def target_count(self) -> int:
        return int(self.position_deltas.shape[0])

    @property
    def skinned(self) -> bool:
        return self.joint_count > 0

    def set_weights(self, weights: NDArray[np.float64]) -> None:
        """The morph weights of the pose (as many as targets)."""
        w = np.asarray(weights, dtype=np.float64).reshape(-1)
        if w.size != self.target_count:
            raise ValueError(f"{w.size} morph weights for {self.target_count} targets")
        self.morph_weights = w

    def posed(
        self, positions: NDArray[np.float32], normals: NDArray[np.float32]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Positions and unit normals of the current pose, in numpy (see the module)."""
        w = self.morph_weights
        p = positions + np.einsum("t,tvc->vc", w, self.position_deltas)
        n = normals + np.einsum("t,tvc->vc", w, self.normal_deltas)
        if self.skinned:
            assert self.joints is not None and self.weights is not None
            blend = np.zeros((p.shape[0], 4, 4))
            for k in range(self.joints.shape[1]):  # (V, 4, 4) at a time, not (V, 8, 4, 4)
                if np.any(self.weights[:, k]):
                    share = self.weights[:, k, None, None]
                    blend += share * self.joint_matrices[self.joints[:, k]]
            p = np.einsum("vij,vj->vi", blend[:, :3, :3], p) + blend[:, :3, 3]
            n = np.einsum("vji,vj->vi", np.linalg.inv(blend[:, :3, :3]), n)
        length = np.linalg.norm(n, axis=1, keepdims=True)
        return p, n / np.maximum(length, 1e-12)
