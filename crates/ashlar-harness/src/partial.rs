//! A shard's partial report (`DIR/shards/part-I-of-N.json`), written after every scene by
//! write-to-temporary-then-rename, so that a retried index never finds a torn file; and
//! `merge`, which joins the partials of every shard into the report an unsharded run writes.
//!
//! Each result carries a hash of what it was made from (the program's version, the device,
//! the run's options, the scene file, the golden and the thresholds) and of the picture it
//! wrote. A retry skips a scene whose inputs hash the same and whose picture is still there
//! with the same hash. Files a scene refers to (meshes, textures) are not hashed: touch the
//! scene file after changing one.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::run::{SceneResult, Status, SuiteReport};
use super::shard::Shard;
use super::suite::{Entry, Suite};
use ashlar::error::{Error, Result};

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PartialDoc {
    pub suite: PathBuf,
    /// Scenes in the whole suite.
    pub scenes: usize,
    pub shard: Shard,
    pub device: String,
    pub results: Vec<PartialResult>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PartialResult {
    /// The scene's place in the suite.
    pub position: usize,
    pub input_hash: String,
    /// The picture written (`actual.png`), when there is one.
    pub output_hash: Option<String>,
    pub result: SceneResult,
}

/// FNV-1a, 64 bits: a content hash for telling whether a file changed, not a guard
/// against anyone.
#[derive(Clone, Copy)]
pub(crate) struct Fnv(u64);

impl Fnv {
    pub(crate) fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }

    pub(crate) fn add(mut self, bytes: &[u8]) -> Fnv {
        for b in bytes {
            self.0 = (self.0 ^ *b as u64).wrapping_mul(0x0100_0000_01b3);
        }
        // A separator, so that ("ab", "c") and ("a", "bc") differ.
        self.0 = (self.0 ^ 0xff).wrapping_mul(0x0100_0000_01b3);
        self
    }

    pub(crate) fn hex(self) -> String {
        format!("{:016x}", self.0)
    }
}

pub(crate) fn file_hash(path: &Path) -> Option<String> {
    std::fs::read(path).ok().map(|b| Fnv::new().add(&b).hex())
}

pub fn part_path(out: &Path, shard: Shard) -> PathBuf {
    out.join("shards").join(format!("part-{}-of-{}.json", shard.index, shard.count))
}

/// A shard's own JUnit file, `DIR/shards/junit-part-I-of-N.xml`, for CI systems that
/// collect one per parallel job (the merged report has the whole suite's).
pub fn write_junit(out: &Path, shard: Shard, report: &SuiteReport) -> Result<PathBuf> {
    let path = out.join("shards").join(format!("junit-part-{}-of-{}.xml", shard.index, shard.count));
    let dir = out.join("shards");
    std::fs::create_dir_all(&dir).map_err(|cause| Error::Write { path: dir, cause })?;
    ashlar::files::write_file(&path, super::report::junit(report)?.as_bytes())?;
    Ok(path)
}

/// A shard's partial report as it is being filled.
pub struct Partial {
    path: PathBuf,
    mode: String,
    doc: PartialDoc,
}

impl Partial {
    /// The partial a previous try of this shard left in `out`, or a new one. `mode` names
    /// the options that change a result (bless, reference raster).
    pub fn resume(out: &Path, suite: &Suite, shard: Shard, device: &str, mode: &str) -> Partial {
        let path = part_path(out, shard);
        let fresh =
            PartialDoc { suite: suite.source.clone(), scenes: suite.entries.len(), shard, device: device.into(), results: Vec::new() };
        let doc = std::fs::read(&path)
            .ok()
            .and_then(|b| serde_json::from_slice::<PartialDoc>(&b).ok())
            .filter(|d| d.suite == fresh.suite && d.scenes == fresh.scenes && d.shard == shard)
            .map(|d| PartialDoc { device: device.into(), ..d })
            .unwrap_or(fresh);
        Partial { path, mode: mode.into(), doc }
    }

    fn input_hash(&self, e: &Entry) -> String {
        let golden = std::fs::read(&e.golden).unwrap_or_else(|_| b"(no golden)".to_vec());
        Fnv::new()
            .add(env!("CARGO_PKG_VERSION").as_bytes())
            .add(self.doc.device.as_bytes())
            .add(self.mode.as_bytes())
            .add(e.scene.to_string_lossy().as_bytes())
            .add(&std::fs::read(&e.scene).unwrap_or_default())
            .add(&golden)
            .add(format!("{:?}", e.thresholds).as_bytes())
            .hex()
    }

    /// The result of scene `position` from a previous try, when its inputs and its picture
    /// are unchanged (a scene that could not render is always tried again).
    pub fn finished(&self, position: usize, e: &Entry, out: &Path) -> Option<SceneResult> {
        let p = self.doc.results.iter().find(|p| p.position == position && p.result.name == e.name)?;
        if !matches!(p.result.status, Status::Pass | Status::Fail) || p.input_hash != self.input_hash(e) {
            return None;
        }
        let picture = out.join(p.result.actual.as_ref()?);
        (file_hash(&picture)? == *p.output_hash.as_ref()?).then(|| p.result.clone())
    }

    /// Adds (or replaces) scene `position`'s result and writes the partial.
    pub fn record(&mut self, position: usize, e: &Entry, r: &SceneResult, out: &Path) -> Result<()> {
        let output_hash = r.actual.as_ref().and_then(|a| file_hash(&out.join(a)));
        let entry = PartialResult { position, input_hash: self.input_hash(e), output_hash, result: r.clone() };
        self.doc.results.retain(|p| p.position != position);
        self.doc.results.push(entry);
        self.doc.results.sort_by_key(|p| p.position);
        self.save()
    }

