//! Many frames of one scene (an animation, an orbit, a sweep of cameras) with the CPU work
//! after each frame — PNG encoding, writing, comparing — done on worker threads while the
//! renderer goes on, and with frames in flight: frame i+1 is prepared and submitted while
//! frame i is still on the GPU (each frame slot has its own command buffer, host copies of
//! the per-frame data and readback). The pixel buffers circulate: a worker hands each back
//! once its frame is done, so a sequence allocates `depth` buffers however long it is.

use std::sync::mpsc;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use super::SceneRenderer;
use crate::error::{Error, Result};
use crate::output::Pixels;
use crate::scene::Scene;

/// How a sequence is run.
#[derive(Debug, Clone, Copy)]
pub struct SequenceOptions {
    /// Worker threads running the sink (0: run it on the rendering thread, one frame at a time).
    pub workers: usize,
    /// Frames that may wait for a worker before rendering pauses; also the number of pixel
    /// buffers the sequence uses.
    pub depth: usize,
    /// Frames on the GPU at once (with workers; 1: each frame is waited for before the next
    /// is prepared).
    pub in_flight: usize,
}

impl Default for SequenceOptions {
    fn default() -> Self {
        SequenceOptions { workers: 2, depth: 3, in_flight: 2 }
    }
}

#[derive(Debug, Clone, Default)]
pub struct SequenceStats {
    pub frames: usize,
    /// From the first render to the last sink call's end.
    pub elapsed: Duration,
    /// Time the rendering thread spent setting frames up, preparing and submitting them (and,
    /// one by one, waiting for them too).
    pub rendering: Duration,
    /// Time the rendering thread spent waiting for frames in flight to finish.
    pub waiting: Duration,
}

impl SequenceStats {
    pub fn frames_per_second(&self) -> f64 {
        self.frames as f64 / self.elapsed.as_secs_f64().max(1e-9)
    }
}

/// Renders frames 0..`count` of `scene`: `update(i, scene)` sets frame i up (moves the
/// camera, a light, a transform), then the frame renders and `sink(i, pixels)` gets its
/// pixels on a worker thread. The first error, from an update, a render or a sink, stops
/// the sequence and is returned; what the sink already did for earlier frames stays done.
pub fn render_sequence(
    renderer: &mut SceneRenderer,
    scene: &mut Scene,
    count: usize,
    options: SequenceOptions,
    mut update: impl FnMut(usize, &mut Scene) -> Result<()>,
    sink: impl Fn(usize, &Pixels) -> Result<()> + Sync,
) -> Result<SequenceStats> {
    let start = Instant::now();
    let mut stats = SequenceStats::default();
    if options.workers == 0 {
        let mut px = None;
        for i in 0..count {
            let t = Instant::now();
            update(i, scene)?;
            let out = match &mut px {
                Some(p) => {
                    renderer.render_into(scene, p)?;
                    p
                }
                None => px.insert(renderer.render(scene)?),
            };
            stats.rendering += t.elapsed();
            sink(i, out)?;
            stats.frames += 1;
        }
        stats.elapsed = start.elapsed();
        return Ok(stats);
    }
    let depth = options.depth.max(1);
    renderer.set_frames_in_flight(options.in_flight)?;
    let (to_workers, jobs) = mpsc::sync_channel::<(usize, Pixels)>(depth);
    let (give_back, returned) = mpsc::channel::<Done>();
    let jobs = Mutex::new(jobs);
    let outcome = std::thread::scope(|s| -> Result<()> {
        for _ in 0..options.workers {
            let (jobs, give_back, sink) = (&jobs, give_back.clone(), &sink);
            s.spawn(move || loop {
                // The lock is held only to take a job, not while the sink runs.
                let job = jobs.lock().unwrap_or_else(|p| p.into_inner()).recv();
                let Ok((i, px)) = job else { return };
                let done = sink(i, &px);
                if give_back.send((px, done)).is_err() {
                    return;
                }
            });
        }
        drop(give_back);
        let mut h = Handoff {
            to_workers: Some(to_workers),
            returned: &returned,
            free: Vec::new(),
            out: 0,
            allocated: 0,
            depth,
            first_error: None,
            waiting: Duration::ZERO,
        };
        let slots = renderer.frames_in_flight().min(options.in_flight.max(1));
        let mut run = || -> Result<()> {
            for i in 0..count {
                let slot = i % slots;
                if renderer.slot_pending(slot) {
                    h.hand_over(renderer, slot, i - slots)?;
                }
                if h.first_error.is_some() {
                    return Ok(());
                }
                let t = Instant::now();
                update(i, scene)?;
                renderer.submit_frame(scene, slot)?;
                stats.rendering += t.elapsed();
                stats.frames += 1;
            }
            // The frames still in flight, oldest first.
            for i in count.saturating_sub(slots)..count {
                if renderer.slot_pending(i % slots) {
                    h.hand_over(renderer, i % slots, i)?;
                }
            }
            Ok(())
        };
        let ran = run();
        if ran.is_err() {
            // Nothing may stay in flight: the renderer is used again after an error.
            let _ = renderer.finish_all();
        }
        stats.waiting = h.waiting;
        let sunk = h.finish();
        ran?;
        sunk
    });
    stats.elapsed = start.elapsed();
    outcome.map(|()| stats)
}

