//! Golden-image verdicts, shared by the harness and Ashlar's own tests: compare with a
//! committed reference by every metric, pass or fail by thresholds, and write a missing
//! golden only when blessing was asked for.

use std::path::{Path, PathBuf};

use image::RgbaImage;
use serde::{Deserialize, Serialize};

use super::compare::{compare, Comparison, Tolerance};
use super::metrics::{flip_heatmap, measure, Metrics};
use ashlar::error::{Error, Result};
use ashlar::output::Pixels;

/// When a picture still counts as its golden. Absent metric bounds are not checked.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Thresholds {
    /// A pixel is "different" when any channel differs by more than this.
    pub channel_tolerance: u8,
    /// At most this fraction of pixels may be different.
    pub different_fraction: f64,
    /// Upper bounds on the FLIP error.
    pub flip_mean: Option<f64>,
    pub flip_p99: Option<f64>,
    /// Lower bounds.
    pub psnr: Option<f64>,
    pub ssim: Option<f64>,
    pub max_abs: Option<u8>,
}

impl Default for Thresholds {
    /// For goldens rendered by the same driver on another CPU: llvmpipe's sRGB rounding can
    /// differ by one bit between CPU vendors, and edge coverage can move a few pixels.
    fn default() -> Self {
        Thresholds {
            channel_tolerance: 2,
            different_fraction: 0.001,
            flip_mean: Some(0.01),
            flip_p99: None,
            psnr: None,
            ssim: None,
            max_abs: None,
        }
    }
}

impl Thresholds {
    /// Every bound the metrics break, in words; empty when the picture passes.
    pub fn failures(&self, m: &Metrics, c: &Comparison) -> Vec<String> {
        let mut out = Vec::new();
        if c.different_fraction() > self.different_fraction {
            out.push(format!(
                "{:.4}% of pixels differ by more than {} (allowed {:.4}%)",
                100.0 * c.different_fraction(),
                self.channel_tolerance,
                100.0 * self.different_fraction
            ));
        }
        let upper = [("FLIP mean", m.flip_mean, self.flip_mean), ("FLIP p99", m.flip_p99, self.flip_p99)];
        for (name, v, bound) in upper {
            if let Some(b) = bound.filter(|b| v > *b) {
                out.push(format!("{name} {v:.5} > {b}"));
            }
        }
        if let Some(b) = self.psnr.filter(|b| m.psnr < *b) {
            out.push(format!("PSNR {:.2} dB < {b}", m.psnr));
        }
        if let Some(b) = self.ssim.filter(|b| m.ssim < *b) {
            out.push(format!("SSIM {:.5} < {b}", m.ssim));
        }
        if let Some(b) = self.max_abs.filter(|b| m.max_abs > *b) {
            out.push(format!("max abs difference {} > {b}", m.max_abs));
        }
        out
    }
}

#[derive(Debug)]
pub enum Verdict {
    Pass {
        metrics: Metrics,
        comparison: Comparison,
    },
    Fail {
        metrics: Metrics,
        comparison: Comparison,
        reasons: Vec<String>,
    },
    /// No golden existed; it was written because blessing was asked for.
    Blessed(PathBuf),
    /// No golden exists and blessing was not asked for.
    Missing(PathBuf),
}

impl Verdict {
    pub fn passed(&self) -> bool {
        matches!(self, Verdict::Pass { .. } | Verdict::Blessed(_))
    }
    pub fn metrics(&self) -> Option<&Metrics> {
        match self {
            Verdict::Pass { metrics, .. } | Verdict::Fail { metrics, .. } => Some(metrics),
            _ => None,
        }
    }
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let summary = |m: &Metrics| {
            format!(
                "FLIP mean {:.5} (p99 {:.4}), PSNR {:.2} dB, SSIM {:.5}, max abs {}",
                m.flip_mean, m.flip_p99, m.psnr, m.ssim, m.max_abs
            )
        };
        match self {
            Verdict::Pass { metrics, .. } => write!(f, "pass: {}", summary(metrics)),
            Verdict::Fail { metrics, reasons, .. } => write!(f, "FAIL: {}; {}", reasons.join("; "), summary(metrics)),
            Verdict::Blessed(p) => write!(f, "no golden existed; blessed {}", p.display()),
            Verdict::Missing(p) => write!(f, "FAIL: golden {} is missing (bless it after looking at the actual image)", p.display()),
        }
    }
}

