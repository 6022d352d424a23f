#version 460
#extension GL_GOOGLE_include_directive : require
// The deform pre-pass (vkrender.gpu_scene.deform): one deformed mesh's vertices blended
// from its rest shape into the scene's vertex buffer, before the frame's draws read it.
// Morph targets: p = p_rest + sum_t w_t dp_t, n likewise (glTF 2.0 §3.7.2.2). Skin, after
// it (§3.7.3): M = sum_i v_i J_i over up to eight influences, p' = M p, n' = inverse
// transpose of M's 3x3 times n, t' = M's 3x3 times t. The vertex buffer is read as floats:
// position at 0, normal at 3, the tangent (xyz, w kept) at push.tangent_offset (0: none).
layout(local_size_x = 64) in;

layout(std430, set = 0, binding = 0) readonly buffer Rest {
    vec4 rest[];  // per vertex: position (w 1), normal (w 0), tangent (w handedness)
};
layout(std430, set = 0, binding = 1) readonly buffer Deltas {
    vec4 deltas[];  // target t, vertex v: [2 (t V + v)] position delta, [+1] normal delta
};
layout(std430, set = 0, binding = 2) readonly buffer Influences {
    uvec4 joint_ids[];  // per vertex: JOINTS_0, JOINTS_1
};
layout(std430, set = 0, binding = 3) readonly buffer InfluenceWeights {
    vec4 joint_weights[];  // per vertex: WEIGHTS_0, WEIGHTS_1
};
layout(std430, set = 0, binding = 4) readonly buffer MorphWeights {
    float morph_weights[];
};
layout(std430, set = 0, binding = 5) readonly buffer JointMatrices {
    mat4 joint_matrices[];  // joint world matrix x inverse bind matrix
};
layout(std430, set = 0, binding = 6) writeonly buffer Vertices {
    float vertex_data[];
};

layout(push_constant) uniform DeformParams {
    uint vertex_count;
    uint first_float;     // the mesh's first vertex in vertex_data, in floats
    uint stride;          // floats per vertex record
    uint target_count;
    uint tangent_offset;  // floats from the record's start to the tangent, 0: none
    uint skinned;
} push;

void main() {
    uint v = gl_GlobalInvocationID.x;
    if (v >= push.vertex_count) {
        return;
    }
    vec3 p = rest[3 * v].xyz;
    vec3 n = rest[3 * v + 1].xyz;
    vec4 t = rest[3 * v + 2];
    for (uint k = 0; k < push.target_count; ++k) {
        float w = morph_weights[k];
        uint at = 2 * (k * push.vertex_count + v);
        p += w * deltas[at].xyz;
        n += w * deltas[at + 1].xyz;
    }
    if (push.skinned != 0u) {
        mat4 m = mat4(0.0);
        for (uint h = 0; h < 2; ++h) {
            uvec4 ids = joint_ids[2 * v + h];
            vec4 ws = joint_weights[2 * v + h];
            for (int c = 0; c < 4; ++c) {
                m += ws[c] * joint_matrices[ids[c]];
            }
        }
        p = (m * vec4(p, 1.0)).xyz;
        mat3 m3 = mat3(m);
        n = transpose(inverse(m3)) * n;
        t.xyz = m3 * t.xyz;
    }
    n = normalize(n);
    uint base = push.first_float + v * push.stride;
    for (int c = 0; c < 3; ++c) {
        vertex_data[base + c] = p[c];
        vertex_data[base + 3 + c] = n[c];
    }
    if (push.tangent_offset != 0u) {
        vec3 tn = normalize(t.xyz);
        for (int c = 0; c < 3; ++c) {
            vertex_data[base + push.tangent_offset + c] = tn[c];
        }
        vertex_data[base + push.tangent_offset + 3] = t.w;
    }
}
