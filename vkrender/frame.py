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
from .io.images import display_rgba8, save_image, save_png, to_rgba8
from .options import OutputFormat
from .scene.camera import Camera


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
    readback): H×W float32 visibility of the indirect light, 1 = unoccluded; ``samples``
    (path tracing): samples a pixel in ``linear``, the running mean, and ``variance``
    (H×W×3) that mean's variance per channel; ``stencil`` (a forward frame with a planar
    mirror, full readback): H×W uint8, 1 on the mirror's visible pixels, 0 elsewhere;
    ``water`` (a forward frame with water, full readback): ``{"reflection": ...,
    "refraction": ...}``, the two H×W×4 float32 linear radiance textures the surface mixes.

    The AOVs a frame was rendered with (`vkrender.techniques.aovs`), else None:
    ``z_depth`` (H×W float32 view-axis depth in scene units, 0 where no surface),
    ``normals`` (H×W×3 float32 world-space unit normals, 0 where no surface),
    ``instance_ids`` (H×W int32 place in ``scene.instances``, −1 where no surface; their
    names in ``instance_names``, for `mask`), ``alpha`` (H×W float32 coverage).
    """

    color: np.ndarray
    linear: np.ndarray | None = None
    depth: np.ndarray | None = None
    gbuffer: dict[str, np.ndarray] = field(default_factory=dict)
    gpu_ms: dict[str, float] = field(default_factory=dict)
    depth_pyramid: DepthPyramid | None = None
    culling: dict[str, int] = field(default_factory=dict)
    ao: np.ndarray | None = None
    stencil: np.ndarray | None = None
    water: dict[str, np.ndarray] | None = None
    z_depth: np.ndarray | None = None
    normals: np.ndarray | None = None
    instance_ids: np.ndarray | None = None
    alpha: np.ndarray | None = None
    instance_names: tuple[str, ...] = ()
    samples: int = 0
    variance: np.ndarray | None = None

    @property
    def width(self) -> int:
        return int(self.color.shape[1])

    @property
    def height(self) -> int:
        return int(self.color.shape[0])

    def save_png(self, path: str | Path) -> Path:
        """Write ``color`` as an 8-bit RGBA PNG (creating parent folders)."""
        return save_png(self.color, path)

    def save(
        self, path: str | Path, output_format: OutputFormat = "rgba8", exr_type: str = "half"
    ) -> Path:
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

    def mask(self, name: str) -> np.ndarray:
        """H×W bool: the pixels showing an instance called ``name`` (every instance of that
        name: a glTF node of several primitives is several instances)."""
        if self.instance_ids is None:
            raise ValueError(
                "mask() needs the instance_ids AOV: render with aovs=('instance_ids',)"
            )
        places = [k for k, n in enumerate(self.instance_names) if n == name]
        if not places:
            known = sorted({n for n in self.instance_names if n})
            raise KeyError(
                f"no instance named {name!r}; named: {', '.join(map(repr, known)) or 'none'}"
            )
        return np.isin(self.instance_ids, places)

    def point_cloud(
        self, camera: Camera, output_format: OutputFormat = "rgba8"
    ) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) float64 world points and (N, 4) uint8 sRGB RGBA colours of every pixel
        that shows a surface, row by row, from ``z_depth`` (or the depth buffer) and
        ``camera`` (the one rendered: each pixel centre back-projected to its depth)."""
        from .io.point_clouds import back_project

        if self.z_depth is not None:
            z = self.z_depth
        elif self.depth is not None:
            z = np.where(self.depth < 1.0, camera.linearize_depth(self.depth), 0.0)
        else:
            raise ValueError("point_cloud() needs the z_depth AOV or a full readback's depth")
        points, covered = back_project(z, camera)
        colours = display_rgba8(self.color, output_format)[covered]
        return points, colours

    def _repr_png_(self) -> bytes:
        """The display colour as PNG bytes (what a Jupyter cell shows)."""
        import io

        from PIL import Image as PILImage

        out = io.BytesIO()
        PILImage.fromarray(to_rgba8(self.color), "RGBA").save(out, format="PNG")
        return out.getvalue()
