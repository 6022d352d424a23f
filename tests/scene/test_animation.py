"""Animation samplers against glTF 2.0's Appendix C, written out here: STEP, LINEAR (and
slerp with the sign of the dot product), CUBICSPLINE (Hermite with td-scaled tangents),
at keyframes, between them and outside their span; bad keyframes refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vkrender.scene.animation import Sampler, slerp

TIMES = np.array([0.0, 0.4, 1.5, 2.0])
VALUES = np.array([[0.0, 1.0], [2.0, -1.0], [2.5, 0.5], [-1.0, 0.0]])
PROBES = [-1.0, 0.0, 0.1, 0.4, 0.77, 1.5, 1.99, 2.0, 7.0]


def _segment(t):
    k = int(np.clip(np.searchsorted(TIMES, t, side="right") - 1, 0, len(TIMES) - 2))
    return k, (t - TIMES[k]) / (TIMES[k + 1] - TIMES[k])


@pytest.mark.parametrize("t", PROBES)
def test_step_and_linear(t):
    step = Sampler(TIMES, VALUES, "STEP").sample(t)
    linear = Sampler(TIMES, VALUES, "LINEAR").sample(t)
    if t <= TIMES[0]:
        want_step = want_linear = VALUES[0]
    elif t >= TIMES[-1]:
        want_step = want_linear = VALUES[-1]
    else:
        k, u = _segment(t)
        want_step = VALUES[k]
        want_linear = VALUES[k] * (1 - u) + VALUES[k + 1] * u
    np.testing.assert_allclose(step, want_step, atol=1e-12)
    np.testing.assert_allclose(linear, want_linear, atol=1e-12)


def _spec_slerp(a, b, t):
    """Appendix C: d = a·b, angle = acos(|d|), s = sign(d)."""
    d = float(np.dot(a, b))
    angle = math.acos(min(abs(d), 1.0))
    s = 1.0 if d >= 0 else -1.0
    return (math.sin(angle * (1 - t)) * a + s * math.sin(angle * t) * b) / math.sin(angle)


def _quat_y(deg):
    return np.array([0.0, math.sin(math.radians(deg) / 2), 0.0, math.cos(math.radians(deg) / 2)])


@pytest.mark.parametrize("t", [0.0, 0.3, 1.0, 1.25, 2.0, 3.0])
def test_rotation_slerp_takes_the_short_arc(t):
    times = np.array([0.0, 1.0, 2.0])
    quats = np.stack([_quat_y(0), _quat_y(120), _quat_y(330)])  # q1 · q2 < 0
    got = Sampler(times, quats, "LINEAR", rotation=True).sample(t)
    if t >= 2.0:
        want = quats[2]
    elif t >= 1.0:
        want = _spec_slerp(quats[1], quats[2], t - 1.0)
    else:
        want = _spec_slerp(quats[0], quats[1], t)
    # q and -q are one rotation: compare up to sign.
    assert min(np.abs(got - want).max(), np.abs(got + want).max()) < 1e-12
    assert abs(np.linalg.norm(got) - 1.0) < 1e-12
    if 1.0 < t < 2.0:  # the short arc from 120° to 330° passes below 120° (−150°)
        angle = 2 * math.degrees(math.atan2(got[1], got[3]))
        assert (angle - 120.0) % 360.0 > 180.0


def test_slerp_of_equal_quaternions_is_that_quaternion():
    q = _quat_y(40)
    np.testing.assert_allclose(slerp(q, q, 0.3), q, atol=1e-12)
    np.testing.assert_allclose(slerp(q, -q, 0.3), q, atol=1e-12)


@pytest.mark.parametrize("t", PROBES)
def test_cubicspline_hermite(t):
    rng = np.random.default_rng(3)
    keys = rng.normal(size=(len(TIMES), 3, 2))  # in-tangent, value, out-tangent
    got = Sampler(TIMES, keys, "CUBICSPLINE").sample(t)
    if t <= TIMES[0]:
        want = keys[0, 1]
    elif t >= TIMES[-1]:
        want = keys[-1, 1]
    else:
        k, u = _segment(t)
        td = TIMES[k + 1] - TIMES[k]
        want = (
            (2 * u**3 - 3 * u**2 + 1) * keys[k, 1]
            + td * (u**3 - 2 * u**2 + u) * keys[k, 2]
            + (-2 * u**3 + 3 * u**2) * keys[k + 1, 1]
            + td * (u**3 - u**2) * keys[k + 1, 0]
        )
    np.testing.assert_allclose(got, want, atol=1e-12)


def test_cubicspline_rotation_is_normalised():
    keys = np.zeros((2, 3, 4))
    keys[0, 1], keys[1, 1] = _quat_y(0), _quat_y(90)
    got = Sampler(np.array([0.0, 1.0]), keys, "CUBICSPLINE", rotation=True).sample(0.5)
    assert abs(np.linalg.norm(got) - 1.0) < 1e-12


@pytest.mark.parametrize(
    "times, values, interpolation, problem",
    [
        ([0.0, 0.0], [[1.0], [2.0]], "LINEAR", "strictly increasing"),
        ([0.0, np.nan], [[1.0], [2.0]], "LINEAR", "finite"),
        ([0.0, 1.0], [[1.0]], "LINEAR", "need values of shape"),
        ([0.0, 1.0], [[1.0], [2.0]], "CUBICSPLINE", "need values of shape"),
        ([0.0, 1.0], [[1.0], [2.0]], "BEZIER", "interpolation must be"),
        ([0.0, 1.0], [[1.0], [np.inf]], "STEP", "values must be finite"),
    ],
)
def test_bad_keyframes_refused(times, values, interpolation, problem):
    with pytest.raises(ValueError, match=problem):
        Sampler(np.array(times), np.array(values), interpolation)


def test_time_must_be_finite():
    s = Sampler(TIMES, VALUES)
    with pytest.raises(ValueError, match="finite"):
        s.sample(math.nan)
