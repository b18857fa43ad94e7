//! Many frames of one scene (`ashlar render --frames`/`--cameras`): an orbit about the
//! camera's target or a list of cameras, each frame written to a numbered file, optionally
//! as one shard of a scheduler's array job.
//!
//! The run keeps a record (`frames.json` beside the frames, or `shards/frames-part-I-of-N.json`
//! for a shard) of every frame written, with a hash of what it was made from (the program's
//! version, the device, the options, the scene file, the camera, the file name) and of the
//! file. It is rewritten by write-to-temporary-then-rename at most once a second while frames
//! come in and at the end, also when a frame fails, so a retried index renders only what is
//! not already there unchanged. `merge` joins the shards' records into the `frames.json` an
//! unsharded run writes.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::partial::{file_hash, Fnv};
use super::shard::Shard;
use ashlar::error::{Error, Result};
use ashlar::render::{render_sequence, RenderOptions, SceneRenderer, SequenceOptions};
use ashlar::scene::desc::CameraDesc;
use ashlar::scene::{Camera, Scene};

/// More frames than this in one run is surely a mistake (a typo in `--frames`).
pub const MAX_FRAMES: usize = 1_000_000;

/// One frame's camera and its name (from the cameras file, or `orbit-N`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameCamera {
    pub name: String,
    pub camera: CameraDesc,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CamerasFile {
    cameras: Vec<CameraEntry>,
}

#[derive(Deserialize)]
struct CameraEntry {
    name: Option<String>,
    #[serde(flatten)]
    camera: CameraDesc,
}

fn bad(what: &str, problem: impl Into<String>) -> Error {
    Error::invalid(what, problem)
}

/// `frames` cameras on a circle about `base`'s target, around its up axis, `degrees` in
/// all (360: a turntable whose last frame stops one step short of the first).
pub fn orbit(base: &CameraDesc, frames: usize, degrees: f64) -> Result<Vec<FrameCamera>> {
    let what = "--orbit";
    if frames == 0 || frames > MAX_FRAMES {
        return Err(bad("--frames", format!("{frames}: give 1 to {MAX_FRAMES}")));
    }
    if !degrees.is_finite() {
        return Err(bad(what, format!("{degrees}: not a finite angle")));
    }
    if base.transform.is_some() {
        return Err(bad(what, "the scene's camera is given by camera.transform: an orbit needs camera.eye and camera.target"));
    }
    Camera::from_desc(base).map_err(|(k, p)| bad(what, format!("the scene's {k} {p}")))?;
    let (eye, target, up) = (glam::DVec3::from(base.eye), glam::DVec3::from(base.target), glam::DVec3::from(base.up));
    let axis = up.normalize();
    let width = (frames - 1).to_string().len();
    Ok((0..frames)
        .map(|i| {
            let angle = (degrees * i as f64 / frames as f64).to_radians();
            let e = target + glam::DQuat::from_axis_angle(axis, angle) * (eye - target);
            FrameCamera { name: format!("orbit-{i:0width$}"), camera: CameraDesc { eye: e.to_array(), ..base.clone() } }
        })
        .collect())
}

