// Ray traversal for the compute-shader ray tracers: the two-level structure built on the CPU
// (src/trace/accel, src/trace/scene_data.rs) and watertight intersection, mirroring the CPU twin.
// Bindings 11-17 of set 0. The bottom level is a BVH of boxes, or with ACCEL_SPHERES a tree
// of spheres, or with ACCEL_GRID a uniform grid (build-time variants: each scene's shader
// holds one traversal and binds only its buffers).

const float FAR_TRACE = 3.4028235e38;

// A tree node, 32 bytes. Boxes: a.xyz min, b.xyz max. Spheres: a.xyz centre, b.x radius.
// a.w is the index (second child, or first triangle) and the count (0 for an interior
// node) is b.w for boxes, b.y for spheres, both as raw bits.
struct Node {
    vec4 a;
    vec4 b;
};
layout(std430, set = 0, binding = 11) readonly buffer TopNodes { Node items[]; } b_top;
struct TraceInstance {
    vec4 to_world[3];  // rows of the 3x4 object-to-camera-relative-world matrix
    vec4 to_object[3]; // and of its inverse
    uvec4 info;        // x mesh, y material
};
layout(std430, set = 0, binding = 12) readonly buffer TraceInstances { TraceInstance items[]; } b_trace_instances;
layout(std430, set = 0, binding = 13) readonly buffer BottomNodes { Node items[]; } b_nodes;
struct Triangle {
    vec4 a;
    vec4 b;
    vec4 c;
};
layout(std430, set = 0, binding = 14) readonly buffer Triangles { Triangle items[]; } b_triangles;
struct TraceMesh {
    uvec4 offsets;     // x first node, y first triangle, z first grid word
    vec4 grid_min;
    vec4 grid_cell;
    uvec4 grid_dims;
};
layout(std430, set = 0, binding = 16) readonly buffer TraceMeshes { TraceMesh items[]; } b_meshes;
#ifdef ACCEL_GRID
// Per grid mesh, from offsets.z: cell_start (cells + 1 words), then the cells' triangle lists.
layout(std430, set = 0, binding = 17) readonly buffer GridCells { uint items[]; } b_grid;
#endif

// Per-ray work, for the statistics.
uint g_nodes = 0u;
uint g_tests = 0u;
// Loop iterations of this invocation, every loop counted. llvmpipe (Mesa 22.3) ends every
// loop of an invocation once 65535 iterations have run in all (a hang guard), which would cut
// rays short without a word: the caller compares this count with its budget and has the
// work redone in smaller batches.
uint g_iters = 0u;

struct Ray {
    vec3 o;
    vec3 d;
    vec3 inv;     // 1 / d, a zero component made tiny (no 0 * inf = NaN in the slab test)
    // Woop's permutation and shear as three rows: a vertex v - o maps to (m0.v, m1.v, m2.v),
    // the ray running along +z. Rows of 0, 1 and the shear, so each dot product is the
    // textbook v[kx] - Sx v[kz] with no vector indexed by a variable (slow on SIMD CPUs).
    vec3 m0;
    vec3 m1;
    vec3 m2;
};

Ray make_ray(vec3 o, vec3 d) {
    Ray r;
    r.o = o;
    r.d = d;
    vec3 safe = mix(d, vec3(1e-30) * sign(d + vec3(1e-38)), lessThan(abs(d), vec3(1e-30)));
    r.inv = 1.0 / safe;
    vec3 a = abs(d);
    int kz = (a.x >= a.y && a.x >= a.z) ? 0 : (a.y >= a.z ? 1 : 2);
    int kx = (kz + 1) % 3;
    int ky = (kz + 2) % 3;
    float dz = kz == 0 ? d.x : (kz == 1 ? d.y : d.z);
    if (dz < 0.0) {
        int s = kx;
        kx = ky;
        ky = s;
    }
    vec3 ex = vec3(equal(ivec3(kx), ivec3(0, 1, 2)));
    vec3 ey = vec3(equal(ivec3(ky), ivec3(0, 1, 2)));
    vec3 ez = vec3(equal(ivec3(kz), ivec3(0, 1, 2)));
    float sx = dot(d, ex) / dz;
    float sy = dot(d, ey) / dz;
    r.m0 = ex - sx * ez;
    r.m1 = ey - sy * ez;
    r.m2 = ez / dz;
    return r;
}

