"""Reference Fresnel reflectance, float64, written from the lecture's impedance form.

For a boundary from medium i to medium t with relative index eta = n_t / n_i and non-magnetic
media (impedance Z = Z0 / n), the lecture's

    R_s = |(Z_2 cos t_i - Z_1 cos t_t) / (Z_2 cos t_i + Z_1 cos t_t)|^2
    R_p = |(Z_2 cos t_t - Z_1 cos t_i) / (Z_2 cos t_t + Z_1 cos t_i)|^2

are evaluated with complex arithmetic: cos t_t = sqrt(1 - sin^2 t_i / eta^2) is imaginary past
the critical angle, which makes |r| = 1 (total internal reflection) without a special case.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def _cos_transmitted(
    cos_i: NDArray[np.float64], eta: NDArray[np.float64]
) -> NDArray[np.complex128]:
    """Snell's law n_i sin t_i = n_t sin t_t, as a complex cosine (imaginary under TIR)."""
    sin2_t = (1.0 - cos_i**2) / eta**2
    return np.sqrt((1.0 - sin2_t).astype(np.complex128))


def fresnel_s_p(
    cos_theta: ArrayLike, eta: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(R_s, R_p) for incidence cosine cos_theta in [0, 1] and eta = n_t / n_i."""
    cos_i = np.asarray(cos_theta, dtype=np.float64)
    eta = np.asarray(eta, dtype=np.float64)
    cos_t = _cos_transmitted(cos_i, eta)
    z1, z2 = 1.0, 1.0 / eta  # impedances relative to medium i
    r_s = (z2 * cos_i - z1 * cos_t) / (z2 * cos_i + z1 * cos_t)
    r_p = (z2 * cos_t - z1 * cos_i) / (z2 * cos_t + z1 * cos_i)
    return np.abs(r_s) ** 2, np.abs(r_p) ** 2


def fresnel_unpolarized(cos_theta: ArrayLike, eta: ArrayLike) -> NDArray[np.float64]:
    """Unpolarised reflectance R = (R_s + R_p) / 2."""
    r_s, r_p = fresnel_s_p(cos_theta, eta)
    return 0.5 * (r_s + r_p)


def fresnel_angles(
    theta_i: ArrayLike, eta: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(R_s, R_p) by the angle forms sin^2(t_i - t_t)/sin^2(t_i + t_t),
    tan^2(t_i - t_t)/tan^2(t_i + t_t).

    Valid for 0 < theta_i < 90 deg below the critical angle; a cross-check of fresnel_s_p.
    """
    theta_i = np.asarray(theta_i, dtype=np.float64)
    theta_t = np.arcsin(np.sin(theta_i) / np.asarray(eta, dtype=np.float64))
    r_s = np.sin(theta_i - theta_t) ** 2 / np.sin(theta_i + theta_t) ** 2
    r_p = np.tan(theta_i - theta_t) ** 2 / np.tan(theta_i + theta_t) ** 2
    return r_s, r_p


def normal_incidence(eta: ArrayLike) -> NDArray[np.float64]:
    """R0 = ((eta - 1) / (eta + 1))^2."""
    eta = np.asarray(eta, dtype=np.float64)
    return ((eta - 1.0) / (eta + 1.0)) ** 2


def brewster_angle(eta: ArrayLike) -> NDArray[np.float64]:
    """Brewster's angle tan t_B = eta (radians), where R_p = 0."""
    return np.arctan(np.asarray(eta, dtype=np.float64))


def critical_angle(eta: ArrayLike) -> NDArray[np.float64]:
    """Critical angle sin t_c = eta for eta < 1 (radians): total internal reflection beyond it."""
    return np.arcsin(np.asarray(eta, dtype=np.float64))


def schlick(f0: ArrayLike, cos_theta: ArrayLike) -> NDArray[np.float64]:
    """Schlick R = R0 + (1 - R0)(1 - cos)^5, cos clamped to [0, 1]; (..., 3) for RGB R0."""
    f0 = np.asarray(f0, dtype=np.float64)
    c = np.clip(np.asarray(cos_theta, dtype=np.float64), 0.0, 1.0)
    return f0 + (1.0 - f0) * (1.0 - c) ** 5
