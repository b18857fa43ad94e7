//! Reading a scene file: TOML or JSON by extension, errors naming the file and key path.

use std::path::Path;

use super::desc::SceneDesc;
use crate::error::{Error, Result};

fn scene_error(path: &Path, key: impl Into<String>, problem: impl Into<String>) -> Error {
    Error::Scene { file: path.display().to_string(), key: key.into(), problem: problem.into() }
}

/// Parses a scene description from `path` (`.toml` or `.json`).
/// The largest scene file read (a generated building of 3,672 objects is 1.6 MB).
pub const MAX_SCENE_BYTES: u64 = 256 << 20;

pub fn read_scene_file(path: &Path) -> Result<SceneDesc> {
    let text = crate::files::read_text(path, MAX_SCENE_BYTES).map_err(|e| scene_error(path, "(file)", e))?;
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("toml") => parse_toml(&text).map_err(|(k, p)| scene_error(path, k, p)),
        Some("json") => parse_json(&text).map_err(|(k, p)| scene_error(path, k, p)),
        _ => Err(scene_error(path, "(file)", "unknown scene format: use a .toml or .json file")),
    }
}

fn key_of(path: &serde_path_to_error::Path) -> String {
    let s = path.to_string();
    if s == "." || s.is_empty() {
        "(top level)".into()
    } else {
        s
    }
}

/// Parses TOML; on error gives (key path, problem with line number).
pub fn parse_toml(text: &str) -> std::result::Result<SceneDesc, (String, String)> {
    let de = toml::Deserializer::new(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let key = key_of(e.path());
        let inner = e.into_inner();
        let line = inner.span().map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        let message = inner.message().trim().to_string();
        (
            key,
            match line {
                Some(l) => format!("{message} (line {l})"),
                None => message,
            },
        )
    })
}

/// Parses JSON; on error gives (key path, problem with line number).
pub fn parse_json(text: &str) -> std::result::Result<SceneDesc, (String, String)> {
    let mut de = serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let key = key_of(e.path());
        let inner = e.into_inner();
        (key, format!("{inner}"))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_keys_and_wrong_types_name_the_key() {
        let (key, problem) = parse_toml("[output]\nwidht = 3\n").unwrap_err();
        assert_eq!(key, "output.widht");
        assert!(problem.contains("unknown field `widht`") && problem.contains("line 2"), "{problem}");

        let (key, problem) = parse_toml(
            "[[objects]]\nmaterial = \"a\"\nmesh = { primitive = \"cube\" }\n[[objects]]\nmaterial = 3\nmesh = { primitive = \"cube\" }\n",
        )
        .unwrap_err();
        assert_eq!(key, "objects[1].material");
        assert!(problem.contains("invalid type"), "{problem}");

        let (key, _) = parse_json(r#"{"camera": {"fov_y": "wide"}}"#).unwrap_err();
        assert_eq!(key, "camera.fov_y");
        let (key, problem) = parse_json(r#"{"lights": [{"kind": "laser"}]}"#).unwrap_err();
        assert_eq!(key, "lights[0].kind");
        assert!(problem.contains("laser"), "{problem}");
    }

    #[test]
    fn toml_and_json_give_the_same_scene() {
        let t = parse_toml("[output]\nwidth = 64\n[camera]\neye = [1.0, 2.0, 3.0]\n").unwrap();
        let j = parse_json(r#"{"output": {"width": 64}, "camera": {"eye": [1.0, 2.0, 3.0]}}"#).unwrap();
        assert_eq!(t, j);
        assert_eq!(t.output.height, 600);
    }
}