/// `frames` cameras along a Catmull-Rom path through `keys` (eye, target and up; field of
/// view, near and far, orthographic height), evenly in the keys' parameter: frame i at key
/// time i (K - 1) / (frames - 1), so a frame that falls on a key is that key exactly. The
/// ends repeat their key, so the path starts and stops along its first and last chords.
pub fn camera_path(keys: &[FrameCamera], frames: usize) -> Result<Vec<FrameCamera>> {
    use ashlar::curves::basis::{Basis, Cubic};
    use glam::DVec3;
    let what = "--cameras with --frames";
    if frames == 0 || frames > MAX_FRAMES {
        return Err(bad("--frames", format!("{frames}: give 1 to {MAX_FRAMES}")));
    }
    if keys.len() < 2 {
        return Err(bad(what, format!("a path needs at least two cameras, not {}", keys.len())));
    }
    let k0 = &keys[0].camera;
    for (i, k) in keys.iter().enumerate() {
        let c = &k.camera;
        if c.transform.is_some() {
            return Err(bad(what, format!("cameras[{i}] ({}) is given by a transform: a path needs eye and target", k.name)));
        }
        if c.projection != k0.projection
            || c.depth != k0.depth
            || c.far.is_some() != k0.far.is_some()
            || c.height.is_some() != k0.height.is_some()
        {
            return Err(bad(
                what,
                format!("cameras[{i}] ({}) differs from cameras[0] in projection, depth, or in giving far or height", k.name),
            ));
        }
    }
    let last = keys.len() - 1;
    let key = |j: isize| &keys[j.clamp(0, last as isize) as usize].camera;
    let scalar = |v: f64| DVec3::new(v, 0.0, 0.0);
    let width = (frames - 1).to_string().len();
    (0..frames)
        .map(|i| {
            let t = if frames == 1 { 0.0 } else { i as f64 * last as f64 / (frames - 1) as f64 };
            let name = format!("path-{i:0width$}");
            if t.fract() == 0.0 {
                return Ok(FrameCamera { name, camera: key(t as isize).clone() });
            }
            let j = (t.floor() as isize).min(last as isize - 1);
            let u = t - j as f64;
            let along = |f: &dyn Fn(&CameraDesc) -> DVec3| {
                Cubic::new(Basis::CatmullRom { tension: 0.0 }, [f(key(j - 1)), f(key(j)), f(key(j + 1)), f(key(j + 2))]).point(u)
            };
            let up = along(&|c| DVec3::from(c.up).normalize_or_zero());
            let camera = CameraDesc {
                eye: along(&|c| DVec3::from(c.eye)).to_array(),
                target: along(&|c| DVec3::from(c.target)).to_array(),
                up: up.to_array(),
                fov_y: along(&|c| scalar(c.fov_y)).x,
                near: along(&|c| scalar(c.near)).x,
                far: k0.far.map(|_| along(&|c| scalar(c.far.unwrap_or(0.0))).x),
                height: k0.height.map(|_| along(&|c| scalar(c.height.unwrap_or(0.0))).x),
                ..k0.clone()
            };
            Camera::from_desc(&camera).map_err(|(k, p)| bad(what, format!("frame {i} of the path (key time {t:.3}): {k} {p}")))?;
            Ok(FrameCamera { name, camera })
        })
        .collect()
}

/// A cameras file (`.toml` or `.json`): `[[cameras]]`, each with an optional `name` and the
/// keys of a scene's `[camera]`. Every camera is checked here, named by its place.
pub fn load_cameras(path: &Path) -> Result<Vec<FrameCamera>> {
    let what = format!("--cameras {}", path.display());
    let text = ashlar::files::read_text(path, 64 << 20).map_err(|p| bad(&what, p))?;
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let file: CamerasFile = match ext.as_deref() {
        Some("toml") => toml::from_str(&text).map_err(|e| bad(&what, e.to_string()))?,
        Some("json") => serde_json::from_str(&text).map_err(|e| bad(&what, e.to_string()))?,
        _ => return Err(bad(&what, "unknown format: use a .toml or .json file")),
    };
    if file.cameras.is_empty() || file.cameras.len() > MAX_FRAMES {
        return Err(bad(&what, format!("{} cameras: give 1 to {MAX_FRAMES}", file.cameras.len())));
    }
    let width = (file.cameras.len() - 1).to_string().len();
    let mut out = Vec::with_capacity(file.cameras.len());
    for (i, c) in file.cameras.into_iter().enumerate() {
        Camera::from_desc(&c.camera).map_err(|(k, p)| bad(&what, format!("cameras[{i}]: {k} {p}")))?;
        let name = c.name.unwrap_or_else(|| format!("camera-{i:0width$}"));
        if name.is_empty() || name.contains(['/', '\\']) {
            return Err(bad(&what, format!("cameras[{i}].name {name:?}: give a name without slashes")));
        }
        if out.iter().any(|f: &FrameCamera| f.name == name) {
            return Err(bad(&what, format!("cameras[{i}].name {name:?} is used twice")));
        }
        out.push(FrameCamera { name, camera: c.camera });
    }
    Ok(out)
}

