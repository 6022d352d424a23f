"""Fresnel reflectance on the GPU (glsl/lib/fresnel.glsl via vkrender.brdf.evaluate_term)
against the float64 reference (tests/reference/fresnel.py) and the physics it must obey.

η = n_t / n_i is the relative index of refraction; cos θ the cosine of the incidence angle.
Error metric: |gpu - ref| / max(ref, 1e-3), i.e. relative, or absolute 1e-7 where R < 1e-3
(R_p vanishes at Brewster's angle). Fresnel has no grazing singularity: cos θ spans [0, 1].
"""

from __future__ import annotations

import numpy as np
import pytest

from reference import fresnel as ref
from vkrender import brdf

N = 5000
TOL = 1e-4
GLASS, WATER, DIAMOND = 1.5, 1.33, 2.42


def gpu(term: str, cos_theta: np.ndarray | float, eta: np.ndarray | float) -> np.ndarray:
    return brdf.evaluate_term(term, cos_theta=np.float32(cos_theta), eta=np.float32(eta)).astype(
        np.float64
    )


def random_incidence(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """cos θ uniform in [0, 1]; η in [1.2, 3] (into the denser medium) or its inverse."""
    rng = np.random.default_rng(seed)
    cos_theta = rng.uniform(0.0, 1.0, N).astype(np.float32)
    eta = rng.uniform(1.2, 3.0, N)
    eta = np.where(rng.uniform(size=N) < 0.5, eta, 1.0 / eta).astype(np.float32)
    return cos_theta, eta


def test_reference_forms_agree() -> None:
    """The reference's complex impedance form equals the textbook angle forms (no GPU)."""
    theta = np.radians(np.linspace(0.5, 89.5, 300))
    for eta in (1.1, GLASS, DIAMOND, 1 / GLASS):
        ok = np.sin(theta) < min(eta, 1.0) * 0.999 if eta < 1 else np.ones_like(theta, bool)
        r_s, r_p = ref.fresnel_s_p(np.cos(theta[ok]), eta)
        a_s, a_p = ref.fresnel_angles(theta[ok], eta)
        np.testing.assert_allclose(r_s, a_s, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(r_p, a_p, rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("term", ["F_dielectric", "F_dielectric_s", "F_dielectric_p"])
def test_dielectric_terms_match_reference(term: str) -> None:
    cos_theta, eta = random_incidence(seed=5)
    r_s, r_p = ref.fresnel_s_p(cos_theta.astype(np.float64), eta.astype(np.float64))
    want = {"F_dielectric": 0.5 * (r_s + r_p), "F_dielectric_s": r_s, "F_dielectric_p": r_p}[term]
    got = gpu(term, cos_theta, eta)
    err = float(np.max(np.abs(got - want) / np.maximum(want, 1e-3)))
    assert err < TOL, f"{term}: max relative error {err:.2e}"
    assert np.all((got >= 0.0) & (got <= 1.0))


def test_schlick_matches_reference() -> None:
    rng = np.random.default_rng(6)
    cos_theta = rng.uniform(0.0, 1.0, N).astype(np.float32)
    f0 = rng.uniform(0.0, 1.0, (N, 3)).astype(np.float32)
    got = brdf.evaluate_term("F_schlick", cos_theta=cos_theta, f0=f0).astype(np.float64)
    want = ref.schlick(f0.astype(np.float64), cos_theta.astype(np.float64)[:, None])
    assert got.shape == (N, 3)
    assert float(np.max(np.abs(got - want) / want)) < TOL


@pytest.mark.parametrize("eta", [WATER, GLASS, DIAMOND, 1 / GLASS, 1 / DIAMOND])
def test_normal_incidence(eta: float) -> None:
    """R = R_s = R_p = ((η-1)/(η+1))² at cos θ = 1 (the lecture's R0; 0.04 for glass)."""
    r0 = ((eta - 1) / (eta + 1)) ** 2
    for term in ("F_dielectric", "F_dielectric_s", "F_dielectric_p"):
        assert gpu(term, 1.0, eta)[0] == pytest.approx(r0, rel=TOL)
    if eta == GLASS:
        assert r0 == pytest.approx(0.04)


@pytest.mark.parametrize("eta", [WATER, GLASS, DIAMOND, 1 / GLASS])
def test_brewster_angle(eta: float) -> None:
    """R_p = 0 at tan θ_B = η (absolute 1e-6), its minimum; R_s > 0 there."""
    theta_b = np.arctan(eta)
    around = theta_b + np.radians([-2.0, -1.0, 0.0, 1.0, 2.0])
    r_p = gpu("F_dielectric_p", np.cos(around), eta)
    assert abs(r_p[2]) < 1e-6, r_p[2]
    assert np.all(r_p[[0, 1, 3, 4]] > r_p[2])
    assert gpu("F_dielectric_s", np.cos(theta_b), eta)[0] > 0.01


@pytest.mark.parametrize("eta", [WATER, GLASS, DIAMOND])
def test_grazing_incidence_reflects_everything(eta: float) -> None:
    """R → 1 as cos θ → 0, increasing toward grazing (unpolarised, into the denser medium)."""
    cos_theta = np.array([1e-4, 1e-3, 1e-2])
    r = gpu("F_dielectric", cos_theta, eta)
    assert gpu("F_dielectric", 0.0, eta)[0] == 1.0
    assert r[0] > 0.999 and np.all(np.diff(r) < 0)
    ramp = gpu("F_dielectric", np.linspace(1.0, 0.0, 200), eta)
    assert np.all(np.diff(ramp) >= -1e-7)


@pytest.mark.parametrize("eta", [1 / WATER, 1 / GLASS, 1 / DIAMOND])
def test_total_internal_reflection(eta: float) -> None:
    """From the denser medium (η < 1), past the critical angle sin θ_c = η, R = 1 exactly
    (R_s and R_p); just inside it R < 1."""
    theta_c = np.arcsin(eta)
    beyond = np.linspace(theta_c + 1e-3, np.pi / 2, 50)
    for term in ("F_dielectric", "F_dielectric_s", "F_dielectric_p"):
        assert np.all(gpu(term, np.cos(beyond), eta) == 1.0), term
    inside = gpu("F_dielectric", np.cos(theta_c - np.radians(1.0)), eta)[0]
    assert inside < 1.0


def test_schlick_approximates_exact_fresnel_for_glass() -> None:
    """Schlick with R0 = ((η-1)/(η+1))² stays within 0.04 of the exact unpolarised R for glass
    (η = 1.5; worst near θ ≈ 85°), both evaluated on the GPU."""
    cos_theta = np.linspace(0.0, 1.0, 2001)
    exact = gpu("F_dielectric", cos_theta, GLASS)
    r0 = ((GLASS - 1) / (GLASS + 1)) ** 2
    schlick = brdf.evaluate_term("F_schlick", cos_theta=cos_theta.astype(np.float32), f0=r0)[
        :, 0
    ].astype(np.float64)
    assert np.max(np.abs(schlick - exact)) < 0.04
    assert schlick[-1] == pytest.approx(exact[-1], rel=TOL) and schlick[0] == exact[0] == 1.0


def test_bad_fresnel_inputs_name_the_parameter() -> None:
    with pytest.raises(ValueError, match="^eta"):
        brdf.evaluate_term("F_dielectric", cos_theta=0.5, eta=0.0)
    with pytest.raises(ValueError, match="^cos_theta"):
        brdf.evaluate_term("F_dielectric_s", cos_theta=1.5, eta=1.5)
    with pytest.raises(ValueError, match="parameter 'eta'"):
        brdf.evaluate_term("F_dielectric_p", cos_theta=0.5)


def test_water_at_the_issue_angles() -> None:
    """Air into water (η = 1.33) at 0°, 45° and 80°: the GPU's exact unpolarised R (float32
    inputs) equals the float64 impedance form within 1e-5 absolute; F0 = 0.02 as in the
    lecture's table (0.0201 from the ior)."""
    theta = np.radians([0.0, 45.0, 80.0])
    want = ref.fresnel_unpolarized(np.cos(theta), WATER)
    got = gpu("F_dielectric", np.cos(theta), WATER)
    assert np.max(np.abs(got - want)) < 1e-5, (got, want)
    assert want[0] == pytest.approx(0.02, abs=5e-4)
    assert want[1] == pytest.approx(0.0275, abs=1e-4) and want[2] == pytest.approx(0.3469, abs=1e-4)