/// A frame's pixels back from a worker, with what the sink said.
type Done = (Pixels, Result<()>);

/// The rendering thread's side of the workers: frames handed over, pixel buffers coming
/// back, the first sink error.
struct Handoff<'a> {
    to_workers: Option<mpsc::SyncSender<(usize, Pixels)>>,
    returned: &'a mpsc::Receiver<Done>,
    free: Vec<Pixels>,
    /// Frames with the workers.
    out: usize,
    /// Pixel buffers made so far (at most `depth`).
    allocated: usize,
    depth: usize,
    first_error: Option<Error>,
    /// Time spent waiting for frames in flight.
    waiting: Duration,
}

impl Handoff<'_> {
    fn stopped() -> Error {
        Error::invalid("render sequence", "the workers stopped")
    }

    /// A finished frame: its buffer is free again; a sink error stops the sequence.
    fn collect(&mut self, (px, done): Done) {
        self.out -= 1;
        self.free.push(px);
        if let (Err(e), None) = (done, &self.first_error) {
            self.first_error = Some(e);
        }
    }

    /// A buffer for the next finished frame: a free one, a new one while fewer than
    /// `depth` exist, else the next a worker hands back.
    fn buffer(&mut self) -> Result<Pixels> {
        while let Ok(r) = self.returned.try_recv() {
            self.collect(r);
        }
        if self.free.is_empty() && self.allocated >= self.depth {
            let r = self.returned.recv().map_err(|_| Self::stopped())?;
            self.collect(r);
        }
        Ok(self.free.pop().unwrap_or_else(|| {
            // `finish_frame` gives it the output's size and kind.
            self.allocated += 1;
            Pixels::Ldr(image::RgbaImage::new(1, 1))
        }))
    }

    /// Finishes the frame in `slot` (frame `index`) and hands it to the workers.
    fn hand_over(&mut self, renderer: &mut SceneRenderer, slot: usize, index: usize) -> Result<()> {
        let mut px = self.buffer()?;
        let t = Instant::now();
        renderer.finish_frame(slot, &mut px)?;
        self.waiting += t.elapsed();
        self.to_workers.as_ref().ok_or_else(Self::stopped)?.send((index, px)).map_err(|_| Self::stopped())?;
        self.out += 1;
        Ok(())
    }

    /// Lets the workers finish and returns the first sink error.
    fn finish(mut self) -> Result<()> {
        // Closing the channel ends the workers once they have taken what is queued.
        self.to_workers = None;
        while self.out > 0 {
            let Ok(r) = self.returned.recv() else { break };
            self.collect(r);
        }
        self.first_error.map_or(Ok(()), Err)
    }
}
