"""The real-scene benchmark's sample models, written here (nothing is downloaded).

Two stand-ins for the Khronos sample models that headless glTF users render most, made to
the same shape so that every library pays for what it pays for there:

* ``helmet`` (DamagedHelmet): one mesh, one node, one metallic-roughness material with the
  five 2048² PNG maps DamagedHelmet has (baseColor in sRGB, metallicRoughness, normal,
  occlusion, emissive), about 46,000 triangles (a displaced, UV-mapped, flattened sphere
  with a visor band), no tangents (as DamagedHelmet has none).
* ``engine`` (2CylinderEngine): 277 nodes in a hierarchy (12 groups of 22 parts under
  transformed parents), 96 distinct parts (cylinders, boxes, tori of several sizes and
  tessellations) in 332 glTF meshes (a part with each material it wears, the parts'
  accessors shared, some meshes used by several nodes) and 12 plain materials (factors
  only, no maps): 119,568 triangles.

Both are standard glTF 2.0 (``.gltf`` + ``.bin`` + PNG files beside it, written by
`vkrender.io.gltf_writer.GltfWriter`), deterministic for a seed, with no cameras and no
lights: each benchmark program places the same orbit camera and the same two directional
lights. `write_models(folder)` writes both and a ``models.json`` manifest (file, counts,
world bounds); a folder already holding this version's manifest is reused as it is.
``python -m vkrender.benchmarks.sample_models DIR`` writes them from the command line.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..io.gltf_writer import GltfWriter
from ..scene.geometry import Mesh, cube, uv_sphere, vertex_normals

VERSION = 1  # bump when the models change, so cached folders are rewritten
MANIFEST = "models.json"
MODELS = ("helmet", "engine")
TEXTURE_SIZE = 2048
HELMET_SEGMENTS, HELMET_RINGS = 192, 121  # 2 * 192 * 120 = 46,080 triangles
ENGINE_GROUPS, ENGINE_PARTS = 12, 22  # 12 groups of 22 parts: 12 + 264 + 1 nodes
SEED = 32


def write_models(folder: str | Path, seed: int = SEED) -> dict[str, Any]:
    """Write both models into ``folder`` (made if missing) and return the manifest:
    ``{"version", "seed", "models": {name: {"file", "triangles", "nodes", "meshes",
    "materials", "textures", "bounds"}}}``; reuse the folder if its manifest matches."""
    root = Path(folder)
    manifest_path = root / MANIFEST
    if manifest_path.is_file():
        manifest: dict[str, Any] = json.loads(manifest_path.read_text())
        if manifest.get("version") == VERSION and manifest.get("seed") == seed:
            if all((root / m["file"]).is_file() for m in manifest["models"].values()):
                return manifest
    root.mkdir(parents=True, exist_ok=True)
    models = {
        "helmet": write_helmet(root / "helmet" / "helmet.gltf", seed),
        "engine": write_engine(root / "engine" / "engine.gltf", seed),
    }
    for info in models.values():
        info["file"] = str(Path(info.pop("path")).relative_to(root))
    manifest = {"version": VERSION, "seed": seed, "models": models}
    manifest_path.write_text(json.dumps(manifest, indent=1))
    return manifest


def helmet_mesh(seed: int = SEED) -> Mesh:
    """The helmet's shell: a sphere squashed into a helmet's proportions, its radius
    displaced by a few seeded low-frequency ripples and a raised visor band in front."""
    rng = np.random.default_rng(seed)
    sphere = uv_sphere(1.0, HELMET_SEGMENTS, HELMET_RINGS, name="helmet")
    d = sphere.positions.astype(np.float64)
    theta = np.arccos(np.clip(d[:, 1], -1.0, 1.0))
    phi = np.arctan2(-d[:, 2], d[:, 0])
    radius = np.ones(len(d))
    for _ in range(6):
        k, m, a, p = rng.integers(2, 7), rng.integers(1, 6), rng.uniform(0.01, 0.03), rng.random()
        radius += a * np.sin(k * theta + 2 * np.pi * p) * np.cos(m * phi)
    front = np.clip(np.cos(phi + np.pi / 2), 0.0, None)  # +Z is the front
    visor = np.exp(-(((theta - 1.45) / 0.25) ** 2)) * front**4
    radius += 0.08 * visor
    points = d * radius[:, None] * np.array([0.85, 0.95, 1.0])
    points[:, 1] = np.where(points[:, 1] < -0.55, -0.55 + 0.3 * (points[:, 1] + 0.55), points[:, 1])
    return Mesh(
        positions=points.astype(np.float32),
        normals=vertex_normals(points, sphere.indices),
        uvs=sphere.uvs,
        indices=sphere.indices,
        name="helmet",
    )


def helmet_maps(seed: int = SEED, size: int = TEXTURE_SIZE) -> dict[str, NDArray[np.uint8]]:
    """The five maps, (size, size, 3) uint8 each, row 0 = the image's top: panels of seeded
    colours, roughness and metalness with grooves between them (the normal and occlusion
    maps follow the grooves) and a few glowing panels in the emissive map."""
    rng = np.random.default_rng(seed + 1)
    panels = 16
    cells = size // panels
    y, x = np.mgrid[0:size, 0:size]
    cell = (y // cells) * panels + (x // cells)
    fx, fy = (x % cells) / cells, (y % cells) / cells
    edge = np.minimum(np.minimum(fx, 1 - fx), np.minimum(fy, 1 - fy))
    groove = np.clip(1.0 - edge / 0.06, 0.0, 1.0)  # 1 on the seam, 0 inside a panel
    colours = rng.uniform(40, 220, (panels * panels, 3))
    grain = 0.9 + 0.1 * np.sin(x * 0.37 + np.sin(y * 0.05) * 3.0)
    base = colours[cell] * (1.0 - 0.6 * groove)[..., None] * grain[..., None]
    metal = rng.random(panels * panels) < 0.5
    rough = rng.uniform(0.2, 0.9, panels * panels)
    mr = np.zeros((size, size, 3))
    mr[..., 1] = 255 * np.clip(rough[cell] + 0.3 * groove, 0, 1)
    mr[..., 2] = 255 * metal[cell]
    height = 1.0 - groove
    gy, gx = np.gradient(height)
    n = np.stack([-gx * 6.0, gy * 6.0, np.ones_like(height)], axis=-1)  # +Y up in the map
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    occlusion = np.repeat((255 * (1.0 - 0.7 * groove))[..., None], 3, axis=-1)
    glow = rng.random(panels * panels) < 0.06
    emissive = np.zeros((size, size, 3))
    emissive[glow[cell]] = (255, 150, 40)
    emissive *= (1.0 - groove)[..., None]
    maps = {
        "baseColor": base,
        "metallicRoughness": mr,
        "normal": 255 * (0.5 * n + 0.5),
        "occlusion": occlusion,
        "emissive": emissive,
    }
    return {k: np.clip(np.rint(v), 0, 255).astype(np.uint8) for k, v in maps.items()}


def write_helmet(path: Path, seed: int = SEED) -> dict[str, Any]:
    """Write the helmet model to ``path`` (a ``.gltf``); return its counts and bounds."""
    path.parent.mkdir(parents=True, exist_ok=True)
    w = GltfWriter()
    mesh = helmet_mesh(seed)
    tex = {
        name: w.texture(w.image_png(pixels, f"helmet_{name}.png"), _TRILINEAR_REPEAT)
        for name, pixels in helmet_maps(seed).items()
    }
    pbr = w.lib.PbrMetallicRoughness(
        baseColorTexture=w.lib.TextureInfo(index=tex["baseColor"]),
        metallicRoughnessTexture=w.lib.TextureInfo(index=tex["metallicRoughness"]),
    )
    material = w.material(
        name="helmet",
        pbrMetallicRoughness=pbr,
        normalTexture=w.lib.NormalMaterialTexture(index=tex["normal"]),
        occlusionTexture=w.lib.OcclusionTextureInfo(index=tex["occlusion"]),
        emissiveTexture=w.lib.TextureInfo(index=tex["emissive"]),
        emissiveFactor=[1.0, 1.0, 1.0],
    )
    w.node(mesh=w.mesh(mesh, material), name="helmet")
    w.save(path)
    lo, hi = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
    return {
        "path": str(path),
        "triangles": mesh.triangle_count,
        "nodes": 1,
        "meshes": 1,
        "materials": 1,
        "textures": len(tex),
        "bounds": [lo.tolist(), hi.tolist()],
    }


def cylinder(radius: float, height: float, segments: int, name: str) -> Mesh:
    """A closed cylinder along +Y centred on the origin: smooth sides, flat caps (their own
    vertices), ``4 * segments`` counter-clockwise triangles."""
    phi = 2 * np.pi * np.arange(segments + 1) / segments
    ring = np.stack([np.cos(phi), np.zeros_like(phi), -np.sin(phi)], axis=-1)
    half = np.array([0.0, height / 2, 0.0])
    side = np.concatenate([radius * ring - half, radius * ring + half])
    s = segments + 1
    j = np.arange(segments)
    side_idx = np.concatenate(
        [np.stack([j, j + 1, j + s + 1], -1), np.stack([j, j + s + 1, j + s], -1)]
    )
    parts = [(side, np.concatenate([ring, ring]), side_idx)]
    for sign in (1.0, -1.0):
        cap = np.concatenate([[sign * half], radius * ring + sign * half])
        fan = np.stack([np.zeros_like(j), j + 1, j + 2], -1)
        fan = fan if sign > 0 else fan[:, [0, 2, 1]]
        parts.append((cap, np.tile([0.0, sign, 0.0], (len(cap), 1)), fan))
    return _joined(parts, name)


def torus(major: float, minor: float, segments: int, sides: int, name: str) -> Mesh:
    """A torus about +Y: ``2 * segments * sides`` counter-clockwise triangles."""
    u = 2 * np.pi * np.arange(segments + 1) / segments
    v = 2 * np.pi * np.arange(sides + 1) / sides
    uu, vv = np.meshgrid(u, v, indexing="ij")
    centre = np.stack([np.cos(uu), np.zeros_like(uu), -np.sin(uu)], -1)
    normal = centre * np.cos(vv)[..., None] + np.array([0.0, 1.0, 0.0]) * np.sin(vv)[..., None]
    points = major * centre + minor * normal
    a = np.arange(segments)[:, None] * (sides + 1) + np.arange(sides)[None, :]
    b, c, d = a + sides + 1, a + sides + 2, a + 1
    idx = np.concatenate([np.stack([a, b, c], -1), np.stack([a, c, d], -1)]).reshape(-1, 3)
    return _joined([(points.reshape(-1, 3), normal.reshape(-1, 3), idx)], name)


def _joined(parts: list[tuple[Any, Any, Any]], name: str) -> Mesh:
    positions, normals, indices, base = [], [], [], 0
    for p, n, i in parts:
        positions.append(p)
        normals.append(n)
        indices.append(np.asarray(i) + base)
        base += len(p)
    points = np.concatenate(positions)
    uv = np.stack([np.arctan2(points[:, 2], points[:, 0]) / (2 * np.pi) + 0.5, points[:, 1]], -1)
    return Mesh(
        positions=points.astype(np.float32),
        normals=np.concatenate(normals).astype(np.float32),
        uvs=uv.astype(np.float32),
        indices=np.concatenate(indices).astype(np.uint32),
        name=name,
    )


def engine_meshes(seed: int = SEED) -> list[Mesh]:
    """The engine's distinct parts: seeded cylinders, tori and boxes."""
    rng = np.random.default_rng(seed + 2)
    meshes: list[Mesh] = []
    for k in range(96):
        kind = k % 3
        if kind == 0:
            r, h, seg = rng.uniform(0.05, 0.3), rng.uniform(0.1, 1.2), int(rng.integers(24, 96))
            meshes.append(cylinder(r, h, seg, f"cylinder{k}"))
        elif kind == 1:
            major, seg = rng.uniform(0.1, 0.35), int(rng.integers(24, 64))
            meshes.append(torus(major, major * rng.uniform(0.1, 0.3), seg, 12, f"torus{k}"))
        else:
            meshes.append(cube(1.0, name=f"box{k}"))
    return meshes


