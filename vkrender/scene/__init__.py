"""Scene description: meshes, camera and transforms (pure numpy, no Vulkan)."""

from .camera import Camera
from .geometry import Mesh, cube, face_normals, load_obj, plane, uv_sphere, vertex_normals
from .transforms import (
    look_at,
    normal_matrix,
    orthographic,
    perspective,
    rotate,
    rotate_x,
    rotate_y,
    rotate_z,
    scale,
    transform_normals,
    transform_points,
    translate,
)

__all__ = [
    "Camera",
    "Mesh",
    "cube",
    "face_normals",
    "load_obj",
    "plane",
    "uv_sphere",
    "vertex_normals",
    "look_at",
    "normal_matrix",
    "orthographic",
    "perspective",
    "rotate",
    "rotate_x",
    "rotate_y",
    "rotate_z",
    "scale",
    "transform_normals",
    "transform_points",
    "translate",
]
