"""KHR_lights_punctual lights and glTF cameras at their nodes (units and conventions in
`vkrender.io.gltf`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..scene.camera import MAX_DEPTH_RATIO, Camera
from ..scene.lights import (
    MAX_RANGE,
    MIN_CONE_GAP_DEG,
    MIN_RANGE,
    DirectionalLight,
    Light,
    PointLight,
    SpotLight,
)
from .gltf_accessors import GltfDocument
from .gltf_materials import _vec3


def read_light(
    doc: GltfDocument, index: Any, world: NDArray[np.float64], light_scale: float
) -> Light:
    """KHR_lights_punctual light ``index`` at a node of world matrix ``world`` (see
    `vkrender.io.gltf` for the units), its L_i × ``light_scale``."""
    lights = ((doc.gltf.extensions or {}).get("KHR_lights_punctual") or {}).get("lights")
    lights = lights or []
    if not isinstance(index, int) or not 0 <= index < len(lights):
        raise doc.fail(f"KHR_lights_punctual light {index} does not exist")
    spec = lights[index]
    what = f"light {index} ({spec.get('name', '')!r})"
    try:
        color = _vec3(spec.get("color", (1.0, 1.0, 1.0)))
        intensity = float(spec.get("intensity", 1.0)) / math.pi * light_scale
        position = _vec3(world[:3, 3])
        axis = world[:3, :3] @ np.array([0.0, 0.0, -1.0])
        direction = _vec3(axis / np.linalg.norm(axis))
        kind = spec.get("type")
        bound = spec.get("range")
        reach = None if bound is None else min(max(float(bound), MIN_RANGE), MAX_RANGE)
        if kind == "directional":
            return DirectionalLight(direction, color, intensity)
        if kind == "point":
            return PointLight(position, color, intensity, range=reach)
        if kind == "spot":
            cone = spec.get("spot") or {}
            outer = math.degrees(float(cone.get("outerConeAngle", math.pi / 4)))
            inner = math.degrees(float(cone.get("innerConeAngle", 0.0)))
            outer = min(max(outer, MIN_CONE_GAP_DEG), 90.0)
            inner = min(max(inner, 0.0), outer - MIN_CONE_GAP_DEG)
            return SpotLight(position, direction, color, intensity, inner, outer, range=reach)
    except (TypeError, ValueError) as exc:
        raise doc.fail(f"{what}: {exc}") from None
    raise doc.fail(f"{what}: type {kind!r} is not point, spot or directional")


def read_camera(
    doc: GltfDocument, index: Any, world: NDArray[np.float64], far_hint: float
) -> Camera:
    """glTF camera ``index`` at a node of world matrix ``world``; ``far_hint``: the far
    plane of an infinite perspective camera."""
    cams = doc.gltf.cameras or []
    if not isinstance(index, int) or not 0 <= index < len(cams):
        raise doc.fail(f"camera {index} does not exist ({len(cams)} cameras)")
    cam = cams[index]
    what = f"camera {index} ({cam.name or ''!r})"
    eye = world[:3, 3]
    forward = world[:3, :3] @ np.array([0.0, 0.0, -1.0])
    up = world[:3, :3] @ np.array([0.0, 1.0, 0.0])
    target = eye + forward / np.linalg.norm(forward)
    try:
        if cam.type == "orthographic" and cam.orthographic is not None:
            o = cam.orthographic
            return Camera(
                eye, target, up, near=float(o.znear), far=float(o.zfar),
                ortho_height=2.0 * float(o.ymag),
            )  # fmt: skip
        if cam.type == "perspective" and cam.perspective is not None:
            p = cam.perspective
            near = float(p.znear)
            far = float(p.zfar) if p.zfar is not None else max(far_hint, 2.0 * near)
            far = min(far, near * MAX_DEPTH_RATIO)
            return Camera(eye, target, up, math.degrees(float(p.yfov)), near, far)
    except (TypeError, ValueError) as exc:
        raise doc.fail(f"{what}: {exc}") from None
    raise doc.fail(f"{what}: type {cam.type!r} without its perspective/orthographic block")