// a*b - c*d with one rounding's error (Kahan's algorithm with fma): the sign is right
// wherever the exact value is not zero, so neighbouring triangles agree on shared edges.
float diff_of_products(float a, float b, float c, float d) {
    precise float w = c * d;
    precise float e = fma(-c, d, w);
    precise float f = fma(a, b, -w);
    return f + e;
}

// Woop, Benthin and Wald's watertight test; t in (t_min, t_max). uv: weights of b and c.
bool intersect(Ray r, vec3 a, vec3 b, vec3 c, float t_min, float t_max, out float t, out vec2 uv) {
    g_tests += 1u;
    a -= r.o;
    b -= r.o;
    c -= r.o;
    precise float ax = dot(r.m0, a);
    precise float ay = dot(r.m1, a);
    precise float bx = dot(r.m0, b);
    precise float by = dot(r.m1, b);
    precise float cx = dot(r.m0, c);
    precise float cy = dot(r.m1, c);
    precise float u = cx * by - cy * bx;
    precise float v = ax * cy - ay * cx;
    precise float w = bx * ay - by * ax;
    if (u == 0.0 || v == 0.0 || w == 0.0) {
        u = diff_of_products(cx, by, cy, bx);
        v = diff_of_products(ax, cy, ay, cx);
        w = diff_of_products(bx, ay, by, ax);
    }
    if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) {
        return false;
    }
    precise float det = u + v + w;
    if (det == 0.0 || isinf(det) || isnan(det)) {
        return false;
    }
    precise float ts = u * dot(r.m2, a) + v * dot(r.m2, b) + w * dot(r.m2, c);
    float inv = 1.0 / det;
    t = ts * inv;
    uv = vec2(v, w) * inv;
    return t > t_min && t < t_max;
}

// Where the ray enters node n's volume within (t_min, t_max), or -1.
float enter_box(Ray r, Node n, float t_min, float t_max) {
    vec3 t0 = (n.a.xyz - r.o) * r.inv;
    vec3 t1 = (n.b.xyz - r.o) * r.inv;
    vec3 near = min(t0, t1);
    vec3 far = max(t0, t1);
    float enter = max(max(near.x, near.y), max(near.z, t_min));
    float exit = min(min(far.x, far.y), min(far.z, t_max));
    return enter <= exit ? enter : -1.0;
}

float enter_sphere(Ray r, Node n, float t_min, float t_max) {
    vec3 oc = n.a.xyz - r.o;
    float dd = dot(r.d, r.d);
    float b = dot(oc, r.d) / dd;
    vec3 q = oc - r.d * b;
    float miss2 = n.b.x * n.b.x - dot(q, q);
    if (!(miss2 >= 0.0)) {
        return -1.0;
    }
    float h = sqrt(miss2 / dd);
    return (b + h >= t_min && b - h <= t_max) ? max(b - h, t_min) : -1.0;
}

float enter_node(Ray r, Node n, bool spheres, float t_min, float t_max) {
    g_nodes += 1u;
    return spheres ? enter_sphere(r, n, t_min, t_max) : enter_box(r, n, t_min, t_max);
}

uint node_count(Node n, bool spheres) {
    return floatBitsToUint(spheres ? n.b.y : n.b.w);
}

// The closest hit so far: t, the instance, the triangle (global index) and its weights.
struct Hit {
    float t;
    uint instance;
    uint triangle;
    vec2 uv;
};

// Deep enough for any tree the CPU builds (it stops splitting at depth 60).
const uint STACK = 64u;

// Goes on into the children the ray enters (entry t >= 0): the nearer one next (`node`, its
// data in `n`), the farther pushed with its entry t; `descended` is false for neither.
#define ORDER_CHILDREN(ia, ib, na, nb, ta, tb, descended) \
    descended = true; \
    if ((ta) >= 0.0 && (tb) >= 0.0) { \
        bool a_first = (ta) <= (tb); \
        uint slot = min(top, STACK - 1u); \
        stack[slot] = a_first ? (ib) : (ia); \
        stack_t[slot] = a_first ? (tb) : (ta); \
        top = min(top + 1u, STACK); \
        node = a_first ? (ia) : (ib); \
        n = a_first ? (na) : (nb); \
    } else if ((ta) >= 0.0 || (tb) >= 0.0) { \
        node = (ta) >= 0.0 ? (ia) : (ib); \
        n = (ta) >= 0.0 ? (na) : (nb); \
    } else { \
        descended = false; \
    }

