//! How the trace pass's tiles are cut into dispatches and submissions: the split pass of a
//! traced frame's graph (`nodes::TraceNodes`' tiles step), one dispatch per call.
//!
//! A tile goes in dispatches of `batch` samples a pixel, chained in a submission of about
//! 2^20 pixel samples (GPUs have watchdogs; a small tile with many samples needs few
//! submissions). Where the device ends an invocation's loops after a budget (llvmpipe), a
//! submission some of whose invocations ran into it left those pixels as they were, and goes
//! again in smaller steps, kept for the tiles and frames after; otherwise the batch grows to
//! what a quarter of the budget allows (`BUDGET_SHARE`).

use super::pass::{TracePass, COUNTER_WORDS};
use crate::error::{Error, Result};
use crate::render::graph::Split;
use crate::render::Progress;

/// No dispatch traces more than about this many pixel samples, nor does a submission.
const SUBMISSION_SAMPLES: u32 = 1 << 20;

/// The share of the loop budget a dispatch is sized for, from the most iterations a sample
/// took. llvmpipe counts loop iterations per SIMD vector of invocations (one counter for
/// its 8 lanes), and a vector runs every loop any of its lanes is in, so its count passes
/// the most of any one lane (which the shader counts) where the lanes diverge. At a half,
/// a 128x128 Cornell box at 256 samples threw away a quarter of the samples it traced in
/// batches cut short (docs/ray-tracing.md); at a quarter, 5%.
const BUDGET_SHARE: u32 = 4;

/// What a frame's tiles are traced for, and the tracer's settings the run may change.
pub(super) struct TileJob<'a> {
    pub pass: &'a TracePass,
    /// Samples per pixel each tile still needs.
    pub need: Vec<u32>,
    pub image: [u32; 2],
    /// The samples per pixel the strata are laid out for.
    pub strata: u32,
    /// The samples a pixel ends with (u32::MAX: each pixel's adaptive target).
    pub target: u32,
    /// Samples per pixel per dispatch; smaller after a submission ran into the loop budget.
    pub batch: &'a mut u32,
    /// Submissions traced again in smaller steps.
    pub redone: &'a mut usize,
    pub progress: &'a mut Option<Progress>,
    /// For the error a sample too long for the loop budget gives.
    pub source: &'a str,
    pub device: &'a str,
}

/// Where a frame's tiles stand.
pub(super) struct TileRun<'a> {
    job: TileJob<'a>,
    tile: usize,
    /// Samples done in the current tile.
    done: u32,
    step: u32,
    chain: u32,
    /// Dispatches of the current chain still to record.
    left: u32,
    /// The tile's count of cut-short invocations when its submission began.
    cuts_before: u32,
    /// A chain was submitted and not yet looked at.
    submitted: bool,
    traced: u64,
    planned: u64,
}

impl<'a> TileRun<'a> {
    pub fn new(job: TileJob<'a>) -> TileRun<'a> {
        let planned = job.need.iter().zip(&job.pass.tiles).map(|(k, r)| *k as u64 * (r[2] * r[3]) as u64).sum();
        TileRun { job, tile: 0, done: 0, step: 0, chain: 0, left: 0, cuts_before: 0, submitted: false, traced: 0, planned }
    }

    fn counter(&self, tile: usize, word: usize) -> u32 {
        let at = (tile * COUNTER_WORDS + word) * 4;
        self.job.pass.counters.mapped().map_or(0, |c| bytemuck::pod_read_unaligned::<u32>(&c[at..][..4]))
    }

    /// Invocations of `tile` cut short by the loop budget (counter word 7).
    fn cuts(&self, tile: usize) -> u32 {
        self.counter(tile, 7)
    }

    fn pixels(&self, tile: usize) -> u32 {
        let r = self.job.pass.tiles[tile];
        r[2] * r[3]
    }

    fn finish_tile(&mut self) {
        self.traced += self.job.need[self.tile] as u64 * self.pixels(self.tile) as u64;
        if let Some(p) = self.job.progress.as_mut() {
            p(self.traced, self.planned);
        }
        self.tile += 1;
        self.done = 0;
    }

    /// Looks at the submission that just finished: redone in smaller steps if it was cut
    /// short, else counted, the batch sized from the most iterations a sample took.
    fn check_submitted(&mut self) -> Result<()> {
        self.submitted = false;
        if self.cuts(self.tile) > self.cuts_before {
            if *self.job.batch == 1 {
                return Err(Error::Scene {
                    file: self.job.source.to_string(),
                    key: "render.max_depth".into(),
                    problem: format!(
                        "one sample of a pixel runs more loop iterations than {} allows an invocation (about 65535 on llvmpipe); \
                         lower render.max_depth or simplify the scene",
                        self.job.device
                    ),
                });
            }
            *self.job.batch = (*self.job.batch / 4).max(1);
            *self.job.redone += 1;
            return Ok(());
        }
        self.done += self.chain * self.step;
        if let Some(budget) = self.job.pass.loop_budget {
            // Counter word 9: the most iterations a sample of this tile has taken so far.
            if let Some(fit) = (budget / BUDGET_SHARE).checked_div(self.counter(self.tile, 9)) {
                *self.job.batch = fit.clamp(1, 4096);
            }
        }
        if self.done >= self.job.need[self.tile] {
            self.finish_tile();
        }
        Ok(())
    }

    /// Records the next dispatch, and says whether the graph records another in this
    /// submission, submits first, or is done (nothing recorded).
    pub fn next(&mut self, dev: &ash::Device, cmd: ash::vk::CommandBuffer) -> Result<Split> {
        if self.submitted {
            self.check_submitted()?;
        }
        while self.tile < self.job.need.len() && self.job.need[self.tile] == 0 {
            self.finish_tile();
        }
        if self.tile == self.job.need.len() {
            return Ok(Split::Done);
        }
        if self.left == 0 {
            let (pixels, rest) = (self.pixels(self.tile).max(1), self.job.need[self.tile] - self.done);
            self.step = (*self.job.batch).min(rest).min((SUBMISSION_SAMPLES / pixels).max(1)).max(1);
            self.chain = rest.div_ceil(self.step).min((SUBMISSION_SAMPLES / (pixels * self.step)).max(1)).max(1);
            self.left = self.chain;
            self.cuts_before = self.cuts(self.tile);
        }
        self.job.pass.record_tile(dev, cmd, self.tile, self.job.image, self.job.strata, self.step, self.job.target);
        self.left -= 1;
        if self.left > 0 {
            return Ok(Split::Again);
        }
        self.submitted = true;
        Ok(Split::Submit)
    }
}
