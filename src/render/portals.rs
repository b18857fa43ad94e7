//! Portal culling, pure (no GPU calls): from the camera's cell, walk through every portal it
//! can see, each time clipping the portal polygon to the current frustum (Sutherland-Hodgman,
//! `reference::clip`) and narrowing the frustum's sides to the planes through the eye and the
//! clipped polygon's edges. A cell's objects are drawn when they pass a frustum the cell was
//! reached with. Conservative by construction: anything seen through a chain of portals lies
//! in the frustum narrowed by that chain, so leaving out the rest changes no pixel (walls
//! opaque, the camera farther than its near distance from every wall).

use glam::{DMat4, DVec3, DVec4};

use super::frustum::Frustum;
use crate::reference::clip::{sutherland_hodgman, ClipVertex};
use crate::scene::{Camera, Cells, Projection};

/// Portal traversals one frame may make before the walk gives up and draws every cell: a
/// building whose doors line up in loops could otherwise take exponential time.
pub const MAX_TRAVERSALS: usize = 50_000;

/// What the last frame's walk did (`--stats`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PortalStats {
    /// The cells the eye is in (two on a shared face).
    pub camera_cells: Vec<String>,
    pub cells: usize,
    pub cells_visited: usize,
    /// Portals clipped against a frustum, and those some of which was left.
    pub portals_tested: usize,
    pub portals_passed: usize,
    /// Instances the frustum passed and the portals left out.
    pub instances_left_out: usize,
    /// Why portal culling drew everything this frame, when it did.
    pub warning: Option<String>,
}

impl std::fmt::Display for PortalStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let at = if self.camera_cells.is_empty() { "no cell".to_string() } else { self.camera_cells.join(" and ") };
        write!(
            f,
            "portal culling: camera in {at}; {} of {} cells visited, {} of {} portals tested passed; {} instances left out by portals",
            self.cells_visited, self.cells, self.portals_passed, self.portals_tested, self.instances_left_out
        )?;
        if let Some(w) = &self.warning {
            write!(f, "\nwarning: {w}")?;
        }
        Ok(())
    }
}

/// Which cells the camera may see, and through which frusta.
#[derive(Debug, Clone)]
pub struct Visibility {
    /// Per cell, the narrowed frusta it was reached with (empty: not seen); `None` when the
    /// walk gave up and every cell is drawn.
    frusta: Option<Vec<Vec<Frustum>>>,
    pub stats: PortalStats,
}

impl Visibility {
    /// Whether an instance of `object`, its bounding sphere in view space, may be seen.
    pub fn sees(&self, cells: &Cells, object: usize, center: DVec3, radius: f64) -> bool {
        let Some(frusta) = &self.frusta else { return true };
        let of = &cells.of_object[object];
        of.is_empty() || of.iter().any(|&c| frusta[c].iter().any(|f| f.sees(center, radius)))
    }
}

struct Walk<'a> {
    cells: &'a Cells,
    camera: &'a Camera,
    /// The camera's view of camera-relative points.
    view: DMat4,
    frusta: Vec<Vec<Frustum>>,
    path: Vec<usize>,
    stats: PortalStats,
}

/// Walks the portals from the camera's cell. `frustum`: the camera's, in view space.
pub fn walk(cells: &Cells, camera: &Camera, frustum: &Frustum) -> Visibility {
    let mut stats = PortalStats { cells: cells.cells.len(), ..PortalStats::default() };
    let roots = cells.containing(camera.eye);
    stats.camera_cells = roots.iter().map(|&c| cells.cells[c].name.clone()).collect();
    if roots.is_empty() {
        let e = camera.eye;
        stats.warning = Some(format!(
            "the camera (eye at {:.3}, {:.3}, {:.3}) is in no cell: portal culling is off, drawing every cell",
            e.x, e.y, e.z
        ));
        return Visibility { frusta: None, stats };
    }
    let mut w = Walk { cells, camera, view: camera.view_relative(), frusta: vec![Vec::new(); cells.cells.len()], path: Vec::new(), stats };
    for &r in &roots {
        w.visit(r, frustum.clone());
    }
    let mut stats = w.stats;
    if stats.portals_tested > MAX_TRAVERSALS {
        stats.warning = Some(format!("the walk passed {MAX_TRAVERSALS} portal traversals: drawing every cell"));
        return Visibility { frusta: None, stats };
    }
    stats.cells_visited = w.frusta.iter().filter(|f| !f.is_empty()).count();
    Visibility { frusta: Some(w.frusta), stats }
}

