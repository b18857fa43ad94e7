//! Particle emitters: what the user writes (`ParticlesDesc`, `SimulationDesc`), the checked
//! `Emitter`, and a CPU twin of `shaders/particles.comp` that tests hold the GPU to.
//!
//! Each step integrates gravity and linear drag exactly, so the step size and any drag cost
//! neither accuracy nor stability. The simulation is deterministic by construction. Time advances in fixed steps; spawn
//! number `m` is born at `m / rate` seconds into slot `m % capacity`, its random draws come
//! from a hash of (seed, m), and no step depends on the order threads run in. So frame N is
//! the same however it was reached, and capacity `ceil(rate * lifetime)` is always enough.

use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};
use serde::{Deserialize, Serialize};

use super::texture::{self, ColorSpace, TextureData};
use crate::gpu::ColorFormat;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ParticleBlend {
    /// Light adds up (fire, sparks): order-independent, no sorting.
    #[default]
    Additive,
    /// Straight alpha (smoke, dust): sorted back to front on the GPU every frame.
    Alpha,
}

/// One emitter, `[[particles]]` in a scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ParticlesDesc {
    /// Where particles are born: a ball of `radius` about `position`.
    pub position: [f64; 3],
    pub radius: f32,
    /// Particles born per second.
    pub rate: f32,
    /// Seconds each particle lives.
    pub lifetime: f32,
    /// Mean initial velocity; each particle's direction lies within `spread` degrees of it.
    pub velocity: [f32; 3],
    pub spread: f32,
    /// Speeds vary by up to this fraction of the mean, 0..=1.
    pub speed_jitter: f32,
    /// Acceleration, world units per second squared.
    pub gravity: [f32; 3],
    /// Linear drag per second: dv/dt = gravity - drag * v (integrated exactly, so any value is
    /// stable).
    pub drag: f32,
    /// Linear RGBA at birth and at death, interpolated over life.
    pub color_start: [f32; 4],
    pub color_end: [f32; 4],
    /// Quad side in world units at birth and at death.
    pub size_start: f32,
    pub size_end: f32,
    /// An RGBA sprite (sRGB colour); without one, a soft round spot.
    pub texture: Option<PathBuf>,
    pub blend: ParticleBlend,
    pub seed: u32,
}

impl Default for ParticlesDesc {
    fn default() -> Self {
        ParticlesDesc {
            position: [0.0; 3],
            radius: 0.0,
            rate: 100.0,
            lifetime: 1.0,
            velocity: [0.0, 1.0, 0.0],
            spread: 15.0,
            speed_jitter: 0.0,
            gravity: [0.0, -9.81, 0.0],
            drag: 0.0,
            color_start: [1.0; 4],
            color_end: [1.0, 1.0, 1.0, 0.0],
            size_start: 0.1,
            size_end: 0.1,
            texture: None,
            blend: ParticleBlend::Additive,
            seed: 0,
        }
    }
}

/// The fixed time step of every simulation in the scene, and how many steps the first
/// picture shows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationDesc {
    pub step: f64,
    pub frames: u64,
}

impl Default for SimulationDesc {
    fn default() -> Self {
        SimulationDesc { step: 1.0 / 60.0, frames: 60 }
    }
}

/// The most particles one emitter may hold (`ceil(rate * lifetime)`): 2^22, 128 MiB of state.
pub const MAX_PARTICLES: u64 = 1 << 22;
/// The most steps a scene may ask to simulate before its first picture.
pub const MAX_FRAMES: u64 = 1_000_000;

/// A checked emitter.
#[derive(Debug, Clone, PartialEq)]
pub struct Emitter {
    pub origin: DVec3,
    pub radius: f32,
    pub rate: f64,
    pub lifetime: f32,
    pub velocity: Vec3,
    pub cos_spread: f32,
    pub speed_jitter: f32,
    pub gravity: Vec3,
    pub drag: f32,
    pub color_start: [f32; 4],
    pub color_end: [f32; 4],
    pub size_start: f32,
    pub size_end: f32,
    pub texture: TextureData,
    pub blend: ParticleBlend,
    pub seed: u32,
    /// Slots: enough for every particle alive at once.
    pub capacity: u32,
}

