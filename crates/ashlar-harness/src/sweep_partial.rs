//! A sharded sweep: each shard renders the reference and its share of the grid's points
//! (balanced by pixels times samples) and writes them to `OUT/shards/sweep-part-I-of-N.json`
//! (write-to-temporary-then-rename); `merge` joins every shard's points back into grid
//! order, and the caller writes the table, CSV and plot as an unsharded sweep does.
//! Time ratios are set after the merge, against the cheapest point of the whole grid, so
//! they compare like with like only where every shard ran on the same kind of machine.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::shard::Shard;
use super::sweep::{set_ratios, Point};
use ashlar::error::{Error, Result};

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SweepPart {
    pub scene: PathBuf,
    /// Points in the whole grid.
    pub points_total: usize,
    pub shard: Shard,
    pub device: String,
    pub points: Vec<(usize, Point)>,
    /// What the points were measured from (program version, device, the scene as set, the
    /// grid, the reference, the repeats): a retry keeps the points of the same inputs.
    #[serde(default)]
    pub input_hash: String,
}

/// What `run_shard` did.
pub struct ShardRun {
    pub part: SweepPart,
    pub path: PathBuf,
    pub measured: usize,
    /// Points a previous try of this shard had measured from the same inputs.
    pub kept: usize,
}

/// Measures this shard's share of the grid (balanced by cost), recording the partial after
/// every point, and keeping the points a previous try of this shard measured from the same
/// inputs: a retried index measures only what it had not.
#[allow(clippy::too_many_arguments)]
pub fn run_shard(
    ctx: &ashlar::Context,
    desc: &ashlar::scene::SceneDesc,
    base_dir: &Path,
    scene: &Path,
    grid: &[(String, Vec<String>)],
    reference: &super::sweep::Reference,
    repeats: usize,
    shard: Shard,
    out: &Path,
) -> Result<ShardRun> {
    let owner = super::shard::assign(&super::sweep::point_costs(desc, grid)?, shard.count);
    let mine: Vec<usize> = (0..owner.len()).filter(|&i| owner[i] == shard.index).collect();
    let device = ctx.info().name.clone();
    let input_hash = super::partial::Fnv::new()
        .add(env!("CARGO_PKG_VERSION").as_bytes())
        .add(device.as_bytes())
        .add(serde_json::to_string(desc).unwrap_or_default().as_bytes())
        .add(format!("{grid:?} {reference:?} {repeats}").as_bytes());
    let input_hash = match reference {
        super::sweep::Reference::Image(p) => input_hash.add(&std::fs::read(p).unwrap_or_default()),
        super::sweep::Reference::Settings(_) => input_hash,
    }
    .hex();
    let path = part_path(out, shard);
    let previous: Vec<(usize, Point)> = std::fs::read(&path)
        .ok()
        .and_then(|b| serde_json::from_slice::<SweepPart>(&b).ok())
        .filter(|p| p.scene == scene && p.points_total == owner.len() && p.shard == shard && p.input_hash == input_hash)
        .map(|p| p.points.into_iter().filter(|(i, _)| mine.contains(i)).collect())
        .unwrap_or_default();
    let kept = previous.len();
    let todo: Vec<usize> = mine.iter().copied().filter(|i| !previous.iter().any(|(j, _)| j == i)).collect();
    let mut part = SweepPart { scene: scene.into(), points_total: owner.len(), shard, device, points: previous, input_hash };
    write(out, &part)?;
    let mut record = |i: usize, p: &Point| {
        part.points.push((i, p.clone()));
        part.points.sort_by_key(|p| p.0);
        write(out, &part).map(|_| ())
    };
    let measured = super::sweep::run_points(ctx, desc, base_dir, grid, reference, repeats, Some(&todo), &mut record)?.len();
    Ok(ShardRun { part, path, measured, kept })
}

pub fn part_path(out: &Path, shard: Shard) -> PathBuf {
    out.join("shards").join(format!("sweep-part-{}-of-{}.json", shard.index, shard.count))
}

pub fn write(out: &Path, part: &SweepPart) -> Result<PathBuf> {
    let path = part_path(out, part.shard);
    super::partial::write_json(&path, part, "sweep partial")?;
    Ok(path)
}

/// Whether `dir` holds a sharded sweep's partials (rather than a harness run's).
pub fn present(dir: &Path) -> bool {
    super::partial::has_parts(dir, "sweep-part-")
}

/// Every shard's points from `dirs`, in grid order with their ratios set; and the scene and
/// devices they came from.
pub fn merge(dirs: &[PathBuf]) -> Result<(Vec<Point>, PathBuf, String)> {
    let bad = |problem: String| Error::invalid("ashlar merge", problem);
    let parts: Vec<SweepPart> = super::partial::read_parts(dirs, "sweep-part-", "partial sweep")?.into_iter().map(|(_, p)| p).collect();
    let first = &parts[0];
    let (total, scene) = (first.points_total, first.scene.clone());
    if let Some(p) = parts.iter().find(|p| p.input_hash != first.input_hash) {
        return Err(bad(format!(
            "sweep shard {} was measured from other inputs than shard {} (another scene file, grid, reference, --set or --repeats): run it again with the others' options",
            p.shard, first.shard
        )));
    }
    if let Some(p) = parts.iter().find(|p| p.points_total != total || p.scene != scene) {
        return Err(bad(format!(
            "sweep shard {} ({}) does not belong with shard {} ({})",
            p.shard,
            p.scene.display(),
            first.shard,
            scene.display()
        )));
    }
    let shards: Vec<_> = parts.iter().map(|p| (p.shard, p.scene.display().to_string())).collect();
    super::shard::check_complete(&shards, "sweep")?;
    let mut points: Vec<(usize, Point)> = parts.iter().flat_map(|p| p.points.iter().cloned()).collect();
    points.sort_by_key(|p| p.0);
    if points.iter().map(|p| p.0).collect::<Vec<_>>() != (0..total).collect::<Vec<_>>() {
        return Err(bad(format!("the shards hold {} of the grid's {total} points", points.len())));
    }
    let mut points: Vec<Point> = points.into_iter().map(|p| p.1).collect();
    set_ratios(&mut points);
    let mut devices: Vec<String> = parts.iter().map(|p| p.device.clone()).collect();
    devices.sort();
    devices.dedup();
    Ok((points, scene, devices.join(", ")))
}
