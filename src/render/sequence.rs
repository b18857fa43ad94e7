//! Many frames of one scene (an animation, an orbit, a sweep of cameras) with the CPU work
//! after each frame — PNG encoding, writing, comparing — done on worker threads while the
//! renderer goes on with the next frame. The pixel buffers circulate: a worker hands each
//! back once its frame is done, so a sequence allocates `depth` buffers however long it is.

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
}

impl Default for SequenceOptions {
    fn default() -> Self {
        SequenceOptions { workers: 2, depth: 3 }
    }
}

#[derive(Debug, Clone, Default)]
pub struct SequenceStats {
    pub frames: usize,
    /// From the first render to the last sink call's end.
    pub elapsed: Duration,
    /// Time the rendering thread spent rendering (updates included).
    pub rendering: Duration,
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
    let (to_workers, jobs) = mpsc::sync_channel::<(usize, Pixels)>(depth);
    let (give_back, returned) = mpsc::channel::<(Pixels, Result<()>)>();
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
        let mut free: Vec<Pixels> = Vec::new();
        let mut in_flight = 0usize;
        let mut first_error = None;
        // A finished frame: its buffer is free again; a sink error stops the sequence.
        let collect = |(px, done): (Pixels, Result<()>), free: &mut Vec<Pixels>, first_error: &mut Option<Error>| {
            free.push(px);
            if let (Err(e), None) = (done, &first_error) {
                *first_error = Some(e);
            }
        };
        for i in 0..count {
            while let Ok(r) = returned.try_recv() {
                in_flight -= 1;
                collect(r, &mut free, &mut first_error);
            }
            if first_error.is_some() {
                break;
            }
            if free.is_empty() && in_flight >= depth {
                // Every buffer is out: wait for a worker to hand one back.
                let r = returned.recv().map_err(|_| Error::invalid("render sequence", "the workers stopped"))?;
                in_flight -= 1;
                collect(r, &mut free, &mut first_error);
                if first_error.is_some() {
                    break;
                }
            }
            let t = Instant::now();
            let rendered = update(i, scene).and_then(|()| match free.pop() {
                Some(mut p) => renderer.render_into(scene, &mut p).map(|()| p),
                None => renderer.render(scene),
            });
            stats.rendering += t.elapsed();
            match rendered {
                Ok(px) => {
                    to_workers.send((i, px)).map_err(|_| Error::invalid("render sequence", "the workers stopped"))?;
                    in_flight += 1;
                    stats.frames += 1;
                }
                Err(e) => {
                    first_error = Some(e);
                    break;
                }
            }
        }
        drop(to_workers);
        while in_flight > 0 {
            let Ok(r) = returned.recv() else { break };
            in_flight -= 1;
            collect(r, &mut free, &mut first_error);
        }
        first_error.map_or(Ok(()), Err)
    });
    stats.elapsed = start.elapsed();
    outcome.map(|()| stats)
}