impl Emitter {
    /// Equal in every setting, the sprite compared by its size and format (its pixels would
    /// cost more to compare each frame than they tell).
    pub fn same_as(&self, o: &Emitter) -> bool {
        let (t, u) = (&self.texture, &o.texture);
        (self.origin, self.radius, self.rate, self.lifetime, self.velocity, self.cos_spread)
            == (o.origin, o.radius, o.rate, o.lifetime, o.velocity, o.cos_spread)
            && (self.speed_jitter, self.gravity, self.drag, self.color_start, self.color_end)
                == (o.speed_jitter, o.gravity, o.drag, o.color_start, o.color_end)
            && (self.size_start, self.size_end, self.blend, self.seed, self.capacity)
                == (o.size_start, o.size_end, o.blend, o.seed, o.capacity)
            && (t.width, t.height, t.format) == (u.width, u.height, u.format)
    }
}

fn finite(v: &[f32]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Checks one emitter; `Err((key, problem))` with the key under `particles[i]`.
pub fn check(d: &ParticlesDesc, sim: &SimulationDesc, base: &Path) -> Result<Emitter, (&'static str, String)> {
    if !DVec3::from(d.position).is_finite() {
        return Err(("position", "has a NaN or infinite component".into()));
    }
    if !(d.radius.is_finite() && d.radius >= 0.0) {
        return Err(("radius", format!("{} must be finite and >= 0", d.radius)));
    }
    if !(d.rate.is_finite() && d.rate > 0.0) {
        return Err(("rate", format!("{} particles per second must be positive and finite", d.rate)));
    }
    if !(d.lifetime.is_finite() && d.lifetime as f64 >= sim.step) {
        return Err(("lifetime", format!("{} s must be finite and at least the simulation step ({} s)", d.lifetime, sim.step)));
    }
    let capacity = (d.rate as f64 * d.lifetime as f64).ceil().max(1.0);
    if capacity > MAX_PARTICLES as f64 {
        return Err(("rate", format!("rate x lifetime = {capacity} particles alive at once; at most {MAX_PARTICLES}")));
    }
    if !finite(&d.velocity) || !finite(&d.gravity) {
        return Err(("velocity", "velocity and gravity must be finite".into()));
    }
    if !(0.0..=180.0).contains(&d.spread) {
        return Err(("spread", format!("{} degrees is not in 0..=180", d.spread)));
    }
    if !(0.0..=1.0).contains(&d.speed_jitter) {
        return Err(("speed_jitter", format!("{} is not in 0..=1", d.speed_jitter)));
    }
    if !(d.drag.is_finite() && d.drag >= 0.0) {
        return Err(("drag", format!("{} must be finite and >= 0", d.drag)));
    }
    for (key, c) in [("color_start", d.color_start), ("color_end", d.color_end)] {
        if !finite(&c) || c.iter().any(|x| *x < 0.0) || c[3] > 1.0 {
            return Err((key, format!("{c:?} must be finite and >= 0, with alpha <= 1")));
        }
    }
    for (key, s) in [("size_start", d.size_start), ("size_end", d.size_end)] {
        if !(s.is_finite() && s >= 0.0) {
            return Err((key, format!("{s} must be finite and >= 0")));
        }
    }
    let texture = match &d.texture {
        Some(p) => {
            let path = if p.is_absolute() { p.clone() } else { base.join(p) };
            texture::load(&path, ColorSpace::Srgb).map_err(|e| ("texture", e))?
        }
        None => soft_spot(64),
    };
    Ok(Emitter {
        origin: DVec3::from(d.position),
        radius: d.radius,
        rate: d.rate as f64,
        lifetime: d.lifetime,
        velocity: Vec3::from(d.velocity),
        cos_spread: d.spread.to_radians().cos(),
        speed_jitter: d.speed_jitter,
        gravity: Vec3::from(d.gravity),
        drag: d.drag,
        color_start: d.color_start,
        color_end: d.color_end,
        size_start: d.size_start,
        size_end: d.size_end,
        texture,
        blend: d.blend,
        seed: d.seed,
        capacity: capacity as u32,
    })
}

pub fn check_simulation(s: &SimulationDesc) -> Result<(), (&'static str, String)> {
    if !(s.step.is_finite() && s.step > 0.0 && s.step <= 1.0) {
        return Err(("step", format!("{} s is not in (0, 1]", s.step)));
    }
    if s.frames > MAX_FRAMES {
        return Err(("frames", format!("{} frames; at most {MAX_FRAMES}", s.frames)));
    }
    Ok(())
}

/// A white sprite whose alpha falls smoothly from 1 at the centre to 0 at the rim.
pub fn soft_spot(size: u32) -> TextureData {
    let mut pixels = Vec::with_capacity((size * size * 4) as usize);
    for y in 0..size {
        for x in 0..size {
            let d = |c: u32| (c as f32 + 0.5) / size as f32 * 2.0 - 1.0;
            let r2 = d(x) * d(x) + d(y) * d(y);
            let a = (1.0 - r2).max(0.0).powi(2);
            pixels.extend_from_slice(&[255, 255, 255, (a * 255.0).round() as u8]);
        }
    }
    TextureData { width: size, height: size, format: ColorFormat::Rgba8Srgb, pixels }
}

/// One particle as the GPU stores it (std430, 32 bytes): position relative to the emitter's
/// origin and age; velocity and 1.0 while alive (0.0 before birth and after death).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Particle {
    pub position: [f32; 3],
    pub age: f32,
    pub velocity: [f32; 3],
    pub alive: f32,
}

