"""The public glTF API, ``vkrender.gltf.load(path, animation=N, time=T)``: a re-export of
`vkrender.io.gltf`, where the loader lives."""

from __future__ import annotations

from .io.gltf import (
    DEFAULT_LIGHTS,
    GltfScene,
    Placement,
    check_animation,
    default_camera,
    load,
)

__all__ = ["DEFAULT_LIGHTS", "GltfScene", "Placement", "check_animation", "default_camera", "load"]
