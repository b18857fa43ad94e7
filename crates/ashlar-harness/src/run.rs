//! Running a suite: render each scene, judge it against its golden, keep going past
//! failures, and collect what the report needs.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use super::golden::{self, Verdict};
use super::metrics::{flip_heatmap, Metrics};
use super::suite::{Entry, Suite};
use ashlar::error::{Error, Result};
use ashlar::gpu::Context;
use ashlar::output::Pixels;
use ashlar::render::SceneRenderer;
use ashlar::scene::Scene;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    Pass,
    Fail,
    Blessed,
    /// The scene could not be loaded or rendered.
    Error,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SceneResult {
    pub name: String,
    pub scene: PathBuf,
    pub golden: PathBuf,
    pub status: Status,
    pub message: String,
    pub metrics: Option<Metrics>,
    pub render_ms: f64,
    /// Files written into the report folder, relative to it.
    pub actual: Option<String>,
    pub golden_copy: Option<String>,
    pub difference: Option<String>,
    /// With `--reference-raster`: the scene's flat and unlit parts by the device and by the
    /// CPU's reference rasterizer, compared pixel for pixel.
    pub reference_raster: Option<super::reference_raster::Agreement>,
    /// For `Status::Error`: bad input (no retry helps) or a device or machine failure.
    pub failure: Option<ashlar::error::Failure>,
    /// Loading, rendering, comparing and writing, in seconds.
    #[serde(with = "seconds")]
    pub elapsed: Duration,
}

mod seconds {
    use std::time::Duration;

    pub fn serialize<S: serde::Serializer>(d: &Duration, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(d.as_secs_f64())
    }

