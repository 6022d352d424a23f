"""`Renderer.render` keeps a scene's upload and recorded frame for the next call: an
unchanged scene uploads nothing the second time and renders what a fresh `prepare` of it
renders; any change the call can see (objects replaced, transforms, lights, ambient,
options) makes a new upload, and `forget` / `close` free what was kept."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from vkrender import Camera, DirectionalLight, Material, PointLight, Scene, cube, plane
from vkrender import prepared as prepared_module
from vkrender.scene.texture import Texture
from vkrender.scene.transforms import translate

W, H = 64, 48
VIEW = Camera(eye=(2.0, 2.5, 3.0), target=(0.0, 0.3, 0.0), fov_y_deg=45.0)
OTHER = Camera(eye=(-2.5, 1.5, 2.0), target=(0.0, 0.3, 0.0), fov_y_deg=50.0)


def textured_scene() -> Scene:
    checks = np.indices((16, 16)).sum(axis=0) % 2
    pixels = np.where(checks[..., None], [230, 40, 40, 255], [30, 30, 200, 255]).astype(np.uint8)
    scene = Scene(ambient=(0.1, 0.1, 0.1))
    scene.add(plane(4.0), Material(albedo_texture=Texture(pixels)))
    scene.add(cube(0.8), Material(albedo=(0.8, 0.7, 0.2)), translate((0.0, 0.4, 0.0)))
    scene.add_light(PointLight((1.5, 2.5, 1.0), intensity=4.0))
    return scene


@pytest.fixture
def uploads(monkeypatch) -> list[int]:
    """One entry for every scene upload (`PreparedScene`) a prepared frame makes."""
    made: list[int] = []
    real = prepared_module.PreparedScene

    def counting(*args, **kwargs):
        made.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(prepared_module, "PreparedScene", counting)
    return made


def fresh(renderer, scene: Scene, camera: Camera, **options) -> np.ndarray:
    with renderer.prepare(scene, camera, **options) as p:
        p.run()
        return p.frame().color


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_an_unchanged_scene_uploads_nothing_the_second_time(renderer, uploads, technique):
    r = renderer(W, H)
    scene = textured_scene()
    first = r.render(scene, VIEW, technique=technique).color
    second = r.render(scene, VIEW, technique=technique).color
    moved = r.render(scene, OTHER, technique=technique).color
    assert len(uploads) == 1
    np.testing.assert_array_equal(second, first)
    np.testing.assert_array_equal(first, fresh(r, scene, VIEW, technique=technique))
    np.testing.assert_array_equal(moved, fresh(r, scene, OTHER, technique=technique))
    assert np.mean(np.any(moved != first, axis=-1)) > 0.2  # the camera did move
    r.forget()


def test_every_change_render_can_see_makes_a_new_upload(renderer, uploads):
    r = renderer(W, H)
    scene = textured_scene()
    r.render(scene, VIEW)
    changes = [
        lambda s: s.instances.__setitem__(
            1, replace(s.instances[1], material=Material(albedo=(0.1, 0.8, 0.2)))
        ),
        lambda s: s.instances[1].transform.__setitem__((0, 3), 0.7),  # moved in place
        lambda s: s.add_light(DirectionalLight((0.0, -1.0, -0.3), intensity=0.5)),
        lambda s: setattr(s, "ambient", (0.3, 0.3, 0.3)),
        lambda s: s.instances.pop(),
    ]
    for change in changes:
        change(scene)
        before = len(uploads)
        got = r.render(scene, VIEW).color
        assert len(uploads) == before + 1
        np.testing.assert_array_equal(got, fresh(r, scene, VIEW))
    before = len(uploads)
    r.render(scene, VIEW, technique="deferred")  # other options
    r.render(replace_scene(scene), VIEW)  # an equal scene, but another object
    assert len(uploads) == before + 2
    r.forget()
    r.forget()  # twice is harmless


def replace_scene(scene: Scene) -> Scene:
    return Scene(list(scene.instances), list(scene.lights), scene.ambient, scene.background)


def test_forget_and_close_free_what_was_kept(renderer):
    from vkrender.renderer import Renderer

    r = Renderer(W, H, validation=True)
    try:
        r.render(textured_scene(), VIEW)
        assert len(r._prepared) == 1  # the kept frame, nothing else
        r.forget()
        assert not r._prepared
        plain = textured_scene()
        plain.instances[0] = replace(plain.instances[0], material=Material())
        r.render(plain, VIEW, occlusion_culling=True)
        assert not r._prepared  # never kept: each call starts without a last frame
        r.render(textured_scene(), VIEW)
    finally:
        r.close()
    assert not r._prepared


def test_a_material_replaced_by_an_equal_copy_still_uploads(renderer, uploads):
    """Objects are compared by identity: an equal copy is a new upload (and correct)."""
    r = renderer(W, H)
    scene = textured_scene()
    r.render(scene, VIEW)
    first = scene.instances[0]
    scene.instances[0] = replace(first, material=replace(first.material))
    r.render(scene, VIEW)
    assert len(uploads) == 2
    r.forget()
