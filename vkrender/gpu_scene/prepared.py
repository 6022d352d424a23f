"""A scene on the GPU, whole: its buffers and texture maps, the shadow cubes of its
shadow-casting point lights and its prefiltered environment, with the specialisation
constants of all three.

`PreparedScene` is what a technique draws. It extends `SceneBuffers` (the geometry,
instances, lights and maps a technique binds) with the parts that are rendered or computed
from them: `Deformers` blend the meshes with morph targets or skins (the frame's first
passes), `ShadowMaps` draws the buffers' meshes, `EnvironmentMaps` prefilters the scene's
environment. Built here rather than inside `SceneBuffers`, so each of those modules
depends on the buffers and never the other way round.
"""

from __future__ import annotations

import numpy as np

from ..gpu.device import Device
from ..scene.lights import PointLight
from ..scene.scene import Scene
from .deform import Deformers
from .environment import EnvironmentMaps
from .scene_buffers import SceneBuffers
from .shadows import ShadowMaps


class PreparedScene(SceneBuffers):
    """A Scene uploaded once (`SceneBuffers`), its ``shadows`` and its ``environment``;
    ``features`` holds every specialisation constant the three decide."""

    def __init__(self, device: Device, scene: Scene, bake_lights: bool = True) -> None:
        super().__init__(device, scene, bake_lights)
        try:
            casters = [
                np.asarray(light.position, dtype=np.float64)
                for light in scene.lights
                if isinstance(light, PointLight) and light.shadows
            ]
            self.deformers = Deformers(device, self.vertices, self.vertex_record, self.deformed)
            try:
                self.shadows = ShadowMaps(self, casters, self.vertex_layout)
            except BaseException:
                self.deformers.close()
                raise
            try:
                self.environment = EnvironmentMaps(device, scene.environment)
            except BaseException:
                self.shadows.close()
                self.deformers.close()
                raise
        except BaseException:
            super().close()
            raise
        self.features.update(self.shadows.features())
        self.features.update(self.environment.features())

    def close(self) -> None:
        self.environment.close()
        self.shadows.close()
        self.deformers.close()
        super().close()
