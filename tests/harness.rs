//! The CI render harness, tested by running it: the shipped suite passes; wrong, missing
//! and broken entries fail without stopping the rest; reports are complete.

mod common;

use std::path::{Path, PathBuf};

use ashlar::render::SceneRenderer;
use ashlar::scene::Scene;
use ashlar_harness::report::write_report;
use ashlar_harness::run::{run_suite, RunOptions, Status};
use ashlar_harness::suite::Suite;
use common::{context, finish, four_verdicts_suite, out_dir};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_shipped_suite_passes_and_reports_in_every_format() {
    let ctx = context();
    let suite = Suite::load(&root().join("tests/suite.toml")).unwrap();
    let out = out_dir().join("harness-pass");
    let _ = std::fs::remove_dir_all(&out);
    let report = run_suite(&ctx, &suite, &out, RunOptions::default()).unwrap();
    for r in &report.results {
        println!("{}: {}", r.name, r.message);
    }
    assert!(report.success(), "{:?}", report.results.iter().map(|r| &r.message).collect::<Vec<_>>());
    assert_eq!(report.passed, 5);
    let files = write_report(&report, &out).unwrap();
    let html = std::fs::read_to_string(&files[0]).unwrap();
    assert_eq!(html.matches("data:image/png;base64,").count(), 15, "actual, golden, difference per scene, embedded");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&files[1]).unwrap()).unwrap();
    assert_eq!(json["passed"], 5);
    assert!(json["results"][0]["metrics"]["flip_mean"].as_f64().unwrap() < 0.01);
    let junit = std::fs::read_to_string(&files[2]).unwrap();
    assert!(junit.contains("tests=\"5\" failures=\"0\" errors=\"0\""), "{junit}");
    for name in ["showcase", "shadows", "visibility", "teaset", "curves"] {
        for f in ["actual.png", "golden.png", "difference.png"] {
            assert!(out.join(name).join(f).exists(), "{name}/{f}");
        }
    }
    finish(ctx);
}

fn write_suite(dir: &Path, body: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join("suite.toml");
    std::fs::write(&p, body).unwrap();
    p
}

#[test]
fn failures_are_reported_and_do_not_stop_the_others() {
    let dir = out_dir().join("harness-fail");
    let _ = std::fs::remove_dir_all(&dir);
    let suite = write_suite(&dir, &four_verdicts_suite());
    let ctx = context();
    let report = run_suite(&ctx, &Suite::load(&suite).unwrap(), &dir.join("report"), RunOptions::default()).unwrap();
    let status: Vec<Status> = report.results.iter().map(|r| r.status).collect();
    assert_eq!(status, [Status::Fail, Status::Fail, Status::Error, Status::Pass]);
    assert!(report.results[0].message.contains("FLIP mean"), "{}", report.results[0].message);
    assert!(report.results[1].message.contains("missing"), "{}", report.results[1].message);
    assert!(report.results[2].message.contains("nope.toml"), "{}", report.results[2].message);
    assert!(dir.join("report/wrong-golden/difference.png").exists());
    let junit = write_report(&report, &dir.join("report")).unwrap();
    let text = std::fs::read_to_string(&junit[2]).unwrap();
    assert!(text.contains("failures=\"2\"") && text.contains("errors=\"1\""), "{text}");
    finish(ctx);
}

#[test]
fn the_reference_rasterizer_agrees_with_the_device_on_a_suite_scene() {
    let dir = out_dir().join("harness-reference");
    let _ = std::fs::remove_dir_all(&dir);
    let suite = write_suite(
        &dir,
        &format!(
            "[[scenes]]\nname = \"teaset\"\nscene = \"{}/scenes/teaset.toml\"\ngolden = \"{}/tests/golden/suite/teaset.png\"\n",
            root().display(),
            root().display()
        ),
    );
    let ctx = context();
    let options = RunOptions { reference_raster: true, ..RunOptions::default() };
    let report = run_suite(&ctx, &Suite::load(&suite).unwrap(), &dir.join("report"), options).unwrap();
    let r = &report.results[0];
    assert_eq!(r.status, Status::Pass, "{}", r.message);
    let a = r.reference_raster.as_ref().expect("the comparison ran");
    assert!(a.triangles > 10_000 && a.covered > 100_000 && a.unexplained == 0, "{a}");
    assert!(a.match_fraction() > 0.9999, "{a}");
    let files = write_report(&report, &dir.join("report")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&files[1]).unwrap()).unwrap();
    assert_eq!(json["results"][0]["reference_raster"]["unexplained"], 0);
    finish(ctx);
}

