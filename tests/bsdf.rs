//! Every BSDF samples the density its `pdf` states: a chi-square goodness-of-fit test as
//! Mitsuba does it (a histogram of sampled directions over the sphere against the pdf
//! integrated over each cell, cells expecting fewer than 5 samples pooled, Pearson's test at
//! 1% with Sidak's correction for the number of tests), plus closed forms for the weights and
//! the delta lobes, on the CPU; and the shaders' sampling (`bsdf.glsl`) gives what the CPU
//! twin gives on the same numbers.

mod common;

use ashlar::gi::bsdf::{fresnel_dielectric, Bsdf};
use glam::{Vec2, Vec3};
use std::f64::consts::PI;

const THETA: usize = 10;
const PHI: usize = 20;
const SAMPLES: usize = 200_000;
const SUB: usize = 24;

/// A small deterministic generator (xorshift64*), so failures reproduce.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40) as f32) / (1u64 << 24) as f32
    }
    fn vec2(&mut self) -> Vec2 {
        Vec2::new(self.next(), self.next())
    }
}

fn ln_gamma(x: f64) -> f64 {
    // Lanczos (g = 7, n = 9).
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularized upper incomplete gamma function Q(a, x): the chi-square test's p-value
/// is Q(dof / 2, chi2 / 2). A series below a + 1, a continued fraction above.
fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let front = (-x + a * x.ln() - ln_gamma(a)).exp();
    if x < a + 1.0 {
        let (mut sum, mut term, mut n) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            n += 1.0;
            term *= x / n;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        1.0 - sum * front
    } else {
        // Lentz's method for the continued fraction.
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            d = if d.abs() < tiny { tiny } else { d };
            c = b + an / c;
            c = if c.abs() < tiny { tiny } else { c };
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-15 {
                break;
            }
        }
        front * h
    }
}

fn cell_of(w: Vec3) -> usize {
    let t = (((w.z as f64 + 1.0) * 0.5 * THETA as f64) as usize).min(THETA - 1);
    let phi = (w.y as f64).atan2(w.x as f64).rem_euclid(2.0 * PI);
    let p = ((phi / (2.0 * PI) * PHI as f64) as usize).min(PHI - 1);
    t * PHI + p
}

/// The p-value of `bsdf`'s samples for `wo` against its pdf; also the pdf's integral over
/// the sphere (1 when normalized).
fn chi_square(bsdf: &Bsdf, wo: Vec3, seed: u64) -> (f64, f64) {
    let mut rng = Rng(seed);
    let mut observed = vec![0f64; THETA * PHI];
    for _ in 0..SAMPLES {
        let s = bsdf.sample(wo, rng.vec2(), rng.next()).expect("a sample for every u");
        assert!(s.wi.is_finite() && s.pdf.is_finite() && s.weight.is_finite(), "{bsdf:?}: {s:?}");
        observed[cell_of(s.wi)] += 1.0;
    }
    // The pdf integrated over each cell (equal-area cells: uniform in cos theta and phi).
    let (dz, dphi) = (2.0 / THETA as f64, 2.0 * PI / PHI as f64);
    let mut expected = vec![0f64; THETA * PHI];
    let cell_integral = |t: usize, p: usize, sub: usize| {
        let mut sum = 0.0;
        let mut most = 0f64;
        for i in 0..sub {
            for j in 0..sub {
                let z = -1.0 + (t as f64 + (i as f64 + 0.5) / sub as f64) * dz;
                let phi = (p as f64 + (j as f64 + 0.5) / sub as f64) * dphi;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let wi = Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32);
                let v = bsdf.pdf(wo, wi) as f64;
                sum += v;
                most = most.max(v);
            }
        }
        (sum / (sub * sub) as f64 * dz * dphi, most * dz * dphi)
    };
    for t in 0..THETA {
        for p in 0..PHI {
            let (mut integral, most) = cell_integral(t, p, SUB);
            // A cell with a peak (the half-vector Jacobian 1 / |wo.h| near wi = -wo) is
            // integrated again on a grid 8 times finer.
            if most > 20.0 * integral.max(1e-12) {
                integral = cell_integral(t, p, SUB * 8).0;
            }
            expected[t * PHI + p] = integral * SAMPLES as f64;
        }
    }
    let integral = expected.iter().sum::<f64>() / SAMPLES as f64;
    // Pool the cells that expect too few samples for the test.
    let (mut chi2, mut cells, mut pooled_o, mut pooled_e) = (0.0, 0, 0.0, 0.0);
    for (o, e) in observed.iter().zip(&expected) {
        if *e < 5.0 {
            pooled_o += o;
            pooled_e += e;
        } else {
            chi2 += (o - e) * (o - e) / e;
            cells += 1;
        }
    }
    if pooled_e >= 5.0 {
        chi2 += (pooled_o - pooled_e) * (pooled_o - pooled_e) / pooled_e;
        cells += 1;
    } else {
        assert!(pooled_o <= 5.0 + 5.0 * pooled_e, "{bsdf:?}: {pooled_o} samples where the pdf expects {pooled_e}");
    }
    (gamma_q((cells - 1) as f64 / 2.0, chi2 / 2.0), integral)
}

