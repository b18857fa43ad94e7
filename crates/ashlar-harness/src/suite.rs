//! A suite file: the scenes a CI run renders, each with its golden and thresholds.
//!
//! ```toml
//! [thresholds]              # for every scene without its own
//! flip_mean = 0.01
//!
//! [[scenes]]
//! name = "showcase"
//! scene = "../scenes/showcase.toml"     # relative to the suite file
//! golden = "golden/showcase.png"
//! thresholds = { flip_mean = 0.02, psnr = 35.0 }   # replaces the suite's for this scene
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::golden::Thresholds;
use ashlar::error::{Error, Result};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteDesc {
    #[serde(default)]
    pub thresholds: Thresholds,
    pub scenes: Vec<SuiteScene>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteScene {
    pub name: String,
    pub scene: PathBuf,
    pub golden: PathBuf,
    #[serde(default)]
    pub thresholds: Option<Thresholds>,
}

/// A suite with its paths resolved against the suite file's folder.
#[derive(Debug, Clone)]
pub struct Suite {
    pub source: PathBuf,
    pub entries: Vec<Entry>,
}

#[derive(Debug, Clone)]
pub struct Entry {
    pub name: String,
    pub scene: PathBuf,
    pub golden: PathBuf,
    pub thresholds: Thresholds,
}

impl Suite {
    pub fn load(path: &Path) -> Result<Suite> {
        let err = |key: String, problem: String| Error::Scene { file: path.display().to_string(), key, problem };
        let text = ashlar::files::read_text(path, 64 << 20).map_err(|e| err("(file)".into(), e))?;
        Suite::parse(&text, path)
    }

    /// A suite from its text; `path` is where it came from (errors name it; its paths are
    /// relative to its folder).
    pub fn parse(text: &str, path: &Path) -> Result<Suite> {
        let err = |key: String, problem: String| Error::Scene { file: path.display().to_string(), key, problem };
        let de = toml::Deserializer::new(text);
        let desc: SuiteDesc =
            serde_path_to_error::deserialize(de).map_err(|e| err(e.path().to_string(), e.inner().message().to_string()))?;
        let base = path.parent().unwrap_or(Path::new("."));
        let mut names = std::collections::HashSet::new();
        let mut entries = Vec::new();
        for (i, s) in desc.scenes.iter().enumerate() {
            let ok = !s.name.is_empty() && s.name.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
            if !ok {
                return Err(err(format!("scenes[{i}].name"), format!("{:?}: use letters, digits, '-', '_' and '.'", s.name)));
            }
            if !names.insert(s.name.clone()) {
                return Err(err(format!("scenes[{i}].name"), format!("{:?} is used twice", s.name)));
            }
            entries.push(Entry {
                name: s.name.clone(),
                scene: base.join(&s.scene),
                golden: base.join(&s.golden),
                thresholds: s.thresholds.unwrap_or(desc.thresholds),
            });
        }
        if entries.is_empty() {
            return Err(err("scenes".into(), "the suite lists no scenes".into()));
        }
        Ok(Suite { source: path.into(), entries })
    }
}

/// The fuzz entry point for suite files (`fuzz/`, and `tests/fuzz.rs` replays its corpus):
/// any bytes give a suite or an error, never a panic. The other entry points are the
/// library's, in `ashlar::fuzz_targets`.
pub fn fuzz(data: &[u8]) {
    if let Ok(t) = std::str::from_utf8(data) {
        let _ = Suite::parse(t, Path::new("/nonexistent/suite.toml"));
    }
}
