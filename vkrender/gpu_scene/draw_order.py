"""The order opaque draws are recorded in: the instances of each mesh nearest the eye first.

A CPU rasteriser pays for every fragment that passes the depth test, and lavapipe tests
depth before the fragment shader when the shader neither writes depth nor discards: a
surface drawn behind one already drawn costs only the test. Drawing each mesh's instances
front to back (the spheres of a grid, the repeated props of a level) so shades what is
seen once, where the scene's order (rows drawn far to near, as ``spheres-1080p`` lists
them) shades the hidden parts of the far instances and then the near ones over them.
Different meshes keep the scene's order: their centres say little about which hides which
(the ground's centre lies among the spheres standing on it, which it never hides), and the
scene's author may have put the occluders first.

The order is taken from the eye when the draws are recorded; a camera moved later draws
in that order still, which changes the cost and never the image.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple, Protocol

import numpy as np

# Meshes with more instances than this keep their one instanced draw per group: the
# sort would record that many draws, each a draw call for the driver to set up (1,000
# towers of `occluded_city` sorted cost the forward frame 3 % more CPU time, their walls
# hiding most of them whatever the order).
MAX_SORTED_INSTANCES = 256


class DrawLike(Protocol):
    """What `front_to_back` reads of a `vkrender.gpu_scene.scene_buffers.Draw`."""

    @property
    def instance_count(self) -> int: ...
    @property
    def first_index(self) -> int: ...
    @property
    def vertex_offset(self) -> int: ...
    @property
    def first_instance(self) -> int: ...


class Run(NamedTuple):
    """Instances ``first`` .. ``first + instances - 1`` (instance records) of ``draw``."""

    draw: DrawLike
    first: int
    instances: int


def front_to_back(
    draws: Sequence[DrawLike],
    centres: np.ndarray,
    eye: Sequence[float],
    limit: int = MAX_SORTED_INSTANCES,
) -> list[Run]:
    """``draws`` as runs of consecutive instance records, each mesh's (draws with the same
    first index and vertex offset) in the order its first draw comes, its instances by
    the distance of their ``centres`` ((N, 3), world, by instance record) from ``eye``,
    nearest first; a mesh with more than ``limit`` instances keeps its draws as they are."""
    meshes: dict[tuple[int, int], list[DrawLike]] = {}
    for d in draws:
        meshes.setdefault((d.first_index, d.vertex_offset), []).append(d)
    e = np.asarray(eye, dtype=np.float64)
    runs: list[Run] = []
    for group in meshes.values():
        if sum(d.instance_count for d in group) > limit:
            runs += [Run(d, d.first_instance, d.instance_count) for d in group]
            continue
        pieces = [(d, d.first_instance + j) for d in group for j in range(d.instance_count)]
        records = np.array([k for _, k in pieces])
        distance = np.linalg.norm(centres[records] - e, axis=1)
        for i in np.argsort(distance, kind="stable"):
            d, k = pieces[int(i)]
            last = runs[-1] if runs else None
            if last is not None and last.draw is d and last.first + last.instances == k:
                runs[-1] = Run(d, last.first, last.instances + 1)
            else:
                runs.append(Run(d, k, 1))
    return runs
