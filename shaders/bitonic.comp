#version 460
// One compare-exchange pass of a bitonic sort, descending by key (far to near): stage k,
// distance j. log2(n) * (log2(n) + 1) / 2 passes sort n = 2^p entries.
layout(local_size_x = 256) in;

struct Entry {
    float key;
    uint index;
};
layout(std430, set = 0, binding = 1) buffer Order { Entry items[]; } b_order;

layout(push_constant) uniform Pass {
    uint k;
    uint j;
    uint padded;
} p_pass;

void main() {
    uint i = gl_GlobalInvocationID.x;
    uint l = i ^ p_pass.j;
    if (i >= p_pass.padded || l <= i) {
        return;
    }
    Entry a = b_order.items[i];
    Entry b = b_order.items[l];
    bool descending = (i & p_pass.k) == 0u;
    // Ties keep a fixed order by index, so the result does not depend on scheduling.
    bool a_first = a.key > b.key || (a.key == b.key && a.index < b.index);
    if (a_first != descending) {
        b_order.items[i] = b;
        b_order.items[l] = a;
    }
}
