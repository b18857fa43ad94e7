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
