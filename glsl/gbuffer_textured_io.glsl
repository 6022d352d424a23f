// Varyings of the textured G-buffer pass (gbuffer_textured.vert / .frag).
layout(location = 0) VKR_IO vec3 io_normal;          // world normal
layout(location = 1) flat VKR_IO uint io_instance;   // instance index
layout(location = 2) flat VKR_IO vec3 io_albedo;     // the instance's k_d
layout(location = 3) VKR_IO vec2 io_uv;              // texture coordinate (Vulkan's convention)
#ifdef VKR_NORMAL_MAPS
layout(location = 4) VKR_IO vec4 io_tangent;         // world tangent, w = handedness
#endif
layout(location = 5) VKR_IO vec3 io_color;           // vertex colour (white without)
