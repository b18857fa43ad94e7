//! `cargo bench --bench portals`: the generated building (`demo::building`, 10 x 12 rooms,
//! 25 objects a room: several thousand objects) rendered from the corridor camera and from
//! random cameras in rooms, with portal culling and with frustum culling only: the median
//! frame time (of 5) and CPU prepare time of each, their ratio in the same run, and the
//! counts (instances drawn, left out by portals, culled by the frustum; cells visited).

use std::path::Path;
use std::time::{Duration, Instant};

use ashlar::demo::building::{self, BuildingOptions};
use ashlar::render::SceneRenderer;
use ashlar::scene::*;
use ashlar::{Context, ContextOptions};

fn median(mut v: Vec<Duration>) -> f64 {
    v.sort();
    v[v.len() / 2].as_secs_f64() * 1e3
}

/// Median frame and prepare milliseconds of 5 frames (after one warm-up), the camera moved
/// a little between frames so that no frame's CPU work is reused.
fn time(r: &mut SceneRenderer, scene: &mut Scene, cam: &CameraDesc) -> anyhow::Result<(f64, f64)> {
    let (mut frames, mut prepares) = (Vec::new(), Vec::new());
    for k in 0..6 {
        let mut c = cam.clone();
        c.eye[1] += 1e-4 * k as f64;
        scene.set_camera(&c)?;
        let t = Instant::now();
        r.render(scene)?;
        if k > 0 {
            frames.push(t.elapsed());
            prepares.push(r.stats().prepare);
        }
    }
    Ok((median(frames), median(prepares)))
}

fn main() -> anyhow::Result<()> {
    let o = BuildingOptions::default();
    let t = Instant::now();
    let desc = building::building(&o);
    let mut on = Scene::from_desc(&desc, Path::new("."), "building")?;
    let load = t.elapsed().as_secs_f64() * 1e3;
    let mut off = on.clone();
    off.render.portal_culling = false;
    let ctx = Context::new(&ContextOptions::default())?;
    println!("device: {}", ctx.info().name);
    println!(
        "building: {} x {} rooms, {} objects, {} portals, {} x {} px; generated and loaded in {load:.0} ms",
        o.rooms[0],
        o.rooms[1],
        desc.objects.len(),
        desc.portals.len(),
        o.width,
        o.height
    );
    let mut r_on = SceneRenderer::new(&ctx, &on)?;
    let mut r_off = SceneRenderer::new(&ctx, &off)?;
    println!();
    println!("| camera | cells visited | portals passed / tested | drawn, portals | left out by portals | culled by frustum | drawn, frustum only | frame ms, portals | frame ms, frustum only | ratio | prepare ms, portals | prepare ms, frustum only |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let cameras = building::cameras(&o, &desc, 8, 3);
    let (mut sum_on, mut sum_off) = (0.0, 0.0);
    for (k, cam) in cameras.iter().take(9).enumerate() {
        let (f_on, p_on) = time(&mut r_on, &mut on, cam)?;
        let s = r_on.stats().clone();
        let p = s.portals.clone().unwrap_or_default();
        let (f_off, p_off) = time(&mut r_off, &mut off, cam)?;
        let s_off = r_off.stats();
        sum_on += f_on;
        sum_off += f_off;
        let name = if k == 0 { "corridor".to_string() } else { format!("room {k}") };
        println!(
            "| {name} | {} | {} / {} | {} | {} | {} | {} | {f_on:.2} | {f_off:.2} | {:.2} | {p_on:.3} | {p_off:.3} |",
            p.cells_visited,
            p.portals_passed,
            p.portals_tested,
            s.instances_drawn,
            p.instances_left_out,
            s.instances_culled,
            s_off.instances_drawn,
            f_off / f_on,
        );
    }
    println!();
    println!("mean frame: {:.2} ms with portals, {:.2} ms frustum only: {:.2}x", sum_on / 9.0, sum_off / 9.0, sum_off / sum_on);
    Ok(())
}
