"""Reference implementation of the lecture's lighting model (Lambert + Schlick + normalised
Blinn-Phong).

All functions work in float64 and broadcast over any leading shape ``(...)``; vectors are
``(..., 3)``. Light intensities follow the lecture convention L_i = pi * L_o of an ideal white
diffuse surface, so the outgoing radiance is

    L = k_d * ambient + sum_i (k_d / pi + k_n F (n.h_i)^s) * max(n.l_i, 0) * pi * L_i *
        att_i * spot_i.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Vec3 = Sequence[float] | NDArray[np.float64]


@dataclass(frozen=True)
class PointLight:
    """Point light at ``position`` with RGB ``radiance``; att = 1/d^2, or
    clip(1-(d/r)^4, 0, 1)^2 / d^2 with a range r."""

    position: Vec3
    radiance: Vec3
    range: float | None = None


@dataclass(frozen=True)
class SpotLight:
    """Spot light at ``position`` shining along ``direction``; spot = t^2,
    t = clip((cos - cos_outer)/(cos_inner - cos_outer), 0, 1)."""

    position: Vec3
    direction: Vec3
    radiance: Vec3
    cos_inner: float
    cos_outer: float
    range: float | None = None


@dataclass(frozen=True)
class DirectionalLight:
    """Directional light whose light travels along ``direction``; l = -normalize(direction),
    att = spot = 1."""

    direction: Vec3
    radiance: Vec3


Light = PointLight | SpotLight | DirectionalLight


def normalize(v: ArrayLike) -> NDArray[np.float64]:
    """v / |v| along the last axis (zero vectors stay zero)."""
    v = np.asarray(v, dtype=np.float64)
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, length, out=np.zeros_like(v), where=length > 0.0)


def _dot(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Dot product along the last axis."""
    return np.sum(a * b, axis=-1)


def lambert(kd: ArrayLike) -> NDArray[np.float64]:
    """Lambertian BRDF f_d = k_d / pi."""
    return np.asarray(kd, dtype=np.float64) / np.pi


def schlick(f0: ArrayLike, cos: ArrayLike) -> NDArray[np.float64]:
    """Schlick Fresnel F = F0 + (1 - F0)(1 - cos)^5 with cos clamped to [0, 1] first."""
    f0 = np.asarray(f0, dtype=np.float64)
    c = np.clip(np.asarray(cos, dtype=np.float64), 0.0, 1.0)
    return f0 + (1.0 - f0) * (1.0 - c) ** 5


def kn_blinn_phong(s: ArrayLike) -> NDArray[np.float64]:
    """Blinn-Phong normalisation k_n = (s + 2)(s + 4) / (8 pi (2^(-s/2) + s))."""
    s = np.asarray(s, dtype=np.float64)
    return (s + 2.0) * (s + 4.0) / (8.0 * np.pi * (np.power(2.0, -s / 2.0) + s))


def distance_attenuation(d: ArrayLike, light_range: float | None = None) -> NDArray[np.float64]:
    """att = 1 / d^2, or clip(1 - (d/r)^4, 0, 1)^2 / d^2 when a range r is given."""
    d = np.asarray(d, dtype=np.float64)
    att = 1.0 / (d * d)
    if light_range is not None:
        att = att * np.clip(1.0 - (d / float(light_range)) ** 4, 0.0, 1.0) ** 2
    return att


def spot_factor(
    l: ArrayLike, direction: Vec3, cos_inner: float, cos_outer: float
) -> NDArray[np.float64]:
    """spot = t^2 with
    t = clip((dot(-l, normalize(dir)) - cos_outer) / (cos_inner - cos_outer), 0, 1)."""
    axis = normalize(np.asarray(direction, dtype=np.float64))
    cos_angle = _dot(-np.asarray(l, dtype=np.float64), axis)
    t = np.clip((cos_angle - cos_outer) / (cos_inner - cos_outer), 0.0, 1.0)
    return t * t


def light_terms(
    light: Light, x: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Return (l, att, spot) of ``light`` at points x: unit direction towards the light and the
    scalar factors."""
    x = np.asarray(x, dtype=np.float64)
    shape = x.shape[:-1]
    if isinstance(light, DirectionalLight):
        l = np.broadcast_to(-normalize(np.asarray(light.direction, dtype=np.float64)), x.shape)
        return l, np.ones(shape), np.ones(shape)
    if isinstance(light, (PointLight, SpotLight)):
        to_light = np.asarray(light.position, dtype=np.float64) - x
        d = np.linalg.norm(to_light, axis=-1)
        l = to_light / d[..., None]
        att = distance_attenuation(d, light.range)
        if isinstance(light, SpotLight):
            spot = spot_factor(l, light.direction, light.cos_inner, light.cos_outer)
        else:
            spot = np.ones(shape)
        return l, att, spot
    raise TypeError(f"unknown light type {type(light).__name__}")


def shade(
    x: ArrayLike,
    n: ArrayLike,
    v: ArrayLike,
    kd: ArrayLike,
    f0: ArrayLike,
    shininess: ArrayLike,
    lights: Sequence[Light],
    ambient: ArrayLike = (0.0, 0.0, 0.0),
    brdf: Callable[
        [NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]
    ]
    | None = None,
) -> NDArray[np.float64]:
    """Outgoing linear RGB radiance (..., 3) of the lecture model (see module docstring).

    x: points (..., 3); n: unit normals; v: unit vectors towards the eye; kd: (..., 3) or (3,);
    f0: (..., 3), (3,) or scalar; shininess: scalar or (...,); ambient: RGB. Per light,
    h = normalize(l + v), F = schlick(f0, v.h), and n.h is clamped to [0, 1].
    ``brdf(n, l, v) -> f_r`` (flat (M, 3) arrays), if given, replaces the lecture model's f_r;
    kd is then only the ambient factor k_a (f0 and shininess are unused).
    """
    x = np.asarray(x, dtype=np.float64)
    n = np.asarray(n, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    kd = np.asarray(kd, dtype=np.float64)
    f0 = np.asarray(f0, dtype=np.float64)
    s = np.asarray(shininess, dtype=np.float64)
    if s.ndim > 0:
        s = s[..., None]
    kn = kn_blinn_phong(s)
    shape = np.broadcast_shapes(x.shape, n.shape, v.shape)
    radiance = np.broadcast_to(kd * np.asarray(ambient, dtype=np.float64), shape).copy()
    for light in lights:
        l, att, spot = light_terms(light, x)
        n_dot_l = np.maximum(_dot(n, l), 0.0)
        if brdf is None:
            h = normalize(l + v)
            n_dot_h = np.clip(_dot(n, h), 0.0, 1.0)
            fresnel = schlick(f0, _dot(v, h)[..., None])
            f_r = lambert(kd) + kn * fresnel * n_dot_h[..., None] ** s
        else:
            lit = np.broadcast_to(n_dot_l > 0.0, shape[:-1])
            f_r = np.zeros(shape)
            if np.any(lit):
                f_r[lit] = brdf(*(np.broadcast_to(a, shape)[lit] for a in (n, l, v)))
        scale = (n_dot_l * att * spot)[..., None]
        radiance = radiance + f_r * scale * np.pi * np.asarray(light.radiance, dtype=np.float64)
    return radiance
