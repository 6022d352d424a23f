// Varyings of the G-buffer pass: only what gbuffer.frag stores. Every varying costs
// lavapipe a store per shaded vertex and a plane equation per triangle, so the pass does not
// share the forward pass's five. VKR_IO is `out` (vertex stage) or `in` (fragment stage).
layout(location = 0) VKR_IO vec3 io_normal;          // world normal (unit at the vertices)
layout(location = 1) flat VKR_IO uint io_instance;   // instance index
layout(location = 2) flat VKR_IO vec3 io_albedo;     // the instance's k_d