def write_engine(path: Path, seed: int = SEED) -> dict[str, Any]:
    """Write the engine model to ``path`` (a ``.gltf``); return its counts and bounds."""
    path.parent.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed + 3)
    w = GltfWriter()
    meshes = engine_meshes(seed)
    mesh_ids = [w.mesh(m) for m in meshes]
    materials = []
    for k in range(12):
        pbr = w.lib.PbrMetallicRoughness(
            baseColorFactor=[*rng.uniform(0.2, 0.9, 3).round(3).tolist(), 1.0],
            metallicFactor=float(k % 2),
            roughnessFactor=round(float(rng.uniform(0.3, 0.8)), 3),
        )
        materials.append(w.material(name=f"paint{k}", pbrMetallicRoughness=pbr))
    # One glTF mesh per (mesh, material) pair used: glTF binds the material in the mesh.
    pairs: dict[tuple[int, int], int] = {}
    groups, triangles, points = [], 0, []
    for g in range(ENGINE_GROUPS):
        children: list[int] = []
        for _ in range(ENGINE_PARTS):
            m, mat = int(rng.integers(len(meshes))), int(rng.integers(len(materials)))
            if (m, mat) not in pairs:
                pairs[(m, mat)] = _mesh_with_material(w, mesh_ids[m], materials[mat])
            t = rng.uniform(-0.6, 0.6, 3)
            # Cylinders and tori scaled uniformly, boxes into plates and bars.
            s = rng.uniform(0.05, 0.4, 3) if m % 3 == 2 else np.full(3, rng.uniform(0.3, 1.0))
            q = _quaternion(rng.normal(size=3), rng.uniform(0, math.pi))
            children.append(
                w.node(
                    root=False,
                    mesh=pairs[(m, mat)],
                    translation=t.tolist(),
                    rotation=q,
                    scale=list(map(float, s)),
                    name=f"part{g}_{len(children)}",
                )
            )
            triangles += meshes[m].triangle_count
            points.append(_placed(meshes[m], g, t, q, s))
        groups.append(w.node(root=False, children=children, translation=_group_offset(g)))
    w.node(children=groups, name="engine")
    w.save(path)
    every = np.concatenate(points)
    return {
        "path": str(path),
        "triangles": triangles,
        "nodes": 1 + len(groups) + ENGINE_GROUPS * ENGINE_PARTS,
        "meshes": len(w.gltf.meshes),
        "materials": len(materials),
        "textures": 0,
        "bounds": [every.min(axis=0).tolist(), every.max(axis=0).tolist()],
    }