impl Walk<'_> {
    fn visit(&mut self, cell: usize, frustum: Frustum) {
        if self.stats.portals_tested > MAX_TRAVERSALS {
            return;
        }
        self.path.push(cell);
        for &pi in &self.cells.portals_of[cell] {
            let portal = &self.cells.portals[pi];
            let (next, sign) = if portal.cells[0] == cell { (portal.cells[1], 1.0) } else { (portal.cells[0], -1.0) };
            if self.path.contains(&next) {
                continue;
            }
            self.stats.portals_tested += 1;
            if let Some(narrowed) = through(self.camera, &self.view, &frustum, &portal.points, portal.normal * sign) {
                self.stats.portals_passed += 1;
                self.visit(next, narrowed);
            }
        }
        self.path.pop();
        self.frusta[cell].push(frustum);
    }
}

/// The frustum narrowed to what passes through a portal (world-space `points`, `normal`
/// pointing the way the walk goes), or `None` when nothing does.
fn through(camera: &Camera, view: &DMat4, frustum: &Frustum, points: &[DVec3], normal: DVec3) -> Option<Frustum> {
    // Camera-relative before view space: exact enough for buildings far from the origin.
    let rel: Vec<DVec3> = points.iter().map(|p| *p - camera.eye).collect();
    let n = view.transform_vector3(normal);
    let poly: Vec<DVec3> = rel.iter().map(|p| view.transform_point3(*p)).collect();
    let ortho = camera.projection == Projection::Orthographic;
    if ortho {
        // Rays run along -z: they cross from this side to the next only if n . -z > 0.
        if -n.z <= 1e-12 {
            return None;
        }
    } else {
        // The eye's distance from the portal's plane, positive on the side the walk leaves
        // (the eye is the origin and the normal points the way the walk goes).
        let h = n.dot(poly[0]);
        if h < -camera.near {
            // The eye is beyond the portal's plane: no ray from it crosses it this way.
            return None;
        }
        if h <= camera.near && inside_prism(&poly, n, camera.near) {
            // The eye stands in the doorway: the portal is seen edge-on, and all the frustum
            // sees on the far side comes through it. Pass it on unnarrowed.
            return Some(frustum.clone());
        }
        if h < 0.0 {
            return None;
        }
    }
    let mut planes: Vec<DVec4> = frustum.sides().iter().map(|(n, d)| n.extend(*d)).collect();
    if !ortho {
        // Keep what is in front of the eye.
        planes.push(DVec4::new(0.0, 0.0, -1.0, -1e-6 * camera.near));
    }
    let input: Vec<ClipVertex> = poly.iter().map(|p| ClipVertex { position: p.extend(1.0), attribute: DVec3::ZERO }).collect();
    let clipped: Vec<DVec3> = sutherland_hodgman(&input, &planes).iter().map(|v| v.position.truncate()).collect();
    if clipped.len() < 3 {
        return None;
    }
    let centroid = clipped.iter().sum::<DVec3>() / clipped.len() as f64;
    let mut sides = Vec::new();
    for i in 0..clipped.len() {
        let (a, b) = (clipped[i], clipped[(i + 1) % clipped.len()]);
        let (mut n, d) = if ortho {
            let n = (b - a).cross(DVec3::Z);
            (n, -n.dot(a))
        } else {
            (a.cross(b), 0.0)
        };
        let len = n.length();
        // A cut edge in line with the eye (or a sliver) bounds nothing: leaving it out only
        // widens the frustum.
        if !(len > 1e-12 * a.length().max(b.length()).max(1e-300).powi(2)) {
            continue;
        }
        n /= len;
        let mut d = d / len;
        if n.dot(centroid) + d < 0.0 {
            n = -n;
            d = -d;
        }
        sides.push((n, d));
    }
    if sides.len() < 3 {
        // The clipped polygon has no area seen from the eye: nothing passes.
        return None;
    }
    Some(frustum.with_sides(sides))
}

