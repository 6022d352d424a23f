"""glTF animations: a loaded pose equals numpy's composition of the asset's keyframes,
evaluated here with the spec's formulas (STEP, LINEAR, slerp, CUBICSPLINE); `pose(T)`
re-poses a prepared frame without re-recording it; bad indices and times are refused."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from vkrender.errors import SceneFileError, VkRenderError
from vkrender.gltf import load
from vkrender.io import gltf_assets as A
from vkrender.scene.scene import Instance

TIMES = [-0.5, 0.0, 0.25, 0.5, 0.75, 1.0, 1.7, 2.0, 2.5, 4.0]


def _span(times, t):
    """(k, u): t in [t_k, t_k+1), u its fraction; None outside the span."""
    if t <= times[0] or t >= times[-1]:
        return None
    k = int(np.searchsorted(times, t, side="right") - 1)
    return k, (t - times[k]) / (times[k + 1] - times[k])


def _clamped(times, values, t):
    return values[0] if t <= times[0] else values[-1]


def linear(times, values, t):
    s = _span(times, t)
    if s is None:
        return _clamped(times, values, t).astype(np.float64)
    k, u = s
    return (1 - u) * values[k] + u * values[k + 1]


def step(times, values, t):
    s = _span(times, t)
    return (_clamped(times, values, t) if s is None else values[s[0]]).astype(np.float64)


def spec_slerp(times, quats, t):
    s = _span(times, t)
    if s is None:
        return _clamped(times, quats, t).astype(np.float64)
    k, u = s
    a, b = quats[k].astype(np.float64), quats[k + 1].astype(np.float64)
    d = float(a @ b)
    angle, sign = math.acos(min(abs(d), 1.0)), math.copysign(1.0, d)
    return (math.sin(angle * (1 - u)) * a + sign * math.sin(angle * u) * b) / math.sin(angle)


def hermite(times, keys, t):
    s = _span(times, t)
    if s is None:
        return _clamped(times, keys, t)[1].astype(np.float64)
    k, u = s
    td = times[k + 1] - times[k]
    return (
        (2 * u**3 - 3 * u**2 + 1) * keys[k, 1]
        + td * (u**3 - 2 * u**2 + u) * keys[k, 2]
        + (-2 * u**3 + 3 * u**2) * keys[k + 1, 1]
        + td * (u**3 - u**2) * keys[k + 1, 0]
    )


def trs(t, q, s):
    x, y, z, w = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    m = np.eye(4)
    m[:3, :3] = r @ np.diag(s)
    m[:3, 3] = t
    return m


def dance_worlds(t):
    spinner = trs(
        step(A.HOP_TIMES, A.HOP_TRANSLATIONS, t),
        spec_slerp(A.SPIN_TIMES, A.SPIN_ROTATIONS, t),
        np.ones(3),
    )
    bob = spinner @ trs(
        hermite(A.BOB_TIMES, A.BOB_CUBIC, t),
        (0.0, 0.0, 0.0, 1.0),
        linear(A.GROW_TIMES, A.GROW_SCALES, t),
    )
    return spinner, bob


@pytest.fixture(scope="module")
def boxes(tmp_path_factory):
    return A.animated_boxes(tmp_path_factory.mktemp("anim") / "boxes.glb")


@pytest.mark.parametrize("t", TIMES)
def test_pose_at_time_equals_the_spec_formulas(boxes, t):
    loaded = load(boxes, animation=0, time=t)
    spinner, bob = loaded.scene.instances
    want_spinner, want_bob = dance_worlds(t)
    np.testing.assert_allclose(spinner.transform, want_spinner, atol=2e-6)
    np.testing.assert_allclose(bob.transform, want_bob, atol=2e-6)
    assert loaded.time == t and loaded.animation == 0


def test_rest_pose_without_animation_and_second_animation(boxes):
    rest = load(boxes)
    np.testing.assert_allclose(rest.scene.instances[0].transform, np.eye(4))
    assert [a.name for a in rest.animations] == ["dance", "shuffle"]
    assert rest.animations[0].duration == pytest.approx(3.0)
    shuffled = load(boxes, animation=1, time=0.25)
    np.testing.assert_allclose(shuffled.scene.instances[0].transform[:3, 3], (0, 0, 0.25), 1e-6)


def test_pose_in_place_matches_a_fresh_load(boxes):
    loaded = load(boxes, animation=0, time=0.0)
    for t in (0.75, 2.2, 0.1):
        loaded.pose(t)
        fresh = load(boxes, animation=0, time=t)
        for a, b in zip(loaded.scene.instances, fresh.scene.instances, strict=True):
            np.testing.assert_allclose(a.transform, b.transform, atol=1e-12)
    loaded.pose(0.5, animation=1)
    np.testing.assert_allclose(loaded.scene.instances[0].transform[:3, 3], (0, 0, 0.5), 1e-6)


def test_prepared_frame_follows_pose_without_re_recording(boxes, renderer):
    r = renderer(64, 48)
    loaded = load(boxes, animation=0, time=0.0)
    camera = load(boxes, animation=0, time=1.7).camera()
    prepared = r.prepare(loaded.scene, camera)
    try:
        recorded = prepared.commands
        prepared.run()
        at_zero = prepared.frame().linear.copy()
        loaded.pose(1.7)
        prepared.run()
        posed = prepared.frame().linear.copy()
        assert prepared.commands is recorded
    finally:
        prepared.close()
    fresh = r.render(load(boxes, animation=0, time=1.7).scene, camera).linear
    np.testing.assert_allclose(posed, fresh, atol=1e-6)
    assert np.abs(at_zero - posed).max() > 0.05  # the pose moved something on screen


def test_changed_instances_need_a_new_prepare(boxes, renderer):
    r = renderer(32, 24)
    loaded = load(boxes)
    prepared = r.prepare(loaded.scene, loaded.camera())
    try:
        inst = loaded.scene.instances[0]
        copy = replace(inst.mesh, name="another")
        loaded.scene.instances[0] = Instance(copy, inst.material, inst.transform)
        with pytest.raises(VkRenderError, match="another mesh or material"):
            prepared.run()
    finally:
        prepared.close()


@pytest.mark.parametrize(
    "kwargs, problem",
    [
        ({"animation": 2}, r"animation 2 asked for, the file has animations 0\.\.1"),
        ({"animation": -1}, "animation -1 asked for"),
        ({"animation": "0"}, "animation index must be an integer"),
        ({"time": math.nan}, "finite number of seconds"),
        ({"animation": 0, "time": math.inf}, "finite number of seconds"),
    ],
)
def test_bad_animation_or_time(boxes, kwargs, problem):
    with pytest.raises(SceneFileError, match=problem) as err:
        load(boxes, **kwargs)
    assert "boxes.glb" in str(err.value)


def test_bad_pose_time_and_file_without_animations(boxes, tmp_path):
    loaded = load(boxes)
    with pytest.raises(SceneFileError, match="finite number"):
        loaded.pose(math.nan)
    with pytest.raises(SceneFileError, match="animation 3 asked for"):
        loaded.pose(1.0, animation=3)
    still = A.nested_hierarchy(tmp_path / "still.glb")
    with pytest.raises(SceneFileError, match="the file has no animations"):
        load(still, time=1.0)