/// Frame `index`'s file: the last run of `#` in the file name replaced by the index, zero
/// padded to the run's length (`frame-####.png` -> `frame-0042.png`).
pub fn frame_path(pattern: &Path, index: usize) -> PathBuf {
    let name = pattern.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let Some(end) = name.rfind('#') else { return pattern.to_path_buf() };
    let start = name[..end].rfind(|c| c != '#').map_or(0, |i| i + 1);
    let width = end + 1 - start;
    pattern.with_file_name(format!("{}{index:0width$}{}", &name[..start], &name[end + 1..]))
}

/// Checks the output pattern before any rendering: a run of `#` in the file name when there
/// is more than one frame, and a format the extension names.
pub fn check_pattern(pattern: &Path, frames: usize) -> Result<()> {
    let name = pattern.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    if frames > 1 && !name.contains('#') {
        return Err(bad(
            "--output",
            format!("{}: {frames} frames need a file name with a run of # for the frame number, like frame-####.png", pattern.display()),
        ));
    }
    ashlar::output::check_output_path(&frame_path(pattern, 0), true)
}

/// What a run (or a shard of one) wrote: the record `frames.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FramesDoc {
    pub scene: PathBuf,
    /// Frames in the whole run.
    pub frames_total: usize,
    /// `None` for an unsharded run and for a merged one.
    pub shard: Option<Shard>,
    pub device: String,
    /// Seconds spent rendering and writing (summed over the shards once merged).
    pub seconds: f64,
    /// What every frame of the run shares (program version, options, scene file; not the
    /// device): shards of other inputs do not merge.
    #[serde(default)]
    pub run_hash: String,
    /// The frames written, in order.
    pub frames: Vec<FrameRecord>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameRecord {
    pub index: usize,
    pub name: String,
    /// The file, relative to the folder of frames.
    pub file: String,
    pub camera: CameraDesc,
    pub input_hash: String,
    pub output_hash: String,
}

/// How a run of frames goes.
#[derive(Default)]
pub struct FramesOptions {
    pub shard: Option<Shard>,
    pub render: RenderOptions,
    /// Names the options that change a picture (for the input hash).
    pub mode: String,
    /// Called with (frames done, frames to do) as frames are written.
    pub progress: Option<Box<dyn Fn(usize, usize) + Send + Sync>>,
}

/// What `render_frames` did.
#[derive(Debug, Clone)]
pub struct FramesRun {
    pub rendered: usize,
    /// Frames a previous try had already written, unchanged.
    pub skipped: usize,
    /// This run's share of the frames.
    pub owned: usize,
    pub record: PathBuf,
    pub doc: FramesDoc,
}

/// Where a run writes its record.
pub fn record_path(folder: &Path, shard: Option<Shard>) -> PathBuf {
    match shard {
        Some(s) => folder.join("shards").join(format!("frames-part-{}-of-{}.json", s.index, s.count)),
        None => folder.join("frames.json"),
    }
}

