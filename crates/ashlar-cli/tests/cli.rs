//! The `ashlar` program as a user runs it: checks made before any GPU work, errors that say
//! what to install or which input is wrong, exit codes a script can act on. What the
//! program calls is tested beside the library and the harness; this is the program's own.

#[path = "../../../tests/common/mod.rs"]
mod common;

use std::path::PathBuf;
use std::process::Command;

use common::{out_dir, root};

fn ashlar() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_ashlar"));
    // Relative paths in the arguments (tests/suite.toml) are the repository's.
    c.current_dir(root());
    c
}

fn scene(name: &str) -> PathBuf {
    root().join("scenes").join(name)
}

/// The CLI with the Vulkan driver list pointed away: any command that reaches the GPU
/// fails with "no Vulkan device", so an error about the output proves it came first.
fn ashlar_without_device(args: &[&str]) -> (bool, String) {
    let out = ashlar()
        .args(args)
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// Issue 9's defect: outputs are checked before any GPU work, and nothing is left behind.
#[test]
fn output_paths_are_checked_before_any_gpu_work() {
    let dir = out_dir().join("defects-output");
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

#[test]
fn missing_driver_says_what_to_install() {
    // A loader that finds no driver manifest: the driver list pointed away.
    let (ok, stderr) = ashlar_without_device(&["info"]);
    assert!(!ok);
    assert!(stderr.contains("install mesa-vulkan-drivers"), "{stderr}");
}

/// `--memory-limit` (and its variable): too little memory is exit 3 with the message, a
/// size it cannot read is exit 2 naming it, before any GPU work.
#[test]
fn the_command_line_takes_a_memory_limit() {
    let dir = out_dir().join("memory-cli");
    let _ = std::fs::remove_dir_all(&dir);
    let scene = scene("shadows.toml");
    let out = dir.join("shadows.png");
    let run = |limit: &str, env: Option<&str>| {
        let mut c = ashlar();
        c.args(["--validation", "render", scene.to_str().unwrap(), "-o", out.to_str().unwrap()]);
        if !limit.is_empty() {
            c.args(["--memory-limit", limit]);
        }
        c.env_remove("ASHLAR_DEVICE_MEMORY_LIMIT");
        if let Some(v) = env {
            c.env("ASHLAR_DEVICE_MEMORY_LIMIT", v);
        }
        let o = c.output().unwrap();
        (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let (code, err) = run("4M", None);
    assert_eq!(code, Some(3), "{err}");
    assert!(err.contains("out of device memory") && err.contains("4194304 bytes"), "{err}");
    assert!(!out.exists(), "a picture was written by a failed render");
    let (code, err) = run("", Some("4M"));
    assert_eq!(code, Some(3), "the variable: {err}");
    let (code, err) = run("12X", None);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("12X") && err.contains("unit"), "{err}");
    let (code, err) = run("", Some("lots"));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("ASHLAR_DEVICE_MEMORY_LIMIT") && err.contains("lots"), "{err}");
    let (code, err) = run("1G", None);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.is_file());
}

/// `ashlar harness`: exit 2 when a scene is bad input (the broken one; failed pictures
/// alone exit 1, tests/shards.rs); `--bless` writes the missing golden and says so. The
/// verdicts themselves are the harness's (tests/harness.rs runs the same suite).
#[test]
fn the_harness_command_exits_by_the_worst_verdict_and_blesses() {
    let dir = out_dir().join("harness-cli");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let suite = dir.join("suite.toml");
    std::fs::write(&suite, common::four_verdicts_suite()).unwrap();
    let run = |args: &[&str]| ashlar().args(args).output().unwrap();
    let out = run(&["harness", suite.to_str().unwrap(), "--out", dir.join("cli").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("[4/4] good: pass"));
    assert!(!dir.join("new/visibility.png").exists());
    let out = run(&["harness", suite.to_str().unwrap(), "--out", dir.join("cli").to_str().unwrap(), "--bless"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("blessed"), "{}", String::from_utf8_lossy(&out.stdout));
    assert!(dir.join("new/visibility.png").exists());
}
