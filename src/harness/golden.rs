//! Golden-image checks: compare with a committed reference, write what is needed to see a
//! failure, and write a missing golden only when blessing was asked for.

use std::path::{Path, PathBuf};

use image::RgbaImage;

use super::compare::{compare, difference_image, Comparison, Tolerance};
use crate::error::{Error, Result};
use crate::output::Pixels;

#[derive(Debug)]
pub enum Verdict {
    Pass(Comparison),
    /// Actual and difference images were written to these paths.
    Fail { comparison: Comparison, actual: PathBuf, difference: PathBuf },
    /// No golden existed; it was written because blessing was asked for.
    Blessed(PathBuf),
    /// No golden exists and blessing was not asked for; the actual image was written.
    Missing { golden: PathBuf, actual: PathBuf },
}

impl Verdict {
    pub fn passed(&self) -> bool {
        matches!(self, Verdict::Pass(_) | Verdict::Blessed(_))
    }
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Verdict::Pass(c) => write!(f, "matches its golden: {c}"),
            Verdict::Fail { comparison, actual, difference } => write!(
                f,
                "differs from its golden: {comparison}; actual image {}, difference {}",
                actual.display(),
                difference.display()
            ),
            Verdict::Blessed(p) => write!(f, "no golden existed; blessed {}", p.display()),
            Verdict::Missing { golden, actual } => write!(
                f,
                "golden {} is missing (set ASHLAR_BLESS=1 to write it, after looking at {})",
                golden.display(),
                actual.display()
            ),
        }
    }
}

fn load(path: &Path) -> Result<RgbaImage> {
    image::open(path).map(|i| i.to_rgba8()).map_err(|source| Error::Encode { path: path.into(), source })
}

/// Compares `actual` with the golden at `golden`. Failures leave `NAME-actual.png` and
/// `NAME-difference.png` in `out_dir`.
pub fn check(name: &str, actual: &RgbaImage, golden: &Path, out_dir: &Path, tolerance: Tolerance, bless: bool) -> Result<Verdict> {
    let write = |suffix: &str, img: &RgbaImage| -> Result<PathBuf> {
        std::fs::create_dir_all(out_dir).map_err(|source| Error::Write { path: out_dir.into(), source })?;
        let path = out_dir.join(format!("{name}-{suffix}.png"));
        Pixels::Ldr(img.clone()).save(&path)?;
        Ok(path)
    };
    if !golden.exists() {
        if bless {
            if let Some(dir) = golden.parent() {
                std::fs::create_dir_all(dir).map_err(|source| Error::Write { path: dir.into(), source })?;
            }
            Pixels::Ldr(actual.clone()).save(golden)?;
            return Ok(Verdict::Blessed(golden.into()));
        }
        return Ok(Verdict::Missing { golden: golden.into(), actual: write("actual", actual)? });
    }
    let expected = load(golden)?;
    let comparison = compare(actual, &expected, tolerance)?;
    if comparison.passes() {
        return Ok(Verdict::Pass(comparison));
    }
    let actual_path = write("actual", actual)?;
    let difference = write("difference", &difference_image(actual, &expected))?;
    Ok(Verdict::Fail { comparison, actual: actual_path, difference })
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    #[test]
    fn missing_fails_unless_blessed_and_differences_leave_files() {
        let dir = std::env::temp_dir().join(format!("ashlar-golden-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let golden = dir.join("golden/a.png");
        let out = dir.join("out");
        let img = RgbaImage::from_pixel(8, 8, Rgba([10, 20, 30, 255]));

        let v = check("a", &img, &golden, &out, Tolerance::EXACT, false).unwrap();
        assert!(matches!(v, Verdict::Missing { .. }) && !v.passed() && !golden.exists());
        assert!(out.join("a-actual.png").exists());

        let v = check("a", &img, &golden, &out, Tolerance::EXACT, true).unwrap();
        assert!(matches!(v, Verdict::Blessed(_)) && golden.exists());
        assert!(check("a", &img, &golden, &out, Tolerance::EXACT, false).unwrap().passed());

        let mut changed = img.clone();
        changed.put_pixel(3, 3, Rgba([200, 20, 30, 255]));
        let v = check("a", &changed, &golden, &out, Tolerance::GOLDEN, true).unwrap();
        let Verdict::Fail { comparison, difference, .. } = v else { panic!("a changed image must fail: {v}") };
        assert_eq!(comparison.different_pixels, 1);
        let diff = image::open(difference).unwrap().to_rgba8();
        assert_eq!(diff.get_pixel(3, 3).0[0], 255);
        assert_eq!(diff.get_pixel(0, 0).0[0], 0);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