    pub fn deserialize<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Duration, D::Error> {
        let x: f64 = serde::Deserialize::deserialize(d)?;
        Ok(Duration::try_from_secs_f64(x).unwrap_or_default())
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SuiteReport {
    pub suite: PathBuf,
    pub device: String,
    pub passed: usize,
    pub failed: usize,
    pub results: Vec<SceneResult>,
}

impl SuiteReport {
    pub fn success(&self) -> bool {
        self.failed == 0
    }

    /// The exit code a scheduler's per-index retry policy can act on: 0 every scene passed,
    /// 1 a picture failed, 2 bad input (do not retry), 3 a device or machine failure (retry).
    pub fn exit_code(&self) -> u8 {
        let failures: Vec<_> = self.results.iter().filter(|r| r.status == Status::Error).map(|r| r.failure).collect();
        if failures.iter().any(|f| *f != Some(ashlar::error::Failure::BadInput)) {
            3
        } else if !failures.is_empty() {
            2
        } else if self.success() {
            0
        } else {
            1
        }
    }

    /// Passed and failed counted from the results.
    pub fn from_results(suite: PathBuf, device: String, results: Vec<SceneResult>) -> SuiteReport {
        let passed = results.iter().filter(|r| matches!(r.status, Status::Pass | Status::Blessed)).count();
        SuiteReport { suite, device, passed, failed: results.len() - passed, results }
    }
}

fn render(ctx: &Context, e: &Entry) -> Result<(image::RgbaImage, f64, Scene)> {
    let scene = Scene::load(&e.scene)?;
    let mut r = SceneRenderer::new(ctx, &scene)?;
    let t = Instant::now();
    let px = r.render(&scene)?;
    Ok((px.to_rgba8(), t.elapsed().as_secs_f64() * 1e3, scene))
}

fn save(img: &image::RgbaImage, dir: &Path, name: &str, file: &str) -> Result<String> {
    let rel = format!("{name}/{file}");
    Pixels::Ldr(img.clone()).save(&dir.join(&rel))?;
    Ok(rel)
}

fn run_one(ctx: &Context, e: &Entry, out: &Path, bless: bool, reference_raster: bool) -> SceneResult {
    let start = Instant::now();
    let mut r = SceneResult {
        name: e.name.clone(),
        scene: e.scene.clone(),
        golden: e.golden.clone(),
        status: Status::Error,
        message: String::new(),
        metrics: None,
        render_ms: 0.0,
        actual: None,
        golden_copy: None,
        difference: None,
        reference_raster: None,
        failure: None,
        elapsed: Duration::ZERO,
    };
    let outcome = (|| -> Result<()> {
        let (actual, ms, scene) = render(ctx, e)?;
        r.render_ms = ms;
        std::fs::create_dir_all(out.join(&e.name)).map_err(|cause| Error::Write { path: out.join(&e.name), cause })?;
        r.actual = Some(save(&actual, out, &e.name, "actual.png")?);
        let verdict = golden::check(&actual, &e.golden, &e.thresholds, bless)?;
        r.message = verdict.to_string();
        r.metrics = verdict.metrics().copied();
        r.status = match verdict {
            Verdict::Pass { .. } => Status::Pass,
            Verdict::Blessed(_) => Status::Blessed,
            Verdict::Fail { .. } | Verdict::Missing(_) => Status::Fail,
        };
        if e.golden.exists() {
            let g = golden::load_golden(&e.golden)?;
            r.golden_copy = Some(save(&g, out, &e.name, "golden.png")?);
            if g.dimensions() == actual.dimensions() {
                r.difference = Some(save(&flip_heatmap(&actual, &g)?, out, &e.name, "difference.png")?);
            }
        }
        if reference_raster {
            let a = super::reference_raster::compare(ctx, &scene)?;
            r.message = format!("{}; {a}", r.message);
            // A pixel that is neither a tie at an edge nor a tie in depth breaks a rule.
            if a.unexplained > 0 && r.status == Status::Pass {
                r.status = Status::Fail;
            }
            r.reference_raster = Some(a);
        }
        Ok(())
    })();
    if let Err(err) = outcome {
        r.status = Status::Error;
        r.message = err.to_string();
        r.failure = Some(err.failure());
    }
    r.elapsed = start.elapsed();
    r
}

/// How a suite runs.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunOptions {
    /// Write missing goldens.
    pub bless: bool,
    /// A progress bar on a terminal, plain lines elsewhere.
    pub progress: bool,
    /// Compare each scene's flat and unlit parts with the reference rasterizer too; a pixel
    /// that differs unexplained fails the scene.
    pub reference_raster: bool,
    /// Run only this shard's share of the scenes and write a partial report
    /// (`shards/part-I-of-N.json`) after each, for `merge`; finished scenes whose inputs and
    /// picture are unchanged since a previous try are not rendered again.
    pub shard: Option<super::shard::Shard>,
}

/// Runs every scene of the suite; a scene that fails or cannot render does not stop the
/// others.
pub fn run_suite(ctx: &Context, suite: &Suite, out: &Path, options: RunOptions) -> Result<SuiteReport> {
    let RunOptions { bless, progress, reference_raster, shard } = options;
    std::fs::create_dir_all(out).map_err(|cause| Error::Write { path: out.into(), cause })?;
    // This shard's entries (all of them unsharded), by their place in the suite.
    let mine: Vec<usize> = match shard {
        None => (0..suite.entries.len()).collect(),
        Some(s) => {
            let costs: Vec<f64> = suite.entries.iter().map(|e| super::shard::scene_cost(&e.scene)).collect();
            let owner = super::shard::assign(&costs, s.count);
            (0..suite.entries.len()).filter(|&i| owner[i] == s.index).collect()
        }
    };
    let device = ctx.info().name.clone();
    let mode = format!("bless={bless} reference_raster={reference_raster}");
    let mut partial = shard.map(|s| super::partial::Partial::resume(out, suite, s, &device, &mode));
    if let Some(p) = &partial {
        p.save()?;
    }
    let n = mine.len();
    let bar = (progress && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(n as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let mut results = Vec::new();
    for (k, &i) in mine.iter().enumerate() {
        let e = &suite.entries[i];
        if let Some(b) = &bar {
            b.set_message(e.name.clone());
        }
        let reused = partial.as_ref().and_then(|p| p.finished(i, e, out));
        let was_reused = reused.is_some();
        let r = reused.unwrap_or_else(|| run_one(ctx, e, out, bless, reference_raster));
        let line = format!(
            "{}: {}{}",
            r.name,
            r.message,
            if was_reused { " (finished before, inputs unchanged: not rendered again)" } else { "" }
        );
        match &bar {
            Some(b) => {
                b.println(line);
                b.inc(1);
            }
            None if progress => eprintln!("[{}/{n}] {line}", k + 1),
            None => {}
        }
        if let Some(p) = &mut partial {
            p.record(i, e, &r, out)?;
        }
        results.push(r);
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    Ok(SuiteReport::from_results(suite.source.clone(), device, results))
}
