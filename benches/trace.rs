//! `cargo bench --bench trace`: rays on the Stanford bunny at 1920x1080, traced by Ashlar's
//! compute-shader traversal (`RayQuery`, the Whitted shader's traversal) and, on the same
//! rays in the same run, by obvhs (a CWBVH CPU library) and Ashlar's own CPU twin, both on
//! all cores with rayon. Three kinds: primary rays through the pixel centres (closest hit),
//! shadow rays from the primary hits towards a directional light (any hit), and diffuse
//! bounces, cosine-distributed about the surface normal (closest hit, incoherent). Prints
//! Mrays/s per kind and the ratios to obvhs; also the BVH build of the bunny and of about
//! 1 M triangles (the bunny instanced into one soup).

use std::time::{Duration, Instant};

use ashlar::scene::*;
use ashlar::trace::accel::{self, Ray};
use ashlar::trace::{QueryRay, RayQuery};
use ashlar::{Context, ContextOptions};
use glam::{Vec3, Vec3A};
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::ray::{Ray as ORay, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;
use rayon::prelude::*;

const W: u32 = 1920;
const H: u32 = 1080;
const REPEATS: usize = 3;

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn main() -> anyhow::Result<()> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let desc = SceneDesc {
        output: OutputDesc { width: W, height: H, ..Default::default() },
        camera: CameraDesc { eye: [0.0, 0.13, 0.32], target: [-0.02, 0.1, 0.0], fov_y: 40.0, ..Default::default() },
        materials: [("m".to_string(), MaterialDesc { model: ShadingModel::Lambert, ..Default::default() })].into(),
        objects: vec![ObjectDesc {
            mesh: MeshDesc { obj: Some("stanford-bunny.obj".into()), ..Default::default() },
            material: "m".into(),
            ..Default::default()
        }],
        render: RenderDesc { integrator: Integrator::Whitted, ..Default::default() },
        ..Default::default()
    };
    let scene = Scene::from_desc(&desc, &root.join("assets"), "bench")?;
    let ctx = Context::new(&ContextOptions::default())?;
    let device = ctx.info().name.clone();
    let t = Instant::now();
    let mut query = RayQuery::new(&ctx, &scene)?;
    let ashlar_build = t.elapsed();

    // The rays, camera-relative (the eye at the origin), as the tracer makes them.
    let proj = scene.camera.projection_matrix(W as f64 / H as f64).as_dmat4();
    let inv = (proj * scene.camera.view_relative()).inverse().as_mat4();
    let primary: Vec<QueryRay> = (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .map(|(x, y)| {
            let ndc = glam::Vec2::new((x as f32 + 0.5) / W as f32, (y as f32 + 0.5) / H as f32) * 2.0 - 1.0;
            let p = inv * glam::Vec4::new(ndc.x, ndc.y, 1.0, 1.0);
            QueryRay::new(Vec3::ZERO, (p.truncate() / p.w).normalize(), 0.0, f32::INFINITY)
        })
        .collect();
    let twin = query.traced().accel.clone();
    let mesh = &twin.meshes[0];
    // Primary hits on the CPU twin give the points and normals the other rays start from.
    let hits: Vec<(Vec3, Vec3)> = primary
        .par_iter()
        .filter_map(|r| {
            let ray = Ray::new(Vec3::from(r.origin), Vec3::from(r.dir))?;
            let h = twin.closest(&ray, 0.0, f32::INFINITY)?;
            let [a, b, c] = mesh.triangles[h.hit.triangle as usize];
            let n = (b - a).cross(c - a).normalize_or_zero();
            let n = if n.dot(ray.dir) > 0.0 { -n } else { n };
            Some((ray.at(h.hit.t), n))
        })
        .collect();
    let light = Vec3::new(0.4, 1.0, 0.3).normalize();
    let eps = 1e-5;
    let shadow: Vec<QueryRay> = hits.iter().map(|(p, n)| QueryRay::new(*p + *n * eps, light, 0.0, f32::INFINITY)).collect();
    let diffuse: Vec<QueryRay> = hits
        .iter()
        .enumerate()
        .map(|(i, (p, n))| {
            // Cosine-weighted about n, from a hash of the index.
            let h = |k: u64| ((i as u64 * 2 + k).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) as f32 / (1u64 << 24) as f32;
            let (u1, u2) = (h(0), h(1));
            let (r, phi) = (u1.sqrt(), 2.0 * std::f32::consts::PI * u2);
            let (t, b) = n.any_orthonormal_pair();
            let d = t * (r * phi.cos()) + b * (r * phi.sin()) + *n * (1.0 - u1).max(0.0).sqrt();
            QueryRay::new(*p + *n * eps, d, 0.0, f32::INFINITY)
        })
        .collect();

    // obvhs over the same triangles.
    let tris: Vec<Triangle> =
        mesh.triangles.iter().map(|t| Triangle { v0: Vec3A::from(t[0]), v1: Vec3A::from(t[1]), v2: Vec3A::from(t[2]) }).collect();
    // The bunny's triangles are in object space; the instance moves them camera-relative.
    let offset = twin.instances[0].to_world.translation;
    let tris: Vec<Triangle> = tris.iter().map(|t| Triangle { v0: t.v0 + offset, v1: t.v1 + offset, v2: t.v2 + offset }).collect();
    let t = Instant::now();
    let cw = build_cwbvh_from_tris(&tris, BvhBuildParams::medium_build(), &mut Duration::default());
    let obvhs_build = t.elapsed();
    let threads = rayon::current_num_threads();
    println!("bunny ({} triangles) at {W}x{H} on {device}; CPU peers on {threads} threads", tris.len());
    println!(
        "  build: Ashlar BVH + upload {:.1} ms (BVH alone {:.1} ms), obvhs CWBVH medium {:.1} ms",
        ashlar_build.as_secs_f64() * 1e3,
        query.traced().build_time.as_secs_f64() * 1e3,
        obvhs_build.as_secs_f64() * 1e3
    );
    println!("| rays | count | Ashlar GPU Mrays/s | Ashlar CPU twin Mrays/s | obvhs Mrays/s | GPU / obvhs | twin / obvhs |");
    println!("|---|---|---|---|---|---|---|");
    let away: Vec<QueryRay> = primary.iter().map(|r| QueryRay { dir: (-Vec3::from(r.dir)).to_array(), ..*r }).collect();
    for (name, rays, any) in
        [("primary", &primary, false), ("shadow", &shadow, true), ("diffuse", &diffuse, false), ("away (all miss)", &away, false)]
    {
        let mut gpu = Vec::new();
        let mut gpu_hits = 0;
        for _ in 0..REPEATS {
            let (h, d) = query.trace(rays, any)?;
            gpu_hits = h.iter().filter(|h| h.is_some()).count();
            gpu.push(d);
        }
        let cpu_twin = |r: &QueryRay| {
            let ray = Ray::new(Vec3::from(r.origin), Vec3::from(r.dir)).expect("finite rays");
            if any {
                twin.any_hit(&ray, 0.0, f32::INFINITY)
            } else {
                twin.closest(&ray, 0.0, f32::INFINITY).is_some()
            }
        };
        let peer = |r: &QueryRay| {
            let ray = ORay::new_inf(Vec3A::from(r.origin), Vec3A::from(r.dir));
            if any {
                !cw.ray_traverse_miss(ray, |ray, id| tris[cw.primitive_indices[id] as usize].intersect(ray))
            } else {
                let mut hit = RayHit::none();
                cw.ray_traverse(ray, &mut hit, |ray, id| tris[cw.primitive_indices[id] as usize].intersect(ray))
            }
        };
        let time = |f: &(dyn Fn(&QueryRay) -> bool + Sync)| {
            let mut runs = Vec::new();
            let mut n = 0;
            for _ in 0..REPEATS {
                let t = Instant::now();
                n = rays.par_iter().filter(|r| f(r)).count();
                runs.push(t.elapsed());
            }
            (median(runs), n)
        };
        let (twin_t, twin_hits) = time(&cpu_twin);
        let (peer_t, peer_hits) = time(&peer);
        let gpu_t = median(gpu);
        let rate = |d: Duration| rays.len() as f64 / d.as_secs_f64() / 1e6;
        println!(
            "| {name} | {} ({gpu_hits} / {twin_hits} / {peer_hits} hit) | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
            rays.len(),
            rate(gpu_t),
            rate(twin_t),
            rate(peer_t),
            peer_t.as_secs_f64() / gpu_t.as_secs_f64(),
            peer_t.as_secs_f64() / twin_t.as_secs_f64()
        );
    }
    drop(query);

    // About a million triangles: the bunny 15 times over, shifted, as one soup.
    let soup: Vec<[Vec3; 3]> = (0..15).flat_map(|k| mesh.triangles.iter().map(move |t| t.map(|v| v + Vec3::X * 0.2 * k as f32))).collect();
    let t = Instant::now();
    let big = accel::build(&soup);
    println!("build of {} triangles: Ashlar BVH {:.0} ms ({} nodes)", soup.len(), t.elapsed().as_secs_f64() * 1e3, big.nodes.len());
    Ok(())
}