/// Whether the eye (the origin) projects onto the polygon's plane within `margin` of it.
fn inside_prism(poly: &[DVec3], normal: DVec3, margin: f64) -> bool {
    let centroid = poly.iter().sum::<DVec3>() / poly.len() as f64;
    (0..poly.len()).all(|i| {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let mut inward = normal.cross(b - a).normalize_or_zero();
        if inward.dot(centroid - a) < 0.0 {
            inward = -inward;
        }
        inward.dot(-a) >= -margin
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::cells::{check, CellDesc, PortalDesc};
    use crate::scene::CameraDesc;

    /// Three rooms in a row along +x, 4 wide, doors 1 wide in the middle of each wall.
    fn row(doors_at: [f64; 2]) -> Cells {
        let cell = |i: usize| CellDesc {
            name: format!("r{i}"),
            min: [4.0 * i as f64, 0.0, 0.0],
            max: [4.0 * (i + 1) as f64, 3.0, 4.0],
            objects: vec![format!("o{i}")],
        };
        let door = |i: usize, z: f64| PortalDesc {
            cells: [format!("r{i}"), format!("r{}", i + 1)],
            points: vec![
                [4.0 * (i + 1) as f64, 0.0, z - 0.5],
                [4.0 * (i + 1) as f64, 0.0, z + 0.5],
                [4.0 * (i + 1) as f64, 2.0, z + 0.5],
                [4.0 * (i + 1) as f64, 2.0, z - 0.5],
            ],
        };
        check(&[cell(0), cell(1), cell(2)], &[door(0, doors_at[0]), door(1, doors_at[1])], &["o0".into(), "o1".into(), "o2".into()])
            .unwrap()
    }

    fn camera(eye: [f64; 3], target: [f64; 3]) -> Camera {
        Camera::from_desc(&CameraDesc { eye, target, near: 0.05, ..CameraDesc::default() }).unwrap()
    }

    fn seen(cells: &Cells, cam: &Camera, p: [f64; 3]) -> bool {
        let f = Frustum::new(cam, 1.0);
        let v = walk(cells, cam, &f);
        let o = (p[0] / 4.0) as usize;
        let c = cam.view_relative().transform_point3(DVec3::from_array(p) - cam.eye);
        f.sees(c, 0.01) && v.sees(cells, o, c, 0.01)
    }

    #[test]
    fn a_chain_of_doors_shows_what_lies_along_it_and_nothing_beside() {
        let cells = row([2.0, 2.0]);
        let cam = camera([1.0, 1.0, 2.0], [12.0, 1.0, 2.0]);
        assert!(seen(&cells, &cam, [10.0, 1.0, 2.0]), "through both doors");
        assert!(!seen(&cells, &cam, [10.0, 1.0, 3.8]), "beside the far door's view");
        let v = walk(&cells, &cam, &Frustum::new(&cam, 1.0));
        assert_eq!((v.stats.cells_visited, v.stats.portals_passed), (3, 2));
        // Offset doors: the line of sight through both is blocked from here.
        let cells = row([1.0, 3.5]);
        let cam = camera([0.5, 1.0, 0.5], [12.0, 1.0, 0.6]);
        let v = walk(&cells, &cam, &Frustum::new(&cam, 1.0));
        assert_eq!(v.stats.cells_visited, 2, "{:?}", v.stats);
    }

    #[test]
    fn looking_away_from_a_door_or_from_beyond_its_plane_sees_nothing_through_it() {
        let cells = row([2.0, 2.0]);
        let cam = camera([2.0, 1.0, 2.0], [-5.0, 1.0, 2.0]);
        let v = walk(&cells, &cam, &Frustum::new(&cam, 1.0));
        assert_eq!((v.stats.cells_visited, v.stats.portals_passed), (1, 0));
        assert!(!v.sees(&cells, 1, DVec3::new(0.0, 0.0, -5.0), 1.0));
    }

    #[test]
    fn in_a_doorway_both_rooms_are_seen_whole() {
        let cells = row([2.0, 2.0]);
        // On the plane of the first door, looking along it (the door seen edge-on).
        let cam = camera([4.0, 1.0, 2.0], [4.0, 1.0, -10.0]);
        let v = walk(&cells, &cam, &Frustum::new(&cam, 1.0));
        assert_eq!(v.stats.camera_cells, vec!["r0", "r1"]);
        assert!(seen(&cells, &cam, [3.5, 1.0, 0.2]) && seen(&cells, &cam, [4.5, 1.0, 0.2]));
        // Just behind the plane, within the near distance, looking sideways: still both.
        let cam = camera([3.98, 1.0, 2.0], [3.98, 1.0, -10.0]);
        assert!(seen(&cells, &cam, [4.5, 1.0, 0.2]));
    }

    #[test]
    fn a_camera_in_no_cell_draws_everything_with_a_warning() {
        let cells = row([2.0, 2.0]);
        let cam = camera([-3.0, 1.0, 2.0], [12.0, 1.0, 2.0]);
        let v = walk(&cells, &cam, &Frustum::new(&cam, 1.0));
        assert!(v.stats.warning.as_deref().unwrap().contains("in no cell"));
        assert!(v.sees(&cells, 2, DVec3::new(0.0, 0.0, -10.0), 0.1));
    }

    #[test]
    fn far_from_the_origin_the_walk_is_the_same() {
        let shift = 1e7;
        let moved = |mut c: Cells| {
            for cell in &mut c.cells {
                cell.min.x += shift;
                cell.max.x += shift;
            }
            for p in &mut c.portals {
                p.points.iter_mut().for_each(|q| q.x += shift);
                p.offset += p.normal.x * shift;
            }
            c
        };
        let cells = moved(row([2.0, 2.0]));
        let cam = camera([1.0 + shift, 1.0, 2.0], [12.0 + shift, 1.0, 2.0]);
        let v = walk(&cells, &cam, &Frustum::new(&cam, 1.0));
        assert_eq!((v.stats.cells_visited, v.stats.portals_passed), (3, 2));
        assert!(seen(&row([2.0, 2.0]), &camera([1.0, 1.0, 2.0], [12.0, 1.0, 2.0]), [10.0, 1.0, 2.0]));
    }
}
