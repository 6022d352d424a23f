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
from ..scene.fog import fog_constants
from ..scene.lights import DirectionalLight, PointLight, SpotLight
from ..scene.scene import Scene, world_points
from .deform import Deformers
from .environment import EnvironmentMaps
from .scene_buffers import SceneBuffers
from .shadows import ShadowMaps, bounding_sphere


class PreparedScene(SceneBuffers):
    """A Scene uploaded once (`SceneBuffers`), its ``shadows`` and its ``environment``;
    ``features`` holds every specialisation constant the three decide."""

    def __init__(self, device: Device, scene: Scene, bake_lights: bool = True) -> None:
        super().__init__(device, scene, bake_lights)
        casters = [
            np.asarray(light.position, dtype=np.float64)
            for light in scene.lights
            if isinstance(light, (PointLight, SpotLight)) and light.shadows
        ]
        planes = [
            np.asarray(light.direction, dtype=np.float64)
            for light in scene.lights
            if isinstance(light, DirectionalLight) and light.shadows
        ]
        sphere = bounding_sphere(world_points(scene)) if planes else (np.zeros(3), 1.0)
        self.deformers = self.own(
            Deformers(device, self.vertices, self.vertex_record, self.deformed)
        )
        self.shadows = self.own(
            ShadowMaps(self, casters, self.vertex_layout, planes=planes, sphere=sphere)
        )
        self.environment = self.own(EnvironmentMaps(device, scene.environment))
        self.features.update(self.shadows.features())
        self.features.update(self.environment.features())
        self.features.update(fog_constants(scene.fog, scene.lights))
        if self.maps is not None:  # last: the set-up work above waits for the queue
            self.maps.submit_upload()
