"""glTF animations and the node hierarchy they move: `read_animations` turns the
document's animations into `vkrender.scene.animation.Animation`s (accessors checked, every
problem a `SceneFileError` naming the file and the animation), `Rig` holds every placed
node's rest TRS and computes world matrices under an animation's values."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import SceneFileError
from ..scene.animation import INTERPOLATIONS, PATHS, Animation, Channel, Sampler
from ..scene.geometry import Mesh
from ..scene.materials import Material
from ..scene.scene import Instance
from .gltf_accessors import GltfDocument

COLLAPSED_SCALE = 1e-4
"""A node its animation scales to zero is drawn at this scale (below a pixel), since an
instance needs an invertible transform."""


def read_animations(doc: GltfDocument) -> list[Animation]:
    """Every animation of the document, its samplers read and checked."""
    return [_animation(doc, i, a) for i, a in enumerate(doc.gltf.animations or [])]


def _animation(doc: GltfDocument, index: int, ga: Any) -> Animation:
    name = ga.name or f"animation {index}"
    what = f"animation {index} ({name!r})"
    nodes = doc.gltf.nodes or []
    samplers = ga.samplers or []
    made: dict[tuple[int, bool], Sampler] = {}
    channels = []
    for c, ch in enumerate(ga.channels or []):
        target = ch.target
        if target is None or target.path not in PATHS:
            path = None if target is None else target.path
            if path == "pointer":
                doc.note(f"{what} channel {c}: KHR_animation_pointer targets are not read")
                continue
            raise doc.fail(f"{what} channel {c}: target path {path!r} is not one of {PATHS}")
        if target.node is None:
            continue  # glTF: a channel without a node is ignored (an extension's)
        if not isinstance(target.node, int) or not 0 <= target.node < len(nodes):
            raise doc.fail(f"{what} channel {c}: node {target.node} does not exist")
        s = ch.sampler
        if not isinstance(s, int) or not 0 <= s < len(samplers):
            raise doc.fail(f"{what} channel {c}: sampler {s} does not exist")
        rotation = target.path == "rotation"
        if (s, rotation) not in made:
            made[(s, rotation)] = _sampler(doc, samplers[s], rotation, f"{what} sampler {s}")
        sampler = made[(s, rotation)]
        width = sampler.values.shape[-1]
        if target.path in ("translation", "scale") and width != 3:
            raise doc.fail(f"{what} channel {c}: {target.path} needs VEC3 values")
        channels.append(Channel(target.node, target.path, sampler))
    return Animation(name, tuple(channels))


def _sampler(doc: GltfDocument, gs: Any, rotation: bool, what: str) -> Sampler:
    interpolation = gs.interpolation or "LINEAR"
    if interpolation not in INTERPOLATIONS:
        raise doc.fail(f"{what}: interpolation {interpolation!r} is not one of {INTERPOLATIONS}")
    times = doc.accessor(gs.input)
    if times.shape[1] != 1 or times.dtype.kind != "f":
        raise doc.fail(f"{what}: input (keyframe times) must be float SCALAR")
    values = doc.accessor(gs.output)
    if values.dtype.kind != "f":
        raise doc.fail(f"{what}: output must be float or normalised integers")
    k = times.shape[0]
    per_key = 3 * k if interpolation == "CUBICSPLINE" else k
    if values.size % per_key:
        raise doc.fail(f"{what}: {values.size} output numbers do not divide into {k} keyframes")
    width = values.size // per_key
    flat = values.reshape(-1)
    shaped = flat.reshape(k, 3, width) if interpolation == "CUBICSPLINE" else flat.reshape(k, width)
    try:
        return Sampler(times[:, 0], shaped, interpolation, rotation)
    except ValueError as exc:
        raise doc.fail(f"{what}: {exc}") from None


@dataclass
class RigNode:
    """One placement of a node: its glTF index, the placement of its parent (-1: a root)
    and its rest local transform (TRS, or a fixed matrix, which glTF never animates)."""

    node: int
    parent: int
    translation: NDArray[np.float64]
    rotation: NDArray[np.float64]
    scale: NDArray[np.float64]
    matrix: NDArray[np.float64] | None = None


class Rig:
    """The scene's placed nodes, parents first: world matrices at rest or under an
    animation's values (`Animation.evaluate`)."""

    def __init__(self, nodes: list[RigNode]) -> None:
        self.nodes = nodes

    def worlds(
        self, values: dict[tuple[int, str], NDArray[np.float64]] | None = None
    ) -> list[NDArray[np.float64]]:
        """Each placement's world matrix (parent × local), ``values`` replacing the rest
        translation, rotation and scale of the nodes they name."""
        values = values or {}
        out: list[NDArray[np.float64]] = []
        for rn in self.nodes:
            local = rn.matrix
            if local is None:
                t = values.get((rn.node, "translation"), rn.translation)
                r = values.get((rn.node, "rotation"), rn.rotation)
                s = values.get((rn.node, "scale"), rn.scale)
                local = trs_matrix(t, r, s)
            out.append(local if rn.parent < 0 else out[rn.parent] @ local)
        return out


