//! Splitting a suite across the indices of a scheduler's array job: which shard this process
//! is (`--shard I/N`, or the scheduler's environment), and a deterministic split of the work
//! balanced by estimated cost.
//!
//! Kubernetes Indexed Jobs set `JOB_COMPLETION_INDEX` (the count comes from `--shards` or
//! `ASHLAR_SHARD_COUNT`: the Job's `completions`); Slurm job arrays set
//! `SLURM_ARRAY_TASK_ID` with `SLURM_ARRAY_TASK_MIN` and `SLURM_ARRAY_TASK_COUNT`; anything
//! else can set `ASHLAR_SHARD_INDEX` and `ASHLAR_SHARD_COUNT`. A flag wins over the
//! environment, the generic variables over the schedulers'.

use std::path::Path;

use serde::{Deserialize, Serialize};

use ashlar::error::{Error, Result};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

fn bad(what: &str, problem: String) -> Error {
    Error::InvalidArgument { what: what.into(), problem }
}

impl Shard {
    pub fn new(index: usize, count: usize, what: &str) -> Result<Shard> {
        if count == 0 || count > 100_000 {
            return Err(bad(what, format!("{count} shards: give 1 to 100000")));
        }
        if index >= count {
            return Err(bad(what, format!("index {index} is not below the shard count {count} (indices start at 0)")));
        }
        Ok(Shard { index, count })
    }

    /// `I/N`, indices from 0.
    pub fn parse(text: &str) -> Result<Shard> {
        let what = "--shard";
        let (i, n) = text.split_once('/').ok_or_else(|| bad(what, format!("{text:?}: write INDEX/COUNT, e.g. 0/4")))?;
        let num = |s: &str| s.trim().parse::<usize>().map_err(|e| bad(what, format!("{text:?}: {s:?} is not a count ({e})")));
        Shard::new(num(i)?, num(n)?, what)
    }

    /// The shard `var` (a variable lookup, `std::env::var` in use) describes, if any; `count`
    /// is `--shards`.
    pub fn from_env(var: impl Fn(&str) -> Option<String>, count: Option<usize>) -> Result<Option<Shard>> {
        let num = |name: &str| -> Result<Option<usize>> {
            match var(name) {
                None => Ok(None),
                Some(v) => v.trim().parse::<usize>().map(Some).map_err(|e| bad(name, format!("{v:?} is not a number ({e})"))),
            }
        };
        if let Some(i) = num("ASHLAR_SHARD_INDEX")? {
            let n = count
                .or(num("ASHLAR_SHARD_COUNT")?)
                .ok_or_else(|| bad("ASHLAR_SHARD_INDEX", "set ASHLAR_SHARD_COUNT or --shards too".into()))?;
            return Shard::new(i, n, "ASHLAR_SHARD_INDEX").map(Some);
        }
        if let Some(i) = num("JOB_COMPLETION_INDEX")? {
            let n = count.or(num("ASHLAR_SHARD_COUNT")?).ok_or_else(|| {
                bad(
                    "JOB_COMPLETION_INDEX",
                    "a Kubernetes Indexed Job does not tell its completions: give --shards N (or ASHLAR_SHARD_COUNT)".into(),
                )
            })?;
            return Shard::new(i, n, "JOB_COMPLETION_INDEX").map(Some);
        }
        if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let n = count
                .or(num("SLURM_ARRAY_TASK_COUNT")?)
                .ok_or_else(|| bad("SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_COUNT is not set: give --shards N".into()))?;
            let i = id.checked_sub(min).ok_or_else(|| bad("SLURM_ARRAY_TASK_ID", format!("{id} is below SLURM_ARRAY_TASK_MIN {min}")))?;
            return Shard::new(i, n, "SLURM_ARRAY_TASK_ID").map(Some);
        }
        match count {
            Some(n) => Err(bad("--shards", format!("{n} shards, but no index: give --shard I/{n} or run under a scheduler that sets one"))),
            None => Ok(None),
        }
    }
}

/// The partials of a run, `(shard, where it was found)`, are every shard of one count once:
/// none twice, none missing, none of another count. `what` names the kind of run.
pub fn check_complete(parts: &[(Shard, String)], what: &str) -> Result<()> {
    let bad = |problem: String| Error::invalid("ashlar merge", problem);
    let Some((first, place)) = parts.first() else { return Err(bad(format!("no {what} partials found"))) };
    let count = first.count;
    let mut seen = vec![false; count];
    for (s, at) in parts {
        if s.count != count {
            return Err(bad(format!("{what} shard {s} ({at}) does not belong with shard {first} ({place})")));
        }
        if std::mem::replace(&mut seen[s.index], true) {
            return Err(bad(format!("{what} shard {s} appears twice ({at})")));
        }
    }
    let missing: Vec<String> = (0..count).filter(|&i| !seen[i]).map(|i| i.to_string()).collect();
    if !missing.is_empty() {
        return Err(bad(format!("{what} shards {} of {count} have not reported yet", missing.join(", "))));
    }
    Ok(())
}

