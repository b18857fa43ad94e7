//! Sharded harness runs: four local processes, each finding its index the way a scheduler
//! gives it (Kubernetes' JOB_COMPLETION_INDEX, Slurm's array variables, Ashlar's own), then
//! `ashlar merge`: the same summary.json as one unsharded run apart from timings, the same
//! JUnit verdicts; a retried shard renders nothing again; exit codes a retry policy can use.

#[path = "../../../tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::*;

fn ashlar(args: &[&str], env: &[(&str, String)]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_ashlar"));
    c.current_dir(root());
    c.args(args);
    for var in [
        "ASHLAR_SHARD_INDEX",
        "ASHLAR_SHARD_COUNT",
        "JOB_COMPLETION_INDEX",
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_COUNT",
    ] {
        c.env_remove(var);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    c
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// Four scenes, one of them compared with another scene's golden (a failure), and one
/// extra scene per shard-count test.
fn suite(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let (s, g) = (root().join("scenes"), root().join("tests/golden/suite"));
    let body = format!(
        "[[scenes]]\nname = \"visibility\"\nscene = \"{s}/visibility.json\"\ngolden = \"{g}/visibility.png\"\n\
         [[scenes]]\nname = \"shadows\"\nscene = \"{s}/shadows.toml\"\ngolden = \"{g}/shadows.png\"\n\
         [[scenes]]\nname = \"curves\"\nscene = \"{s}/curves.toml\"\ngolden = \"{g}/curves.png\"\n\
         [[scenes]]\nname = \"wrong\"\nscene = \"{s}/shadows.toml\"\ngolden = \"{g}/visibility.png\"\n\
         [[scenes]]\nname = \"teaset\"\nscene = \"{s}/teaset.toml\"\ngolden = \"{g}/teaset.png\"\n",
        s = s.display(),
        g = g.display()
    );
    let p = dir.join("suite.toml");
    std::fs::write(&p, body).unwrap();
    p
}

/// summary.json without what differs between runs: timings.
fn verdicts(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for r in v["results"].as_array_mut().unwrap() {
        let r = r.as_object_mut().unwrap();
        r.remove("render_ms");
        r.remove("elapsed");
    }
    v
}

/// JUnit test cases as (name, verdict), timings left out.
fn junit_verdicts(dir: &Path) -> Vec<(String, &'static str)> {
    let x = std::fs::read_to_string(dir.join("junit.xml")).unwrap();
    x.split("<testcase")
        .skip(1)
        .map(|case| {
            let name = case.split("name=\"").nth(1).and_then(|s| s.split('"').next()).unwrap_or("").to_string();
            let verdict = if case.contains("<failure") {
                "failure"
            } else if case.contains("<error") {
                "error"
            } else {
                "pass"
            };
            (name, verdict)
        })
        .collect()
}

#[test]
fn four_shards_merged_equal_one_unsharded_run() {
    let dir = out_dir().join("shards");
    let _ = std::fs::remove_dir_all(&dir);
    let suite = suite(&dir);
    let suite = suite.to_str().unwrap();
    let one = dir.join("one");
    let o = ashlar(&["harness", suite, "--out", one.to_str().unwrap()], &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(1), "a picture failed: exit 1\n{}", text(&o));

    // Four processes at once, into one folder, each told its index a different way.
    let four = dir.join("four");
    let out = four.to_str().unwrap();
    let ways: [Vec<(&str, String)>; 4] = [
        vec![("JOB_COMPLETION_INDEX", "0".into())],
        vec![("SLURM_ARRAY_TASK_ID", "6".into()), ("SLURM_ARRAY_TASK_MIN", "5".into()), ("SLURM_ARRAY_TASK_COUNT", "4".into())],
        vec![("ASHLAR_SHARD_INDEX", "2".into()), ("ASHLAR_SHARD_COUNT", "4".into())],
        vec![],
    ];
    let children: Vec<_> = ways
        .iter()
        .enumerate()
        .map(|(i, env)| {
            let mut args = vec!["harness", suite, "--out", out];
            match i {
                0 => args.extend(["--shards", "4"]),
                3 => args.extend(["--shard", "3/4"]),
                _ => {}
            }
            ashlar(&args, env).spawn().unwrap()
        })
        .collect();
    for c in children {
        let o = c.wait_with_output().unwrap();
        assert!(matches!(o.status.code(), Some(0) | Some(1)), "{}", text(&o));
    }
    let mut shard_verdicts = Vec::new();
    for i in 0..4 {
        assert!(four.join(format!("shards/part-{i}-of-4.json")).exists(), "shard {i} wrote its partial");
        let junit = four.join(format!("shards/junit-part-{i}-of-4.xml"));
        let x = std::fs::read_to_string(&junit).unwrap_or_else(|e| panic!("shard {i}'s JUnit {}: {e}", junit.display()));
        let tmp = dir.join("junit-part");
        std::fs::create_dir_all(&tmp).unwrap();
        std::fs::write(tmp.join("junit.xml"), x).unwrap();
        shard_verdicts.extend(junit_verdicts(&tmp));
    }
    assert!(!four.join("summary.json").exists(), "shards leave the summary to merge");
    let o = ashlar(&["merge", out], &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert_eq!(verdicts(&one), verdicts(&four), "summary.json: the same apart from timings");
    assert_eq!(junit_verdicts(&one), junit_verdicts(&four));
    assert_eq!(junit_verdicts(&four).len(), 5);
    shard_verdicts.sort();
    let mut all = junit_verdicts(&one);
    all.sort();
    assert_eq!(shard_verdicts, all, "the shards' own JUnit files hold every scene once, as one run does");
    for name in ["visibility", "shadows", "curves", "wrong", "teaset"] {
        assert!(four.join(name).join("actual.png").exists(), "{name}");
    }

    // A retried index renders nothing again and leaves the same partial.
    let part = four.join("shards/part-2-of-4.json");
    let before = std::fs::read_to_string(&part).unwrap();
    let o = ashlar(&["harness", suite, "--out", out, "--shard", "2/4"], &[]).output().unwrap();
    let t = text(&o);
    let scenes = before.matches("\"position\"").count();
    assert_eq!(t.matches("not rendered again").count(), scenes, "{t}");
    assert_eq!(verdicts_of_partial(&before), verdicts_of_partial(&std::fs::read_to_string(&part).unwrap()));

    // Merging into another folder copies the pictures; a missing shard is named.
    let elsewhere = dir.join("merged");
    let o = ashlar(&["merge", out, "--out", elsewhere.to_str().unwrap()], &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(elsewhere.join("teaset/actual.png").exists() && elsewhere.join("index.html").exists());
    std::fs::remove_file(four.join("shards/part-1-of-4.json")).unwrap();
    let o = ashlar(&["merge", out], &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("shards 1 of 4 have not reported yet"), "{}", text(&o));
}

fn verdicts_of_partial(json: &str) -> Vec<(String, String)> {
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    v["results"].as_array().unwrap().iter().map(|r| (r["result"]["name"].to_string(), r["result"]["message"].to_string())).collect()
}

#[test]
fn exit_codes_tell_bad_input_from_failed_pictures() {
    let dir = out_dir().join("shards-exit");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("bad.toml");
    std::fs::write(&p, "[[scenes]]\nname = \"missing\"\nscene = \"nope.toml\"\ngolden = \"x.png\"\n").unwrap();
    let o = ashlar(&["harness", p.to_str().unwrap(), "--out", dir.join("r").to_str().unwrap()], &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "a scene that cannot load is bad input\n{}", text(&o));
    let o = ashlar(&["harness", p.to_str().unwrap(), "--shard", "1/1"], &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("not below the shard count"), "{}", text(&o));
    let o = ashlar(&["harness", p.to_str().unwrap(), "--out", dir.join("r").to_str().unwrap()], &[("JOB_COMPLETION_INDEX", "0".into())])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--shards"), "{}", text(&o));
    let o = ashlar(&["render", "nope.toml", "-o", dir.join("x.png").to_str().unwrap()], &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = ashlar(&["merge", dir.to_str().unwrap()], &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "nothing to merge\n{}", text(&o));
}

#[test]
fn a_retry_renders_again_only_what_changed_or_was_lost() {
    let dir = out_dir().join("shards-retry");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("vis.json");
    std::fs::copy(root().join("scenes/visibility.json"), &scene).unwrap();
    let g = root().join("tests/golden/suite");
    let p = dir.join("suite.toml");
    std::fs::write(
        &p,
        format!(
            "[[scenes]]\nname = \"copy\"\nscene = \"vis.json\"\ngolden = \"{g}/visibility.png\"\n\
             [[scenes]]\nname = \"shipped\"\nscene = \"{s}/visibility.json\"\ngolden = \"{g}/visibility.png\"\n",
            g = g.display(),
            s = root().join("scenes").display()
        ),
    )
    .unwrap();
    let out = dir.join("r");
    let run = || {
        let o = ashlar(&["harness", p.to_str().unwrap(), "--out", out.to_str().unwrap(), "--shard", "0/1"], &[]).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        text(&o).matches("not rendered again").count()
    };
    assert_eq!(run(), 0);
    assert_eq!(run(), 2, "both finished and unchanged");
    let mut t = std::fs::read_to_string(&scene).unwrap();
    t.push('\n');
    std::fs::write(&scene, t).unwrap();
    assert_eq!(run(), 1, "the changed scene is rendered again");
    std::fs::remove_file(out.join("shipped/actual.png")).unwrap();
    assert_eq!(run(), 1, "a lost picture is rendered again");
    // A partial cut short (a torn write cannot happen, but a hand-edited file can) is
    // started over, not an error.
    let part = out.join("shards/part-0-of-1.json");
    let text_before = std::fs::read_to_string(&part).unwrap();
    std::fs::write(&part, &text_before[..text_before.len() / 2]).unwrap();
    assert_eq!(run(), 0);
}

/// A sweep split over three shards and merged: the same points with the same errors as the
/// unsharded sweep (timings aside).
#[test]
fn a_sharded_sweep_merges_into_the_unsharded_table() {
    let dir = out_dir().join("shards-sweep");
    let _ = std::fs::remove_dir_all(&dir);
    let scene = root().join("scenes/visibility.json");
    let common = [
        "--grid",
        "msaa=1,4",
        "--grid",
        "supersampling=1,2",
        "--reference",
        "supersampling=4",
        "--set",
        "width=48",
        "--set",
        "height=36",
        "--repeats",
        "0",
    ];
    let errors = |d: &Path| -> Vec<String> {
        std::fs::read_to_string(d.join("sweep.csv")).unwrap().lines().map(|l| l.split(',').take(8).collect::<Vec<_>>().join(",")).collect()
    };
    let one = dir.join("one");
    let mut args = vec!["sweep", scene.to_str().unwrap()];
    args.extend(common);
    let o = ashlar(&[&args[..], &["--out", one.to_str().unwrap()]].concat(), &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let three = dir.join("three");
    for i in 0..3 {
        let shard = format!("{i}/3");
        let o = ashlar(&[&args[..], &["--out", three.to_str().unwrap(), "--shard", &shard]].concat(), &[]).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    }
    let o = ashlar(&["merge", three.to_str().unwrap()], &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(errors(&one), errors(&three));
    assert_eq!(errors(&three).len(), 5, "a header and four points");
    assert!(three.join("sweep.png").exists() && three.join("table.md").exists());

    // A retried shard measures nothing it had measured; other inputs start it over.
    let o = ashlar(&[&args[..], &["--out", three.to_str().unwrap(), "--shard", "0/3"]].concat(), &[]).output().unwrap();
    assert!(text(&o).contains("1 of 4 points (0 measured, 1 already there)"), "{}", text(&o));
    let mut other = args.clone();
    let last = other.len() - 1;
    other[last] = "1"; // --repeats 1 rather than 0
    let o = ashlar(&[&other[..], &["--out", three.to_str().unwrap(), "--shard", "0/3"]].concat(), &[]).output().unwrap();
    assert!(text(&o).contains("1 of 4 points (1 measured, 0 already there)"), "{}", text(&o));
    let o = ashlar(&["merge", three.to_str().unwrap()], &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("measured from other inputs"), "{}", text(&o));
    // A shard without points renders nothing, not even the reference, and still reports.
    let seven = dir.join("seven");
    let o = ashlar(&[&args[..], &["--out", seven.to_str().unwrap(), "--shard", "6/7"]].concat(), &[]).output().unwrap();
    assert!(text(&o).contains("0 of 4 points (0 measured, 0 already there)"), "{}", text(&o));
    assert!(seven.join("shards/sweep-part-6-of-7.json").exists());
}

/// A small scene file for the frame tests (96 x 72, so that a frame is quick).
fn small_scene(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let desc = scene_file("shadows.toml", 96, 72);
    let p = dir.join("scene.json");
    std::fs::write(&p, serde_json::to_string(&desc).unwrap()).unwrap();
    p
}

/// frames.json without its timing.
fn frames_record(folder: &Path) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(folder.join("frames.json")).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("seconds");
    v
}

#[test]
fn an_orbit_rendered_as_three_shards_equals_one_run() {
    let dir = out_dir().join("shards-frames");
    let _ = std::fs::remove_dir_all(&dir);
    let scene = small_scene(&dir);
    let scene = scene.to_str().unwrap();
    let run = |folder: &str, extra: &[&str], env: &[(&str, String)]| {
        let pattern = dir.join(folder).join("orbit-###.png");
        let mut args = vec!["render", scene, "--frames", "7", "--orbit", "300", "-o", pattern.to_str().unwrap()];
        args.extend(extra);
        ashlar(&args, env)
    };
    let o = run("one", &[], &[]).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("7 rendered, 0 already there"), "{}", text(&o));

    type Way<'a> = (Vec<&'a str>, Vec<(&'a str, String)>);
    let ways: [Way; 3] = [
        (vec!["--shards", "3"], vec![("JOB_COMPLETION_INDEX", "0".into())]),
        (vec![], vec![("SLURM_ARRAY_TASK_ID", "2".into()), ("SLURM_ARRAY_TASK_MIN", "1".into()), ("SLURM_ARRAY_TASK_COUNT", "3".into())]),
        (vec!["--shard", "2/3"], vec![]),
    ];
    let piped = |mut c: Command| {
        c.stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped());
        c.spawn().unwrap()
    };
    let children: Vec<_> = ways.iter().map(|(args, env)| piped(run("three", args, env))).collect();
    let mut counts = Vec::new();
    for c in children {
        let o = c.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", text(&o));
        let t = text(&o);
        counts.push(t.split(" of 7 frames").next().and_then(|s| s.rsplit(' ').next()).unwrap_or("?").to_string());
    }
    assert_eq!(counts, ["3", "2", "2"], "seven frames balanced over three shards");
    let three = dir.join("three");
    assert!(!three.join("frames.json").exists(), "shards leave frames.json to merge");
    let o = ashlar(&["merge", three.to_str().unwrap()], &[]).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(frames_record(&dir.join("one")), frames_record(&three), "frames.json: the same apart from the time");
    for i in 0..7 {
        let name = format!("orbit-{i:03}.png");
        let (a, b) = (std::fs::read(dir.join("one").join(&name)).unwrap(), std::fs::read(three.join(&name)).unwrap());
        assert!(a == b, "{name} differs between one run and three shards");
    }
    // Frame 0 is the scene's own camera: the same picture as a plain render.
    let still = dir.join("still.png");
    let o = ashlar(&["render", scene, "-o", still.to_str().unwrap()], &[]).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let open = |p: &Path| image::open(p).unwrap().to_rgba8();
    assert_eq!(open(&still), open(&three.join("orbit-000.png")));

    // A retried index renders nothing it finished; a lost frame is rendered again.
    let o = run("three", &["--shard", "1/3"], &[]).output().unwrap();
    assert!(text(&o).contains("0 rendered, 2 already there"), "{}", text(&o));
    let record = frames_record(&three);
    let lost = record["frames"].as_array().unwrap().iter().find(|f| f["index"] == 4).unwrap()["file"].as_str().unwrap().to_string();
    std::fs::remove_file(three.join(&lost)).unwrap();
    // Seven frames of equal cost go round the shards: frame 4 is shard 1's, with frame 1.
    let part = std::fs::read_to_string(three.join("shards/frames-part-1-of-3.json")).unwrap();
    assert!(part.contains(&lost), "frame 4 is not in shard 1's record");
    let o = run("three", &["--shard", "1/3"], &[]).output().unwrap();
    assert!(text(&o).contains("1 rendered, 1 already there"), "{}", text(&o));
    assert!(three.join(&lost).exists());

    // A merge names what is wrong: a frame changed since its shard wrote it, a shard missing.
    std::fs::write(three.join("orbit-005.png"), b"not the frame").unwrap();
    let o = ashlar(&["merge", three.to_str().unwrap()], &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("orbit-005.png") && text(&o).contains("changed"), "{}", text(&o));
    std::fs::remove_file(three.join("shards/frames-part-1-of-3.json")).unwrap();
    let o = ashlar(&["merge", three.to_str().unwrap()], &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("shards 1 of 3 have not reported"), "{}", text(&o));
    // A shard rendered with other options does not join the others.
    let o = run("three", &["--shard", "1/3", "--no-portals"], &[]).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let o = ashlar(&["merge", three.to_str().unwrap()], &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("rendered from other inputs"), "{}", text(&o));
}

#[test]
fn a_cameras_file_renders_a_frame_per_camera() {
    let dir = out_dir().join("shards-cameras");
    let _ = std::fs::remove_dir_all(&dir);
    let scene = small_scene(&dir);
    let scene = scene.to_str().unwrap();
    // The orbit's first and third frames of four, as a cameras file: the same pictures.
    let o = ashlar(&["render", scene, "--frames", "4", "-o", dir.join("orbit/f-#.png").to_str().unwrap()], &[]).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let record: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("orbit/frames.json")).unwrap()).unwrap();
    let cam = |i: usize| serde_json::to_string(&record["frames"][i]["camera"]).unwrap();
    let file = dir.join("cameras.json");
    std::fs::write(&file, format!("{{\"cameras\": [{}, {{\"name\": \"back\", {}]}}", cam(0), &cam(2)[1..])).unwrap();
    let o = ashlar(&["render", scene, "--cameras", file.to_str().unwrap(), "-o", dir.join("cams/c-##.png").to_str().unwrap()], &[])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    for (a, b) in [("orbit/f-0.png", "cams/c-00.png"), ("orbit/f-2.png", "cams/c-01.png")] {
        assert_eq!(std::fs::read(dir.join(a)).unwrap(), std::fs::read(dir.join(b)).unwrap(), "{a} and {b}");
    }
    // With --frames, a path through the cameras: its ends are the cameras, its middle neither.
    let o = ashlar(
        &["render", scene, "--cameras", file.to_str().unwrap(), "--frames", "3", "-o", dir.join("path/p-#.png").to_str().unwrap()],
        &[],
    )
    .output()
    .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let read = |p: &str| std::fs::read(dir.join(p)).unwrap();
    assert_eq!(read("path/p-0.png"), read("cams/c-00.png"));
    assert_eq!(read("path/p-2.png"), read("cams/c-01.png"));
    assert!(read("path/p-1.png") != read("path/p-0.png") && read("path/p-1.png") != read("path/p-2.png"));
    let o = ashlar(
        &["render", scene, "--cameras", file.to_str().unwrap(), "--orbit", "90", "-o", dir.join("x/o-#.png").to_str().unwrap()],
        &[],
    )
    .output()
    .unwrap();
    assert_eq!(o.status.code(), Some(2), "--orbit with --cameras: {}", text(&o));
    let names: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("cams/frames.json")).unwrap()).unwrap();
    assert_eq!(names["frames"][0]["name"], "camera-0");
    assert_eq!(names["frames"][1]["name"], "back");

    // Bad input is exit 2, named, before anything is rendered.
    std::fs::write(&file, "[[cameras]]\neye = [0.0, 1.0, 5.0]\n[[cameras]]\nfov_y = 0.0\n").unwrap();
    let toml = dir.join("cameras.toml");
    std::fs::rename(&file, &toml).unwrap();
    let bad = dir.join("bad/c-#.png");
    let o = ashlar(&["render", scene, "--cameras", toml.to_str().unwrap(), "-o", bad.to_str().unwrap()], &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("cameras[1]") && text(&o).contains("fov_y"), "{}", text(&o));
    let o = ashlar(&["render", scene, "--frames", "3", "-o", dir.join("x/still.png").to_str().unwrap()], &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("run of #"), "{}", text(&o));
    let o = ashlar(&["render", scene, "--shard", "0/2", "-o", dir.join("x/still.png").to_str().unwrap()], &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(!dir.join("bad").exists() && !dir.join("x").exists(), "nothing written for bad input");
}

/// More shards than scenes: a shard with nothing to do still reports (an empty partial and
/// JUnit), so that the merge finds every shard.
#[test]
fn more_shards_than_scenes_still_merge() {
    let dir = out_dir().join("shards-idle");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (s, g) = (root().join("scenes"), root().join("tests/golden/suite"));
    let body = format!(
        "[[scenes]]\nname = \"shadows\"\nscene = \"{s}/shadows.toml\"\ngolden = \"{g}/shadows.png\"\n",
        s = s.display(),
        g = g.display()
    );
    let suite = dir.join("suite.toml");
    std::fs::write(&suite, body).unwrap();
    let out = dir.join("out");
    for i in 0..3 {
        let o = ashlar(&["harness", suite.to_str().unwrap(), "--out", out.to_str().unwrap(), "--shard", &format!("{i}/3")], &[])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "shard {i}: {}", text(&o));
        assert!(out.join(format!("shards/part-{i}-of-3.json")).exists(), "shard {i} reported");
        assert!(out.join(format!("shards/junit-part-{i}-of-3.xml")).exists(), "shard {i} wrote its JUnit");
    }
    let o = ashlar(&["merge", out.to_str().unwrap()], &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(junit_verdicts(&out), [("shadows".to_string(), "pass")]);
}
