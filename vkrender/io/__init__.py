"""Files in and out: scene files (TOML, glTF), images (PNG/JPEG, EXR/NPY), atomic writes.

Nothing here touches Vulkan: a file becomes a `vkrender.scene.Scene` (or an array becomes a
file) without a device, so every check on a file's contents runs before GPU work.
"""