/// The shard each item goes to: longest first to the least-loaded shard (ties to the lower
/// index), so that no shard carries much more than the mean plus the largest item. The same
/// costs give the same split in every process.
pub fn assign(costs: &[f64], shards: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..costs.len()).collect();
    order.sort_by(|&a, &b| costs[b].total_cmp(&costs[a]).then(a.cmp(&b)));
    let mut load = vec![0.0f64; shards.max(1)];
    let mut out = vec![0; costs.len()];
    for i in order {
        let s = (0..load.len()).min_by(|&a, &b| load[a].total_cmp(&load[b]).then(a.cmp(&b))).unwrap_or(0);
        load[s] += costs[i].max(0.0);
        out[i] = s;
    }
    out
}

/// A scene's estimated cost: pixels times samples (MSAA or rays per pixel, times the
/// supersampling factor squared). A file that cannot be read costs 1: its shard reports the
/// error.
pub fn scene_cost(path: &Path) -> f64 {
    ashlar::scene::load::read_scene_file(path).map_or(1.0, |d| desc_cost(&d))
}

/// `scene_cost` of a description.
pub fn desc_cost(d: &ashlar::scene::SceneDesc) -> f64 {
    let o = &d.output;
    let ss = o.supersampling.max(1) as f64;
    let samples = if d.render.ray_traced() {
        d.render.samples_per_pixel.max(1) as f64 * d.render.max_depth.max(1) as f64
    } else {
        o.msaa.max(1) as f64
    };
    (o.width as f64 * o.height as f64 * ss * ss * samples).max(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let m: HashMap<String, String> = pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        move |k| m.get(k).cloned()
    }

    #[test]
    fn shards_come_from_the_flag_or_the_schedulers_variables() {
        assert_eq!(Shard::parse("2/4").unwrap(), Shard { index: 2, count: 4 });
        assert!(Shard::parse("4/4").unwrap_err().to_string().contains("not below"));
        assert!(Shard::parse("1-4").is_err() && Shard::parse("a/4").is_err() && Shard::parse("0/0").is_err());
        assert_eq!(Shard::from_env(env(&[]), None).unwrap(), None);
        assert_eq!(Shard::from_env(env(&[("JOB_COMPLETION_INDEX", "3")]), Some(5)).unwrap(), Some(Shard { index: 3, count: 5 }));
        assert!(Shard::from_env(env(&[("JOB_COMPLETION_INDEX", "3")]), None).unwrap_err().to_string().contains("--shards"));
        let slurm = env(&[("SLURM_ARRAY_TASK_ID", "11"), ("SLURM_ARRAY_TASK_MIN", "10"), ("SLURM_ARRAY_TASK_COUNT", "4")]);
        assert_eq!(Shard::from_env(slurm, None).unwrap(), Some(Shard { index: 1, count: 4 }));
        let both = env(&[("ASHLAR_SHARD_INDEX", "0"), ("ASHLAR_SHARD_COUNT", "2"), ("JOB_COMPLETION_INDEX", "1")]);
        assert_eq!(Shard::from_env(both, None).unwrap(), Some(Shard { index: 0, count: 2 }), "the generic variables win");
        assert!(Shard::from_env(env(&[("SLURM_ARRAY_TASK_ID", "x")]), None).unwrap_err().to_string().contains("SLURM_ARRAY_TASK_ID"));
        assert!(Shard::from_env(env(&[]), Some(3)).is_err(), "a count without an index");
    }

    #[test]
    fn the_split_is_deterministic_and_balanced_by_cost() {
        let costs = [100.0, 1.0, 1.0, 1.0, 50.0, 50.0, 1.0, 1.0];
        let a = assign(&costs, 2);
        assert_eq!(a, assign(&costs, 2));
        let load = |s: usize| (0..costs.len()).filter(|&i| a[i] == s).map(|i| costs[i]).sum::<f64>();
        assert_eq!((load(0), load(1)), (103.0, 102.0));
        // By count alone shard 0 would take 100 + 50 + 50.
        assert_eq!(assign(&[5.0; 3], 4), vec![0, 1, 2]);
        assert!(assign(&[], 3).is_empty());
        let many: Vec<f64> = (0..1000).map(|i| ((i * 7919) % 101) as f64 + 1.0).collect();
        let a = assign(&many, 7);
        let loads: Vec<f64> = (0..7).map(|s| (0..many.len()).filter(|&i| a[i] == s).map(|i| many[i]).sum()).collect();
        let mean = many.iter().sum::<f64>() / 7.0;
        assert!(loads.iter().all(|l| (l - mean).abs() <= 101.0), "{loads:?} around {mean}");
    }
}
