// Varyings of the textured forward pass (forward_textured.vert / .frag): the untextured
// ones the Phong path reads, plus the texture coordinate and the world tangent.
layout(location = 0) VKR_IO vec3 io_world;          // world position
layout(location = 1) VKR_IO vec3 io_normal;         // world normal (unnormalised)
layout(location = 2) VKR_IO vec2 io_uv;             // texture coordinate (Vulkan's convention)
layout(location = 3) flat VKR_IO uint io_instance;  // instance index
#ifdef VKR_NORMAL_MAPS
layout(location = 4) VKR_IO vec4 io_tangent;        // world tangent, w = handedness
#endif
layout(location = 5) VKR_IO vec4 io_color;          // vertex colour (white without)
