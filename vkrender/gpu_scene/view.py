"""Per-view constants: one camera's matrices in a uniform buffer of their own.

`ViewBuffer` fills ``ViewBlock`` (glsl/lib/view.glsl) for one camera at one viewport size.
It is apart from the scene's buffers, so moving the camera writes one small buffer and a
frame may draw one uploaded scene from several views.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..gpu import layouts
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.layouts import gl_matrix
from ..gpu.memory import Buffer
from ..gpu.ownership import Owner
from ..scene.camera import Camera

VIEW_DTYPE = layouts.register(
    "ViewBlock",
    np.dtype(
        [
            ("view_proj", "<f4", 16),
            ("pixel_to_world", "<f4", 16),
            ("world_to_view", "<f4", 16),
            ("eye", "<f4", 4),
            ("proj", "<f4", 4),
            ("size", "<u4", 4),
        ]
    ),
    "VIEW_DTYPE (vkrender.gpu_scene.view)",
)


class ViewBuffer(Owner):
    """The ``view`` uniform buffer of one camera over a ``width`` × ``height`` viewport."""

    def __init__(self, device: Device, width: int, height: int) -> None:
        self.width, self.height = width, height
        self.buffer = self.own(
            Buffer(device, VIEW_DTYPE.itemsize, vk.VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT, name="view")
        )
        self._constants: np.ndarray | None = self.buffer.view(VIEW_DTYPE, (1,))
        self.defer(lambda: setattr(self, "_constants", None))  # no view outlives the buffer

    def set_camera(self, camera: Camera) -> None:
        """Write ``camera``'s constants (the GPU must not be reading them meanwhile)."""
        w, h = self.width, self.height
        self.set_matrices(
            camera.view(), camera.projection(w / h), camera.eye, camera.near, camera.far
        )

    def set_matrices(
        self, view: np.ndarray, proj: np.ndarray, eye: ArrayLike, near: float, far: float
    ) -> None:
        """Write a view given by its matrices (a cube face's, a light's): world → view,
        view → clip, the eye in world space, and the projection's near and far planes."""
        w, h = self.width, self.height
        # Pixel (x, y) with centre (x + 0.5, y + 0.5) → NDC, then the inverse view-projection.
        pixel_to_ndc = np.array(
            [
                [2.0 / w, 0.0, 0.0, 1.0 / w - 1.0],
                [0.0, 2.0 / h, 0.0, 1.0 / h - 1.0],
                [0.0, 0.0, 1.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
        c = self._constants
        assert c is not None, "set_camera on a closed ViewBuffer"
        view_proj = proj @ view  # Camera.view_projection, without computing both again
        c["view_proj"][0] = gl_matrix(view_proj)
        c["pixel_to_world"][0] = gl_matrix(np.linalg.inv(view_proj) @ pixel_to_ndc)
        c["world_to_view"][0] = gl_matrix(view)
        c["eye"][0] = (*np.asarray(eye, dtype=np.float64), 1.0)
        c["proj"][0] = (proj[0, 0], proj[1, 1], near, far)
        c["size"][0] = (w, h, int(proj[3, 3] == 1.0), 0)  # z: 1 for an orthographic view

    def eye(self) -> tuple[float, float, float]:
        """The camera position last set (world)."""
        c = self._constants
        assert c is not None, "eye of a closed ViewBuffer"
        x, y, z, _ = (float(v) for v in c["eye"][0])
        return (x, y, z)
