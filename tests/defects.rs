//! Issue 9's defects, each with a test that failed before its fix: checks made before any
//! GPU work, errors that name the input, outputs that leave nothing behind on failure.

mod common;

use std::path::PathBuf;
use std::process::Command;

fn scene(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)
}

/// The CLI with the Vulkan driver list pointed away: any command that reaches the GPU
/// fails with "no Vulkan device", so an error about the output proves it came first.
fn ashlar_without_device(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_ashlar"))
        .args(args)
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn output_paths_are_checked_before_any_gpu_work() {
    let dir = common::out_dir().join("defects-output");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("a-folder.png")).unwrap();
    let bmp = dir.join("showcase.bmp");
    let showcase = scene("showcase.toml");
    let (ok, err) = ashlar_without_device(&["render", showcase.to_str().unwrap(), "-o", bmp.to_str().unwrap()]);
    assert!(!ok && err.contains("unsupported extension .bmp") && err.contains("showcase.bmp"), "{err}");
    let (ok, err) = ashlar_without_device(&["render", "--demo", "triangle", "-o", bmp.to_str().unwrap()]);
    assert!(!ok && err.contains("unsupported extension .bmp"), "{err}");
    let folder = dir.join("a-folder.png");
    let (ok, err) = ashlar_without_device(&["render", showcase.to_str().unwrap(), "-o", folder.to_str().unwrap()]);
    assert!(!ok && err.contains("is a directory"), "{err}");
    assert_eq!(err.matches("is a directory").count(), 1, "said once: {err}");
    let file = dir.join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let (ok, err) = ashlar_without_device(&["harness", "tests/suite.toml", "--out", file.to_str().unwrap()]);
    assert!(!ok && err.contains("is not a folder"), "{err}");
    // Nothing was written beside them.
    let mut names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    names.sort();
    assert_eq!(names, ["a-file", "a-folder.png"]);
}
