//! Parametric surfaces p(u, v) on [0, 1]^2 with their partial derivatives, and normals from
//! them: n = dp/du x dp/dv (oriented outward). Where the derivatives are parallel or vanish
//! (a sphere's poles, a cone's apex) the normal is the limit from the neighbouring rows, as
//! production patch evaluators do. The built-in primitives take their normals from here,
//! checked against the analytic normals.

use std::f64::consts::{PI, TAU};

use glam::DVec3;

pub trait Parametric {
    fn point(&self, u: f64, v: f64) -> DVec3;
    fn du(&self, u: f64, v: f64) -> DVec3;
    fn dv(&self, u: f64, v: f64) -> DVec3;
    /// +1 when du x dv points outward, -1 when dv x du does.
    fn orientation(&self) -> f64;
}

/// The unit normal at (u, v), from the partial derivatives; at a degenerate point the limit
/// along v from inside the domain (u held: a cone's apex keeps each side's normal; along u
/// where a whole edge u = const collapses), by Richardson extrapolation of two nearby rows,
/// 2 n(h) - n(2h), exact to O(h^2).
pub fn normal(s: &impl Parametric, u: f64, v: f64) -> DVec3 {
    let at = |u: f64, v: f64| (s.du(u, v).cross(s.dv(u, v)) * s.orientation()).normalize_or_zero();
    let scale = s.du(u, v).length().max(s.dv(u, v).length()).max(1.0);
    let n = s.du(u, v).cross(s.dv(u, v)) * s.orientation();
    if n.length() > 1e-9 * scale * scale {
        return n.normalize();
    }
    let h = 1e-4;
    let (su, sv) = (if u + 2.0 * h <= 1.0 { h } else { -h }, if v + 2.0 * h <= 1.0 { h } else { -h });
    // Along v first; where a whole edge u = const collapses, along u; then diagonally.
    let limit = |du: f64, dv: f64| {
        let (a, b) = (at(u + du, v + dv), at(u + 2.0 * du, v + 2.0 * dv));
        if a == DVec3::ZERO || b == DVec3::ZERO {
            return None;
        }
        (a * 2.0 - b).try_normalize()
    };
    limit(0.0, sv).or_else(|| limit(su, 0.0)).or_else(|| limit(su, sv)).unwrap_or(DVec3::Y)
}

/// The unit sphere: u the longitude from +z towards +x, v from the north pole (+y) down.
pub struct Sphere;

impl Parametric for Sphere {
    fn point(&self, u: f64, v: f64) -> DVec3 {
        let (t, p) = (PI * v, TAU * u);
        DVec3::new(t.sin() * p.sin(), t.cos(), t.sin() * p.cos())
    }
    fn du(&self, u: f64, v: f64) -> DVec3 {
        let (t, p) = (PI * v, TAU * u);
        DVec3::new(t.sin() * p.cos(), 0.0, -t.sin() * p.sin()) * TAU
    }
    fn dv(&self, u: f64, v: f64) -> DVec3 {
        let (t, p) = (PI * v, TAU * u);
        DVec3::new(t.cos() * p.sin(), -t.sin(), t.cos() * p.cos()) * PI
    }
    fn orientation(&self) -> f64 {
        -1.0
    }
}

/// The torus of ring radius 1 about y and tube radius `minor`: u around the ring from +z
/// towards +x, v around the tube from the outer equator upwards.
pub struct Torus {
    pub minor: f64,
}

impl Parametric for Torus {
    fn point(&self, u: f64, v: f64) -> DVec3 {
        let (a, t) = (TAU * u, TAU * v);
        let c = DVec3::new(a.sin(), 0.0, a.cos());
        c + (c * t.cos() + DVec3::Y * t.sin()) * self.minor
    }
    fn du(&self, u: f64, v: f64) -> DVec3 {
        let (a, t) = (TAU * u, TAU * v);
        DVec3::new(a.cos(), 0.0, -a.sin()) * (TAU * (1.0 + self.minor * t.cos()))
    }
    fn dv(&self, u: f64, v: f64) -> DVec3 {
        let (a, t) = (TAU * u, TAU * v);
        let c = DVec3::new(a.sin(), 0.0, a.cos());
        (c * -t.sin() + DVec3::Y * t.cos()) * (TAU * self.minor)
    }
    fn orientation(&self) -> f64 {
        1.0
    }
}

/// A cone of base radius 1 at y = -1 and apex at y = 1 (u around, v up): its apex is a
/// degenerate point whose limit normal is the side's.
pub struct Cone;

impl Parametric for Cone {
    fn point(&self, u: f64, v: f64) -> DVec3 {
        let a = TAU * u;
        let r = 1.0 - v;
        DVec3::new(r * a.sin(), 2.0 * v - 1.0, r * a.cos())
    }
    fn du(&self, u: f64, v: f64) -> DVec3 {
        let a = TAU * u;
        DVec3::new(a.cos(), 0.0, -a.sin()) * (TAU * (1.0 - v))
    }
    fn dv(&self, u: f64, _v: f64) -> DVec3 {
        let a = TAU * u;
        DVec3::new(-a.sin(), 2.0, -a.cos())
    }
    fn orientation(&self) -> f64 {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> impl Iterator<Item = (f64, f64)> {
        (0..=24).flat_map(|i| (0..=12).map(move |j| (i as f64 / 24.0, j as f64 / 12.0)))
    }

    /// Normals from the partial derivatives equal the analytic ones (the sphere's position,
    /// the torus's offset from its ring, the cone's side normal), the degenerate poles and
    /// apex included: unit length and within 1e-6 (well under 1e-3 degrees).
    #[test]
    fn normals_from_partial_derivatives_match_the_analytic_normals() {
        for (u, v) in grid() {
            let s = normal(&Sphere, u, v);
            assert!((s - Sphere.point(u, v)).length() < 1e-6, "sphere at {u} {v}: {s:?}");
            let t = Torus { minor: 0.3 };
            let a = TAU * u;
            let ring = DVec3::new(a.sin(), 0.0, a.cos());
            let want = (t.point(u, v) - ring) / 0.3;
            assert!((normal(&t, u, v) - want).length() < 1e-6, "torus at {u} {v}");
            // The cone's side: radius falls 1 over a height of 2, so n = (2 sin a, 1, 2 cos a) / sqrt 5.
            let want = DVec3::new(2.0 * a.sin(), 1.0, 2.0 * a.cos()) / 5f64.sqrt();
            let c = normal(&Cone, u, v);
            assert!((c.length() - 1.0).abs() < 1e-12 && (c - want).length() < 1e-6, "cone at {u} {v}: {c:?} against {want:?}");
        }
    }
}
