//! BSDFs with importance sampling, in the local shading frame (the normal is +z). Every
//! function is pure: directions are unit vectors, `u` are uniform numbers in [0, 1).
//!
//! - `eval(wo, wi)` is f, the BSDF itself (without the cosine).
//! - `pdf(wo, wi)` is the solid-angle density with which `sample(wo, u)` returns wi. It
//!   integrates to 1 over the whole sphere: a sampled wi below the surface is returned (with
//!   weight 0) rather than dropped, so the density needs no renormalization.
//! - `sample(wo, u)` returns wi, its pdf, and the weight f |cos theta_i| / pdf.
//!
//! The formulas are in docs/global-illumination.md.

use glam::{Vec2, Vec3};
use std::f32::consts::PI;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bsdf {
    /// kd / pi.
    Lambert { albedo: Vec3 },
    /// Energy-normalized Phong (Lafortune and Willems): ks (n + 2) / (2 pi) cos^n alpha, alpha
    /// between wi and the mirror direction of wo.
    Phong { ks: Vec3, exponent: f32 },
    /// Normalized Blinn-Phong: ks (n + 8) / (8 pi) cos^n theta_h.
    BlinnPhong { ks: Vec3, exponent: f32 },
    /// Ward's anisotropic model, roughness along x and y; sampled as Walter (2005) shows.
    Ward { ks: Vec3, alpha_x: f32, alpha_y: f32 },
    /// GGX microfacets with Smith's height-correlated shadowing and Schlick's Fresnel; sampled
    /// by visible normals (Heitz 2018).
    Ggx { f0: Vec3, alpha: f32 },
    /// A perfect mirror (a delta lobe).
    Mirror { kr: Vec3 },
    /// A smooth dielectric of relative index `ior` (inside over outside): reflection and
    /// refraction by the exact Fresnel term, chosen in proportion to it.
    Dielectric { ior: f32 },
}

/// One sampled direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BsdfSample {
    pub wi: Vec3,
    /// Solid-angle density (for a delta lobe: the probability of choosing it).
    pub pdf: f32,
    /// f |cos theta_i| / pdf: what the path's throughput is multiplied by.
    pub weight: Vec3,
    /// From a delta lobe (mirror, smooth dielectric): no light sampling can find it.
    pub delta: bool,
}

fn reflect(wo: Vec3) -> Vec3 {
    Vec3::new(-wo.x, -wo.y, wo.z)
}

/// An orthonormal basis with `n` as its third axis (Duff et al. 2017, branchless).
fn basis(n: Vec3) -> (Vec3, Vec3) {
    let s = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    (Vec3::new(1.0 + s * n.x * n.x * a, s * b, -s * n.x), Vec3::new(b, s + n.y * n.y * a, -n.y))
}

/// Cosine-weighted direction about +z.
pub fn cosine_hemisphere(u: Vec2) -> Vec3 {
    let r = u.x.sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u.x).max(0.0).sqrt())
}

/// A direction about `axis` with density (n + 1) / (2 pi) cos^n of the angle to it.
fn power_cosine(axis: Vec3, n: f32, u: Vec2) -> Vec3 {
    let c = u.x.powf(1.0 / (n + 1.0));
    let s = (1.0 - c * c).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    let (t, b) = basis(axis);
    (t * (s * phi.cos()) + b * (s * phi.sin()) + axis * c).normalize()
}

fn power_cosine_pdf(n: f32, cos: f32) -> f32 {
    if cos <= 0.0 {
        0.0
    } else {
        (n + 1.0) / (2.0 * PI) * cos.powf(n)
    }
}

/// The half vector of wo and wi on the +z side.
fn half_up(wo: Vec3, wi: Vec3) -> Option<Vec3> {
    let h = wo + wi;
    let len = h.length();
    if !(len > 1e-7) {
        return None;
    }
    let h = h / len;
    Some(if h.z < 0.0 { -h } else { h })
}

/// Unpolarized Fresnel reflectance of a dielectric for cos theta on the incident side and
/// eta = n_incident / n_transmitted; 1 past the critical angle.
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// GGX's normal distribution for cos theta_h.
fn ggx_d(alpha: f32, h: Vec3) -> f32 {
    if h.z <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let t = h.z * h.z * (a2 - 1.0) + 1.0;
    a2 / (PI * t * t)
}

/// Smith's Lambda for GGX.
fn ggx_lambda(alpha: f32, w: Vec3) -> f32 {
    let c2 = w.z * w.z;
    if c2 >= 1.0 {
        return 0.0;
    }
    let tan2 = (1.0 - c2) / c2.max(1e-12);
    0.5 * ((1.0 + alpha * alpha * tan2).sqrt() - 1.0)
}

