"""The gallery: labelled PNG sheets of spheres that show what the BRDF models and the
lecture's F0 table look like (SPEC §2).

``brdf_models.png``: one row per BRDF model, one column per roughness r; the shininess models
use the Blinn-Phong exponent of the same lobe width, s = 2/α² − 2 with α = r² (the usual
Blinn-Phong ↔ Beckmann/GGX correspondence), so a column compares like with like.
``f0_presets.png``: one sphere per F0 preset (GGX, metals with black diffuse), with the
preset's sRGB colour as a swatch, as the lecture's table shows it. Without an environment to
reflect, metals show their colour only in highlights.
Each cell is its own render with `vkrender.Renderer` (one sphere, two lights).
``assets.png``: the project's glTF assets (`vkrender.io.gltf_assets`, written beside it into
``assets/`` by the same script as ``make assets``), each rendered from its own first camera at
``ASSET_SCALE`` × the cell size, its file name under it.
``colour.png``: the lecture's colour slides (`vkrender.figures`): the visible spectrum, the
CIE 1931 chromaticity diagram and the eye's response beside sRGB, one under the other,
COLOUR_SCALE × the cell size wide (at least 400 pixels).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from ..color import encode_srgb8
from ..io.images import label_font
from ..renderer import Renderer
from ..scene.camera import Camera
from ..scene.geometry import uv_sphere
from ..scene.lights import PointLight
from ..scene.materials import F0_PRESETS, METALS, Material
from ..scene.scene import Scene

ROWS = (
    "lambert",
    "phong",
    "blinn_phong",
    "blinn_phong_normalized",
    "cook_torrance",
    "ggx",
    "ggx_anisotropic",
    "metallic_roughness",
)  # every BRDF model, pragmatic to physical
ROUGHNESS_COLUMNS = (0.25, 0.35, 0.5, 0.7, 0.9)
F0_PER_ROW = 6
SHININESS_MODELS = ("phong", "blinn_phong", "blinn_phong_normalized", "cook_torrance")
BASE = (0.55, 0.16, 0.07)
GOLD = F0_PRESETS["gold"]
BACKGROUND = (0.02, 0.02, 0.025)
TEXT = (225, 225, 225)
LABEL_WIDTH = 190
HEADER = 34
CAMERA = Camera(eye=(0.0, 0.0, 3.2), target=(0.0, 0.0, 0.0), fov_y_deg=40.0, near=0.1, far=10.0)
SPHERE = uv_sphere(1.0, 96, 48, name="gallery sphere")
LIGHTS = (
    PointLight((2.0, 2.5, 3.0), color=(1.0, 0.96, 0.9), intensity=9.0),
    PointLight((-3.0, -0.5, 1.5), color=(0.55, 0.65, 1.0), intensity=2.5),
)


def shininess_for(roughness: float) -> float:
    """Blinn-Phong exponent with the lobe width of GGX roughness r: s = 2/α² − 2, α = r²."""
    return 2.0 / roughness**4 - 2.0


def model_material(model: str, roughness: float) -> Material:
    """The sphere of one cell of brdf_models.png."""
    s = shininess_for(roughness)
    if model in ("phong", "blinn_phong"):
        return Material(albedo=BASE, f0=0.3, shininess=s, model=model)
    if model == "metallic_roughness":
        return Material.metallic_roughness(GOLD, metallic=1.0, roughness=roughness)
    return Material(
        albedo=BASE,
        f0=0.04,
        shininess=s,
        roughness=roughness,
        anisotropy=0.8 if model == "ggx_anisotropic" else 0.0,
        model=model,
    )


def model_label(model: str) -> str:
    return {
        "phong": "Phong (k_s=0.3)",
        "blinn_phong": "Blinn-Phong (k_s=0.3)",
        "blinn_phong_normalized": "lecture: norm. Blinn-Phong",
        "cook_torrance": "Cook-Torrance",
        "ggx": "GGX",
        "lambert": "Lambert",
        "ggx_anisotropic": "GGX anisotropic a=0.8",
        "metallic_roughness": "metal/rough: gold, m=1",
    }[model]


def _render_cell(renderer: Renderer, material: Material) -> Image.Image:
    scene = Scene(ambient=(0.03, 0.03, 0.03), background=BACKGROUND)
    scene.add(SPHERE, material)
    for light in LIGHTS:
        scene.add_light(light)
    frame = renderer.render(scene, CAMERA, bake_lights=False)  # small cells: compile less
    return Image.fromarray(frame.color[..., :3].copy(), "RGB")


def _sheet(width: int, height: int) -> Image.Image:
    return Image.new("RGB", (width, height), tuple(int(c) for c in encode_srgb8(BACKGROUND)))


def brdf_sheet(renderer: Renderer, size: int) -> Image.Image:
    """Rows: BRDF models; columns: roughness (and the matching shininess)."""
    models = list(ROWS)
    sheet = _sheet(LABEL_WIDTH + len(ROUGHNESS_COLUMNS) * size, HEADER + len(models) * size)
    draw = ImageDraw.Draw(sheet)
    font = label_font(max(11, size // 11))
    for j, r in enumerate(ROUGHNESS_COLUMNS):
        x = LABEL_WIDTH + j * size + 6
        draw.text((x, 3), f"roughness {r:g}", fill=TEXT, font=font)
        draw.text((x, 3 + HEADER // 2), f"shininess {shininess_for(r):.0f}", fill=TEXT, font=font)
    for i, model in enumerate(models):
        y = HEADER + i * size
        draw.text((8, y + size // 2 - 8), model_label(model), fill=TEXT, font=font)
        for j, r in enumerate(ROUGHNESS_COLUMNS):
            sheet.paste(
                _render_cell(renderer, model_material(model, r)), (LABEL_WIDTH + j * size, y)
            )
    return sheet


def f0_sheet(renderer: Renderer, size: int) -> Image.Image:
    """One sphere per F0 preset (rows of F0_PER_ROW) with its name, linear F0 and sRGB swatch."""
    names = list(F0_PRESETS)
    text = max(11, size // 11)
    swatch = text + 4
    cell_h = size + swatch + text + 14
    rows = -(-len(names) // F0_PER_ROW)
    sheet = _sheet(F0_PER_ROW * size, rows * cell_h)
    draw = ImageDraw.Draw(sheet)
    font = label_font(text)
    for k, name in enumerate(names):
        x, y = (k % F0_PER_ROW) * size, (k // F0_PER_ROW) * cell_h
        material = Material.preset(name, model="ggx", roughness=0.45)
        sheet.paste(_render_cell(renderer, material), (x, y))
        f0 = F0_PRESETS[name]
        rgb = tuple(int(c) for c in encode_srgb8(f0))
        draw.rectangle((x + 6, y + size + 2, x + 6 + swatch, y + size + 2 + swatch), fill=rgb)
        draw.text(
            (x + 12 + swatch, y + size + 4),
            name + (" (metal)" if name in METALS else ""),
            fill=TEXT,
            font=font,
        )
        values = ", ".join(f"{c:.2f}" for c in f0)
        draw.text((x + 6, y + size + 8 + swatch), f"F0 {values}", fill=TEXT, font=font)
    return sheet


ASSET_SCALE = 2
ASSET_LABEL = 22


def assets_sheet(renderer: Renderer, assets: list[Path]) -> Image.Image:
    """One cell per glTF file in ``assets``: its render from its first camera (or the default
    rig), the file name in a strip under it."""
    from ..io import gltf

    size = renderer.width
    sheet = _sheet(len(assets) * size, size + ASSET_LABEL)
    draw = ImageDraw.Draw(sheet)
    font = label_font(14)
    for k, path in enumerate(assets):
        loaded = gltf.load(path)
        frame = renderer.render(loaded.scene, loaded.camera())
        sheet.paste(Image.fromarray(frame.color[..., :3].copy(), "RGB"), (k * size, 0))
        draw.text((k * size + 6, size + 3), path.name, fill=TEXT, font=font)
    return sheet


COLOUR_SCALE = 5


def colour_sheet(device: object, size: int) -> Image.Image:
    """The three colour figures rendered on ``device``, stacked at one width."""
    from ..figures import DEFAULT_SIZES, FIGURES, MIN_SIZE, render_figure

    width = max(400, COLOUR_SCALE * int(size))
    figures = []
    for name in FIGURES:
        w, h = DEFAULT_SIZES[name]
        height = max(MIN_SIZE[1], round(width * h / w))
        figures.append(render_figure(name, width, height, device=device))  # type: ignore[arg-type]
    sheet = _sheet(width, sum(f.shape[0] for f in figures))
    y = 0
    for f in figures:
        sheet.paste(Image.fromarray(f[..., :3].copy(), "RGB"), (0, y))
        y += f.shape[0]
    return sheet


AO_COLUMNS = ("reference", "GTAO", "SSAO", "GTAO - reference", "SSAO - reference")


def ao_difference(diff: np.ndarray, scale: float = 4.0) -> np.ndarray:
    """A signed difference as RGB bytes: red where brighter (less occluded) than the
    reference, blue where darker, ``scale`` × |difference| (so 0.25 saturates); black 0."""
    d = np.nan_to_num(np.asarray(diff, dtype=np.float64)) * scale
    rgb = np.stack([np.clip(d, 0, 1), np.zeros_like(d), np.clip(-d, 0, 1)], axis=-1)
    return np.round(rgb * 255).astype(np.uint8)


def ao_sheet(rows: Sequence[tuple[str, np.ndarray, np.ndarray, np.ndarray]]) -> Image.Image:
    """Screen-space AO against its ray-cast reference (docs/ambient_occlusion.md): one row
    per scene (its name, then the reference, GTAO and SSAO visibilities, H×W in [0, 1], NaN
    where the reference was not cast), columns AO_COLUMNS; the differences by
    `ao_difference`. Visibility is shown as linear grey (white = open)."""
    h, w = rows[0][1].shape
    sheet = _sheet(LABEL_WIDTH + len(AO_COLUMNS) * w, HEADER + len(rows) * h)
    draw = ImageDraw.Draw(sheet)
    font = label_font(14)
    for k, title in enumerate(AO_COLUMNS):
        draw.text((LABEL_WIDTH + k * w + 6, 10), title, fill=TEXT, font=font)
    for i, (name, ref, gtao, ssao) in enumerate(rows):
        y = HEADER + i * h
        draw.text((8, y + h // 2 - 7), name, fill=TEXT, font=font)
        grey = [np.nan_to_num(a, nan=1.0) for a in (ref, gtao, ssao)]
        cells = [
            np.repeat(np.round(np.clip(g, 0, 1) * 255).astype(np.uint8)[..., None], 3, 2)
            for g in grey
        ]
        cells += [ao_difference(gtao - ref), ao_difference(ssao - ref)]
        for k, cell in enumerate(cells):
            sheet.paste(Image.fromarray(cell, "RGB"), (LABEL_WIDTH + k * w, y))
    return sheet


SHEETS = ("brdf_models", "f0_presets", "assets", "colour")


def write_gallery(
    out_dir: Path,
    size: int = 160,
    device: str | int | None = None,
    sheets: Sequence[str] | None = None,
) -> list[Path]:
    """Render the gallery into ``out_dir`` (created) with ``size``-pixel cells; returns the
    PNG paths. ``sheets``: which of SHEETS (default all: the BRDF models, the F0 presets,
    the glTF assets, the colour figures). ``device`` selects the Vulkan device as
    `Renderer` does."""
    if not (isinstance(size, (int, np.integer)) and 32 <= size <= 1024):
        raise ValueError(f"gallery cell size must be an integer in 32..1024, got {size!r}")
    chosen = list(SHEETS if sheets is None else sheets)
    unknown = [s for s in chosen if s not in SHEETS]
    if unknown or not chosen:
        raise ValueError(f"gallery sheets {unknown or chosen!r}: choose from {', '.join(SHEETS)}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    spheres = {"brdf_models": brdf_sheet, "f0_presets": f0_sheet}
    if any(name in spheres for name in chosen):
        with Renderer(int(size), int(size), device=device) as renderer:
            for name, make in spheres.items():
                if name in chosen:
                    path = out_dir / f"{name}.png"
                    make(renderer, size).save(path)
                    paths.append(path)
    if "assets" in chosen:
        from ..io import gltf_assets

        assets = [p for p in gltf_assets.write_all(out_dir / "assets") if p.suffix == ".glb"]
        big = ASSET_SCALE * int(size)
        with Renderer(big, big, device=device) as renderer:
            path = out_dir / "assets.png"
            assets_sheet(renderer, assets).save(path)
            paths.append(path)
    if "colour" in chosen:
        from ..gpu.device import Device

        with Device(device) as dev:
            path = out_dir / "colour.png"
            colour_sheet(dev, int(size)).save(path)
            paths.append(path)
    return paths