// Pops the next pushed subtree the ray can still reach (entered before `limit`) into `node`;
// `popped` is false when none is left. A macro over the walk's own stack (stack, stack_t,
// top): GLSL passes arrays to functions by copy.
#define POP_REACHABLE(limit) \
    bool popped = false; \
    while (top > 0u) { \
        g_iters += 1u; \
        top -= 1u; \
        if (stack_t[top] <= (limit)) { \
            node = stack[top]; \
            popped = true; \
            break; \
        } \
    }

// Leaf triangles [first, first + count) of mesh `tri_base`, against the ray; `any`: stop at one.
// Triangle i against the ray within (t_min, h.t); a hit becomes h.
bool test_triangle(Ray r, uint i, float t_min, inout Hit h, uint instance) {
    g_iters += 1u;
    // Only xyz: loading the whole struct would fetch the unused w lanes too.
    vec3 ta = b_triangles.items[i].a.xyz;
    vec3 tb = b_triangles.items[i].b.xyz;
    vec3 tc = b_triangles.items[i].c.xyz;
    float t;
    vec2 uv;
    if (!intersect(r, ta, tb, tc, t_min, h.t, t, uv)) {
        return false;
    }
    h.t = t;
    h.instance = instance;
    h.triangle = i;
    h.uv = uv;
    return true;
}

bool test_triangles(Ray r, uint first, uint count, float t_min, inout Hit h, uint instance, bool any) {
    bool found = false;
    for (uint i = first; i < first + count; ++i) {
        if (test_triangle(r, i, t_min, h, instance)) {
            found = true;
            if (any) {
                return true;
            }
        }
    }
    return found;
}

// A tree of boxes or spheres (nodes from `base`, triangles from `tri_base`), nearer child
// first with a short stack; the order and the culling of `accel::bvh::walk`. The node visited is
// carried from its parent's test rather than loaded again, and a pushed subtree keeps the t
// where the ray enters it: it is skipped on popping once a hit is nearer (the same test as
// testing its box again against the shorter ray, without the loads).
bool walk_tree(Ray r, uint base, uint tri_base, bool spheres, float t_min, inout Hit h, uint instance, bool any) {
    uint stack[STACK];
    float stack_t[STACK];
    uint top = 0u;
    uint node = 0u;
    Node n = b_nodes.items[base];
    if (node_count(n, spheres) == 0u && floatBitsToUint(n.a.w) == 0u) {
        return false; // the empty tree's root: no second child can be node 0
    }
    bool found = false;
    // "While-while" (Aila and Laine 2009): descend to a leaf in an inner loop, then test its
    // triangles; SIMD lanes (llvmpipe's, a GPU's) then test triangles together instead of
    // running both the leaf and the interior code in every iteration.
    while (true) {
        bool at_leaf = true;
        while (node_count(n, spheres) == 0u) {
            g_iters += 1u;
            uint ia = node + 1u;
            uint ib = floatBitsToUint(n.a.w);
            Node na = b_nodes.items[base + ia];
            Node nb = b_nodes.items[base + ib];
            float ta = enter_node(r, na, spheres, t_min, h.t);
            float tb = enter_node(r, nb, spheres, t_min, h.t);
            bool descended;
            ORDER_CHILDREN(ia, ib, na, nb, ta, tb, descended);
            if (!descended) {
                at_leaf = false; // neither child: on to the next pushed subtree
                break;
            }
        }
        if (at_leaf && test_triangles(r, tri_base + floatBitsToUint(n.a.w), node_count(n, spheres), t_min, h, instance, any)) {
            found = true;
            if (any) {
                return true;
            }
        }
        POP_REACHABLE(h.t);
        if (!popped) {
            return found;
        }
        n = b_nodes.items[base + node];
    }
    return found;
}