pub fn load_golden(path: &Path) -> Result<RgbaImage> {
    image::open(path).map(|i| i.to_rgba8()).map_err(|cause| Error::Encode { path: path.into(), cause })
}

/// Compares `actual` with the golden at `golden`.
pub fn check(actual: &RgbaImage, golden: &Path, thresholds: &Thresholds, bless: bool) -> Result<Verdict> {
    if !golden.exists() {
        if !bless {
            return Ok(Verdict::Missing(golden.into()));
        }
        if let Some(dir) = golden.parent() {
            std::fs::create_dir_all(dir).map_err(|cause| Error::Write { path: dir.into(), cause })?;
        }
        Pixels::Ldr(actual.clone()).save(golden)?;
        return Ok(Verdict::Blessed(golden.into()));
    }
    let expected = load_golden(golden)?;
    let tolerance = Tolerance { max_channel_diff: thresholds.channel_tolerance, max_different_fraction: thresholds.different_fraction };
    let comparison = compare(actual, &expected, tolerance)?;
    let metrics = measure(actual, &expected)?;
    let reasons = thresholds.failures(&metrics, &comparison);
    Ok(if reasons.is_empty() { Verdict::Pass { metrics, comparison } } else { Verdict::Fail { metrics, comparison, reasons } })
}

/// Writes `NAME-actual.png` and, when the golden exists, `NAME-difference.png` (the FLIP
/// heat map) into `dir`, for a person to look at a failure.
pub fn write_evidence(name: &str, actual: &RgbaImage, golden: &Path, dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|cause| Error::Write { path: dir.into(), cause })?;
    let mut written = vec![dir.join(format!("{name}-actual.png"))];
    Pixels::Ldr(actual.clone()).save(&written[0])?;
    if golden.exists() {
        let expected = load_golden(golden)?;
        if expected.dimensions() == actual.dimensions() {
            let path = dir.join(format!("{name}-difference.png"));
            Pixels::Ldr(flip_heatmap(actual, &expected)?).save(&path)?;
            written.push(path);
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    #[test]
    fn missing_fails_unless_blessed_and_differences_fail() {
        let dir = std::env::temp_dir().join(format!("ashlar-golden-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let golden = dir.join("golden/a.png");
        let img = RgbaImage::from_pixel(16, 16, Rgba([10, 20, 30, 255]));
        let t = Thresholds::default();

        let v = check(&img, &golden, &t, false).unwrap();
        assert!(matches!(v, Verdict::Missing(_)) && !v.passed() && !golden.exists());
        let v = check(&img, &golden, &t, true).unwrap();
        assert!(matches!(v, Verdict::Blessed(_)) && golden.exists());
        assert!(check(&img, &golden, &t, false).unwrap().passed());

        let mut changed = img.clone();
        for x in 0..4 {
            changed.put_pixel(x, 3, Rgba([200, 20, 30, 255]));
        }
        let v = check(&changed, &golden, &t, true).unwrap();
        let Verdict::Fail { reasons, comparison, .. } = &v else { panic!("a changed image must fail: {v}") };
        assert_eq!(comparison.different_pixels, 4);
        assert!(reasons.iter().any(|r| r.contains("differ by more than 2")), "{reasons:?}");
        let files = write_evidence("a", &changed, &golden, &dir.join("out")).unwrap();
        assert_eq!(files.len(), 2);
        let heat = image::open(&files[1]).unwrap().to_rgba8();
        assert!(heat.get_pixel(1, 3).0[0] > heat.get_pixel(10, 12).0[0], "the heat map shows where");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn thresholds_parse_from_toml_with_defaults() {
        let t: Thresholds = toml::from_str("psnr = 40.0\nflip_mean = 0.02\n").unwrap();
        assert_eq!((t.psnr, t.flip_mean, t.channel_tolerance), (Some(40.0), Some(0.02), 2));
        assert!(toml::from_str::<Thresholds>("psnrr = 1.0").is_err());
    }
}
