// Ray casting through the host-built BVH (vkrender.scene.bvh): a flat node array walked with
// a small stack, nearer child first, and the watertight ray-triangle test of Woop, Benthin
// and Wald (2013), which never lets a ray slip between two triangles sharing an edge.
// The including shader declares the buffers `bvh_nodes` and `bvh_triangles` (below) first.
#ifndef VKR_BVH_GLSL
#define VKR_BVH_GLSL

// One node: a leaf holds triangles first .. first + count - 1; an interior node (count 0)
// has children first and first + 1.
struct BvhNode {
    vec3 lo;
    int first;
    vec3 hi;
    int count;
};

// A triangle's world-space vertices, in the leaves' order (w unused).
struct BvhTriangle {
    vec4 v0;
    vec4 v1;
    vec4 v2;
};

layout(set = 0, binding = 0, std430) readonly buffer BvhNodes {
    BvhNode bvh_nodes[];
};

layout(set = 0, binding = 1, std430) readonly buffer BvhTriangles {
    BvhTriangle bvh_triangles[];
};

#define BVH_STACK 64

// A ray prepared for the watertight test: the axis kz of d's largest component, kx and ky
// the others (keeping the winding), the shear that maps d onto +z.
struct Ray {
    vec3 o;
    vec3 d;
    vec3 inv_d;
    mat3 perm;  // (kx, ky, kz) components of a vector, without dynamic indexing
    vec3 shear;
};

// The unit vector along axis k.
vec3 axis_vector(int k) {
    return vec3(equal(ivec3(k), ivec3(0, 1, 2)));
}

Ray make_ray(vec3 o, vec3 d) {
    Ray r;
    r.o = o;
    r.d = d;
    r.inv_d = 1.0 / d;
    vec3 a = abs(d);
    int kz = a.x > a.y ? (a.x > a.z ? 0 : 2) : (a.y > a.z ? 1 : 2);
    int kx = (kz + 1) % 3;
    int ky = (kx + 1) % 3;
    if (d[kz] < 0.0) {
        int tmp = kx;
        kx = ky;
        ky = tmp;
    }
    r.perm = transpose(mat3(axis_vector(kx), axis_vector(ky), axis_vector(kz)));
    vec3 dp = r.perm * d;
    r.shear = vec3(dp.x / dp.z, dp.y / dp.z, 1.0 / dp.z);
    return r;
}

// Woop et al.'s test: the hit distance and barycentrics (of v0, v1, v2) where the ray meets
// triangle i inside (0, t_max), else t = -1.
vec4 intersect_triangle(Ray r, uint i, float t_max) {
    BvhTriangle tri = bvh_triangles[i];
    vec3 a = r.perm * (tri.v0.xyz - r.o);
    vec3 b = r.perm * (tri.v1.xyz - r.o);
    vec3 c = r.perm * (tri.v2.xyz - r.o);
    vec3 s = r.shear;
    float ax = a.x - s.x * a.z, ay = a.y - s.y * a.z;
    float bx = b.x - s.x * b.z, by = b.y - s.y * b.z;
    float cx = c.x - s.x * c.z, cy = c.y - s.y * c.z;
    float u = cx * by - cy * bx;
    float v = ax * cy - ay * cx;
    float w = bx * ay - by * ax;
    if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) {
        return vec4(-1.0);
    }
    float det = u + v + w;
    if (det == 0.0) {
        return vec4(-1.0);
    }
    float t = (u * a.z + v * b.z + w * c.z) * s.z / det;
    if (!(t > 0.0 && t < t_max)) {
        return vec4(-1.0);
    }
    return vec4(t, vec3(u, v, w) / det);
}

const float BVH_MISS = 3.4e38;  // beyond any t_max the tracer uses (at most BVH_FAR)
const float BVH_FAR = 3.0e38;

// Entry distance of the ray into a node's box, or BVH_MISS when it misses.
float enter_box(Ray r, vec3 lo, vec3 hi, float t_max) {
    vec3 t0 = (lo - r.o) * r.inv_d;
    vec3 t1 = (hi - r.o) * r.inv_d;
    vec3 tn = min(t0, t1);
    vec3 tf = max(t0, t1);
    float t_near = max(max(tn.x, tn.y), max(tn.z, 0.0));
    float t_far = min(min(tf.x, tf.y), min(tf.z, t_max));
    // Robust to rounding at box faces (Ize 2013): widen the far distance by 2 ulp-ish.
    return t_near <= t_far * 1.00000024 ? t_near : BVH_MISS;
}

// The nearest hit within (0, t_max): xyz barycentrics, w its distance, and the triangle
// (in leaf order) in `tri`; w = -1 for none. `any_hit`: stop at the first hit (shadows).
// A node's box is read once, by its parent's test; the stack keeps each deferred child's
// entry distance, so a pop tests it against the shrunken t_max without reading it again.
vec4 trace_bvh(Ray r, float t_max, bool any_hit, out uint tri) {
    int stack[BVH_STACK];
    float stack_t[BVH_STACK];
    int top = 0;
    int node = 0;
    vec4 best = vec4(0.0, 0.0, 0.0, -1.0);
    tri = 0u;
    if (enter_box(r, bvh_nodes[0].lo, bvh_nodes[0].hi, t_max) > t_max) {
        return best;
    }
    while (true) {
        int first = bvh_nodes[node].first;
        int count = bvh_nodes[node].count;
        if (count > 0) {
            for (int j = 0; j < count; ++j) {
                uint i = uint(first + j);
                vec4 h = intersect_triangle(r, i, t_max);
                if (h.x > 0.0) {
                    t_max = h.x;
                    best = vec4(h.yzw, h.x);
                    tri = i;
                    if (any_hit) {
                        return best;
                    }
                }
            }
        } else {
            float tl = enter_box(r, bvh_nodes[first].lo, bvh_nodes[first].hi, t_max);
            float tr = enter_box(r, bvh_nodes[first + 1].lo, bvh_nodes[first + 1].hi, t_max);
            bool hit_l = tl <= t_max;
            bool hit_r = tr <= t_max;
            if (hit_l && hit_r) {
                bool left_first = tl <= tr;
                stack[top] = left_first ? first + 1 : first;
                stack_t[top] = left_first ? tr : tl;
                top++;
                node = left_first ? first : first + 1;
                continue;
            }
            if (hit_l || hit_r) {
                node = hit_l ? first : first + 1;
                continue;
            }
        }
        // Pop until a node the ray still reaches within the current t_max.
        bool found = false;
        while (top > 0) {
            --top;
            if (stack_t[top] <= t_max) {
                node = stack[top];
                found = true;
                break;
            }
        }
        if (!found) {
            break;
        }
    }
    return best;
}

#endif