def trs_matrix(t: Any, r: Any, s: Any) -> NDArray[np.float64]:
    """T × R × S of a translation, a quaternion ``(x, y, z, w)`` (normalised here) and a
    scale."""
    m = quaternion_matrix(r)
    m[:3, :3] = m[:3, :3] * np.asarray(s, dtype=np.float64)[None, :]
    m[:3, 3] = np.asarray(t, dtype=np.float64)
    return m


def quaternion_matrix(q: Any) -> NDArray[np.float64]:
    """The 4×4 rotation of the quaternion ``(x, y, z, w)`` (glTF's order), normalised."""
    x, y, z, w = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    m = np.eye(4)
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    return m


def drawable(world: NDArray[np.float64]) -> NDArray[np.float64]:
    """``world``, or where it is singular (a node scaled to zero) its origin at
    `COLLAPSED_SCALE`: an instance's transform must be invertible."""
    if abs(np.linalg.det(world[:3, :3])) >= 1e-12:
        return world
    out = np.diag([COLLAPSED_SCALE, COLLAPSED_SCALE, COLLAPSED_SCALE, 1.0])
    out[:3, 3] = world[:3, 3]
    return out


def check_time(path: Path, time: Any) -> float:
    """A pose time in seconds: a finite number, else `SceneFileError` naming ``path``."""
    if isinstance(time, bool) or not isinstance(time, (int, float)) or not math.isfinite(time):
        raise SceneFileError(
            path, f"animation time must be a finite number of seconds, got {time!r}"
        )
    return float(time)


@dataclass(frozen=True)
class Skin:
    """A glTF skin: its joints (node indices) and their inverse bind matrices (J, 4, 4)."""

    joints: tuple[int, ...]
    inverse_binds: NDArray[np.float64]


def read_skins(doc: GltfDocument) -> list[Skin]:
    """Every skin of the document, its joints and inverse bind matrices checked."""
    nodes = doc.gltf.nodes or []
    out = []
    for i, gs in enumerate(doc.gltf.skins or []):
        what = f"skin {i} ({gs.name or ''!r})"
        joints = list(gs.joints or [])
        if not joints:
            raise doc.fail(f"{what} has no joints")
        for j in joints:
            if not isinstance(j, int) or not 0 <= j < len(nodes):
                raise doc.fail(f"{what}: joint node {j} does not exist")
        doc.charge(len(joints) * 16 * 8, what)
        if gs.inverseBindMatrices is None:
            binds = np.tile(np.eye(4), (len(joints), 1, 1))
        else:
            m = doc.accessor(gs.inverseBindMatrices)
            if m.shape != (len(joints), 16) or m.dtype.kind != "f":
                raise doc.fail(
                    f"{what}: inverseBindMatrices must be {len(joints)} float MAT4, "
                    f"got {m.shape[0]} × {m.shape[1]}"
                )
            binds = m.reshape(-1, 4, 4).transpose(0, 2, 1)  # column-major
        out.append(Skin(tuple(joints), binds))
    return out


