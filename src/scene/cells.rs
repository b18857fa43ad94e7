//! Cells and portals: the rooms of a scene and the openings between them, for portal
//! culling (`render::portals` walks them each frame). What the user writes and its checks.
//!
//! A cell is a box (where the camera may stand) and the objects inside it; a portal is a
//! convex planar polygon joining two cells. The walls between cells must be opaque objects:
//! portal culling assumes that whatever one cell sees of another it sees through a portal.
//! Objects in no cell are drawn whenever the frustum passes them, as in a scene without cells.

use std::collections::HashMap;

use glam::DVec3;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellDesc {
    pub name: String,
    /// The box the cell fills (world space): the camera is in the cell when its eye is in it.
    pub min: [f64; 3],
    pub max: [f64; 3],
    /// The objects in the cell, by name (an object on a boundary, a wall, may be in two).
    #[serde(default)]
    pub objects: Vec<String>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PortalDesc {
    /// The two cells it joins, by name.
    pub cells: [String; 2],
    /// A convex planar polygon (world space), at least three points, in either winding.
    pub points: Vec<[f64; 3]>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub name: String,
    pub min: DVec3,
    pub max: DVec3,
    /// Indices into `Scene::objects`.
    pub objects: Vec<usize>,
}

impl Cell {
    pub fn contains(&self, p: DVec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    fn center(&self) -> DVec3 {
        (self.min + self.max) * 0.5
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Portal {
    pub cells: [usize; 2],
    pub points: Vec<DVec3>,
    /// The polygon's plane `normal . p = offset`, the normal pointing from `cells[0]` into
    /// `cells[1]`.
    pub normal: DVec3,
    pub offset: f64,
}

/// The checked cells and portals, and for each object the cells that hold it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Cells {
    pub cells: Vec<Cell>,
    pub portals: Vec<Portal>,
    /// Per object, the cells listing it (empty: in no cell, never left out by portals).
    pub of_object: Vec<Vec<usize>>,
    /// Per cell, the portals touching it.
    pub portals_of: Vec<Vec<usize>>,
}

impl Cells {
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// The cells whose box holds `p` (more than one on a shared face, in a doorway).
    pub fn containing(&self, p: DVec3) -> Vec<usize> {
        (0..self.cells.len()).filter(|&c| self.cells[c].contains(p)).collect()
    }
}

type Problem = (String, String);

/// Checks the cells and portals against the scene's object names. Errors are (key, problem).
pub fn check(cells: &[CellDesc], portals: &[PortalDesc], object_names: &[String]) -> Result<Cells, Problem> {
    if cells.is_empty() && !portals.is_empty() {
        return Err(("portals".into(), "portals join cells, and the scene has no [[cells]]".into()));
    }
    let mut by_object: HashMap<&str, usize> = HashMap::new();
    for (i, n) in object_names.iter().enumerate() {
        by_object.entry(n.as_str()).or_insert(i);
    }
    let mut index = HashMap::new();
    let mut out = Cells { of_object: vec![Vec::new(); object_names.len()], ..Cells::default() };
    for (i, c) in cells.iter().enumerate() {
        let key = |k: &str| format!("cells[{i}].{k}");
        if c.name.is_empty() {
            return Err((key("name"), "a cell needs a name (portals refer to it)".into()));
        }
        if index.insert(c.name.clone(), i).is_some() {
            return Err((key("name"), format!("{:?} names two cells", c.name)));
        }
        let (min, max) = (DVec3::from_array(c.min), DVec3::from_array(c.max));
        if !min.is_finite() || !max.is_finite() {
            return Err((key("min"), "the box's corners must be finite".into()));
        }
        if !min.cmplt(max).all() {
            return Err((key("max"), format!("{:?} is not above min {:?} on every axis", c.max, c.min)));
        }
        let mut objects = Vec::new();
        for (j, name) in c.objects.iter().enumerate() {
            let o =
                *by_object.get(name.as_str()).ok_or_else(|| (format!("cells[{i}].objects[{j}]"), format!("no object named {name:?}")))?;
            if !objects.contains(&o) {
                objects.push(o);
                out.of_object[o].push(i);
            }
        }
        out.cells.push(Cell { name: c.name.clone(), min, max, objects });
    }
    out.portals_of = vec![Vec::new(); out.cells.len()];
    for (i, p) in portals.iter().enumerate() {
        let key = |k: &str| format!("portals[{i}].{k}");
        let mut ends = [0; 2];
        for (k, name) in p.cells.iter().enumerate() {
            ends[k] = *index.get(name).ok_or_else(|| {
                let known: Vec<_> = cells.iter().take(8).map(|c| c.name.as_str()).collect();
                (
                    format!("portals[{i}].cells[{k}]"),
                    format!("no cell named {name:?} (cells: {}{})", known.join(", "), if cells.len() > 8 { ", ..." } else { "" }),
                )
            })?;
        }
        if ends[0] == ends[1] {
            return Err((key("cells"), format!("a portal joins two different cells, not {:?} to itself", p.cells[0])));
        }
        let points: Vec<DVec3> = p.points.iter().map(|q| DVec3::from_array(*q)).collect();
        if points.iter().any(|q| !q.is_finite()) {
            return Err((key("points"), "every point must be finite".into()));
        }
        let (normal, offset) = convex_plane(&points).map_err(|e| (key("points"), e))?;
        // Orient the plane from the first cell into the second; each cell's centre must lie
        // on its own side, or the walk could not tell which way the portal leads.
        let side = |c: usize| normal.dot(out.cells[c].center()) - offset;
        let (a, b) = (side(ends[0]), side(ends[1]));
        if a * b >= 0.0 {
            return Err((
                key("points"),
                format!("the portal's plane does not separate the centres of {:?} and {:?}", p.cells[0], p.cells[1]),
            ));
        }
        let (normal, offset) = if a < 0.0 { (normal, offset) } else { (-normal, -offset) };
        out.portals_of[ends[0]].push(i);
        out.portals_of[ends[1]].push(i);
        out.portals.push(Portal { cells: ends, points, normal, offset });
    }
    Ok(out)
}

/// The plane of a convex planar polygon, or what is wrong with it: fewer than three
/// points, repeated points, no area, points off the plane, or a turn the wrong way.
pub fn convex_plane(points: &[DVec3]) -> Result<(DVec3, f64), String> {
    let n = points.len();
    if n < 3 {
        return Err(format!("a portal polygon needs at least 3 points, not {n}"));
    }
    let center = points.iter().sum::<DVec3>() / n as f64;
    let size = points.iter().map(|p| p.distance(center)).fold(0.0, f64::max);
    // Newell's normal: the polygon's area vector, robust for any planar polygon.
    let mut area = DVec3::ZERO;
    for i in 0..n {
        let (p, q) = (points[i] - center, points[(i + 1) % n] - center);
        area += p.cross(q);
        if p.distance(q) <= 1e-9 * size {
            return Err(format!("points {i} and {} are the same point", (i + 1) % n));
        }
    }
    if area.length() <= 1e-9 * size * size {
        return Err("the polygon has no area (its points are collinear)".into());
    }
    let normal = area.normalize();
    let offset = normal.dot(center);
    for (i, p) in points.iter().enumerate() {
        let off = normal.dot(*p) - offset;
        if off.abs() > 1e-6 * size {
            return Err(format!("point {i} is {off:.3e} off the polygon's plane: a portal must be planar"));
        }
    }
    for i in 0..n {
        let (a, b, c) = (points[i], points[(i + 1) % n], points[(i + 2) % n]);
        if (b - a).cross(c - b).dot(normal) < -1e-9 * size * size {
            return Err(format!("the polygon turns the other way at point {}: a portal must be convex", (i + 1) % n));
        }
    }
    Ok((normal, offset))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(name: &str, x0: f64, objects: &[&str]) -> CellDesc {
        CellDesc {
            name: name.into(),
            min: [x0, 0.0, 0.0],
            max: [x0 + 4.0, 3.0, 4.0],
            objects: objects.iter().map(|s| s.to_string()).collect(),
        }
    }

    fn door(a: &str, b: &str) -> PortalDesc {
        PortalDesc { cells: [a.into(), b.into()], points: vec![[4.0, 0.0, 1.5], [4.0, 0.0, 2.5], [4.0, 2.0, 2.5], [4.0, 2.0, 1.5]] }
    }

    fn names() -> Vec<String> {
        vec!["chair".into(), "wall".into()]
    }

    #[test]
    fn portals_are_oriented_from_their_first_cell_and_objects_know_their_cells() {
        let c = check(&[cell("a", 0.0, &["chair", "wall"]), cell("b", 4.0, &["wall"])], &[door("b", "a")], &names()).unwrap();
        let p = &c.portals[0];
        assert_eq!(p.cells, [1, 0]);
        assert!(p.normal.dot(DVec3::new(2.0, 1.0, 2.0)) - p.offset > 0.0, "points into a, the second cell");
        assert_eq!(c.of_object, vec![vec![0], vec![0, 1]]);
        assert_eq!(c.containing(DVec3::new(4.0, 1.0, 2.0)), vec![0, 1], "on the shared face: both");
        assert_eq!(c.portals_of, vec![vec![0], vec![0]]);
    }

    #[test]
    fn bad_cells_and_portals_are_named() {
        let cells = [cell("a", 0.0, &[]), cell("b", 4.0, &[])];
        let err = |c: &[CellDesc], p: &[PortalDesc]| check(c, p, &names()).unwrap_err();
        assert_eq!(err(&cells, &[door("a", "kitchen")]).0, "portals[0].cells[1]");
        assert!(err(&cells, &[door("a", "kitchen")]).1.contains("no cell named \"kitchen\""));
        assert_eq!(err(&[cell("a", 0.0, &["sofa"])], &[]).0, "cells[0].objects[0]");
        assert_eq!(err(&[cell("a", 0.0, &[]), cell("a", 4.0, &[])], &[]).0, "cells[1].name");
        assert_eq!(err(&cells, &[door("a", "a")]).0, "portals[0].cells");
        assert_eq!(err(&[], &[door("a", "b")]).0, "portals");
        let mut flat = cell("a", 0.0, &[]);
        flat.max[1] = 0.0;
        assert_eq!(err(&[flat], &[]).0, "cells[0].max");
        let mut bent = door("a", "b");
        bent.points[2][0] = 4.3;
        assert!(err(&cells, &[bent]).1.contains("planar"));
        // A bow tie: planar, its area vector non-zero, but not convex.
        let mut bow = door("a", "b");
        bow.points = vec![[4.0, 0.0, 1.5], [4.0, 2.0, 2.5], [4.0, 0.0, 2.5], [4.0, 2.0, 1.5], [4.0, 1.0, 1.0]];
        assert!(err(&cells, &[bow]).1.contains("convex"));
        let mut line = door("a", "b");
        line.points = vec![[4.0, 0.0, 1.0], [4.0, 1.0, 1.0], [4.0, 2.0, 1.0]];
        assert!(err(&cells, &[line]).1.contains("collinear"));
        let mut two = door("a", "b");
        two.points.truncate(2);
        assert!(err(&cells, &[two]).1.contains("at least 3"));
        let mut nan = door("a", "b");
        nan.points[0][1] = f64::NAN;
        assert!(err(&cells, &[nan]).1.contains("finite"));
        // A portal whose plane does not lie between the cells it claims to join.
        let mut aside = door("a", "b");
        aside.points = vec![[1.0, 0.0, 4.0], [2.0, 0.0, 4.0], [2.0, 2.0, 4.0], [1.0, 2.0, 4.0]];
        assert!(err(&cells, &[aside]).1.contains("does not separate"));
    }

    #[test]
    fn convex_polygons_in_either_winding_pass() {
        let sq = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let (n, _) = convex_plane(&sq).unwrap();
        assert!((n - DVec3::Z).length() < 1e-12);
        let rev: Vec<_> = sq.iter().rev().copied().collect();
        assert!((convex_plane(&rev).unwrap().0 + DVec3::Z).length() < 1e-12);
        let far: Vec<_> = sq.iter().map(|p| *p + DVec3::splat(1e7)).collect();
        assert!(convex_plane(&far).is_ok(), "far from the origin");
    }
}
