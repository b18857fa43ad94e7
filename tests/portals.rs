//! Portal culling: the picture with it equals the picture without it, pixel for pixel, from
//! cameras all over a generated building (in rooms, in doorways, down a chain of doors),
//! while it leaves out most of what the frustum alone would draw.

mod common;

use std::path::Path;

use ashlar::demo::building::{self, BuildingOptions};
use ashlar::render::SceneRenderer;
use ashlar::scene::*;
use common::*;

fn options() -> BuildingOptions {
    BuildingOptions { rooms: [6, 6], objects_per_room: 10, width: 160, height: 120, ..BuildingOptions::default() }
}

#[test]
fn portal_culling_changes_no_pixel_from_anywhere_in_the_building() {
    let o = options();
    let desc = building::building(&o);
    assert!(desc.cells.len() == 36 && desc.portals.len() >= 35, "{} cells, {} portals", desc.cells.len(), desc.portals.len());
    let mut on = Scene::from_desc(&desc, Path::new("."), "building").unwrap();
    let mut off = on.clone();
    off.render.portal_culling = false;
    let ctx = context();
    let (mut r_on, mut r_off) = (SceneRenderer::new(&ctx, &on).unwrap(), SceneRenderer::new(&ctx, &off).unwrap());
    let cameras = building::cameras(&o, &desc, 24, 7);
    let (mut left_out, mut culled, mut drawn) = (0, 0, 0);
    for (k, cam) in cameras.iter().enumerate() {
        on.set_camera(cam).unwrap();
        off.set_camera(cam).unwrap();
        let a = ldr(r_on.render(&on).unwrap());
        let b = ldr(r_off.render(&off).unwrap());
        let s = r_on.stats();
        let p = s.portals.clone().expect("portal statistics");
        assert!(p.warning.is_none(), "camera {k}: {p}");
        assert!(r_off.stats().portals.is_none(), "off: no walk");
        let differ = a.pixels().zip(b.pixels()).filter(|(x, y)| x != y).count();
        if differ > 0 {
            a.save(out_dir().join(format!("portals-{k}-on.png"))).ok();
            b.save(out_dir().join(format!("portals-{k}-off.png"))).ok();
        }
        assert_eq!(differ, 0, "camera {k} ({cam:?}): {differ} pixels differ; {p}");
        assert_eq!(s.instances_drawn + p.instances_left_out, r_off.stats().instances_drawn, "camera {k}: every instance accounted for");
        left_out += p.instances_left_out;
        culled += s.instances_culled;
        drawn += s.instances_drawn;
        if k == 0 {
            // The corridor: a chain through every room of its row.
            assert!(p.cells_visited >= o.rooms[0], "down the corridor: {p}");
        }
        if k > 24 {
            // In a doorway: in both rooms at once.
            assert_eq!(p.camera_cells.len(), 2, "camera {k} in a doorway: {p}");
        }
    }
    println!("{} cameras: drawn {drawn}, left out by portals {left_out}, by the frustum {culled}", cameras.len());
    assert!(left_out > 2 * drawn, "portals leave out most of what the frustum passes: {left_out} vs {drawn} drawn");
    drop((r_on, r_off));
    finish(ctx);
}

#[test]
fn a_camera_outside_every_cell_draws_everything_and_says_so() {
    let o = options();
    let mut desc = building::building(&o);
    desc.camera = CameraDesc { eye: [-5.0, 8.0, -5.0], target: [12.0, 0.0, 12.0], ..CameraDesc::default() };
    let scene = Scene::from_desc(&desc, Path::new("."), "building").unwrap();
    let mut off = scene.clone();
    off.render.portal_culling = false;
    let ctx = context();
    let mut r = SceneRenderer::new(&ctx, &scene).unwrap();
    let a = ldr(r.render(&scene).unwrap());
    let p = r.stats().portals.clone().unwrap();
    assert!(p.warning.as_deref().is_some_and(|w| w.contains("in no cell")), "{p}");
    assert_eq!(p.instances_left_out, 0);
    assert!(r.stats().to_string().contains("warning: the camera"), "--stats shows it");
    let mut r2 = SceneRenderer::new(&ctx, &off).unwrap();
    assert_eq!(a, ldr(r2.render(&off).unwrap()));
    drop((r, r2));
    finish(ctx);
}

#[test]
fn bad_cells_and_portals_name_the_key_in_a_scene_file() {
    let text = r#"
        [materials.m]
        [[objects]]
        name = "box"
        mesh = { primitive = "cube" }
        material = "m"
        [[cells]]
        name = "a"
        min = [0, 0, 0]
        max = [4, 3, 4]
        objects = ["box"]
        [[cells]]
        name = "b"
        min = [4, 0, 0]
        max = [8, 3, 4]
        [[portals]]
        cells = ["a", "c"]
        points = [[4, 0, 1], [4, 0, 2], [4, 2, 2], [4, 2, 1]]
    "#;
    let dir = out_dir();
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad-portal.toml");
    std::fs::write(&path, text).unwrap();
    let e = Scene::load(&path).unwrap_err().to_string();
    assert!(e.contains("portals[0].cells[1]") && e.contains("no cell named \"c\"") && e.contains("bad-portal.toml"), "{e}");
    std::fs::write(&path, text.replace("\"c\"", "\"b\"").replace("[4, 2, 1]]", "[4.5, 2, 1]]")).unwrap();
    let e = Scene::load(&path).unwrap_err().to_string();
    assert!(e.contains("portals[0].points") && e.contains("planar"), "{e}");
    std::fs::write(&path, text.replace("\"c\"", "\"b\"").replace("objects = [\"box\"]", "objects = [\"bx\"]")).unwrap();
    let e = Scene::load(&path).unwrap_err().to_string();
    assert!(e.contains("cells[0].objects[0]") && e.contains("no object named \"bx\""), "{e}");
    std::fs::write(&path, text.replace("\"c\"", "\"b\"")).unwrap();
    let scene = Scene::load(&path).unwrap();
    assert_eq!((scene.cells.cells.len(), scene.cells.portals.len()), (2, 1));
}
