// Forward pass, fragment stage: per-fragment lighting in Phong mode, else the interpolated
// (Gouraud) or per-triangle (flat) colour. Writes the display colour (location 0) and the
// linear radiance (location 1); with VKR_AOV (forward_aov.frag) also the AOV targets
// (lib/aov_outputs.glsl).
#include "lib/display.glsl"
#include "lib/shading.glsl"
#include "lib/spec_ids.glsl"
#include "lib/aov_outputs.glsl"

layout(constant_id = SPEC_SHADING) const int SHADING = SHADING_PHONG;

#define VKR_IO in
#define VKR_SUFFIX
#include "forward_io.glsl"

layout(location = 0) out vec4 out_color;
layout(location = 1) out vec4 out_linear;

void main() {
    vec3 L;
    if (SHADING == SHADING_FLAT) {
        L = io_flat;
    } else if (SHADING == SHADING_GOURAUD) {
        L = io_gouraud;
    } else {
        vec3 x = io_world;
        L = shade(x, normalize(io_normal), normalize(view.eye.xyz - x),
                  instance_material(io_instance));
    }
    L = fog_apply(L, io_world);
    out_linear = vec4(L, 1.0);
    out_color = display_color(L);
    write_aovs(io_normal, io_instance);
}
