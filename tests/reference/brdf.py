"""Reference BRDF models and terms, float64, written from the formulas (docs/brdf.md).

Every model returns f_r(l, v) without the cosine, shape (N, 3), for unit vectors n, l, v of
shape (N, 3) (l toward the light, v toward the eye); colours are (3,), (N, 3) or scalars,
scalar parameters scalars or (N,). Diffuse and specular are summed as the lecture does.
GGX uses the glTF/Filament convention alpha = roughness^2 (at least MIN_ALPHA); anisotropic GGX
alpha_t = alpha (1 + a), alpha_b = alpha (1 - a), each at least MIN_ALPHA.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from reference.fresnel import schlick

MIN_ALPHA = 1e-3
Array = NDArray[np.float64]


def _vec(a: ArrayLike) -> Array:
    return np.asarray(a, dtype=np.float64)


def _dot(a: Array, b: Array) -> Array:
    return np.sum(a * b, axis=-1)


def _rgb(c: ArrayLike, count: int) -> Array:
    """A colour as (N, 3): scalar → grey, (3,) → one colour, (N,) → grey per sample."""
    c = _vec(c)
    if c.ndim == 0 or (c.ndim == 1 and c.shape[0] != 3):
        c = c[..., None] * np.ones(3)
    return np.broadcast_to(c, (count, 3))


def _scalar(x: ArrayLike) -> Array:
    """A scalar parameter as (N, 1) (or (1, 1)), to scale RGB columns."""
    return np.atleast_1d(_vec(x))[:, None]


def half_vector(l: Array, v: Array) -> Array:
    """h = (l + v) / |l + v|."""
    h = l + v
    return h / np.linalg.norm(h, axis=-1, keepdims=True)


# ----------------------------------------------------------------------------- terms


def d_blinn_phong(n_dot_h: ArrayLike, s: ArrayLike) -> Array:
    """Normalised Blinn-Phong distribution D = (s + 2) / (2 pi) (n.h)^s."""
    s = _vec(s)
    return (s + 2.0) / (2.0 * np.pi) * np.clip(_vec(n_dot_h), 0.0, 1.0) ** s


def g_cook_torrance(n_dot_h: Array, n_dot_v: Array, n_dot_l: Array, v_dot_h: Array) -> Array:
    """Cook-Torrance G = min(1, 2 (n.h)(n.v) / (v.h), 2 (n.h)(n.l) / (v.h))."""
    return np.minimum(
        1.0, np.minimum(2.0 * n_dot_h * n_dot_v / v_dot_h, 2.0 * n_dot_h * n_dot_l / v_dot_h)
    )


def ggx_alpha(roughness: ArrayLike) -> Array:
    """alpha = max(roughness^2, MIN_ALPHA)."""
    return np.maximum(_vec(roughness) ** 2, MIN_ALPHA)


def d_ggx(n: ArrayLike, l: ArrayLike, v: ArrayLike, roughness: ArrayLike) -> Array:
    """Trowbridge-Reitz D = alpha^2 / (pi ((n.h)^2 (alpha^2 - 1) + 1)^2) at h = normalize(l + v)."""
    a2 = ggx_alpha(roughness) ** 2
    nh = np.clip(_dot(_vec(n), half_vector(_vec(l), _vec(v))), 0.0, 1.0)
    return a2 / (np.pi * (nh**2 * (a2 - 1.0) + 1.0) ** 2)


def smith_lambda_ggx(cos_theta: Array, alpha: Array) -> Array:
    """Smith Lambda(w) = (-1 + sqrt(1 + alpha^2 tan^2 theta)) / 2 of the GGX distribution."""
    tan2 = (1.0 - cos_theta**2) / cos_theta**2
    return 0.5 * (-1.0 + np.sqrt(1.0 + alpha**2 * tan2))


def g_smith_ggx(n: ArrayLike, l: ArrayLike, v: ArrayLike, roughness: ArrayLike) -> Array:
    """Height-correlated Smith G2 = 1 / (1 + Lambda(l) + Lambda(v)) (Heitz 2014)."""
    alpha = ggx_alpha(roughness)
    n = _vec(n)
    return 1.0 / (
        1.0 + smith_lambda_ggx(_dot(n, _vec(l)), alpha) + smith_lambda_ggx(_dot(n, _vec(v)), alpha)
    )


def tangent_from_normal(n: ArrayLike) -> Array:
    """The renderer's tangent rule: normalize(Y x n), or normalize(X x n) where |n_y| > 0.999."""
    n = _vec(n)
    axis = np.where((np.abs(n[..., 1]) > 0.999)[..., None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    t = np.cross(axis, n)
    return t / np.linalg.norm(t, axis=-1, keepdims=True)


def tangent_frame(n: Array, tangent: ArrayLike | None) -> tuple[Array, Array]:
    """(t, b): the tangent made orthogonal to n by Gram-Schmidt, and b = n x t."""
    t = tangent_from_normal(n) if tangent is None else np.broadcast_to(_vec(tangent), n.shape)
    t = t - n * _dot(n, t)[..., None]
    t = t / np.linalg.norm(t, axis=-1, keepdims=True)
    return t, np.cross(n, t)


def anisotropic_alphas(roughness: ArrayLike, anisotropy: ArrayLike) -> tuple[Array, Array]:
    """(alpha_t, alpha_b) = (alpha (1 + a), alpha (1 - a)), alpha = roughness^2, each
    >= MIN_ALPHA."""
    alpha = _vec(roughness) ** 2
    a = _vec(anisotropy)
    return np.maximum(alpha * (1.0 + a), MIN_ALPHA), np.maximum(alpha * (1.0 - a), MIN_ALPHA)


def d_ggx_anisotropic(
    n: ArrayLike,
    l: ArrayLike,
    v: ArrayLike,
    roughness: ArrayLike,
    anisotropy: ArrayLike,
    tangent: ArrayLike | None = None,
) -> Array:
    """Burley's D = 1 / (pi a_t a_b ((t.h / a_t)^2 + (b.h / a_b)^2 + (n.h)^2)^2)."""
    n = _vec(n)
    t, b = tangent_frame(n, tangent)
    at, ab = anisotropic_alphas(roughness, anisotropy)
    h = half_vector(_vec(l), _vec(v))
    k = (_dot(t, h) / at) ** 2 + (_dot(b, h) / ab) ** 2 + np.clip(_dot(n, h), 0.0, 1.0) ** 2
    return 1.0 / (np.pi * at * ab * k**2)


def g_smith_ggx_anisotropic(
    n: ArrayLike,
    l: ArrayLike,
    v: ArrayLike,
    roughness: ArrayLike,
    anisotropy: ArrayLike,
    tangent: ArrayLike | None = None,
) -> Array:
    """Height-correlated G2 = 1 / (1 + Lambda(l) + Lambda(v)),
    Lambda(w) = (-1 + sqrt(1 + (a_t^2 (t.w)^2 + a_b^2 (b.w)^2) / (n.w)^2)) / 2."""
    n = _vec(n)
    t, b = tangent_frame(n, tangent)
    at, ab = anisotropic_alphas(roughness, anisotropy)

    def lam(w: Array) -> Array:
        return 0.5 * (
            -1.0
            + np.sqrt(1.0 + (at**2 * _dot(t, w) ** 2 + ab**2 * _dot(b, w) ** 2) / _dot(n, w) ** 2)
        )

    return 1.0 / (1.0 + lam(_vec(l)) + lam(_vec(v)))


# ----------------------------------------------------------------------------- models


def lambert(n: ArrayLike, l: ArrayLike, v: ArrayLike, kd: ArrayLike) -> Array:
    """f_r = k_d / pi."""
    return _rgb(kd, len(_vec(n))) / np.pi


def phong(
    n: ArrayLike, l: ArrayLike, v: ArrayLike, kd: ArrayLike, ks: ArrayLike, shininess: ArrayLike
) -> Array:
    """f_r = k_d / pi + k_s max(r.v, 0)^s with r = 2 (n.l) n - l."""
    n, l, v = _vec(n), _vec(l), _vec(v)
    r = 2.0 * _dot(n, l)[..., None] * n - l
    lobe = np.maximum(_dot(r, v), 0.0)[:, None] ** _scalar(shininess)
    return lambert(n, l, v, kd) + _rgb(ks, len(n)) * lobe


def blinn_phong(
    n: ArrayLike, l: ArrayLike, v: ArrayLike, kd: ArrayLike, ks: ArrayLike, shininess: ArrayLike
) -> Array:
    """f_r = k_d / pi + k_s (n.h)^s."""
    n, l, v = _vec(n), _vec(l), _vec(v)
    nh = np.clip(_dot(n, half_vector(l, v)), 0.0, 1.0)
    return lambert(n, l, v, kd) + _rgb(ks, len(n)) * nh[:, None] ** _scalar(shininess)


def kn_blinn_phong(s: ArrayLike) -> Array:
    """The lecture's k_n = (s + 2)(s + 4) / (8 pi (2^(-s/2) + s))."""
    s = _vec(s)
    return (s + 2.0) * (s + 4.0) / (8.0 * np.pi * (2.0 ** (-s / 2.0) + s))


def blinn_phong_normalized(
    n: ArrayLike, l: ArrayLike, v: ArrayLike, kd: ArrayLike, f0: ArrayLike, shininess: ArrayLike
) -> Array:
    """The lecture's model: f_r = k_d / pi + k_n F(v.h) (n.h)^s, F Schlick."""
    n, l, v = _vec(n), _vec(l), _vec(v)
    h = half_vector(l, v)
    s = _scalar(shininess)
    nh = np.clip(_dot(n, h), 0.0, 1.0)[:, None]
    fresnel = schlick(_rgb(f0, len(n)), _dot(v, h)[:, None])
    return lambert(n, l, v, kd) + kn_blinn_phong(s) * fresnel * nh**s


def cook_torrance(
    n: ArrayLike, l: ArrayLike, v: ArrayLike, kd: ArrayLike, f0: ArrayLike, shininess: ArrayLike
) -> Array:
    """f_r = k_d / pi + F G D / (4 (n.l)(n.v)), D normalised Blinn-Phong, G Cook-Torrance, F Schlick
    at v.h."""
    n, l, v = _vec(n), _vec(l), _vec(v)
    h = half_vector(l, v)
    nl, nv, nh, vh = _dot(n, l), _dot(n, v), np.clip(_dot(n, h), 0.0, 1.0), _dot(v, h)
    spec = (
        d_blinn_phong(nh, np.atleast_1d(_vec(shininess)))
        * g_cook_torrance(nh, nv, nl, vh)
        / (4.0 * nl * nv)
    )
    return lambert(n, l, v, kd) + schlick(_rgb(f0, len(n)), vh[:, None]) * spec[:, None]


def ggx(
    n: ArrayLike, l: ArrayLike, v: ArrayLike, kd: ArrayLike, f0: ArrayLike, roughness: ArrayLike
) -> Array:
    """f_r = k_d / pi + F D G / (4 (n.l)(n.v)), D GGX, G height-correlated Smith, F Schlick at
    v.h."""
    n, l, v = _vec(n), _vec(l), _vec(v)
    h = half_vector(l, v)
    spec = (
        d_ggx(n, l, v, roughness)
        * g_smith_ggx(n, l, v, roughness)
        / (4.0 * _dot(n, l) * _dot(n, v))
    )
    return lambert(n, l, v, kd) + schlick(_rgb(f0, len(n)), _dot(v, h)[:, None]) * spec[:, None]


def ggx_anisotropic(
    n: ArrayLike,
    l: ArrayLike,
    v: ArrayLike,
    kd: ArrayLike,
    f0: ArrayLike,
    roughness: ArrayLike,
    anisotropy: ArrayLike,
    tangent: ArrayLike | None = None,
) -> Array:
    """As ggx with Burley's anisotropic D and the anisotropic height-correlated Smith G."""
    n, l, v = _vec(n), _vec(l), _vec(v)
    h = half_vector(l, v)
    d = d_ggx_anisotropic(n, l, v, roughness, anisotropy, tangent)
    g = g_smith_ggx_anisotropic(n, l, v, roughness, anisotropy, tangent)
    spec = d * g / (4.0 * _dot(n, l) * _dot(n, v))
    return lambert(n, l, v, kd) + schlick(_rgb(f0, len(n)), _dot(v, h)[:, None]) * spec[:, None]


def metallic_roughness(
    n: ArrayLike,
    l: ArrayLike,
    v: ArrayLike,
    base_color: ArrayLike,
    metallic: ArrayLike,
    roughness: ArrayLike,
) -> Array:
    """glTF: ggx with k_d = base (1 - metallic), F0 = 0.04 (1 - metallic) + base metallic."""
    base = _rgb(base_color, len(_vec(n)))
    m = _scalar(metallic)
    return ggx(n, l, v, base * (1.0 - m), 0.04 * (1.0 - m) + base * m, roughness)


MODELS: dict[str, Callable[..., Array]] = {
    "lambert": lambert,
    "phong": phong,
    "blinn_phong": blinn_phong,
    "blinn_phong_normalized": blinn_phong_normalized,
    "cook_torrance": cook_torrance,
    "ggx": ggx,
    "ggx_anisotropic": ggx_anisotropic,
    "metallic_roughness": metallic_roughness,
}


def diffuse_albedo(model: str, **params: ArrayLike) -> Array:
    """k_d of a model's parameters (the ambient factor k_a = k_d): base (1 - metallic) for
    metallic_roughness."""
    if model == "metallic_roughness":
        return _vec(params["base_color"]) * (1.0 - _vec(params["metallic"]))
    return _vec(params["kd"])
