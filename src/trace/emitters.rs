//! Area lights for the path tracer: every triangle of every instance whose material emits,
//! placed camera-relative like the instances, with a cumulative distribution that picks a
//! triangle in proportion to its power (area times the luminance of its radiance). Since
//! the radiance is uniform over a material, the area density of a point chosen this way is
//! luminance(L) / total power, whatever the triangle: a hit found by BSDF sampling needs no
//! lookup to weigh itself against light sampling (multiple importance sampling).

use glam::Vec3;

use crate::color::luminance;
use crate::scene::Scene;
use crate::trace::TraceScene;

/// `Emitter` in `path.comp`: 64 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct EmitterGpu {
    /// First vertex; w: the cumulative probability up to and including this triangle.
    pub a: [f32; 4],
    /// b - a; w: the area.
    pub e1: [f32; 4],
    /// c - a (cross(e1, e2) is the emitting side); w: 1 when both sides emit.
    pub e2: [f32; 4],
    /// Radiance; w: its luminance.
    pub radiance: [f32; 4],
}

/// The emitting triangles of a placed scene and their total power (luminance x area).
#[derive(Debug, Default, Clone)]
pub struct Emitters {
    pub items: Vec<EmitterGpu>,
    pub total_power: f32,
}

impl Emitters {
    /// Whether the scene has anything that emits (decides the shader variant and buffer).
    pub fn any(scene: &Scene) -> bool {
        scene.objects.iter().any(|o| scene.materials[o.material].desc.emits() && !o.transforms.is_empty())
    }

    /// The emitting triangles of `traced` as placed now (camera-relative, f32).
    pub fn of(scene: &Scene, traced: &TraceScene) -> Emitters {
        let mut items = Vec::new();
        let mut sum = 0.0f64;
        for (i, inst) in traced.accel.instances.iter().enumerate() {
            let material = traced.materials[i].0 as usize;
            let le = scene.materials[material].desc.emission();
            // The shaders weigh the same luminance (linear sRGB, Rec. 709) for the same choice.
            let lum = luminance(le.map(f64::from)) as f32;
            if lum <= 0.0 {
                continue;
            }
            let two_sided = scene.materials[material].desc.double_sided;
            let mesh = &traced.accel.meshes[inst.mesh as usize];
            let source = &scene.meshes[traced.source_mesh(inst.mesh)];
            let normal_matrix = inst.to_world.matrix3.inverse().transpose();
            for (t, tri) in mesh.triangles.iter().enumerate() {
                let [a, b, c] = tri.map(|v| inst.to_world.transform_point3(v));
                // The emitting side is where the vertex normals point (the winding may disagree).
                let idx = &source.indices[3 * t..3 * t + 3];
                let n_obj: Vec3 = idx.iter().map(|&k| Vec3::from(source.normals.get(k as usize).copied().unwrap_or([0.0; 3]))).sum();
                let n = normal_matrix * n_obj;
                let (b, c) = if (b - a).cross(c - a).dot(n) < 0.0 { (c, b) } else { (b, c) };
                let area = 0.5 * (b - a).cross(c - a).length();
                if !(area > 0.0 && area.is_finite()) {
                    continue;
                }
                sum += (area * lum) as f64;
                items.push(EmitterGpu {
                    a: a.extend(sum as f32).to_array(),
                    e1: (b - a).extend(area).to_array(),
                    e2: (c - a).extend(two_sided as u32 as f32).to_array(),
                    radiance: [le[0], le[1], le[2], lum],
                });
            }
        }
        for e in &mut items {
            e.a[3] = (e.a[3] as f64 / sum) as f32;
        }
        // The last entry's cumulative probability is exactly 1, so every number in [0, 1) finds one.
        if let Some(last) = items.last_mut() {
            last.a[3] = 1.0;
        }
        Emitters { items, total_power: sum as f32 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn luminance_weights_sum_to_one() {
        assert!((luminance([1.0; 3]) - 1.0).abs() < 1e-12);
    }
}