    /// Writes the partial as it stands (also before the first scene: a shard that gets no
    /// scenes, with more shards than scenes, still reports).
    pub fn save(&self) -> Result<()> {
        write_json(&self.path, &self.doc, "partial report")
    }
}

/// `value` as pretty JSON into `path` (its folder made), all or nothing; `what` names it in
/// errors.
pub(crate) fn write_json(path: &Path, value: &impl Serialize, what: &str) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|cause| Error::Write { path: dir.into(), cause })?;
    }
    let json = serde_json::to_vec_pretty(value).map_err(|e| Error::invalid(what, e.to_string()))?;
    ashlar::files::write_file(path, &json)
}

/// Whether `dir/shards` holds partial files whose names start with `prefix`.
pub fn has_parts(dir: &Path, prefix: &str) -> bool {
    std::fs::read_dir(dir.join("shards"))
        .map(|l| l.filter_map(|e| e.ok()).any(|e| e.file_name().to_string_lossy().starts_with(prefix)))
        .unwrap_or(false)
}

/// Every `DIR/shards/PREFIX*.json` under `dirs`, read as `T`, with the folder it was found
/// in; `what` names the kind in errors ("partial report").
pub(crate) fn read_parts<T: serde::de::DeserializeOwned>(dirs: &[PathBuf], prefix: &str, what: &str) -> Result<Vec<(PathBuf, T)>> {
    let bad = |problem: String| Error::invalid("ashlar merge", problem);
    let mut parts = Vec::new();
    for dir in dirs {
        for path in list_parts(dir, prefix)? {
            let bytes = std::fs::read(&path).map_err(|e| bad(format!("{}: {e}", path.display())))?;
            let doc: T = serde_json::from_slice(&bytes).map_err(|e| bad(format!("{}: not a {what}: {e}", path.display())))?;
            parts.push((dir.clone(), doc));
        }
    }
    if parts.is_empty() {
        return Err(bad(format!("no {what}s under {dirs:?}")));
    }
    Ok(parts)
}

/// The partial files `DIR/shards/PREFIX*.json`, sorted.
pub fn list_parts(dir: &Path, prefix: &str) -> Result<Vec<PathBuf>> {
    let shards = dir.join("shards");
    let listing = std::fs::read_dir(&shards)
        .map_err(|e| Error::invalid("ashlar merge", format!("{}: no partial reports here ({e})", shards.display())))?;
    let mut names: Vec<PathBuf> = listing
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with(prefix) && n.ends_with(".json")))
        .collect();
    names.sort();
    Ok(names)
}

/// Joins every shard's partial found under `dirs` (each `DIR/shards/part-*.json`) into one
/// report, the scenes in suite order, as an unsharded run reports them. The pictures each
/// result names are copied into `out` when they are elsewhere. Every shard must be there
/// exactly once, each from the same suite and count.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<SuiteReport> {
    let bad = |problem: String| Error::invalid("ashlar merge", problem);
    let parts: Vec<(PathBuf, PartialDoc)> = read_parts(dirs, "part-", "partial report")?;
    let first = &parts[0].1;
    let (suite, scenes) = (first.suite.clone(), first.scenes);
    if let Some((dir, d)) = parts.iter().find(|(_, d)| d.suite != suite || d.scenes != scenes) {
        return Err(bad(format!(
            "{}: shard {} from {} ({} scenes) does not belong with shard {} from {} ({scenes} scenes)",
            dir.display(),
            d.shard,
            d.suite.display(),
            d.scenes,
            first.shard,
            suite.display(),
        )));
    }
    let shards: Vec<_> = parts.iter().map(|(dir, d)| (d.shard, format!("under {}", dir.display()))).collect();
    super::shard::check_complete(&shards, "harness")?;
    let mut results: Vec<(usize, PathBuf, SceneResult)> =
        parts.iter().flat_map(|(dir, d)| d.results.iter().map(move |p| (p.position, dir.clone(), p.result.clone()))).collect();
    results.sort_by_key(|r| r.0);
    let done: Vec<usize> = results.iter().map(|r| r.0).collect();
    if done != (0..scenes).collect::<Vec<_>>() {
        let unfinished: Vec<String> = (0..scenes).filter(|i| !done.contains(i)).map(|i| i.to_string()).collect();
        return Err(bad(format!("scenes {} of {scenes} are in no finished shard (a shard stopped part way?)", unfinished.join(", "))));
    }
    std::fs::create_dir_all(out).map_err(|cause| Error::Write { path: out.into(), cause })?;
    for (_, dir, r) in &results {
        if dir.as_path() == out {
            continue;
        }
        for rel in [&r.actual, &r.golden_copy, &r.difference].into_iter().flatten() {
            let (from, to) = (dir.join(rel), out.join(rel));
            if let Some(parent) = to.parent() {
                std::fs::create_dir_all(parent).map_err(|cause| Error::Write { path: parent.into(), cause })?;
            }
            let bytes = std::fs::read(&from).map_err(|e| bad(format!("{}: {e}", from.display())))?;
            ashlar::files::write_file(&to, &bytes)?;
        }
    }
    let mut devices: Vec<String> = parts.iter().map(|(_, d)| d.device.clone()).collect();
    devices.sort();
    devices.dedup();
    Ok(SuiteReport::from_results(suite, devices.join(", "), results.into_iter().map(|r| r.2).collect()))
}
