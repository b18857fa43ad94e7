//! `cargo bench --bench accel`: the CPU BVH on the Stanford bunny (69,451 triangles): build
//! time, node count and SAH cost, and closest-hit and any-hit rays per second on one thread
//! (rays from a sphere around the bunny towards it, half of them hitting).

use std::time::Instant;

use ashlar::trace::accel::{self, Ray};
use glam::Vec3;

fn main() -> anyhow::Result<()> {
    let mesh = ashlar::scene::obj::load("assets/stanford-bunny.obj".as_ref()).map_err(anyhow::Error::msg)?;
    let tris: Vec<[Vec3; 3]> = mesh.indices.chunks(3).map(|t| [0, 1, 2].map(|k| Vec3::from(mesh.positions[t[k] as usize]))).collect();
    let mut builds = Vec::new();
    let mut bvh = accel::build(&tris);
    for _ in 0..5 {
        let t = Instant::now();
        bvh = accel::build(&tris);
        builds.push(t.elapsed().as_secs_f64() * 1e3);
    }
    builds.sort_by(f64::total_cmp);
    println!(
        "bunny, {} triangles: BVH build median {:.1} ms (min {:.1}), {} nodes of 32 bytes, depth {}, SAH cost {:.1}",
        tris.len(),
        builds[2],
        builds[0],
        bvh.nodes.len(),
        bvh.depth,
        bvh.sah_cost
    );
    let mut state = 1u64;
    let mut next = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((state >> 40) as f32) / (1u64 << 24) as f32 - 0.5
    };
    let center = Vec3::new(-0.02, 0.11, 0.0);
    let rays: Vec<Ray> = (0..200_000)
        .filter_map(|_| {
            let from = center + Vec3::new(next(), next(), next()).normalize_or(Vec3::X) * 0.3;
            let to = center + Vec3::new(next(), next(), next()) * 0.12;
            Ray::new(from, (to - from).normalize())
        })
        .collect();
    for (kind, any) in [("closest hit", false), ("any hit", true)] {
        let t = Instant::now();
        let hits: usize = rays
            .iter()
            .filter(|r| if any { bvh.any_hit(&tris, r, 0.0, f32::INFINITY) } else { bvh.closest(&tris, r, 0.0, f32::INFINITY).is_some() })
            .count();
        let s = t.elapsed().as_secs_f64();
        println!("  {kind}: {:.2} Mrays/s on one thread ({} rays, {hits} hit)", rays.len() as f64 / s / 1e6, rays.len());
    }
    Ok(())
}
