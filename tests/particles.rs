//! Particles: the GPU simulation against its CPU twin, determinism of frame N, the GPU sort,
//! what is built only when needed, the demo scene's picture, and bad settings.

mod common;

use ashlar::render::SceneRenderer;
use ashlar::scene::particles::{self, Particle};
use ashlar::scene::*;
use common::*;

fn emitter(blend: ParticleBlend) -> ParticlesDesc {
    ParticlesDesc {
        position: [0.0, -1.0, 0.0],
        radius: 0.1,
        rate: 400.0,
        lifetime: 1.2,
        velocity: [0.3, 3.0, 0.0],
        spread: 25.0,
        speed_jitter: 0.3,
        gravity: [0.0, -4.0, 0.0],
        drag: 0.4,
        color_start: [1.0, 0.6, 0.2, 0.8],
        color_end: [0.2, 0.1, 1.0, 0.0],
        size_start: 0.15,
        size_end: 0.05,
        blend,
        seed: 42,
        ..Default::default()
    }
}

fn scene(emitters: Vec<ParticlesDesc>, frames: u64) -> SceneDesc {
    SceneDesc {
        output: OutputDesc { width: 96, height: 96, background: vec![0.0, 0.0, 0.0, 1.0], ..Default::default() },
        camera: CameraDesc { eye: [0.0, 0.5, 5.0], target: [0.0, 0.0, 0.0], fov_y: 50.0, ..Default::default() },
        particles: emitters,
        simulation: SimulationDesc { step: 1.0 / 60.0, frames },
        ..Default::default()
    }
}

