//! A picture's own error estimate, from each pixel's running statistics: the variance of a
//! pixel's mean is the sample variance over n, and the picture's relative MSE is the mean
//! over pixels of variance / (mean^2 + eps) (on luminance; `REL_MSE_EPSILON`). Adaptive
//! sampling spends the next samples where that estimate is high: to reach a mean error T
//! with the fewest samples, pixel i gets n_i proportional to sqrt(v_i), where v_i is its
//! per-sample relative variance (minimizing sum v_i / n_i for a fixed sum n_i, by Lagrange).

use crate::scene::render_settings::REL_MSE_EPSILON;

/// `Sum` in `tracer.glsl`: one pixel's running statistics (48 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct PixelSums {
    /// The running weighted mean of colour and alpha.
    pub color: [f32; 4],
    /// Sum of filter weights, samples tried, finite samples, 0.
    pub stats: [f32; 4],
    /// Welford's running mean and M2 of the samples' luminance, 0, 0.
    pub lum: [f32; 4],
}

impl PixelSums {
    pub fn samples(&self) -> u32 {
        self.stats[1] as u32
    }

    /// Per-sample relative variance sigma^2 / (mu^2 + eps) of the luminance; 0 with fewer
    /// than 2 finite samples (nothing to estimate from).
    pub fn relative_variance(&self) -> f64 {
        let n = self.stats[2] as f64;
        if n < 2.0 {
            return 0.0;
        }
        let mean = self.lum[0] as f64;
        (self.lum[1] as f64 / (n - 1.0)).max(0.0) / (mean * mean + REL_MSE_EPSILON)
    }

    /// The estimated relative MSE of this pixel's mean.
    pub fn rel_mse(&self) -> f64 {
        let n = self.stats[2] as f64;
        if n < 2.0 {
            0.0
        } else {
            self.relative_variance() / n
        }
    }
}

/// What a picture's statistics say about its error.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PictureError {
    /// Estimated relative MSE of the picture (mean over pixels).
    pub rel_mse: f64,
    pub mean_samples: f64,
    pub min_samples: u32,
    pub max_samples: u32,
}

impl PictureError {
    pub fn of(pixels: &[PixelSums]) -> PictureError {
        let n = pixels.len().max(1) as f64;
        PictureError {
            rel_mse: pixels.iter().map(PixelSums::rel_mse).sum::<f64>() / n,
            mean_samples: pixels.iter().map(|p| p.stats[1] as f64).sum::<f64>() / n,
            min_samples: pixels.iter().map(PixelSums::samples).min().unwrap_or(0),
            max_samples: pixels.iter().map(PixelSums::samples).max().unwrap_or(0),
        }
    }

    /// Samples per pixel that uniform sampling needs for relative MSE `target` (the error
    /// falls as 1 / samples).
    pub fn samples_for(&self, target: f64) -> f64 {
        self.mean_samples * self.rel_mse / target
    }
}

