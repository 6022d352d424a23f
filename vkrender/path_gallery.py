"""The gallery's path-tracing sheet (``path_tracing.png``): one scene three ways, side by
side: rasterised with the lecture's ambient term, path-traced with direct light only
(``bounces=1``: the lecture's model with exact shadows) and path-traced with 8 bounces
(the light the ambient term stands for, computed)."""

from __future__ import annotations

from PIL import Image, ImageDraw

from .frame import label_font
from .renderer import Renderer
from .scene.scene import default_scene

TEXT = (225, 225, 225)
LABEL = 22
PANELS = (
    ("raster, ambient 0.03", None),
    ("path, direct only", 1),
    ("path, 8 bounces", 8),
)


def path_sheet(
    width: int, height: int, samples: int, device: str | int | None = None
) -> Image.Image:
    """Three ``width`` × ``height`` panels of the untextured default scene, labelled."""
    scene, camera = default_scene(textures=False)
    sheet = Image.new("RGB", (3 * width, height + LABEL), (5, 5, 6))
    draw = ImageDraw.Draw(sheet)
    font = label_font(max(11, LABEL - 8))
    with Renderer(width, height, device=device) as r:
        for k, (label, bounces) in enumerate(PANELS):
            if bounces is None:
                frame = r.render(scene, camera)
            else:
                frame = r.render(scene, camera, technique="path", samples=samples, bounces=bounces)
            sheet.paste(Image.fromarray(frame.color[..., :3].copy(), "RGB"), (k * width, 0))
            draw.text((k * width + 6, height + 3), label, fill=TEXT, font=font)
    return sheet
