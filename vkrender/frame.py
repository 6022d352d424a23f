"""A rendered frame as numpy arrays, and writing it to PNG or JPEG (the display image) or
to OpenEXR or NumPy ``.npy`` (the linear radiance, `vkrender.io.linear_files`), each
written atomically (`vkrender.io.files`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .hiz import DepthPyramid
from .io.files import LINEAR_TYPES, output_type
from .io.images import display_rgba8, save_image, save_png


@dataclass
class Frame:
    """What one render produced.

    ``color``: H×W×C display image in the output format's numpy type (uint8 sRGB for the
    default ``rgba8``); ``linear``: H×W×4 float32 linear radiance before clamping;
    ``depth``: H×W float32 depth in [0,1] (Vulkan convention, 1 = far plane / background);
    ``gbuffer`` (deferred, full readback): its targets decoded
    (`vkrender.gbuffer_views.decode_gbuffer`: albedo, normal, instance, light_count, depth,
    and roughness, metallic, emissive, occlusion where the scene's maps give the G-buffer
    those targets); ``gpu_ms``: GPU time per pass from timestamp queries;
    ``depth_pyramid``: the levels of the hierarchical depth buffer
    (`vkrender.hiz.DepthPyramid`) when rendered with one; ``culling``: instances drawn and
    culled by occlusion culling, when on; ``ao`` (deferred with ambient occlusion, full
    readback): H×W float32 visibility of the indirect light, 1 = unoccluded.
    """

    color: np.ndarray
    linear: np.ndarray | None = None
    depth: np.ndarray | None = None
    gbuffer: dict[str, np.ndarray] = field(default_factory=dict)
    gpu_ms: dict[str, float] = field(default_factory=dict)
    depth_pyramid: DepthPyramid | None = None
    culling: dict[str, int] = field(default_factory=dict)
    ao: np.ndarray | None = None

    @property
    def width(self) -> int:
        return int(self.color.shape[1])

    @property
    def height(self) -> int:
        return int(self.color.shape[0])

    def save_png(self, path: str | Path) -> Path:
        """Write ``color`` as an 8-bit RGBA PNG (creating parent folders)."""
        return save_png(self.color, path)

    def save(self, path: str | Path, output_format: str = "rgba8", exr_type: str = "half") -> Path:
        """Write the frame by the path's extension: ``.png`` / ``.jpg`` the display image
        ``color`` (rendered in ``output_format``) sRGB-encoded (see `display_rgba8`);
        ``.exr`` (``exr_type`` ``half`` or ``float``) and ``.npy`` (float32) the linear
        radiance ``linear``, RGBA as rendered, before clamping and encoding."""
        if output_type(path) in LINEAR_TYPES.values():
            from .io import linear_files

            if self.linear is None:
                raise ValueError(f"output file {str(path)!r}: this frame has no linear image")
            return linear_files.save(self.linear, path, exr_type)
        return save_image(display_rgba8(self.color, output_format), path)