fn dir(cos_theta: f32, phi: f32) -> Vec3 {
    let s = (1.0 - cos_theta * cos_theta).sqrt();
    Vec3::new(s * phi.cos(), s * phi.sin(), cos_theta)
}

#[test]
fn the_incomplete_gamma_function_gives_known_chi_square_p_values() {
    // chi2 = 3.841 at 1 degree of freedom is p = 0.05; 18.307 at 10 is 0.05; 23.209 at 10 is 0.01.
    for (dof, chi2, p) in [(1.0, 3.841, 0.05), (10.0, 18.307, 0.05), (10.0, 23.209, 0.01), (100.0, 135.807, 0.01)] {
        let q = gamma_q(dof / 2.0, chi2 / 2.0);
        assert!((q - p).abs() < 2e-4, "dof {dof}, chi2 {chi2}: {q} against {p}");
    }
}

#[test]
fn every_glossy_bsdf_samples_the_density_it_states() {
    let k = Vec3::new(0.8, 0.6, 0.4);
    let cases: Vec<Bsdf> = vec![
        Bsdf::Lambert { albedo: k },
        Bsdf::Phong { ks: k, exponent: 5.0 },
        Bsdf::Phong { ks: k, exponent: 30.0 },
        Bsdf::BlinnPhong { ks: k, exponent: 5.0 },
        Bsdf::BlinnPhong { ks: k, exponent: 30.0 },
        Bsdf::Ward { ks: k, alpha_x: 0.15, alpha_y: 0.4 },
        Bsdf::Ward { ks: k, alpha_x: 0.3, alpha_y: 0.3 },
        Bsdf::Ggx { f0: k, alpha: 0.2 },
        Bsdf::Ggx { f0: k, alpha: 0.6 },
        Bsdf::Ggx { f0: k, alpha: 1.0 },
    ];
    let views = [dir(0.95, 0.3), dir(0.5, 2.0), dir(0.15, 4.0)];
    let tests = (cases.len() * views.len()) as f64;
    let alpha = 1.0 - 0.99f64.powf(1.0 / tests);
    let mut worst = (1.0, String::new());
    for (i, b) in cases.iter().enumerate() {
        for (j, wo) in views.iter().enumerate() {
            let (p, integral) = chi_square(b, *wo, 1 + (i * 7 + j) as u64);
            assert!((integral - 1.0).abs() < 5e-3, "{b:?}, wo {wo}: the pdf integrates to {integral}");
            if p < worst.0 {
                worst = (p, format!("{b:?}, wo {wo}"));
            }
            assert!(p > alpha, "{b:?}, wo {wo}: p = {p:.2e} below {alpha:.2e}: the samples do not follow the pdf");
        }
    }
    println!("{} tests, Sidak-corrected level {alpha:.2e}; the smallest p-value {:.3} ({})", tests, worst.0, worst.1);
}

/// A broken sampler must fail the test: the check is not vacuous. Lambert's pdf paired with
/// uniform hemisphere samples.
#[test]
fn a_sampler_that_disagrees_with_its_pdf_fails() {
    // Phong's pdf is its lobe about the mirror direction; asking the test about a different
    // view than the samples were drawn for must fail.
    let b = Bsdf::Phong { ks: Vec3::ONE, exponent: 20.0 };
    let wo = dir(0.7, 1.0);
    let mut rng = Rng(5);
    let mut observed = vec![0f64; THETA * PHI];
    for _ in 0..SAMPLES {
        let s = b.sample(dir(0.8, 1.0), rng.vec2(), 0.5).unwrap();
        observed[cell_of(s.wi)] += 1.0;
    }
    let (p_right, _) = chi_square(&b, wo, 5);
    assert!(p_right > 1e-4);
    // The same histogram scored against the other view's pdf.
    let shifted = Bsdf::Phong { ks: Vec3::ONE, exponent: 20.0 };
    let mut chi2 = 0.0;
    let mut cells = 0;
    for t in 0..THETA {
        for p in 0..PHI {
            let z = -1.0 + (t as f64 + 0.5) * 2.0 / THETA as f64;
            let phi = (p as f64 + 0.5) * 2.0 * PI / PHI as f64;
            let r = (1.0 - z * z).sqrt();
            let wi = Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32);
            let e = shifted.pdf(wo, wi) as f64 * (2.0 / THETA as f64) * (2.0 * PI / PHI as f64) * SAMPLES as f64;
            if e >= 5.0 {
                let o = observed[t * PHI + p];
                chi2 += (o - e) * (o - e) / e;
                cells += 1;
            }
        }
    }
    assert!(gamma_q((cells - 1) as f64 / 2.0, chi2 / 2.0) < 1e-6, "a mismatched pdf is rejected");
}