fn ggx_g1(alpha: f32, w: Vec3) -> f32 {
    1.0 / (1.0 + ggx_lambda(alpha, w))
}

/// A visible normal of GGX seen from `wo` (Heitz 2018, "Sampling the GGX Distribution of
/// Visible Normals").
fn ggx_sample_visible(alpha: f32, wo: Vec3, u: Vec2) -> Vec3 {
    let vh = Vec3::new(alpha * wo.x, alpha * wo.y, wo.z).normalize();
    let len2 = vh.x * vh.x + vh.y * vh.y;
    let t1 = if len2 > 0.0 { Vec3::new(-vh.y, vh.x, 0.0) / len2.sqrt() } else { Vec3::X };
    let t2 = vh.cross(t1);
    let r = u.x.sqrt();
    let phi = 2.0 * PI * u.y;
    let p1 = r * phi.cos();
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * r * phi.sin();
    let nh = t1 * p1 + t2 * p2 + vh * (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
    Vec3::new(alpha * nh.x, alpha * nh.y, nh.z.max(1e-7)).normalize()
}

/// Ward's anisotropic Beckmann-like distribution of half vectors, times cos theta_h: the
/// density of `ward_sample_half`.
fn ward_half_pdf(ax: f32, ay: f32, h: Vec3) -> f32 {
    if h.z <= 0.0 {
        return 0.0;
    }
    let c2 = h.z * h.z;
    let e = (h.x * h.x / (ax * ax) + h.y * h.y / (ay * ay)) / c2;
    (-e).exp() / (PI * ax * ay * c2 * h.z)
}

fn ward_sample_half(ax: f32, ay: f32, u: Vec2) -> Vec3 {
    // Walter 2005: phi from the anisotropy, tan^2 theta from an exponential.
    let mut phi = (ay / ax * (2.0 * PI * u.y).tan()).atan();
    if u.y > 0.25 && u.y <= 0.75 {
        phi += PI;
    } else if u.y > 0.75 {
        phi += 2.0 * PI;
    }
    let (c, s) = (phi.cos(), phi.sin());
    let tan2 = -(1.0 - u.x).max(1e-30).ln() / (c * c / (ax * ax) + s * s / (ay * ay));
    let cos_t = 1.0 / (1.0 + tan2).sqrt();
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    Vec3::new(sin_t * c, sin_t * s, cos_t)
}

impl Bsdf {
    /// As `bsdf.glsl`'s `Bsdf` holds it: the kind, the colour, and the parameters (exponent;
    /// alpha_x, alpha_y; alpha; ior).
    pub fn packed(&self) -> (u32, [f32; 3], [f32; 2]) {
        use crate::shader_ids::*;
        match *self {
            Bsdf::Lambert { albedo } => (BSDF_LAMBERT, albedo.to_array(), [0.0; 2]),
            Bsdf::Phong { ks, exponent } => (BSDF_PHONG, ks.to_array(), [exponent, 0.0]),
            Bsdf::BlinnPhong { ks, exponent } => (BSDF_BLINN_PHONG, ks.to_array(), [exponent, 0.0]),
            Bsdf::Ward { ks, alpha_x, alpha_y } => (BSDF_WARD, ks.to_array(), [alpha_x, alpha_y]),
            Bsdf::Ggx { f0, alpha } => (BSDF_GGX, f0.to_array(), [alpha, 0.0]),
            Bsdf::Mirror { kr } => (BSDF_MIRROR, kr.to_array(), [0.0; 2]),
            Bsdf::Dielectric { ior } => (BSDF_DIELECTRIC, [1.0; 3], [ior, 0.0]),
        }
    }

    pub fn is_delta(&self) -> bool {
        matches!(self, Bsdf::Mirror { .. } | Bsdf::Dielectric { .. })
    }

    /// f(wo, wi), without the cosine; 0 for delta lobes.
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        let (co, ci) = (wo.z, wi.z);
        let reflective = co > 0.0 && ci > 0.0;
        match *self {
            Bsdf::Lambert { albedo } if reflective => albedo / PI,
            Bsdf::Phong { ks, exponent } if reflective => {
                ks * ((exponent + 2.0) / (2.0 * PI) * reflect(wo).dot(wi).max(0.0).powf(exponent))
            }
            Bsdf::BlinnPhong { ks, exponent } if reflective => {
                let h = (wo + wi).normalize();
                ks * ((exponent + 8.0) / (8.0 * PI) * h.z.max(0.0).powf(exponent))
            }
            Bsdf::Ward { ks, alpha_x, alpha_y } if reflective => {
                // Ward's own form, as the rasterizer's lights.glsl has it.
                let h = (wo + wi).normalize();
                let e = (h.x * h.x / (alpha_x * alpha_x) + h.y * h.y / (alpha_y * alpha_y)) / (h.z * h.z);
                ks * ((-e).exp() / (4.0 * PI * alpha_x * alpha_y * (co * ci).sqrt()))
            }
            Bsdf::Ggx { f0, alpha } if reflective => {
                let h = (wo + wi).normalize();
                let f = f0 + (Vec3::ONE - f0) * (1.0 - wo.dot(h).clamp(0.0, 1.0)).powi(5);
                let g = 1.0 / (1.0 + ggx_lambda(alpha, wo) + ggx_lambda(alpha, wi));
                f * (ggx_d(alpha, h) * g / (4.0 * co * ci))
            }
            _ => Vec3::ZERO,
        }
    }

    /// The density with which `sample` returns wi (0 for delta lobes).
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 {
            return 0.0;
        }
        match *self {
            Bsdf::Lambert { .. } => wi.z.max(0.0) / PI,
            Bsdf::Phong { exponent, .. } => power_cosine_pdf(exponent, reflect(wo).dot(wi)),
            Bsdf::BlinnPhong { exponent, .. } => half_up(wo, wi).map_or(0.0, |h| power_cosine_pdf(exponent, h.z) / (4.0 * wo.dot(h).abs())),
            Bsdf::Ward { alpha_x, alpha_y, .. } => {
                half_up(wo, wi).map_or(0.0, |h| ward_half_pdf(alpha_x, alpha_y, h) / (4.0 * wo.dot(h).abs()))
            }
            Bsdf::Ggx { alpha, .. } => {
                let Some(h) = half_up(wo, wi) else { return 0.0 };
                if wo.dot(h) <= 0.0 {
                    return 0.0;
                }
                ggx_g1(alpha, wo) * ggx_d(alpha, h) / (4.0 * wo.z)
            }
            Bsdf::Mirror { .. } | Bsdf::Dielectric { .. } => 0.0,
        }
    }

    fn weighted(&self, wo: Vec3, wi: Vec3, pdf: f32) -> Option<BsdfSample> {
        let weight = if pdf > 0.0 && wi.z > 0.0 { self.eval(wo, wi) * wi.z / pdf } else { Vec3::ZERO };
        (pdf.is_finite() && weight.is_finite()).then_some(BsdfSample { wi, pdf, weight, delta: false })
    }

    /// A direction wi for `wo` (which must be above the surface, but for the dielectric),
    /// from uniform numbers `u` (and `lobe` to choose reflection or refraction).
    pub fn sample(&self, wo: Vec3, u: Vec2, lobe: f32) -> Option<BsdfSample> {
        if !(wo.is_finite() && (wo.z > 0.0 || matches!(self, Bsdf::Dielectric { .. }))) {
            return None;
        }
        match *self {
            Bsdf::Lambert { .. } => {
                let wi = cosine_hemisphere(u);
                self.weighted(wo, wi, self.pdf(wo, wi))
            }
            Bsdf::Phong { exponent, .. } => {
                let wi = power_cosine(reflect(wo), exponent, u);
                self.weighted(wo, wi, self.pdf(wo, wi))
            }
            Bsdf::BlinnPhong { exponent, .. } => {
                let h = power_cosine(Vec3::Z, exponent, u);
                let wi = 2.0 * wo.dot(h) * h - wo;
                self.weighted(wo, wi, self.pdf(wo, wi))
            }
            Bsdf::Ward { alpha_x, alpha_y, .. } => {
                let h = ward_sample_half(alpha_x, alpha_y, u);
                let wi = 2.0 * wo.dot(h) * h - wo;
                self.weighted(wo, wi, self.pdf(wo, wi))
            }
            Bsdf::Ggx { alpha, .. } => {
                let h = ggx_sample_visible(alpha, wo, u);
                let wi = 2.0 * wo.dot(h) * h - wo;
                self.weighted(wo, wi, self.pdf(wo, wi))
            }
            Bsdf::Mirror { kr } => Some(BsdfSample { wi: reflect(wo), pdf: 1.0, weight: kr, delta: true }),
            Bsdf::Dielectric { ior } => {
                // Entering from outside (+z) or leaving from inside.
                let entering = wo.z > 0.0;
                let eta = if entering { 1.0 / ior } else { ior };
                let cos_i = wo.z.abs();
                let f = fresnel_dielectric(cos_i, eta);
                if lobe < f {
                    return Some(BsdfSample { wi: reflect(wo), pdf: f, weight: Vec3::ONE, delta: true });
                }
                let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
                let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
                let n = if entering { Vec3::Z } else { -Vec3::Z };
                let wi = (-wo * eta + n * (eta * cos_i - cos_t)).normalize();
                // Radiance is compressed into the denser medium: a factor eta^2.
                Some(BsdfSample { wi, pdf: 1.0 - f, weight: Vec3::splat(eta * eta), delta: true })
            }
        }
    }
}