/// What one step needs beyond the emitter: computed in f64 on the CPU so that spawn counts
/// are exact for any frame number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepSpawns {
    /// The first spawn number in this step, and how many there are.
    pub first: u64,
    pub count: u32,
    /// How far into the step (in spawn intervals) the first spawn falls, in [0, 1).
    pub phase: f32,
}

/// Spawns `m` with `t0 <= m / rate < t0 + step`, for the step from frame `frame`.
pub fn spawns(rate: f64, step: f64, frame: u64) -> StepSpawns {
    let per_step = rate * step;
    let start = frame as f64 * per_step;
    let first = start.ceil() as u64;
    // From the frame number, not start + per_step, so one step's end is the next one's start
    // to the bit and no spawn is counted twice or lost.
    let end = ((frame + 1) as f64 * per_step).ceil() as u64;
    StepSpawns { first, count: (end - first) as u32, phase: (first as f64 - start) as f32 }
}

/// PCG hash (O'Neill), the same bits as `pcg` in shaders/particles.comp.
pub fn pcg(v: u32) -> u32 {
    let state = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

fn next01(state: &mut u32) -> f32 {
    *state = pcg(*state);
    (*state >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Frisvad/Duff orthonormal basis about unit `n`, as `basis` in the shader.
fn basis(n: Vec3) -> (Vec3, Vec3) {
    let s = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    (Vec3::new(1.0 + s * n.x * n.x * a, s * b, -s * n.x), Vec3::new(b, s + n.y * n.y * a, -n.y))
}

/// Spawn number `m`'s offset from the origin and velocity.
pub fn birth(e: &Emitter, m: u64) -> (Vec3, Vec3) {
    let mut s = pcg(e.seed ^ pcg(m as u32));
    let cos_t = 1.0 + (e.cos_spread - 1.0) * next01(&mut s);
    let phi = std::f32::consts::TAU * next01(&mut s);
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let speed = e.velocity.length();
    let axis = if speed > 0.0 { e.velocity / speed } else { Vec3::Y };
    let (t, b) = basis(axis);
    let dir = t * (sin_t * phi.cos()) + b * (sin_t * phi.sin()) + axis * cos_t;
    let speed = speed * (1.0 + e.speed_jitter * (2.0 * next01(&mut s) - 1.0));
    let r = e.radius * next01(&mut s).cbrt();
    let z = 2.0 * next01(&mut s) - 1.0;
    let a = std::f32::consts::TAU * next01(&mut s);
    let rho = (1.0 - z * z).max(0.0).sqrt();
    (Vec3::new(rho * a.cos(), rho * a.sin(), z) * r, dir * speed)
}

/// Over `h` seconds, exactly under gravity and linear drag (so any step and any drag are
/// stable, and the step size costs no accuracy); see `integrate` in shaders/particles.comp.
fn integrate(e: &Emitter, p: &mut Particle, h: f32) {
    let (k, kh) = (e.drag, e.drag * h);
    let decay = (-kh).exp();
    let gain = if kh < 1e-3 { h * (1.0 - kh * (0.5 - kh / 6.0)) } else { (1.0 - decay) / k };
    let rest = if kh < 1e-3 { h * h * (0.5 - kh / 6.0) } else { (h - gain) / k };
    let v = Vec3::from(p.velocity);
    p.position = (Vec3::from(p.position) + v * gain + e.gravity * rest).into();
    p.velocity = (v * decay + e.gravity * gain).into();
    p.age += h;
    if p.age >= e.lifetime {
        p.alive = 0.0;
    }
}

/// One step of every slot, as the compute shader does it.
pub fn step(e: &Emitter, particles: &mut [Particle], step: f32, sp: StepSpawns) {
    let c = e.capacity as u64;
    for (slot, p) in particles.iter_mut().enumerate() {
        let j = (slot as u64 + c - sp.first % c) % c;
        if j < sp.count as u64 {
            let m = sp.first + j;
            let born_at = (j as f32 + sp.phase) / e.rate as f32;
            let (pos, vel) = birth(e, m);
            *p = Particle { position: pos.into(), age: 0.0, velocity: vel.into(), alive: 1.0 };
            integrate(e, p, step - born_at);
        } else if p.alive > 0.0 {
            integrate(e, p, step);
        }
    }
}

/// The state after `frames` steps from empty.
pub fn simulate(e: &Emitter, step_s: f64, frames: u64) -> Vec<Particle> {
    let mut particles = vec![Particle::default(); e.capacity as usize];
    for f in 0..frames {
        step(e, &mut particles, step_s as f32, spawns(e.rate, step_s, f));
    }
    particles
}

#[cfg(test)]
mod tests {
    use super::*;

    fn emitter(rate: f32, lifetime: f32) -> Emitter {
        let d = ParticlesDesc { rate, lifetime, ..Default::default() };
        check(&d, &SimulationDesc::default(), Path::new(".")).unwrap()
    }

    #[test]
    fn spawn_counts_add_up_over_any_number_of_steps() {
        for rate in [1.0, 7.5, 60.0, 1000.0, 123_456.7] {
            let total: u64 = (0..600).map(|f| spawns(rate, 1.0 / 60.0, f).count as u64).sum();
            assert_eq!(total, (600.0 * (rate * (1.0 / 60.0))).ceil() as u64, "rate {rate}");
            assert!(total.abs_diff((rate * 10.0).ceil() as u64) <= 1, "rate {rate}: {total}");
            for f in [0, 1, 599, 1_000_000] {
                let s = spawns(rate, 1.0 / 60.0, f);
                assert!((0.0..1.0).contains(&s.phase), "phase {}", s.phase);
            }
        }
    }

    #[test]
    fn capacity_is_never_exceeded() {
        // With capacity ceil(rate * lifetime), a slot's particle is dead before its next spawn.
        let e = emitter(97.0, 0.5);
        let mut particles = vec![Particle::default(); e.capacity as usize];
        let mut alive_max = 0;
        for f in 0..200 {
            for p in &particles {
                assert!(p.alive == 0.0 || p.age < e.lifetime + 1e-4);
            }
            step(&e, &mut particles, 1.0 / 60.0, spawns(e.rate, 1.0 / 60.0, f));
            alive_max = alive_max.max(particles.iter().filter(|p| p.alive > 0.0).count());
        }
        assert!(alive_max as u32 <= e.capacity && alive_max as u32 + 2 >= e.capacity, "{alive_max} of {}", e.capacity);
    }

    #[test]
    fn gravity_alone_matches_the_closed_form() {
        let d = ParticlesDesc { rate: 1.0, lifetime: 5.0, spread: 0.0, velocity: [0.0, 5.0, 0.0], ..Default::default() };
        let e = check(&d, &SimulationDesc::default(), Path::new(".")).unwrap();
        // Spawn 0 is born at t = 0; after 60 steps of 1/60 s, t = 1.
        let p = simulate(&e, 1.0 / 60.0, 60)[0];
        // Exact integration: the closed form 5 t - g t^2 / 2 whatever the step.
        let y = 5.0 - 0.5 * 9.81;
        assert!((p.position[1] - y).abs() < 1e-4, "{} vs {y}", p.position[1]);
        assert!((p.velocity[1] - (5.0 - 9.81)).abs() < 1e-4);
        assert!((p.age - 1.0).abs() < 1e-5);
    }

    #[test]
    fn stiff_drag_stays_finite_and_reaches_terminal_velocity() {
        // k h = 1000 / 60: explicit Euler would blow up (|1 - k h| > 1) within a few steps.
        let d = ParticlesDesc { rate: 10.0, lifetime: 5.0, drag: 1000.0, velocity: [0.0, 50.0, 0.0], ..Default::default() };
        let e = check(&d, &SimulationDesc::default(), Path::new(".")).unwrap();
        let p = simulate(&e, 1.0 / 60.0, 120);
        let terminal = -9.81 / 1000.0;
        for q in p.iter().filter(|q| q.alive > 0.0 && q.age > 0.1) {
            assert!(q.position.iter().chain(&q.velocity).all(|c| c.is_finite()));
            assert!((q.velocity[1] - terminal).abs() < 1e-6, "{:?}", q.velocity);
        }
    }

    #[test]
    fn directions_stay_inside_the_cone() {
        let d = ParticlesDesc { spread: 30.0, velocity: [1.0, 2.0, -0.5], speed_jitter: 0.5, radius: 0.2, ..Default::default() };
        let e = check(&d, &SimulationDesc::default(), Path::new(".")).unwrap();
        let axis = e.velocity.normalize();
        for m in 0..2000 {
            let (pos, vel) = birth(&e, m);
            assert!(pos.length() <= 0.2 + 1e-6);
            assert!(vel.normalize().dot(axis) >= e.cos_spread - 1e-5);
            let ratio = vel.length() / e.velocity.length();
            assert!((0.5 - 1e-5..=1.5 + 1e-5).contains(&ratio));
        }
    }

    #[test]
    fn bad_settings_name_the_key() {
        let sim = SimulationDesc::default();
        let bad = |d: ParticlesDesc| check(&d, &sim, Path::new(".")).unwrap_err().0;
        assert_eq!(bad(ParticlesDesc { rate: f32::NAN, ..Default::default() }), "rate");
        assert_eq!(bad(ParticlesDesc { lifetime: 0.001, ..Default::default() }), "lifetime");
        assert_eq!(bad(ParticlesDesc { rate: 1e7, lifetime: 10.0, ..Default::default() }), "rate");
        assert_eq!(bad(ParticlesDesc { spread: 200.0, ..Default::default() }), "spread");
        assert_eq!(bad(ParticlesDesc { color_end: [1.0, 1.0, 1.0, 2.0], ..Default::default() }), "color_end");
        assert_eq!(bad(ParticlesDesc { texture: Some("missing.png".into()), ..Default::default() }), "texture");
        assert!(check_simulation(&SimulationDesc { step: 0.0, frames: 1 }).is_err());
    }
}
