//! Area lights for the path tracer: every triangle of every instance whose material emits,
//! with a cumulative distribution that picks a triangle in proportion to its power (area
//! times the luminance of its radiance). Since the radiance is uniform over a material, the
//! area density of a point chosen this way is luminance(L) / total power, whatever the
//! triangle: a hit found by BSDF sampling needs no lookup to weigh itself against light
//! sampling (multiple importance sampling).
//!
//! Everything is computed in f64 world space from the mesh and the object's transform: the
//! edges and areas, and so the powers and the density, keep their precision wherever the
//! emitter and the camera are. Only the first vertex is placed camera-relative and rounded
//! to f32 (as the instances are): rounding it moves a sampled point by half an f32 step, but
//! cannot change the triangle's size. (Areas taken from camera-relative f32 vertices lost a
//! tiny emitter's power: a side of 1e-6 two units from the camera is four f32 steps.)

use glam::DVec3;

use crate::color::luminance;
use crate::scene::Scene;

/// `Emitter` in `path.comp`: 64 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct EmitterGpu {
    /// First vertex, camera-relative; w: the cumulative probability up to and including
    /// this triangle.
    pub a: [f32; 4],
    /// b - a; w: the area.
    pub e1: [f32; 4],
    /// c - a (cross(e1, e2) is the emitting side); w: 1 when both sides emit.
    pub e2: [f32; 4],
    /// Radiance; w: its luminance.
    pub radiance: [f32; 4],
}

/// The emitting triangles of a scene as placed for its camera, and their total power
/// (luminance x area).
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

    /// The emitting triangles of `scene`, their first vertices relative to its camera.
    pub fn of(scene: &Scene) -> Emitters {
        let eye = scene.camera.eye;
        let mut items = Vec::new();
        let mut sum = 0.0f64;
        for o in &scene.objects {
            let material = &scene.materials[o.material].desc;
            let le = material.emission();
            // The shaders weigh the same luminance (linear sRGB, Rec. 709) for the same choice.
            let lum = luminance(le.map(f64::from));
            if !(lum > 0.0) {
                continue;
            }
            let mesh = &scene.meshes[o.mesh];
            let vertex = |k: u32| DVec3::from(mesh.positions[k as usize].map(f64::from));
            let normal = |k: u32| DVec3::from(mesh.normals.get(k as usize).copied().unwrap_or([0.0; 3]).map(f64::from));
            for to_world in &o.transforms {
                let normal_matrix = glam::DMat3::from_mat4(*to_world).inverse().transpose();
                for idx in mesh.indices.chunks_exact(3) {
                    let [a, b, c] = [0, 1, 2].map(|k| to_world.transform_point3(vertex(idx[k])));
                    // The emitting side is where the vertex normals point (the winding may disagree).
                    let n = normal_matrix * idx.iter().map(|&k| normal(k)).sum::<DVec3>();
                    let (b, c) = if (b - a).cross(c - a).dot(n) < 0.0 { (c, b) } else { (b, c) };
                    let (e1, e2) = (b - a, c - a);
                    let area = 0.5 * e1.cross(e2).length();
                    if !(area > 0.0 && area.is_finite()) {
                        continue;
                    }
                    sum += area * lum;
                    items.push(EmitterGpu {
                        a: (a - eye).as_vec3().extend(sum as f32).to_array(),
                        e1: e1.as_vec3().extend(area as f32).to_array(),
                        e2: e2.as_vec3().extend(material.double_sided as u32 as f32).to_array(),
                        radiance: [le[0], le[1], le[2], lum as f32],
                    });
                }
            }
        }
        // The cumulative sums again, as fractions of the total (in f64, then rounded).
        let mut run = 0.0f64;
        for e in &mut items {
            run += e.e1[3] as f64 * e.radiance[3] as f64;
            e.a[3] = (run / sum) as f32;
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

    /// A square of side 2e-6 two units from the camera: its f32 edges and area are those of
    /// the f64 geometry (a relative 1e-6 or better), where camera-relative f32 vertices
    /// would have rounded each coordinate by a quarter of the side.
    #[test]
    fn a_tiny_emitter_keeps_its_area_far_from_the_camera() {
        use crate::scene::*;
        let glow = MaterialDesc { model: ShadingModel::Lambert, emissive: [1.0; 3], ..Default::default() };
        for (eye, side) in [([0.0, 0.0, 2.0], 1e-6), ([1e6, 3.0, -1e6], 1e-8), ([0.0, 1e3, 0.0], 1e-3)] {
            let d = SceneDesc {
                camera: CameraDesc { eye, target: [0.0, 1.0, 0.0], ..Default::default() },
                materials: [("glow".to_string(), glow.clone())].into(),
                objects: vec![ObjectDesc {
                    mesh: MeshDesc { primitive: Some(Primitive::Plane), ..Default::default() },
                    material: "glow".into(),
                    transform: TransformDesc { translate: [0.0, 1.0, 0.0], scale: ScaleDesc::Uniform(side), ..Default::default() },
                    ..Default::default()
                }],
                ..Default::default()
            };
            let scene = Scene::from_desc(&d, std::path::Path::new("."), "tiny").unwrap();
            let e = Emitters::of(&scene);
            // The plane is 2 x 2: scaled by s, a square of side 2s.
            let (edge, want) = (2.0 * side, 4.0 * side * side);
            let area: f64 = e.items.iter().map(|t| t.e1[3] as f64).sum();
            assert!((area / want - 1.0).abs() < 1e-6, "side {edge} seen from {eye:?}: area {area:e}");
            assert!((e.total_power as f64 / want - 1.0).abs() < 1e-6);
            let e1 = glam::Vec3::from_slice(&e.items[0].e1[..3]).length() as f64;
            assert!((e1 / edge - 1.0).abs() < 1e-6 || (e1 / (edge * 2f64.sqrt()) - 1.0).abs() < 1e-6, "an edge of {e1:e}");
        }
    }
}