#[test]
fn bad_suite_files_name_the_key() {
    let dir = out_dir().join("harness-bad");
    let p = write_suite(&dir, "[[scenes]]\nname = \"a\"\nscene = \"s.toml\"\ngoldn = \"g.png\"\n");
    let e = Suite::load(&p).unwrap_err().to_string();
    assert!(e.contains("scenes[0]") && e.contains("goldn"), "{e}");
    let p = write_suite(&dir, "[[scenes]]\nname = \"a b\"\nscene = \"s.toml\"\ngolden = \"g.png\"\n");
    assert!(Suite::load(&p).unwrap_err().to_string().contains("scenes[0].name"));
    let p = write_suite(&dir, "[thresholds]\npsnr = \"high\"\n[[scenes]]\nname = \"a\"\nscene = \"s\"\ngolden = \"g\"\n");
    assert!(Suite::load(&p).unwrap_err().to_string().contains("thresholds.psnr"));
}

#[test]
fn the_same_scene_rendered_twice_in_one_process_is_bit_identical() {
    let ctx = context();
    for file in ["showcase.toml", "shadows.toml", "visibility.json"] {
        let scene = Scene::load(&root().join("scenes").join(file)).unwrap();
        let a = SceneRenderer::new(&ctx, &scene).unwrap().render(&scene).unwrap().to_rgba8();
        let b = SceneRenderer::new(&ctx, &scene).unwrap().render(&scene).unwrap().to_rgba8();
        assert!(a == b, "{file}: two renders differ");
    }
    finish(ctx);
}

#[test]
fn a_sweep_measures_error_falling_as_quality_rises() {
    use ashlar_harness::sweep::{self, Reference};
    let mut desc = ashlar::scene::load::read_scene_file(&root().join("scenes/shadows.toml")).unwrap();
    desc.output.width = 96;
    desc.output.height = 60;
    desc.lights.iter_mut().for_each(|l| l.shadow_resolution = 256);
    let grid = vec![sweep::parse_axis("msaa=1,4").unwrap(), sweep::parse_axis("supersampling=1,2,4").unwrap()];
    let reference = Reference::Settings(vec![("supersampling".into(), "8".into()), ("msaa".into(), "4".into())]);
    let ctx = context();
    let points = sweep::run_sweep(&ctx, &desc, &root().join("scenes"), &grid, &reference, 2).unwrap();
    print!("{}", sweep::table(&points));
    assert_eq!(points.len(), 6);
    let flip = |label: &str| points.iter().find(|p| p.label() == label).unwrap().metrics.flip_mean;
    // More samples, nearer the 8x8-supersampled reference.
    assert!(flip("msaa=1 supersampling=4") < flip("msaa=1 supersampling=2"));
    assert!(flip("msaa=1 supersampling=2") < flip("msaa=1 supersampling=1"));
    assert!(flip("msaa=4 supersampling=1") < flip("msaa=1 supersampling=1"));
    assert!(points.iter().any(|p| p.ratio == 1.0) && points.iter().all(|p| p.ratio >= 1.0));
    let dir = out_dir().join("sweep");
    std::fs::create_dir_all(&dir).unwrap();
    sweep::plot(&points, "test sweep", &dir.join("sweep.png"), &dir.join("sweep.svg")).unwrap();
    assert_eq!(image::open(dir.join("sweep.png")).unwrap().width(), 900);
    assert!(std::fs::read_to_string(dir.join("sweep.svg")).unwrap().contains("mean FLIP error"));
    assert_eq!(sweep::csv(&points).lines().count(), 7);
    finish(ctx);
}
