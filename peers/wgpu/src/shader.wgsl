// The benchmark scenes in WGSL, as a wgpu program would draw them: per-object data in a
// storage buffer indexed by the instance index, one directional light.
struct Frame {
    view_proj: mat4x4<f32>,
    light_dir: vec4<f32>,
    light_color: vec4<f32>,
    ambient: vec4<f32>,
    eye: vec4<f32>,
};
struct Object {
    model: mat4x4<f32>,
    color: vec4<f32>,
    specular: vec4<f32>,
};
@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> objects: array<Object>;

struct VOut {
    @builtin(position) position: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) index: u32,
};

@vertex
fn vs_main(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>, @builtin(instance_index) i: u32) -> VOut {
    let o = objects[i];
    let w = o.model * vec4<f32>(p, 1.0);
    var out: VOut;
    out.position = frame.view_proj * w;
    // The exported matrix is Vulkan's (clip-space y down); wgpu's clip space has y up.
    out.position.y = -out.position.y;
    out.world = w.xyz;
    out.normal = (o.model * vec4<f32>(n, 0.0)).xyz;
    out.index = i;
    return out;
}

fn facing(v: VOut, front: bool) -> vec3<f32> {
    let n = normalize(v.normal);
    return select(-n, n, front);
}

@fragment
fn fs_lambert(v: VOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let o = objects[v.index];
    let n = facing(v, front);
    let c = frame.ambient.rgb + o.color.rgb * frame.light_color.rgb * max(dot(n, frame.light_dir.xyz), 0.0);
    return vec4<f32>(c, 1.0);
}

@fragment
fn fs_blinn(v: VOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let o = objects[v.index];
    let n = facing(v, front);
    let view = normalize(frame.eye.xyz - v.world);
    let l = frame.light_dir.xyz;
    let nl = dot(n, l);
    var c = frame.ambient.rgb;
    if (nl > 0.0) {
        let h = normalize(l + view);
        c += frame.light_color.rgb * nl * (o.color.rgb + o.specular.rgb * pow(max(dot(n, h), 1e-30), o.color.w));
    }
    return vec4<f32>(c, 1.0);
}
