"""The scene on the GPU: buffers, textures, environment maps, shadow maps and the camera's
constants, uploaded once and owned together by a `PreparedScene`."""