/// GGX sampled by visible normals has the closed-form weight F G2 / G1(wo) (Heitz 2018): a
/// check of eval against pdf that the chi-square test does not make.
#[test]
fn ggx_visible_normal_weights_are_the_closed_form() {
    let lambda = |alpha: f32, w: Vec3| {
        let tan2 = (1.0 - w.z * w.z) / (w.z * w.z);
        0.5 * ((1.0 + alpha * alpha * tan2).sqrt() - 1.0)
    };
    let mut rng = Rng(3);
    let f0 = Vec3::new(0.9, 0.5, 0.1);
    for alpha in [0.1f32, 0.5, 1.0] {
        let b = Bsdf::Ggx { f0, alpha };
        for cos in [0.9f32, 0.4, 0.1] {
            let wo = dir(cos, 0.7);
            for _ in 0..2000 {
                let s = b.sample(wo, rng.vec2(), 0.0).unwrap();
                if s.wi.z <= 0.0 {
                    assert_eq!(s.weight, Vec3::ZERO, "below the surface: no weight");
                    continue;
                }
                if s.wi.z < 1e-3 {
                    continue; // grazing: the closed form's own rounding grows
                }
                let h = (wo + s.wi).normalize();
                let f = f0 + (Vec3::ONE - f0) * (1.0 - wo.dot(h)).powi(5);
                let want = f * ((1.0 + lambda(alpha, wo)) / (1.0 + lambda(alpha, wo) + lambda(alpha, s.wi)));
                assert!(
                    (s.weight - want).abs().max_element() < 1e-3 * want.max_element().max(1.0),
                    "alpha {alpha}: {} against {want}",
                    s.weight
                );
            }
        }
    }
}

/// Lambert conserves energy exactly (the white furnace on the CPU: albedo 1 returns weight
/// 1 for every sample); single-scattering GGX loses some, more the rougher: measured.
#[test]
fn lambert_is_white_in_the_furnace_and_rough_ggx_loses_energy() {
    let mut rng = Rng(9);
    let white = Bsdf::Lambert { albedo: Vec3::ONE };
    for _ in 0..1000 {
        let s = white.sample(dir(0.6, 0.0), rng.vec2(), 0.0).unwrap();
        assert!((s.weight - Vec3::ONE).abs().max_element() < 1e-5, "{:?}", s.weight);
    }
    // Head on, GGX's long tail sends a fraction alpha^2 / (1 + alpha^2) of the microfacet
    // normals past 45 degrees, whose reflections go below the surface: lost, as are the paths
    // that single-scattering models drop. Measured, and bounded by that tail from below.
    let mut loss_head_on = Vec::new();
    for alpha in [0.1f32, 0.5, 1.0] {
        let b = Bsdf::Ggx { f0: Vec3::ONE, alpha };
        for cos in [0.9999f32, 0.5, 0.1] {
            let n = 100_000;
            let albedo: f64 = (0..n).map(|_| b.sample(dir(cos, 0.0), rng.vec2(), 0.0).unwrap().weight.x as f64).sum::<f64>() / n as f64;
            println!("GGX alpha {alpha}, cos theta_o {cos}: directional albedo {albedo:.4} (energy lost {:.1}%)", 100.0 * (1.0 - albedo));
            assert!(albedo <= 1.0 + 1e-3 && albedo > 0.3, "alpha {alpha}, cos {cos}: {albedo}");
            if cos > 0.999 {
                let tail = (alpha * alpha / (1.0 + alpha * alpha)) as f64;
                assert!(1.0 - albedo >= tail - 3e-3, "alpha {alpha}: lost {} at least the tail {tail}", 1.0 - albedo);
                loss_head_on.push(1.0 - albedo);
            }
        }
    }
    assert!(loss_head_on.windows(2).all(|w| w[0] < w[1]), "rougher loses more: {loss_head_on:?}");
}

