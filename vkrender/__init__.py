"""vkrender: a small, tested, headless Vulkan renderer for Mesa lavapipe.

The scene side (`vkrender.scene`, `vkrender.color`) is pure numpy; `Renderer` (imported on
first use, since it loads the Vulkan loader) renders to numpy arrays.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .ao import AO
from .color import linear_to_srgb, srgb_to_linear
from .errors import (
    FormatError,
    NoDeviceError,
    SceneFileError,
    ShaderError,
    ValidationError,
    VkRenderError,
)
from .options import RenderOptions
from .package_data import package_version
from .scene import Camera, Mesh, cube, load_obj, plane, uv_sphere
from .scene.environment import Environment
from .scene.lights import DirectionalLight, PointLight, SpotLight
from .scene.materials import F0_PRESETS, Material
from .scene.scene import Instance, Scene, default_scene
from .scene.texture import Sampler, Texture

if TYPE_CHECKING:
    from .frame import Frame
    from .prepared import PreparedFrame
    from .renderer import Renderer

__version__ = package_version()
__all__ = [
    "AO",
    "Camera",
    "DirectionalLight",
    "Environment",
    "F0_PRESETS",
    "FormatError",
    "Frame",
    "Instance",
    "Material",
    "Mesh",
    "NoDeviceError",
    "PointLight",
    "PreparedFrame",
    "RenderOptions",
    "Renderer",
    "Sampler",
    "Scene",
    "SceneFileError",
    "ShaderError",
    "SpotLight",
    "Texture",
    "ValidationError",
    "VkRenderError",
    "cube",
    "default_scene",
    "linear_to_srgb",
    "load_obj",
    "plane",
    "srgb_to_linear",
    "uv_sphere",
]


def __getattr__(name: str) -> object:
    if name in ("Renderer", "PreparedFrame"):
        from . import renderer

        return getattr(renderer, name)
    if name == "Frame":
        from .frame import Frame

        return Frame
    raise AttributeError(f"module 'vkrender' has no attribute {name!r}")