/// The samples each pixel of a `width`-wide picture should end with for the picture to
/// reach relative MSE `target`, at most `growth` times its samples now and `max_samples`;
/// `None` when no pixel would get more (the target is met, or every pixel that needs more is
/// at the cap). A pixel's variance counts as the largest in its 3x3 neighbourhood: a rare
/// bright event (the edge of a small light, a caustic) that a few samples of one pixel
/// missed has usually shown itself in a neighbour's.
pub fn adaptive_targets(pixels: &[PixelSums], width: usize, target: f64, growth: u32, max_samples: u32) -> Option<Vec<u32>> {
    if PictureError::of(pixels).rel_mse <= target || width == 0 {
        return None;
    }
    let own: Vec<f64> = pixels.iter().map(PixelSums::relative_variance).collect();
    let height = pixels.len() / width;
    let roots: Vec<f64> = (0..pixels.len())
        .map(|i| {
            let (x, y) = (i % width, i / width);
            let mut v = 0.0f64;
            for yy in y.saturating_sub(1)..(y + 2).min(height) {
                for xx in x.saturating_sub(1)..(x + 2).min(width) {
                    v = v.max(own[yy * width + xx]);
                }
            }
            v.sqrt()
        })
        .collect();
    // n_i = c sqrt(v_i) with sum v_i / n_i = P T: c = sum sqrt(v_j) / (P T) (with the
    // neighbourhood's v in both, which asks for somewhat more than the own v would).
    let c = roots.iter().sum::<f64>() / (pixels.len() as f64 * target);
    let mut grew = false;
    let targets = pixels
        .iter()
        .zip(&roots)
        .map(|(p, r)| {
            let now = p.samples();
            let want = (c * r).ceil().min(max_samples as f64) as u32;
            let t = want.clamp(now, now.saturating_mul(growth).min(max_samples).max(now));
            grew |= t > now;
            t
        })
        .collect();
    grew.then_some(targets)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pixel that saw `n` samples of values alternating a and b.
    fn pixel(n: u32, a: f32, b: f32) -> PixelSums {
        let mut p = PixelSums::default();
        for k in 0..n {
            let x = if k % 2 == 0 { a } else { b };
            p.stats[1] += 1.0;
            p.stats[2] += 1.0;
            let d = x - p.lum[0];
            p.lum[0] += d / p.stats[2];
            p.lum[1] += d * (x - p.lum[0]);
        }
        p
    }

    #[test]
    fn the_estimate_is_the_sample_variance_over_n() {
        // Values 0 and 2: mean 1, sample variance n / (n - 1).
        let p = pixel(100, 0.0, 2.0);
        let want = (100.0 / 99.0) / (1.0 + REL_MSE_EPSILON) / 100.0;
        assert!((p.rel_mse() - want).abs() < 1e-6 * want, "{} against {want}", p.rel_mse());
        let e = PictureError::of(&[p, pixel(100, 1.0, 1.0)]);
        assert!((e.rel_mse - want / 2.0).abs() < 1e-6 * want);
        assert_eq!((e.min_samples, e.max_samples), (100, 100));
        assert!((e.samples_for(e.rel_mse / 4.0) - 400.0).abs() < 1e-6);
    }

    #[test]
    fn adaptive_targets_go_where_the_variance_is_and_stop_at_the_target() {
        let noisy = pixel(16, 0.0, 2.0);
        let calm = pixel(16, 0.9, 1.1);
        let flat = pixel(16, 1.0, 1.0);
        // A column of three pixels two apart, so no two are neighbours (width 1, gaps flat).
        let pixels = [noisy, flat, calm, flat, flat];
        let t = adaptive_targets(&pixels, 1, 1e-4, 1_000_000, 1 << 20).unwrap();
        assert!(t[0] > 8 * t[2] && t[2] > 16 && t[4] == 16, "{t:?}");
        assert_eq!(t[1], t[0], "a neighbour of the noisy pixel counts as noisy");
        // Those targets meet the goal: sum v_i / n_i over pixels <= T.
        let err: f64 = pixels.iter().zip(&t).map(|(p, n)| p.relative_variance() / *n as f64).sum::<f64>() / 5.0;
        assert!(err <= 1.0001e-4, "{err}");
        // Growth and the cap bound a round; a met target asks for nothing.
        let capped = adaptive_targets(&pixels, 1, 1e-4, 4, 1 << 20).unwrap();
        assert_eq!(capped[0], 64);
        assert!(adaptive_targets(&pixels, 1, 1.0, 4, 1 << 20).is_none());
        assert!(adaptive_targets(&[pixel(16, 0.0, 2.0)], 1, 1e-9, 4, 16).is_none(), "at the cap");
    }

    /// The shader's incremental weighted mean (`tracer.glsl`), in f32 as there, over 1e5
    /// samples: within 1e-5 of the f64 mean.
    #[test]
    fn the_running_mean_keeps_its_precision_at_1e5_samples() {
        let mut state = 12345u64;
        let (mut mean, mut weights, mut exact) = (0.0f32, 0.0f32, 0.0f64);
        let n = 100_000;
        for _ in 0..n {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let x = (state >> 40) as f32 / (1u64 << 24) as f32 * 2.0 + 0.3;
            weights += 1.0;
            mean += (1.0 / weights) * (x - mean);
            exact += x as f64;
        }
        let exact = exact / n as f64;
        let err = (mean as f64 - exact).abs() / exact;
        assert!(err < 1e-5, "relative error {err:.2e}");
    }
}