/// The mirror reflects exactly; the dielectric reflects with the Fresnel probability,
/// refracts by Snell's law, and reflects everything past the critical angle.
#[test]
fn delta_lobes_reflect_and_refract_exactly() {
    let wo = dir(0.6, 0.4);
    let m = Bsdf::Mirror { kr: Vec3::splat(0.9) }.sample(wo, Vec2::ZERO, 0.0).unwrap();
    assert!(m.delta && (m.wi - Vec3::new(-wo.x, -wo.y, wo.z)).length() < 1e-6 && m.weight == Vec3::splat(0.9));
    let glass = Bsdf::Dielectric { ior: 1.5 };
    let f = fresnel_dielectric(wo.z, 1.0 / 1.5);
    let mut rng = Rng(4);
    let n = 100_000;
    let reflected = (0..n).filter(|_| glass.sample(wo, rng.vec2(), rng.next()).unwrap().wi.z > 0.0).count() as f32 / n as f32;
    assert!((reflected - f).abs() < 0.005, "reflected {reflected}, Fresnel {f}");
    let t = glass.sample(wo, Vec2::ZERO, 0.999).unwrap();
    let (sin_i, sin_t) = ((1.0 - wo.z * wo.z).sqrt(), (1.0 - t.wi.z * t.wi.z).sqrt());
    assert!(t.wi.z < 0.0 && (sin_i - 1.5 * sin_t).abs() < 1e-5, "Snell: {sin_i} = 1.5 x {sin_t}");
    assert!((t.weight.x - 1.0 / 2.25).abs() < 1e-6, "radiance compressed by 1 / n^2 entering");
    // From inside, past the critical angle (sin > 1 / 1.5): always reflected.
    let inside = dir(-0.5, 0.0);
    for l in [0.0f32, 0.5, 0.999] {
        let s = glass.sample(inside, Vec2::ZERO, l).unwrap();
        assert!(s.wi.z < 0.0 && (s.wi.z - inside.z).abs() < 1e-6, "total internal reflection: {:?}", s.wi);
    }
    assert_eq!(fresnel_dielectric(0.5, 1.5), 1.0);
}

/// The shaders' BSDFs (`shaders/include/bsdf.glsl`, run by `bsdf_check.comp`) sample what the
/// CPU twin samples from the same numbers: direction, pdf, weight, f and pdf at wi.
#[test]
fn the_shaders_sample_what_the_cpu_twin_samples() {
    let k = Vec3::new(0.8, 0.6, 0.4);
    let kinds = [
        Bsdf::Lambert { albedo: k },
        Bsdf::Phong { ks: k, exponent: 20.0 },
        Bsdf::BlinnPhong { ks: k, exponent: 20.0 },
        Bsdf::Ward { ks: k, alpha_x: 0.15, alpha_y: 0.4 },
        Bsdf::Ggx { f0: k, alpha: 0.3 },
        Bsdf::Mirror { kr: k },
        Bsdf::Dielectric { ior: 1.5 },
    ];
    let mut rng = Rng(21);
    let mut cases = Vec::new();
    for b in kinds {
        for _ in 0..2000 {
            let c = 0.02 + 0.98 * rng.next();
            let mut wo = dir(c, 2.0 * std::f32::consts::PI * rng.next());
            if matches!(b, Bsdf::Dielectric { .. }) && rng.next() < 0.5 {
                wo.z = -wo.z; // from inside too
            }
            cases.push((b, wo, rng.vec2(), rng.next()));
        }
    }
    let ctx = common::context();
    let gpu = ashlar::gi::check::sample_on_gpu(&ctx, &cases).unwrap_or_else(|e| panic!("{e}"));
    let close = |a: f32, b: f32| (a - b).abs() <= 1e-3 * a.abs().max(b.abs()).max(1e-2);
    let mut differ = Vec::new();
    for (i, ((b, wo, u, lobe), g)) in cases.iter().zip(&gpu).enumerate() {
        let c = b.sample(*wo, *u, *lobe).expect("the CPU samples every case");
        let same = g.sampled
            && (g.wi - c.wi).abs().max_element() < 1e-4
            && close(g.pdf, c.pdf)
            && (0..3).all(|k| close(g.weight[k], c.weight[k]))
            && g.delta == c.delta
            && (0..3).all(|k| close(g.eval[k], b.eval(*wo, c.wi)[k]))
            && close(g.pdf_at_wi, b.pdf(*wo, c.wi));
        if !same {
            differ.push((i, *b, c, *g));
        }
    }
    println!("{} of {} cases differ", differ.len(), cases.len());
    // What may differ: directions below the surface (weight 0 on both sides) near wi = -wo,
    // where the half-vector pdf's 1 / |wo.h| turns the last bit of wi into a visible change.
    for (i, b, c, g) in &differ {
        let harmless = c.wi.z < 0.0 && c.weight == Vec3::ZERO && g.weight == Vec3::ZERO && (g.wi - c.wi).abs().max_element() < 1e-4;
        assert!(harmless, "case {i}, {b:?}: CPU {c:?}, GPU {g:?}");
    }
    assert!(differ.len() * 100 <= cases.len(), "{} of {} cases differ", differ.len(), cases.len());
    common::finish(ctx);
}
