// Varyings of the forward pass, shared by its vertex, geometry and fragment stages.
// VKR_IO is `out` or `in`; VKR_SUFFIX is `[]` for the geometry stage's inputs.
layout(location = 0) VKR_IO vec3 io_world VKR_SUFFIX;          // world position
layout(location = 1) VKR_IO vec3 io_normal VKR_SUFFIX;         // world normal (unnormalised)
layout(location = 2) VKR_IO vec3 io_gouraud VKR_SUFFIX;        // per-vertex lighting
layout(location = 3) flat VKR_IO uint io_instance VKR_SUFFIX;  // instance index
layout(location = 4) flat VKR_IO vec3 io_flat VKR_SUFFIX;      // per-triangle lighting