@dataclass(frozen=True)
class Placement:
    """One instance the file draws: the rig placement of its node (glTF index ``node``),
    its mesh and material; ``skin``: the node's skin; ``rest_weights``: its morph weights
    when no animation sets them (the node's ``weights``, else the mesh's, else zeros)."""

    rig_index: int
    mesh: Mesh
    material: Material
    node: int = -1
    skin: int | None = None
    rest_weights: NDArray[np.float64] | None = None
    name: str = ""  # the node's, for `Scene.index` and masks


def posed_instances(
    rig: Rig,
    placements: list[Placement],
    skins: list[Skin],
    values: dict[tuple[int, str], NDArray[np.float64]],
) -> list[Instance]:
    """The instances of ``placements`` under an animation's ``values``: node transforms,
    and in each deformed mesh's `Deformation` the morph weights and joint matrices (a
    skinned instance's transform is the identity: its joints place it)."""
    worlds = rig.worlds(values)
    world_of: dict[int, NDArray[np.float64]] = {}
    for rn, world in zip(rig.nodes, worlds, strict=True):
        world_of.setdefault(rn.node, world)
    out = []
    for p in placements:
        d = p.mesh.deformation
        if d is not None and d.target_count and p.rest_weights is not None:
            d.set_weights(values.get((p.node, "weights"), p.rest_weights))
        transform = drawable(worlds[p.rig_index])
        if p.skin is not None and d is not None:
            skin = skins[p.skin]
            d.joint_matrices = np.stack(
                [world_of[j] @ ibm for j, ibm in zip(skin.joints, skin.inverse_binds, strict=True)]
            )
            transform = np.eye(4)
        out.append(Instance(p.mesh, p.material, transform, name=p.name))
    return out


# Limits on what a file's numbers make the loader allocate, checked before it does: a
# 400-byte file may declare a 24 GiB accessor (gltf_accessors) or a hierarchy of 2^40 paths.
MAX_NODE_PLACEMENTS = 1 << 17  # nodes placed while walking the hierarchy: 131072 instances


def placement_count(nodes: list[Any], roots: list[Any]) -> int:
    """How many nodes walking the hierarchy from ``roots`` places (a node reached along
    several paths counts once per path), counted per node from its children's counts
    without walking the paths, and capped just past `MAX_NODE_PLACEMENTS`. Malformed
    children and cycles count 1 here: the walk reports them."""
    cap = MAX_NODE_PLACEMENTS + 1
    counts: dict[int, int] = {}
    for root in roots:
        stack: list[tuple[Any, bool]] = [(root, False)]
        visiting: set[int] = set()
        while stack:
            i, done = stack.pop()
            if not isinstance(i, int) or not 0 <= i < len(nodes) or nodes[i] is None:
                continue
            if done:
                visiting.discard(i)
                kids = [c for c in (nodes[i].children or []) if isinstance(c, int)]
                counts[i] = min(cap, 1 + sum(counts.get(c, 1) for c in kids))
                continue
            if i in counts or i in visiting:
                continue
            visiting.add(i)
            stack.append((i, True))
            stack.extend((c, False) for c in nodes[i].children or [])
    return min(cap, sum(counts.get(r, 1) if isinstance(r, int) else 1 for r in roots))


def check_weight_channels(
    doc: GltfDocument, animations: list[Animation], placements: list[Placement]
) -> None:
    """Every ``weights`` channel has as many values a keyframe as its node's mesh has
    morph targets."""
    targets = {p.node: len(p.rest_weights) for p in placements if p.rest_weights is not None}
    for a, anim in enumerate(animations):
        for c in anim.channels:
            if c.path != "weights":
                continue
            want = targets.get(c.node)
            have = c.sampler.values.shape[-1]
            if want is None:
                doc.note(f"animation {a}: weights of node {c.node}, which has no morph targets")
            elif have != want:
                raise doc.fail(
                    f"animation {a} ({anim.name!r}): the weights channel of node {c.node} has "
                    f"{have} values a keyframe, its mesh {want} morph targets"
                )