#ifdef ACCEL_GRID
// The uniform grid of mesh m by 3D-DDA, as `accel::grid`: a hit counts once the walk has
// reached the cell it lies in.
bool walk_grid(Ray r, TraceMesh m, float t_min, inout Hit h, uint instance, bool any) {
    vec3 lo = m.grid_min.xyz;
    vec3 cell = m.grid_cell.xyz;
    ivec3 dims = ivec3(m.grid_dims.xyz);
    Node box = Node(vec4(lo, 0.0), vec4(lo + cell * vec3(dims), 0.0));
    float enter = enter_box(r, box, t_min, h.t);
    if (enter < 0.0) {
        return false;
    }
    vec3 p = r.o + r.d * enter;
    ivec3 c = clamp(ivec3(floor((p - lo) / cell)), ivec3(0), dims - 1);
    ivec3 step = ivec3(sign(r.d));
    vec3 wall = lo + cell * vec3(c + ivec3(greaterThan(step, ivec3(0))));
    vec3 t_next = mix((wall - r.o) * r.inv, vec3(FAR_TRACE), equal(step, ivec3(0)));
    vec3 delta = abs(cell * r.inv);
    uint cells = uint(dims.x * dims.y * dims.z);
    uint base = m.offsets.z;
    bool found = false;
    while (true) {
        g_iters += 1u;
        int axis = (t_next.x <= t_next.y && t_next.x <= t_next.z) ? 0 : (t_next.y <= t_next.z ? 1 : 2);
        float exit = t_next[axis];
        uint index = uint(c.x + dims.x * (c.y + dims.y * c.z));
        uint first = b_grid.items[base + index];
        uint last = b_grid.items[base + index + 1u];
        g_nodes += 1u;
        for (uint i = first; i < last; ++i) {
            if (test_triangle(r, m.offsets.y + b_grid.items[base + cells + 1u + i], t_min, h, instance)) {
                found = true;
                if (any) {
                    return true;
                }
            }
        }
        if ((found && h.t <= exit * (1.0 + 4.0 * 1.1920929e-7)) || exit >= h.t) {
            return found;
        }
        c[axis] += step[axis];
        if (c[axis] < 0 || c[axis] >= dims[axis]) {
            return found;
        }
        t_next[axis] += delta[axis];
    }
    return found;
}

#endif

vec3 row_point(vec4 rows[3], vec3 p) {
    vec4 q = vec4(p, 1.0);
    return vec3(dot(rows[0], q), dot(rows[1], q), dot(rows[2], q));
}

vec3 row_vector(vec4 rows[3], vec3 v) {
    return vec3(dot(rows[0].xyz, v), dot(rows[1].xyz, v), dot(rows[2].xyz, v));
}

// The closest hit (any = false) or any hit (any = true) along o + t d, t in (t_min, h.t),
// over the top level of instances.
bool trace_scene(vec3 o, vec3 d, float t_min, inout Hit h, bool any) {
    Ray world = make_ray(o, d);
    uint stack[STACK];
    float stack_t[STACK];
    uint top = 0u;
    uint node = 0u;
    bool found = false;
    Node n = b_top.items[0];
    if (enter_box(world, n, t_min, h.t) < 0.0) {
        return false;
    }
    while (true) {
        g_iters += 1u;
        uint count = floatBitsToUint(n.b.w);
        bool descended = false;
        if (count > 0u) {
            uint first = floatBitsToUint(n.a.w);
            for (uint i = first; i < first + count; ++i) {
                g_iters += 1u;
                // Instances are stored in the top level's leaf order.
                TraceInstance ti = b_trace_instances.items[i];
                TraceMesh m = b_meshes.items[ti.info.x];
                Ray local = make_ray(row_point(ti.to_object, o), row_vector(ti.to_object, d));
#ifdef ACCEL_GRID
                bool hit = walk_grid(local, m, t_min, h, i, any);
#elif defined(ACCEL_SPHERES)
                bool hit = walk_tree(local, m.offsets.x, m.offsets.y, true, t_min, h, i, any);
#else
                bool hit = walk_tree(local, m.offsets.x, m.offsets.y, false, t_min, h, i, any);
#endif
                if (hit) {
                    found = true;
                    if (any) {
                        return true;
                    }
                }
            }
        } else {
            uint ia = node + 1u;
            uint ib = floatBitsToUint(n.a.w);
            if (ib == 0u) {
                return found;
            }
            Node na = b_top.items[ia];
            Node nb = b_top.items[ib];
            float ta = enter_box(world, na, t_min, h.t);
            float tb = enter_box(world, nb, t_min, h.t);
            g_nodes += 2u;
            ORDER_CHILDREN(ia, ib, na, nb, ta, tb, descended);
        }
        if (!descended) {
            POP_REACHABLE(h.t);
            if (!popped) {
                return found;
            }
            n = b_top.items[node];
        }
    }
    return found;
}
