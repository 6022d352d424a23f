"""BRDF models and terms on the GPU (vkrender.brdf → glsl/lib/brdf.glsl) against the float64
numpy references of tests/reference/brdf.py, their properties, and rendered spheres (SPEC §2).

Error metric for f_r and its terms: |gpu - ref| / max(|ref|, 1e-3) — relative error, or
absolute error 1e-7 per sr where f_r is below 1e-3 (there float32 underflow of (n·h)^s is
harmless). Grazing angles are excluded: every random configuration has n·l >= 0.1 and
n·v >= 0.1 (θ <= 84.3°). Inputs are float32 unit vectors; the reference renormalises them in
float64 (their deviation from unit length is float32 rounding, not part of the input).
"""

from __future__ import annotations

import numpy as np
import pytest

from reference import brdf as ref
from reference import raycast
from reference import shading as ref_shading
from vkrender import Camera, Material, PointLight, Scene, brdf, uv_sphere
from vkrender.glsl_constants import glsl_ids
from vkrender.scene.materials import BRDF_MODELS, DEFAULT_MODEL

N = 5000
COS_MIN = 0.1
FLOOR = 1e-3
TOL = 1e-4  # max relative error (metric above), GPU float32 vs float64 reference
ROUGHNESS = (0.1, 1.0)  # alpha >= 0.01: below it float32 rounding of n, h dominates D
SHININESS = (1.0, 256.0)
ANISOTROPY = (-0.8, 0.8)


def unit(a: np.ndarray) -> np.ndarray:
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


def hemisphere(rng: np.random.Generator, n: np.ndarray, cos_min: float) -> np.ndarray:
    """Random unit vectors around each n with n·w uniform in [cos_min, 1]."""
    helper = np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    t = unit(np.cross(helper, n))
    b = np.cross(n, t)
    c = rng.uniform(cos_min, 1.0, len(n))
    s = np.sqrt(1.0 - c * c)
    phi = rng.uniform(0.0, 2.0 * np.pi, len(n))
    return unit(s[:, None] * (np.cos(phi)[:, None] * t + np.sin(phi)[:, None] * b) + c[:, None] * n)


def random_configs(seed: int, count: int = N) -> dict[str, np.ndarray]:
    """n, l, v and every parameter, per sample, as float32; half the samples have k_d = 0."""
    rng = np.random.default_rng(seed)
    n = unit(rng.normal(size=(count, 3)))
    kd = rng.uniform(0.0, 1.0, (count, 3)) * (rng.uniform(size=(count, 1)) < 0.5)
    tangent = unit(rng.normal(size=(count, 3)))
    away = np.abs(np.sum(tangent * n, axis=1)) > 0.9  # keep tangents >= 25.8° from n
    tangent[away] = unit(np.cross(n[away], tangent[away]))
    cfg = dict(
        n=n,
        l=hemisphere(rng, n, COS_MIN),
        v=hemisphere(rng, n, COS_MIN),
        kd=kd,
        ks=rng.uniform(0.0, 1.0, (count, 3)),
        f0=rng.uniform(0.0, 1.0, (count, 3)),
        base_color=rng.uniform(0.0, 1.0, (count, 3)),
        metallic=rng.uniform(0.0, 1.0, count),
        shininess=np.exp(rng.uniform(*np.log(SHININESS), count)),
        roughness=rng.uniform(*ROUGHNESS, count),
        anisotropy=rng.uniform(*ANISOTROPY, count),
        tangent=tangent,
    )
    return {k: v.astype(np.float32) for k, v in cfg.items()}