fn folder_of(pattern: &Path) -> PathBuf {
    pattern.parent().filter(|p| !p.as_os_str().is_empty()).map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// Renders this run's share of `cameras` (all of them without a shard; balanced by cost,
/// which is the same for every frame of one scene) into `pattern`'s numbered files, skipping
/// frames a previous try wrote from the same inputs and left unchanged.
pub fn render_frames(
    ctx: &ashlar::Context,
    scene: &mut Scene,
    scene_file: &Path,
    cameras: &[FrameCamera],
    pattern: &Path,
    options: &FramesOptions,
) -> Result<FramesRun> {
    let start = Instant::now();
    check_pattern(pattern, cameras.len())?;
    let folder = folder_of(pattern);
    std::fs::create_dir_all(&folder).map_err(|cause| Error::Write { path: folder.clone(), cause })?;
    let owned: Vec<usize> = match options.shard {
        Some(s) => {
            let cost = (scene.output.width as f64) * (scene.output.height as f64);
            let owner = super::shard::assign(&vec![cost; cameras.len()], s.count);
            (0..cameras.len()).filter(|&i| owner[i] == s.index).collect()
        }
        None => (0..cameras.len()).collect(),
    };
    let device = ctx.info().name.clone();
    let scene_bytes = std::fs::read(scene_file).unwrap_or_default();
    let run_hash = Fnv::new()
        .add(env!("CARGO_PKG_VERSION").as_bytes())
        .add(options.mode.as_bytes())
        .add(scene_file.to_string_lossy().as_bytes())
        .add(&scene_bytes)
        .add(pattern.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default().as_bytes())
        .hex();
    // A frame's inputs: the run's, the device, its camera and its file.
    let input_hash = |i: usize, file: &str| -> String {
        let camera = serde_json::to_string(&cameras[i].camera).unwrap_or_default();
        Fnv::new().add(run_hash.as_bytes()).add(device.as_bytes()).add(camera.as_bytes()).add(file.as_bytes()).hex()
    };
    let record = record_path(&folder, options.shard);
    let previous: Vec<FrameRecord> = std::fs::read(&record)
        .ok()
        .and_then(|b| serde_json::from_slice::<FramesDoc>(&b).ok())
        .filter(|d| d.scene == scene_file && d.frames_total == cameras.len() && d.shard == options.shard)
        .map(|d| d.frames)
        .unwrap_or_default();
    let file_name = |i: usize| frame_path(pattern, i).file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let mut kept = Vec::new();
    let mut todo = Vec::new();
    for &i in &owned {
        let file = file_name(i);
        let done = previous.iter().find(|r| {
            r.index == i
                && r.file == file
                && r.input_hash == input_hash(i, &file)
                && file_hash(&folder.join(&file)).as_deref() == Some(r.output_hash.as_str())
        });
        match done {
            Some(r) => kept.push(r.clone()),
            None => todo.push(i),
        }
    }
    let skipped = kept.len();
    let doc = FramesDoc {
        scene: scene_file.to_path_buf(),
        frames_total: cameras.len(),
        shard: options.shard,
        device: device.clone(),
        seconds: 0.0,
        run_hash: run_hash.clone(),
        frames: kept,
    };
    // The record as frames come in, and when it was last written.
    let progress = Mutex::new((doc, Instant::now()));
    let save = |doc: &mut FramesDoc| -> Result<()> {
        doc.frames.sort_by_key(|r| r.index);
        doc.seconds = start.elapsed().as_secs_f64();
        super::partial::write_json(&record, doc, "frames record")
    };
    let outcome = if todo.is_empty() {
        Ok(())
    } else {
        let mut renderer = SceneRenderer::with_options(ctx, scene, &options.render)?;
        render_sequence(
            &mut renderer,
            scene,
            todo.len(),
            SequenceOptions::default(),
            |k, s| s.set_camera(&cameras[todo[k]].camera),
            |k, px| {
                let i = todo[k];
                let file = file_name(i);
                let path = folder.join(&file);
                let bytes = px.encode(&path)?;
                ashlar::files::write_file(&path, &bytes)?;
                let r = FrameRecord {
                    index: i,
                    name: cameras[i].name.clone(),
                    input_hash: input_hash(i, &file),
                    output_hash: Fnv::new().add(&bytes).hex(),
                    file,
                    camera: cameras[i].camera.clone(),
                };
                let mut guard = progress.lock().unwrap_or_else(|p| p.into_inner());
                let (d, last) = &mut *guard;
                d.frames.push(r);
                let done = d.frames.len() - skipped;
                // The record is rewritten at most once a second while frames come in: a
                // retry after a kill renders again at most a second's frames.
                if last.elapsed().as_secs_f64() >= 1.0 {
                    save(d)?;
                    *last = Instant::now();
                }
                drop(guard);
                if let Some(p) = &options.progress {
                    p(done, todo.len());
                }
                Ok(())
            },
        )
        .map(|_| ())
    };
    // Written also after a failure, so that a retry skips the frames that were finished.
    let mut doc = progress.into_inner().unwrap_or_else(|p| p.into_inner()).0;
    save(&mut doc)?;
    outcome?;
    Ok(FramesRun { rendered: todo.len(), skipped, owned: owned.len(), record, doc })
}

/// Whether `dir` holds the frame records of a sharded `ashlar render`.
pub fn present(dir: &Path) -> bool {
    super::partial::has_parts(dir, "frames-part-")
}

/// Joins every shard's record under `dirs` into `out/frames.json`, the record an unsharded
/// run writes, copying frames that are elsewhere into `out`; every shard must be there once,
/// every frame once, and every file as its shard wrote it.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<FramesDoc> {
    let fail = |problem: String| Error::invalid("ashlar merge", problem);
    let parts: Vec<(PathBuf, FramesDoc)> = super::partial::read_parts(dirs, "frames-part-", "frames record")?;
    let shards: Vec<(Shard, String)> = parts
        .iter()
        .map(|(dir, d)| {
            d.shard.map(|s| (s, dir.display().to_string())).ok_or_else(|| fail(format!("{}: a record without a shard", dir.display())))
        })
        .collect::<Result<_>>()?;
    super::shard::check_complete(&shards, "frames")?;
    let (scene, total) = (parts[0].1.scene.clone(), parts[0].1.frames_total);
    if let Some((dir, d)) = parts.iter().find(|(_, d)| d.run_hash != parts[0].1.run_hash) {
        return Err(fail(format!(
            "{}: shard {} rendered from other inputs than shard {} (another scene file, option, file name or program version): render it again with the others' options",
            dir.display(),
            d.shard.map_or("?".into(), |s| s.to_string()),
            parts[0].1.shard.map_or("?".into(), |s| s.to_string())
        )));
    }
    if let Some((dir, d)) = parts.iter().find(|(_, d)| d.scene != scene || d.frames_total != total) {
        return Err(fail(format!(
            "{}: frames of {} ({} in all) do not belong with frames of {} ({total} in all)",
            dir.display(),
            d.scene.display(),
            d.frames_total,
            scene.display()
        )));
    }
    let mut frames: Vec<(PathBuf, FrameRecord)> =
        parts.iter().flat_map(|(dir, d)| d.frames.iter().map(move |r| (dir.clone(), r.clone()))).collect();
    frames.sort_by_key(|f| f.1.index);
    if frames.iter().map(|f| f.1.index).ne(0..total) {
        let have: Vec<usize> = frames.iter().map(|f| f.1.index).collect();
        let missing: Vec<String> = (0..total).filter(|i| !have.contains(i)).take(20).map(|i| i.to_string()).collect();
        return Err(fail(format!(
            "the shards hold {} of the {total} frames; missing {} (a shard stopped part way?)",
            frames.len(),
            missing.join(", ")
        )));
    }
    std::fs::create_dir_all(out).map_err(|cause| Error::Write { path: out.into(), cause })?;
    for (dir, r) in &frames {
        let from = dir.join(&r.file);
        let bytes = std::fs::read(&from).map_err(|e| fail(format!("frame {}: {}: {e}", r.index, from.display())))?;
        if Fnv::new().add(&bytes).hex() != r.output_hash {
            return Err(fail(format!("frame {}: {} changed since its shard wrote it", r.index, from.display())));
        }
        if dir.as_path() != out {
            ashlar::files::write_file(&out.join(&r.file), &bytes)?;
        }
    }
    let mut devices: Vec<String> = parts.iter().map(|(_, d)| d.device.clone()).collect();
    devices.sort();
    devices.dedup();
    let doc = FramesDoc {
        scene,
        frames_total: total,
        shard: None,
        device: devices.join(", "),
        seconds: parts.iter().map(|(_, d)| d.seconds).sum(),
        run_hash: parts[0].1.run_hash.clone(),
        frames: frames.into_iter().map(|f| f.1).collect(),
    };
    super::partial::write_json(&out.join("frames.json"), &doc, "frames record")?;
    Ok(doc)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_numbers_fill_the_last_run_of_hashes() {
        assert_eq!(frame_path(Path::new("out/frame-####.png"), 42), Path::new("out/frame-0042.png"));
        assert_eq!(frame_path(Path::new("a#b-##.exr"), 7), Path::new("a#b-07.exr"));
        assert_eq!(frame_path(Path::new("#.png"), 12345), Path::new("12345.png"));
        assert_eq!(frame_path(Path::new("d#/still.png"), 3), Path::new("d#/still.png"));
        assert!(check_pattern(Path::new("/tmp/x/still.png"), 1).is_ok());
        let e = check_pattern(Path::new("/tmp/x/still.png"), 2).unwrap_err().to_string();
        assert!(e.contains("--output") && e.contains("#"), "{e}");
        assert!(check_pattern(Path::new("/tmp/x/f-##.bmp"), 2).unwrap_err().to_string().contains(".bmp"));
    }

    #[test]
    fn a_camera_path_passes_through_its_keys() {
        let key = |name: &str, eye: [f64; 3], fov_y: f64| FrameCamera {
            name: name.into(),
            camera: CameraDesc { eye, target: [0.0, 0.0, 0.0], fov_y, ..CameraDesc::default() },
        };
        let keys = [key("a", [0.0, 0.0, 4.0], 40.0), key("b", [4.0, 0.0, 4.0], 50.0), key("c", [8.0, 0.0, 4.0], 60.0)];
        let p = camera_path(&keys, 9).unwrap();
        assert_eq!(p.len(), 9);
        // Frames 0, 4 and 8 fall on the keys: the keys exactly.
        for (f, k) in [(0, 0), (4, 1), (8, 2)] {
            assert_eq!(p[f].camera, keys[k].camera);
        }
        // Keys evenly on a line: every frame stays on it and moves forward, and the field of
        // view follows the eye (both are the same affine combination of the keys).
        for (f, c) in p.iter().enumerate() {
            assert!(c.camera.eye[1].abs() < 1e-12 && (c.camera.eye[2] - 4.0).abs() < 1e-12, "frame {f} left the line");
            assert!(f == 0 || c.camera.eye[0] > p[f - 1].camera.eye[0], "frame {f} does not move forward");
            assert!((c.camera.fov_y - (40.0 + 20.0 * c.camera.eye[0] / 8.0)).abs() < 1e-9, "frame {f}: fov follows the eye");
        }
        assert_eq!(p[8].name, "path-8");
        assert!(camera_path(&keys[..1], 5).unwrap_err().to_string().contains("at least two"));
        let ortho = FrameCamera {
            camera: CameraDesc {
                projection: ashlar::scene::desc::Projection::Orthographic,
                far: Some(10.0),
                height: Some(2.0),
                ..keys[1].camera.clone()
            },
            ..keys[1].clone()
        };
        assert!(camera_path(&[keys[0].clone(), ortho], 5).unwrap_err().to_string().contains("cameras[1] (b)"));
        // A path through the target is refused naming the frame.
        let through = [key("a", [0.0, 0.0, 1.0], 40.0), key("b", [0.0, 0.0, -1.0], 40.0)];
        assert!(camera_path(&through, 3).unwrap_err().to_string().contains("frame 1 of the path"));
    }

    #[test]
    fn an_orbit_keeps_its_distance_and_target() {
        let base = CameraDesc { eye: [0.0, 1.0, 4.0], target: [0.0, 1.0, 0.0], ..CameraDesc::default() };
        let o = orbit(&base, 4, 360.0).unwrap();
        assert_eq!(o.len(), 4);
        assert_eq!(o[0].camera, base);
        let expect = [[0.0, 1.0, 4.0], [4.0, 1.0, 0.0], [0.0, 1.0, -4.0], [-4.0, 1.0, 0.0]];
        for (c, e) in o.iter().zip(expect) {
            for k in 0..3 {
                assert!((c.camera.eye[k] - e[k]).abs() < 1e-12, "{} {:?} against {e:?}", c.name, c.camera.eye);
            }
        }
        assert_eq!(o[3].name, "orbit-3");
        assert!(orbit(&base, 0, 360.0).is_err());
        assert!(orbit(&base, 3, f64::NAN).unwrap_err().to_string().contains("--orbit"));
        let t = CameraDesc {
            transform: Some([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]),
            ..base
        };
        assert!(orbit(&t, 3, 360.0).unwrap_err().to_string().contains("camera.transform"));
    }
}
