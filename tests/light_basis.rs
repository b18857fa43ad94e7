//! Issue 9.6: a shadow-casting light pointing straight down must not warn about the
//! camera's up vector (a light's basis has no user-facing up). Its own test binary: it
//! installs a logger that records every warning, and a process has one logger.

mod common;

use std::sync::Mutex;

use ashlar::scene::*;
use common::*;

static WARNINGS: Mutex<Vec<String>> = Mutex::new(Vec::new());

struct Recorder;

impl log::Log for Recorder {
    fn enabled(&self, m: &log::Metadata<'_>) -> bool {
        m.level() <= log::Level::Warn
    }
    fn log(&self, r: &log::Record<'_>) {
        if r.level() <= log::Level::Warn {
            WARNINGS.lock().unwrap().push(r.args().to_string());
        }
    }
    fn flush(&self) {}
}

#[test]
fn lights_pointing_straight_down_build_their_basis_without_warnings() {
    log::set_logger(&Recorder).unwrap();
    log::set_max_level(log::LevelFilter::Warn);
    let down = [0.0, -1.0, 0.0];
    let desc = SceneDesc {
        output: OutputDesc { width: 64, height: 64, ..Default::default() },
        camera: CameraDesc { eye: [0.0, 2.0, 4.0], ..Default::default() },
        materials: [("m".to_string(), material(ShadingModel::Lambert, [0.8; 3]))].into(),
        lights: vec![
            LightDesc { direction: down, shadow: true, ..Default::default() },
            LightDesc { kind: LightKind::Spot, position: [0.0, 3.0, 0.0], direction: down, shadow: true, ..Default::default() },
        ],
        objects: vec![
            primitive(Primitive::Cube, "m", at([0.0, 0.5, 0.0], 0.5)),
            primitive(Primitive::Plane, "m", at([0.0, 0.0, 0.0], 6.0)),
        ],
        ..Default::default()
    };
    let img = ldr(render_desc(&desc).0);
    // The cube shadows the floor straight below it, which the camera sees in front of it.
    assert!(img.pixels().any(|p| p.0[0] < 20) && img.pixels().any(|p| p.0[0] > 150));
    let warnings = WARNINGS.lock().unwrap();
    let vulkan_or_up: Vec<_> = warnings.iter().filter(|w| w.contains("up") || w.starts_with("vulkan")).collect();
    assert!(vulkan_or_up.is_empty(), "{vulkan_or_up:?}");
}