def _mesh_with_material(w: GltfWriter, mesh: int, material: int) -> int:
    """A glTF mesh sharing ``mesh``'s accessors with ``material`` bound."""
    prim = w.gltf.meshes[mesh].primitives[0]
    new = w.lib.Primitive(attributes=prim.attributes, indices=prim.indices, material=material)
    w.gltf.meshes.append(w.lib.Mesh(primitives=[new], name=f"{w.gltf.meshes[mesh].name}"))
    return len(w.gltf.meshes) - 1


def _group_offset(g: int) -> list[float]:
    """Groups along X in two rows, as an engine's cylinders and its accessories sit."""
    return [1.3 * (g % 6) - 3.25, 0.0, 1.6 * (g // 6) - 0.8]


def _quaternion(axis: Any, angle: float) -> list[float]:
    a = np.asarray(axis, dtype=np.float64)
    a /= np.linalg.norm(a)
    x, y, z = a * math.sin(angle / 2)
    return [float(x), float(y), float(z), math.cos(angle / 2)]


def _placed(mesh: Mesh, g: int, t: Any, q: list[float], s: Any) -> NDArray[np.float64]:
    """The mesh's vertices where the node puts them in the world (for the bounds)."""
    x, y, z, w = q
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    local = (mesh.positions.astype(np.float64) * np.asarray(s, dtype=np.float64)) @ r.T + t
    return local + np.asarray(_group_offset(g))


_TRILINEAR_REPEAT = {"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497}


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m vkrender.benchmarks.sample_models DIR", file=sys.stderr)
        return 2
    manifest = write_models(args[0])
    for name, info in manifest["models"].items():
        print(f"{name}: {info['file']} ({info['triangles']} triangles, {info['nodes']} nodes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