def as_reference(cfg: dict[str, np.ndarray], names: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The float32 inputs in float64, unit vectors renormalised."""
    out = {k: cfg[k].astype(np.float64) for k in names}
    for k in ("n", "l", "v"):
        if k in out:
            out[k] = unit(out[k])
    return out


def rel_error(gpu: np.ndarray, want: np.ndarray) -> float:
    return float(np.max(np.abs(gpu.astype(np.float64) - want) / np.maximum(np.abs(want), FLOOR)))


def model_params(model: str, cfg: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    required, optional = brdf.MODELS[model]
    return {k: cfg[k] for k in required + optional}


# ----------------------------------------------------------------------------- names


def test_model_names_agree_everywhere() -> None:
    """One list of models: GLSL ids (material.glsl), Material, evaluate() and the reference."""
    assert set(brdf.MODELS) == set(BRDF_MODELS) == set(ref.MODELS)
    assert BRDF_MODELS[DEFAULT_MODEL] == 0  # all-zero material params mean the lecture model
    assert sorted(BRDF_MODELS.values()) == list(range(len(BRDF_MODELS)))
    terms = glsl_ids("brdf_eval.comp", "TERM_")
    assert {t.lower() for t in brdf.TERMS} == set(terms)


# ----------------------------------------------------------------------------- accuracy


@pytest.mark.parametrize("model", list(brdf.MODELS))
def test_model_matches_reference(model: str) -> None:
    """f_r of every model over N random configurations, per-sample parameters."""
    cfg = random_configs(seed=11)
    params = model_params(model, cfg)
    gpu = brdf.evaluate(model, cfg["n"], cfg["l"], cfg["v"], **params)
    want = ref.MODELS[model](**as_reference(cfg, ("n", "l", "v") + tuple(params)))
    assert gpu.shape == (N, 3) and gpu.dtype == np.float32
    err = rel_error(gpu, want)
    assert err < TOL, f"{model}: max relative error {err:.2e}"


def test_scalar_parameters_broadcast() -> None:
    """Scalar and (3,) parameters mean one value for every sample."""
    cfg = random_configs(seed=12, count=500)
    gpu = brdf.evaluate(
        "ggx", cfg["n"], cfg["l"], cfg["v"], kd=0.25, f0=(0.9, 0.6, 0.3), roughness=0.4
    )
    want = ref.ggx(**as_reference(cfg, ("n", "l", "v")), kd=0.25, f0=(0.9, 0.6, 0.3), roughness=0.4)
    assert rel_error(gpu, want) < TOL


@pytest.mark.parametrize(
    "term", ["D_ggx", "G_smith_ggx", "D_ggx_anisotropic", "G_smith_ggx_anisotropic"]
)
def test_microfacet_term_matches_reference(term: str) -> None:
    """D and G (height-correlated Smith G2, from Λ) against the reference."""
    cfg = random_configs(seed=13)
    required, optional, _ = brdf.TERMS[term]
    names = required + optional
    gpu = brdf.evaluate_term(term, **{k: cfg[k] for k in names})
    want = getattr(ref, term.lower())(**as_reference(cfg, names))
    assert gpu.shape == (N,)
    err = rel_error(gpu, want)
    assert err < TOL, f"{term}: max relative error {err:.2e}"


def test_inverse_square_light_term_matches_reference() -> None:
    """The passes' point-light term: f_r(l, v) max(n·l, 0) / d², from the light's offset d.

    Half the lights sit below the surface (n·l < 0): their term is exactly 0."""
    cfg = random_configs(seed=16)
    rng = np.random.default_rng(17)
    below = rng.uniform(size=N) < 0.5
    l = cfg["l"].astype(np.float64)
    n = cfg["n"].astype(np.float64)
    l[below] -= 2.0 * np.sum(l[below] * n[below], axis=1, keepdims=True) * n[below]
    distance = np.exp(rng.uniform(np.log(0.3), np.log(5.0), N))
    offset = (l * distance[:, None]).astype(np.float32)
    gpu = brdf.evaluate_term(
        "blinn_phong_inverse_square",
        n=cfg["n"],
        v=cfg["v"],
        offset=offset,
        kd=cfg["kd"],
        f0=cfg["f0"],
        shininess=cfg["shininess"],
    )
    ref_in = as_reference(cfg, ("n", "v", "kd", "f0", "shininess"))
    d = offset.astype(np.float64)
    dist2 = np.sum(d * d, axis=1)
    l_unit = d / np.sqrt(dist2)[:, None]
    f = ref.blinn_phong_normalized(
        ref_in["n"], l_unit, ref_in["v"], ref_in["kd"], ref_in["f0"], ref_in["shininess"]
    )
    nl = np.maximum(np.sum(ref_in["n"] * l_unit, axis=1), 0.0)
    want = f * (nl / dist2)[:, None]
    assert gpu.shape == (N, 3)
    assert np.all(gpu[below] == 0.0)
    err = rel_error(gpu[~below], want[~below])
    assert err < TOL, f"max relative error {err:.2e}"


def test_inverse_square_term_rejects_a_zero_offset() -> None:
    with pytest.raises(ValueError, match="offset must be non-zero"):
        brdf.evaluate_term(
            "blinn_phong_inverse_square",
            n=[[0.0, 0.0, 1.0]],
            v=[[0.0, 0.0, 1.0]],
            offset=[[0.0, 0.0, 0.0]],
            kd=0.5,
            f0=0.04,
            shininess=64.0,
        )


def test_default_tangent_is_the_renderers_rule() -> None:
    """Without a tangent, anisotropic GGX uses normalize(Y × n) (X × n near the Y poles)."""
    cfg = random_configs(seed=14, count=2000)
    n = cfg["n"].astype(np.float64)
    n[:300] = unit(n[:300] * [0.01, 1.0, 0.01])  # |n_y| > 0.999: the X-axis branch
    n32 = n.astype(np.float32)
    rng = np.random.default_rng(3)
    l = hemisphere(rng, unit(n32.astype(np.float64)), COS_MIN).astype(np.float32)
    v = hemisphere(rng, unit(n32.astype(np.float64)), COS_MIN).astype(np.float32)
    params = dict(kd=0.1, f0=0.8, roughness=cfg["roughness"], anisotropy=cfg["anisotropy"])
    gpu = brdf.evaluate("ggx_anisotropic", n32, l, v, **params)
    want = ref.ggx_anisotropic(
        unit(n32.astype(np.float64)),
        unit(l.astype(np.float64)),
        unit(v.astype(np.float64)),
        **{k: np.asarray(p, dtype=np.float64) for k, p in params.items()},
    )
    assert rel_error(gpu, want) < TOL


def test_anisotropic_ggx_without_anisotropy_is_ggx() -> None:
    cfg = random_configs(seed=15, count=2000)
    p = dict(kd=cfg["kd"], f0=cfg["f0"], roughness=cfg["roughness"])
    iso = brdf.evaluate("ggx", cfg["n"], cfg["l"], cfg["v"], **p)
    aniso = brdf.evaluate(
        "ggx_anisotropic", cfg["n"], cfg["l"], cfg["v"], anisotropy=0.0, tangent=cfg["tangent"], **p
    )
    assert rel_error(aniso, iso.astype(np.float64)) < 1e-5


def test_metallic_roughness_is_ggx_with_derived_kd_and_f0() -> None:
    """glTF: k_d = base (1 - metallic), F0 = mix(0.04, base, metallic), then GGX."""
    cfg = random_configs(seed=16, count=2000)
    base, m = cfg["base_color"].astype(np.float64), cfg["metallic"].astype(np.float64)[:, None]
    gpu = brdf.evaluate(
        "metallic_roughness",
        cfg["n"],
        cfg["l"],
        cfg["v"],
        base_color=cfg["base_color"],
        metallic=cfg["metallic"],
        roughness=cfg["roughness"],
    )
    as_ggx = brdf.evaluate(
        "ggx",
        cfg["n"],
        cfg["l"],
        cfg["v"],
        kd=base * (1 - m),
        f0=0.04 + (base - 0.04) * m,
        roughness=cfg["roughness"],
    )
    assert rel_error(gpu, as_ggx.astype(np.float64)) < 1e-5


# ----------------------------------------------------------------------------- properties


@pytest.mark.parametrize("model", list(brdf.MODELS))
def test_reciprocity(model: str) -> None:
    """f_r(l, v) = f_r(v, l): every model here is reciprocal (h, n·h, v·h = l·h, the Smith
    and V-cavity G and r·v = 2(n·l)(n·v) - l·v are all symmetric in l and v)."""
    cfg = random_configs(seed=21)
    params = model_params(model, cfg)
    forward = brdf.evaluate(model, cfg["n"], cfg["l"], cfg["v"], **params)
    swapped = brdf.evaluate(model, cfg["n"], cfg["v"], cfg["l"], **params)
    err = rel_error(swapped, forward.astype(np.float64))
    # Bit-identical where only h enters; Phong's r·v is rounded differently from each side.
    assert err < TOL, f"{model}: f_r(l,v) vs f_r(v,l) differ by {err:.2e}"


@pytest.mark.parametrize("model,isotropic", [(m, m != "ggx_anisotropic") for m in brdf.MODELS])
def test_isotropy(model: str, isotropic: bool) -> None:
    """Rotating l and v together about n leaves an isotropic BRDF unchanged; not anisotropic GGX."""
    cfg = random_configs(seed=22, count=2000)
    params = model_params(model, cfg)
    params.pop("tangent", None)
    n, l, v = (unit(cfg[k].astype(np.float64)) for k in ("n", "l", "v"))
    angle = 1.1

    def rotate(w: np.ndarray) -> np.ndarray:  # Rodrigues about n
        return (
            w * np.cos(angle)
            + np.cross(n, w) * np.sin(angle)
            + n * np.sum(n * w, axis=1, keepdims=True) * (1 - np.cos(angle))
        )

    f32 = np.float32
    a = brdf.evaluate(model, n.astype(f32), l.astype(f32), v.astype(f32), **params)
    b = brdf.evaluate(model, n.astype(f32), rotate(l).astype(f32), rotate(v).astype(f32), **params)
    err = rel_error(b, a.astype(np.float64))
    if isotropic:
        assert err < 1e-4, f"{model}: changed by {err:.2e} under rotation about n"
    else:
        assert err > 0.1


def hemisphere_grid(n_theta: int = 192, n_phi: int = 384) -> tuple[np.ndarray, np.ndarray]:
    """Midpoint quadrature of ∫ g(l) (n·l) dω over the upper hemisphere of n = +z:
    directions l and weights cos θ sin θ Δθ Δφ."""
    d_theta, d_phi = np.pi / 2 / n_theta, 2 * np.pi / n_phi
    theta, phi = np.meshgrid(
        (np.arange(n_theta) + 0.5) * d_theta, (np.arange(n_phi) + 0.5) * d_phi, indexing="ij"
    )
    l = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], -1)
    return l.reshape(-1, 3), (np.cos(theta) * np.sin(theta) * d_theta * d_phi).reshape(-1)


VIEW_ANGLES = (0.0, 30.0, 60.0, 75.0, 85.0)


def directional_albedo(model: str, **params: object) -> np.ndarray:
    """A(v) = ∫ f_r(l, v) (n·l) dω_l, by GPU evaluation on the grid, for each of VIEW_ANGLES
    (red channel)."""
    l, w = hemisphere_grid()
    views = np.radians(VIEW_ANGLES)
    v = np.repeat(np.stack([np.sin(views), 0 * views, np.cos(views)], -1), len(l), axis=0)
    n = np.broadcast_to([0.0, 0.0, 1.0], v.shape)
    f = brdf.evaluate(
        model,
        n.astype(np.float32),
        np.tile(l, (len(views), 1)).astype(np.float32),
        v.astype(np.float32),
        **params,
    )
    return f[:, 0].astype(np.float64).reshape(len(views), len(l)) @ w


QUADRATURE_TOL = 5e-4  # grid error: 1.0002 for the exact value 1 at s = 256 (below)


def test_quadrature_reproduces_exact_albedos() -> None:
    """Lambert's A = k_d, and the lecture's k_n makes A = 1 exactly at v = n for F = 1."""
    np.testing.assert_allclose(directional_albedo("lambert", kd=0.7), 0.7, rtol=QUADRATURE_TOL)
    for s in (1.0, 16.0, 64.0, 256.0):
        a0 = directional_albedo("blinn_phong_normalized", kd=0.0, f0=1.0, shininess=s)[0]
        assert abs(a0 - 1.0) < QUADRATURE_TOL, (s, a0)


ENERGY_CONSERVING = [  # specular lobes at F ≡ 1 (F0 = 1): the worst case
    ("lambert", dict(kd=1.0)),
    *[("blinn_phong_normalized", dict(kd=0.0, f0=1.0, shininess=s)) for s in (1, 8, 64, 256)],
    *[("cook_torrance", dict(kd=0.0, f0=1.0, shininess=s)) for s in (1, 8, 64, 256)],
    *[("ggx", dict(kd=0.0, f0=1.0, roughness=r)) for r in (0.2, 0.5, 1.0)],
    *[
        ("ggx_anisotropic", dict(kd=0.0, f0=1.0, roughness=r, anisotropy=0.7))
        for r in (0.3, 0.6, 1.0)
    ],
    *[
        ("metallic_roughness", dict(base_color=1.0, metallic=1.0, roughness=r))
        for r in (0.2, 0.5, 1.0)
    ],
    # Diffuse + specular summed as the lecture does: conserving while k_d + A_spec <= 1.
    ("blinn_phong_normalized", dict(kd=0.5, f0=0.04, shininess=64)),
    ("ggx", dict(kd=0.5, f0=0.04, roughness=0.3)),
    ("metallic_roughness", dict(base_color=0.6, metallic=0.0, roughness=0.3)),
]


@pytest.mark.parametrize(
    "model,params",
    ENERGY_CONSERVING,
    ids=[f"{m}-{i}" for i, (m, _) in enumerate(ENERGY_CONSERVING)],
)
def test_energy_conservation(model: str, params: dict) -> None:
    """∫ f_r (n·l) dω <= 1 at every view angle, within the quadrature's error."""
    albedo = directional_albedo(model, **params)
    assert np.all(albedo <= 1.0 + QUADRATURE_TOL), dict(
        zip(VIEW_ANGLES, albedo.round(4), strict=True)
    )


def test_plain_phong_and_blinn_phong_are_not_energy_conserving() -> None:
    """Without normalisation, Phong (k_s (r·v)^s) and Blinn-Phong (k_s (n·h)^s) reflect more
    than they receive: at k_s = 1, s = 1 and v = n, A = 2π/3 ≈ 2.09 and ≈ 2.86."""
    phong = directional_albedo("phong", kd=0.0, ks=1.0, shininess=1.0)
    blinn = directional_albedo("blinn_phong", kd=0.0, ks=1.0, shininess=1.0)
    assert phong[0] == pytest.approx(2 * np.pi / 3, rel=1e-3)
    assert phong[0] > 2.0 and blinn[0] > 2.8
    # Even a modest k_s = 0.5 exceeds 1 at s = 1.
    assert directional_albedo("blinn_phong", kd=0.0, ks=0.5, shininess=1.0)[0] > 1.0


def test_summed_diffuse_and_specular_can_exceed_one() -> None:
    """The lecture's sum k_d/π + specular has no (1 - F) weighting: a white dielectric
    (k_d = 1, F0 = 0.04) reflects 1 + A_spec > 1, most at grazing views."""
    albedo = directional_albedo("metallic_roughness", base_color=1.0, metallic=0.0, roughness=0.3)
    assert albedo[0] > 1.03 and albedo[-1] > albedo[0]


# ----------------------------------------------------------------------------- API


def test_bad_inputs_raise_value_error_naming_the_parameter() -> None:
    n = np.tile(np.float32([0, 0, 1]), (4, 1))
    ok = dict(kd=0.5, f0=0.04, roughness=0.5)
    cases = [
        (dict(name="gxx"), "model name 'gxx'"),
        (dict(n=n[:, :2]), "^n must"),
        (dict(l=n * 2), "^l must be unit"),
        (dict(v=n[:3]), "^v must"),
        (dict(params=dict(kd=0.5, f0=0.04)), "parameter 'roughness'"),
        (dict(params=dict(ok, shininess=3.0)), "parameter 'shininess'"),
        (dict(params=dict(ok, roughness=1.5)), "^roughness must"),
        (dict(params=dict(ok, kd=np.ones((5, 3)))), "^kd must"),
        (dict(params=dict(ok, f0=np.nan)), "^f0 must"),
    ]
    for change, word in cases:
        args = dict(name="ggx", n=n, l=n, v=n, params=ok) | change
        with pytest.raises(ValueError, match=word):
            brdf.evaluate(args["name"], args["n"], args["l"], args["v"], **args["params"])
    with pytest.raises(ValueError, match="F_fresnel"):
        brdf.evaluate_term("F_fresnel", cos_theta=0.5, eta=1.5)
    with pytest.raises(ValueError, match="tangent"):
        brdf.evaluate(
            "ggx_anisotropic", n, n, n, kd=0, f0=0, roughness=0.5, anisotropy=0.5, tangent=n
        )


def test_explicit_device() -> None:
    """device= evaluates on that device (its pipeline is destroyed after the call)."""
    from vkrender.gpu.device import Device

    cfg = random_configs(seed=31, count=100)
    p = model_params("cook_torrance", cfg)
    with Device() as dev:
        mine = brdf.evaluate("cook_torrance", cfg["n"], cfg["l"], cfg["v"], device=dev, **p)
        dev.check_validation()
    shared = brdf.evaluate("cook_torrance", cfg["n"], cfg["l"], cfg["v"], **p)
    np.testing.assert_array_equal(mine, shared)


# ----------------------------------------------------------------------------- materials


def test_material_model_fields() -> None:
    m = Material(model="ggx_anisotropic", roughness=0.3, anisotropy=-0.5)
    assert m.model_id == BRDF_MODELS["ggx_anisotropic"]
    assert Material().model == DEFAULT_MODEL
    mr = Material.metallic_roughness((1.0, 0.5, 0.0), metallic=0.25, roughness=0.6)
    assert mr.model == "metallic_roughness" and mr.albedo == (1.0, 0.5, 0.0)
    np.testing.assert_allclose(mr.f0, [0.28, 0.155, 0.03])
    for kwargs, word in (
        (dict(model="velvet"), "model"),
        (dict(roughness=-0.1), "roughness"),
        (dict(metallic=2.0), "metallic"),
        (dict(anisotropy=1.5), "anisotropy"),
    ):
        with pytest.raises(ValueError, match=word):
            Material(**kwargs)


# ----------------------------------------------------------------------------- rendering

SIZE = 96
CAMERA = Camera(eye=(0.0, 0.3, 2.6), target=(0.0, 0.0, 0.0), fov_y_deg=45.0, near=0.1, far=20.0)
LIGHT = PointLight((1.2, 1.6, 2.0), color=(1.0, 0.95, 0.9), intensity=5.0)
AMBIENT = (0.03, 0.03, 0.03)
SPHERE_PARAMS = {
    "lambert": dict(kd=(0.7, 0.4, 0.2)),
    "phong": dict(kd=(0.5, 0.3, 0.2), ks=0.4, shininess=24.0),
    "blinn_phong": dict(kd=(0.5, 0.3, 0.2), ks=0.4, shininess=48.0),
    "blinn_phong_normalized": dict(kd=(0.5, 0.3, 0.2), f0=0.04, shininess=48.0),
    "cook_torrance": dict(kd=(0.4, 0.3, 0.2), f0=0.3, shininess=48.0),
    "ggx": dict(kd=(0.4, 0.3, 0.2), f0=0.3, roughness=0.35),
    "ggx_anisotropic": dict(kd=(0.2, 0.2, 0.3), f0=0.6, roughness=0.4, anisotropy=0.7),
    "metallic_roughness": dict(base_color=(0.95, 0.64, 0.54), metallic=0.8, roughness=0.4),
}


def sphere_material(model: str, p: dict) -> Material:
    if model == "metallic_roughness":
        return Material.metallic_roughness(p["base_color"], p["metallic"], p["roughness"])
    return Material(
        albedo=p["kd"],
        f0=p.get("f0", p.get("ks", 0.04)),
        shininess=p.get("shininess", 64.0),
        roughness=p.get("roughness", 0.5),
        anisotropy=p.get("anisotropy", 0.0),
        model=model,
    )


@pytest.mark.parametrize("model", list(SPHERE_PARAMS))
def test_rendered_sphere_matches_reference(renderer, model: str) -> None:
    """A UV sphere under one point light, per-pixel shading, each model: the linear radiance
    against the ray-cast reference of the same triangles, relative error < 1e-4 of
    max(|ref|, 1% of the image's peak) inside the silhouette; the coverage is identical."""
    assert set(SPHERE_PARAMS) == set(brdf.MODELS)
    mesh = uv_sphere(0.9, 64, 32)
    scene = Scene(ambient=AMBIENT, background=(0.0, 0.0, 0.0))
    scene.add(mesh, sphere_material(model, SPHERE_PARAMS[model]))
    scene.add_light(LIGHT)
    frame = renderer(SIZE, SIZE).render(scene, CAMERA)
    want = raycast.render_reference(
        mesh.positions.astype(np.float64),
        mesh.normals.astype(np.float64),
        mesh.indices,
        **raycast.camera_view(CAMERA, SIZE, SIZE),
        lights=[ref_shading.PointLight(LIGHT.position, LIGHT.radiance)],
        ambient=AMBIENT,
        model=model,
        params=SPHERE_PARAMS[model],
    )
    hit = want.tri_index >= 0
    assert np.array_equal(hit, frame.depth < 1.0)
    inside = raycast.interior(hit)
    gpu = frame.linear[..., :3].astype(np.float64)[inside]
    ref_px = want.color[inside]
    scale = np.maximum(np.abs(ref_px), 0.01 * ref_px.max())
    err = float(np.max(np.abs(gpu - ref_px) / scale))
    assert err < 1e-4, f"{model}: max relative error {err:.2e}"


# ----------------------------------------------------------------------------- gallery


# Each cell of the sheets compiles pipelines of its own (its material is compiled in), so
# the BRDF sheet and the other sheets are two tests, which the test runner's workers share.
def test_gallery_writes_the_labelled_brdf_sheet(tmp_path) -> None:
    """write_gallery: a models × roughness sheet covering every model."""
    from PIL import Image

    from vkrender.app import gallery

    assert sorted(gallery.ROWS) == sorted(BRDF_MODELS)
    size = 40
    paths = gallery.write_gallery(tmp_path / "g", size=size, sheets=["brdf_models"])
    assert [p.name for p in paths] == ["brdf_models.png"]
    sheet = np.asarray(Image.open(paths[0]).convert("RGB")).astype(int)
    assert sheet.shape[:2] == (
        gallery.HEADER + len(gallery.ROWS) * size,
        gallery.LABEL_WIDTH + len(gallery.ROUGHNESS_COLUMNS) * size,
    )
    labels = sheet[gallery.HEADER :, : gallery.LABEL_WIDTH]
    assert np.any(labels.min(axis=-1) > 150)  # light label text on the dark background
    for i in range(len(gallery.ROWS)):
        for j in range(len(gallery.ROUGHNESS_COLUMNS)):
            y, x = gallery.HEADER + i * size, gallery.LABEL_WIDTH + j * size
            cell = sheet[y : y + size, x : x + size]
            assert cell.std() > 5, (gallery.ROWS[i], j)  # a lit sphere, not an empty cell


def test_gallery_writes_the_other_sheets(tmp_path) -> None:
    """write_gallery: the F0 presets, the assets, the media, the colour figures and the
    path-traced panels, in that order after the BRDF sheet; the default is every sheet."""
    from PIL import Image

    from vkrender.app import gallery

    assert set(gallery.SHEETS) == {
        "brdf_models", "f0_presets", "assets", "media", "colour", "path_tracing"
    }  # fmt: skip
    size = 40
    others = [s for s in gallery.SHEETS if s != "brdf_models"]
    paths = gallery.write_gallery(tmp_path / "g", size=size, sheets=others)
    assert [p.name for p in paths] == [
        "f0_presets.png", "assets.png", "media.png", "colour.png", "path_tracing.png",
    ]  # fmt: skip
    presets = Image.open(paths[0])
    assert presets.width == gallery.F0_PER_ROW * size
    by_name = {p.name: p for p in paths}
    media = np.asarray(Image.open(by_name["media.png"]).convert("RGB")).astype(float)
    assert all(media[:-22, k * media.shape[1] // 3 :][:, :10].std() > 5 for k in range(3))
    panels = np.asarray(Image.open(by_name["path_tracing.png"]).convert("RGB")).astype(float)
    w = panels.shape[1] // 3
    raster, direct, bounced = (panels[:-22, k * w : (k + 1) * w].mean() for k in range(3))
    assert bounced > direct  # the indirect light the ambient term stands for