fn load(desc: &SceneDesc) -> Scene {
    Scene::from_desc(desc, &assets(), "particle test").unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_gpu_simulation_matches_its_cpu_twin() {
    let desc = scene(vec![emitter(ParticleBlend::Additive)], 90);
    let s = load(&desc);
    let ctx = context();
    let mut r = SceneRenderer::new(&ctx, &s).unwrap();
    let gpu = r.read_particles(0).unwrap();
    let cpu = particles::simulate(&s.particles[0], s.simulation.step, 90);
    assert_eq!(gpu.len(), cpu.len());
    let alive = |p: &Particle| p.alive > 0.0;
    let both: Vec<(&Particle, &Particle)> = gpu.iter().zip(&cpu).filter(|(g, c)| alive(g) && alive(c)).collect();
    let disagree = gpu.iter().zip(&cpu).filter(|(g, c)| alive(g) != alive(c)).count();
    // Life and death agree (a particle exactly at its end of life may fall either way).
    assert!(both.len() > 400 && disagree <= 2, "{} alive in both, {disagree} disagree", both.len());
    let mut max_err = 0f32;
    for (g, c) in &both {
        for k in 0..3 {
            max_err = max_err.max((g.position[k] - c.position[k]).abs()).max((g.velocity[k] - c.velocity[k]).abs());
        }
        max_err = max_err.max((g.age - c.age).abs());
    }
    println!("GPU vs CPU after 90 steps: {} particles, max abs difference {max_err:.2e}", both.len());
    // Only the order of float operations differs (fused multiply-adds, sin and cos).
    assert!(max_err < 1e-4, "max difference {max_err}");
    drop(r);
    finish(ctx);
}

#[test]
fn frame_n_is_the_same_however_it_is_reached() {
    let desc = scene(vec![emitter(ParticleBlend::Additive), emitter(ParticleBlend::Alpha)], 0);
    let s = load(&desc);
    let ctx = context();
    // One renderer steps frame by frame, rendering each; another jumps to 45 at once.
    let mut a = SceneRenderer::new(&ctx, &s).unwrap();
    let mut seen = Vec::new();
    for _ in 0..45 {
        a.advance(1);
        seen.push(ldr(a.render(&s).unwrap()));
    }
    let mut b = SceneRenderer::new(&ctx, &s).unwrap();
    b.advance(45);
    assert_eq!(b.frame_number(), 45);
    let jump = ldr(b.render(&s).unwrap());
    assert_eq!(a.read_particles(0).unwrap(), b.read_particles(0).unwrap(), "additive state differs");
    assert_eq!(a.read_particles(1).unwrap(), b.read_particles(1).unwrap(), "alpha state differs");
    assert!(jump == seen[44], "frame 45 differs between stepping and jumping");
    // And time moves: frame 30 is not frame 45.
    let differ = seen[29].pixels().zip(seen[44].pixels()).filter(|(p, q)| p != q).count();
    assert!(differ > 100, "{differ} pixels differ between frames 30 and 45");
    // Rendering again without advancing shows the same frame.
    assert!(ldr(b.render(&s).unwrap()) == jump);
    // Emitters are fixed when the renderer is made: a changed one is an error, not ignored.
    let mut changed = s.clone();
    changed.particles[0].gravity.y = 0.0;
    let e = b.render(&changed).unwrap_err().to_string();
    assert!(e.contains("particle emitters differ"), "{e}");
    drop((a, b));
    finish(ctx);
}

#[test]
fn blended_particles_are_drawn_far_to_near() {
    // 480 slots (45 passes of the sort) and 9,600, padded to 16,384 (105 passes).
    for rate in [400.0, 8000.0] {
        sorted_far_to_near(rate);
    }
}

fn sorted_far_to_near(rate: f32) {
    let desc = scene(vec![ParticlesDesc { rate, ..emitter(ParticleBlend::Alpha) }], 70);
    let mut s = load(&desc);
    let ctx = context();
    let mut r = SceneRenderer::new(&ctx, &s).unwrap();
    for eye in [[0.0, 0.5, 5.0], [4.0, -2.0, -3.0]] {
        s.set_camera(&CameraDesc { eye, target: [0.0; 3], fov_y: 50.0, ..Default::default() }).unwrap();
        r.render(&s).unwrap();
        let state = r.read_particles(0).unwrap();
        let order = r.read_particle_order(0).unwrap();
        let cap = state.len();
        assert_eq!(order.len(), cap.next_power_of_two());
        // A permutation of the slots, then the padding.
        let mut seen = vec![false; order.len()];
        for &i in &order {
            assert!(!std::mem::replace(&mut seen[i as usize], true), "index {i} twice");
        }
        assert!(order[cap..].iter().all(|&i| i as usize >= cap), "padding sorted among particles");
        let e = &s.particles[0];
        let dist = |i: u32| {
            let p = &state[i as usize];
            let d = (e.origin - glam::DVec3::from(eye)).as_vec3() + glam::Vec3::from(p.position);
            d.length_squared()
        };
        let alive: Vec<u32> = order[..cap].iter().copied().take_while(|&i| state[i as usize].alive > 0.0).collect();
        assert_eq!(alive.len(), state.iter().filter(|p| p.alive > 0.0).count(), "a dead particle sorted among the living");
        assert!(alive.len() > 300);
        for w in alive.windows(2) {
            assert!(dist(w[0]) >= dist(w[1]), "not far to near: {} then {}", dist(w[0]), dist(w[1]));
        }
    }
    drop(r);
    finish(ctx);
}

#[test]
fn only_what_the_emitters_need_is_built() {
    let (_, additive) = render_desc(&scene(vec![emitter(ParticleBlend::Additive)], 10));
    assert!(additive.pipelines.iter().any(|p| p.starts_with("particles simulate")));
    assert!(additive.pipelines.iter().any(|p| p.starts_with("particles+additive")));
    assert!(!additive.pipelines.iter().any(|p| p.contains("sort") || p.contains("alpha")), "{:?}", additive.pipelines);
    assert!(!additive.resources.iter().any(|(n, _)| n.contains("sort order")));
    assert!(!additive.passes.iter().any(|p| p.contains("sort")), "{:?}", additive.passes);
    assert_eq!(additive.simulation_steps, 10);

    let (_, alpha) = render_desc(&scene(vec![emitter(ParticleBlend::Alpha)], 10));
    assert!(alpha.pipelines.iter().any(|p| p.starts_with("particle sort")));
    assert!(alpha.passes.iter().any(|p| p == "particles sort (compute, bitonic)"));

    // A scene without emitters builds none of it.
    let mut plain = scene(vec![], 10);
    plain.materials.insert("m".into(), material(ShadingModel::Unlit, [1.0; 3]));
    plain.objects.push(primitive(Primitive::Cube, "m", at([0.0; 3], 1.0)));
    let (_, stats) = render_desc(&plain);
    assert!(!stats.pipelines.iter().chain(&stats.passes).any(|p| p.contains("particle")), "{stats}");
    assert!(!stats.resources.iter().any(|(n, _)| n.contains("particle")));
    assert_eq!(stats.simulation_steps, 0);
}

#[test]
fn the_particle_demo_scene() {
    let (px, stats) = render_desc(&scene_file("particles.toml", 320, 180));
    assert!(stats.resources.iter().any(|(n, _)| n.contains("particles[0] sprite 32x32")), "the sparks' glow.png: {:?}", stats.resources);
    assert_golden("particles", &ldr(px));
}

#[test]
fn bad_particle_settings_are_errors_naming_the_key() {
    let cases: [(&str, &str); 5] = [
        ("[[particles]]\nrate = -5.0", "particles[0].rate"),
        ("[[particles]]\nlifetime = 0.001", "particles[0].lifetime"),
        ("[[particles]]\nrate = 1e7\nlifetime = 10.0", "particles[0].rate"),
        ("[[particles]]\ntexture = \"no-such-sprite.png\"", "particles[0].texture"),
        ("[simulation]\nstep = 0.0\n[[particles]]", "simulation.step"),
    ];
    for (toml, key) in cases {
        let desc: SceneDesc = toml::from_str(toml).unwrap();
        let e = Scene::from_desc(&desc, &assets(), "bad.toml").unwrap_err().to_string();
        assert!(e.contains(key) && e.contains("bad.toml"), "{toml:?}: {e}");
    }
    // A misspelt key is refused by name too.
    let e = toml::from_str::<SceneDesc>("[[particles]]\nlifetme = 2.0").unwrap_err().to_string();
    assert!(e.contains("lifetme"), "{e}");
}

/// The simulation step would be a quality knob, but each step integrates gravity and drag
/// exactly: against the closed-form trajectory the error is float rounding at every step
/// size, while the cost grows with the number of steps.
#[test]
fn the_step_size_error_against_time_table() {
    let d = ParticlesDesc {
        rate: 100.0,
        lifetime: 3.0,
        velocity: [1.0, 6.0, 0.0],
        spread: 20.0,
        speed_jitter: 0.2,
        drag: 0.8,
        ..emitter(ParticleBlend::Additive)
    };
    let ctx = context();
    let mut errors = Vec::new();
    println!("| step (s) | steps for 1 s | max position error | time to simulate 1 s (ms) |\n|---|---|---|---|");
    for steps in [30u64, 60, 120, 240] {
        let mut desc = scene(vec![d.clone()], steps);
        desc.simulation.step = 1.0 / steps as f64;
        let s = load(&desc);
        let e = &s.particles[0];
        let mut r = SceneRenderer::new(&ctx, &s).unwrap();
        let t = std::time::Instant::now();
        let state = r.read_particles(0).unwrap();
        let ms = t.elapsed().as_secs_f64() * 1e3;
        let (g, k) = (e.gravity, e.drag);
        let mut max_err = 0f32;
        // One second at 100 per second: spawns 0..99, each in the slot of its number.
        for (slot, p) in state.iter().enumerate().filter(|(_, p)| p.alive > 0.0) {
            let (p0, v0) = particles::birth(e, slot as u64);
            let a = p.age;
            let exact = p0 + g * a / k + (v0 - g / k) * (1.0 - (-k * a).exp()) / k;
            max_err = max_err.max((glam::Vec3::from(p.position) - exact).length());
        }
        assert_eq!(state.iter().filter(|p| p.alive > 0.0).count(), 100);
        println!("| 1/{steps} | {steps} | {max_err:.1e} | {ms:.2} |");
        errors.push(max_err);
    }
    // Positions are up to ~6 units from the origin: a few f32 ulps of them, summed over steps.
    assert!(errors.iter().all(|e| *e < 1e-4), "{errors:?}");
    finish(ctx);
}

#[test]
fn a_far_off_emitter_draws_like_one_at_the_origin() {
    let far = [1.0e7, -3.0e6, 2.0e7];
    let near = scene(vec![emitter(ParticleBlend::Alpha), emitter(ParticleBlend::Additive)], 40);
    let mut off = near.clone();
    let shift = |v: &mut [f64; 3]| v.iter_mut().zip(far).for_each(|(c, f)| *c += f);
    off.particles.iter_mut().for_each(|p| shift(&mut p.position));
    shift(&mut off.camera.eye);
    shift(&mut off.camera.target);
    let (a, b) = (ldr(render_desc(&near).0), ldr(render_desc(&off).0));
    // Particles live relative to their emitter and the emitter is placed camera-relative in
    // f64, so 1e7 away the picture is the same.
    let differ = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    assert!(differ == 0, "{differ} pixels differ at 1e7");
}
