"""Planar mirrors (the lecture's stencil use): the mirror's plane and the reflection about it.

A mirror is an instance whose material is `Material.mirror`: its mesh, placed by its
transform, must lie in one plane n·x + d = 0 (|n| = 1, n its front: the side its normals
face). The reflection about that plane is the affine map

    R(x) = x - 2 (n·x + d) n,   as a 4×4 matrix  [[I - 2 n nᵀ, -2 d n], [0, 1]],

its own inverse, determinant -1. The reflected view of a camera with view matrix V is V R:
it sees the world as the mirror shows it, from the eye R(e), with the triangles' winding
reversed. `vkrender.techniques.mirror` draws it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .scene import Scene

PLANAR_TOLERANCE = 1e-5
"""Largest distance from the mirror's plane, relative to the mesh's extent, of a vertex."""


@dataclass(frozen=True)
class MirrorPlane:
    """The one mirror of a scene: its instance's index, plane (n, d) and tint."""

    instance: int
    normal: tuple[float, float, float]
    offset: float
    tint: tuple[float, float, float]

    @property
    def plane(self) -> NDArray[np.float64]:
        """(n_x, n_y, n_z, d): n·x + d >= 0 in front of the mirror."""
        return np.array([*self.normal, self.offset])

    def reflection(self) -> NDArray[np.float64]:
        """The 4×4 reflection about the plane (its own inverse)."""
        return reflection_matrix(np.asarray(self.normal), self.offset)


def reflection_matrix(normal: NDArray[np.float64], offset: float) -> NDArray[np.float64]:
    """x ↦ x - 2 (n·x + d) n for the unit normal n and offset d."""
    n = np.asarray(normal, dtype=np.float64)
    m = np.eye(4)
    m[:3, :3] -= 2.0 * np.outer(n, n)
    m[:3, 3] = -2.0 * offset * n
    return m


def mirror_plane(scene: Scene) -> MirrorPlane | None:
    """The scene's mirror, or None. ValueError, before any GPU work, for more than one
    mirror or a mirror whose mesh is not planar (or whose normals disagree with its plane)."""
    found = [k for k, inst in enumerate(scene.instances) if inst.material.is_mirror]
    if not found:
        return None
    if len(found) > 1:
        raise ValueError(
            f"a scene may hold one mirror (one reflection level); instances {found} are "
            "mirrors: give the others an ordinary Material"
        )
    k = found[0]
    inst = scene.instances[k]
    m = np.asarray(inst.transform, dtype=np.float64)
    p = inst.mesh.positions.astype(np.float64) @ m[:3, :3].T + m[:3, 3]
    centre = p.mean(axis=0)
    extent = float(np.ptp(p, axis=0).max())
    _, sigma, vt = np.linalg.svd(p - centre)
    n = vt[2]
    spread = float(np.abs((p - centre) @ n).max())
    what = f"mirror (instance {k}, mesh {inst.mesh.name!r})"
    if extent <= 0.0 or sigma[1] <= PLANAR_TOLERANCE * extent:
        raise ValueError(f"{what} has no area: a mirror is a planar surface")
    if spread > PLANAR_TOLERANCE * extent:
        raise ValueError(
            f"{what} is not planar: a vertex lies {spread:.3g} from the best plane "
            f"(tolerance {PLANAR_TOLERANCE:g} of its size {extent:.3g}); use a flat mesh"
        )
    normals = inst.mesh.normals.astype(np.float64) @ np.linalg.inv(m[:3, :3])
    facing = normals @ n
    if np.all(facing < 0):
        n = -n
        facing = -facing
    if not np.all(facing > 0):
        raise ValueError(f"{what}: its normals do not all face one side of its plane")
    tint = inst.material.mirror_tint
    assert tint is not None
    return MirrorPlane(k, (float(n[0]), float(n[1]), float(n[2])), float(-n @ centre), tint)
