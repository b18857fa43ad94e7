//! `[[curves]]` at load: each checked; ribbons and tubes become meshes among the objects
//! (flattened for the scene's camera, ribbons turned to face it), lit by their material;
//! line curves and control polygons stay curves, which the rasterizer's line pass flattens
//! every frame for the camera of that frame.

use std::collections::HashMap;

use glam::{DMat4, DVec3};

use super::desc::SceneDesc;
use super::mesh::Mesh;
use super::validate::{Ctx, Object};
use super::{Camera, Integrator};
use crate::curves::shape::dashes;
use crate::curves::{Curve, CurveStyle};
use crate::error::Result;

pub(super) fn add(
    c: &Ctx,
    desc: &SceneDesc,
    camera: &Camera,
    materials: &HashMap<String, usize>,
    meshes: &mut Vec<Mesh>,
    objects: &mut Vec<Object>,
) -> Result<Vec<Curve>> {
    let map = camera.pixel_map(desc.output.width.max(1), desc.output.height.max(1));
    let mut curves = Vec::new();
    for (i, d) in desc.curves.iter().enumerate() {
        let key = |k: &str| format!("curves[{i}].{k}");
        let name = d.name.clone().unwrap_or_else(|| format!("curves[{i}]"));
        let curve = d.check(name.clone()).map_err(|(k, p)| c.err(key(&k), p))?;
        let drawn_as_lines = curve.style == CurveStyle::Line || curve.control.is_some();
        if drawn_as_lines && desc.render.integrator != Integrator::Raster {
            return Err(c.err(
                key(if curve.style == CurveStyle::Line { "style" } else { "show_control" }),
                format!("lines are drawn by the rasterizer only, not {:?}: draw the curve as a ribbon or tube", desc.render.integrator),
            ));
        }
        if curve.style != CurveStyle::Line {
            let m = d.material.as_deref().unwrap_or_default();
            let material = *materials.get(m).ok_or_else(|| c.err(key("material"), format!("no material named {m:?}")))?;
            let points = curve.polyline(&map);
            let pieces = match curve.dash {
                Some([on, off]) => dashes(&points, on, off, &|a, b| a.distance(b)),
                None => vec![points],
            };
            let mut mesh = Mesh::default();
            for piece in pieces.iter().filter(|p| p.len() >= 2) {
                let part = if curve.style == CurveStyle::Ribbon {
                    ribbon(piece, curve.width, camera.eye)
                } else {
                    tube(piece, curve.width, curve.sides)
                };
                append(&mut mesh, part);
            }
            mesh.check().map_err(|p| c.err(key("points"), format!("the curve has no length to draw ({p})")))?;
            meshes.push(mesh);
            objects.push(Object { name, mesh: meshes.len() - 1, material, transforms: vec![DMat4::IDENTITY] });
        }
        curves.push(curve);
    }
    Ok(curves)
}

fn append(to: &mut Mesh, m: Mesh) {
    let base = to.positions.len() as u32;
    to.positions.extend(m.positions);
    to.normals.extend(m.normals);
    to.uvs.extend(m.uvs);
    to.indices.extend(m.indices.into_iter().map(|i| i + base));
}

/// A unit vector perpendicular to `d`.
fn perpendicular(d: DVec3) -> DVec3 {
    let other = if d.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    d.cross(other).normalize()
}

/// A strip `width` wide along the polyline, turned to face `eye` at every point (side =
/// direction x view); where the curve points at the eye, any side perpendicular to it.
pub fn ribbon(points: &[(DVec3, DVec3)], width: f64, eye: DVec3) -> Mesh {
    let mut m = Mesh::default();
    let half = width / 2.0;
    let mut last_side = None;
    for (i, (p, d)) in points.iter().enumerate() {
        let view = (eye - *p).normalize_or_zero();
        let side = d.cross(view).try_normalize().or(last_side).unwrap_or_else(|| perpendicular(*d));
        last_side = Some(side);
        let normal = side.cross(*d).try_normalize().unwrap_or(view);
        let v = i as f32 / (points.len() - 1).max(1) as f32;
        for (s, u) in [(-1.0, 0.0), (1.0, 1.0)] {
            m.positions.push((*p + side * (half * s)).as_vec3().to_array());
            m.normals.push(normal.as_vec3().to_array());
            m.uvs.push([u, v]);
        }
    }
    for i in 0..points.len().saturating_sub(1) as u32 {
        let (a, b, c, d) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
        // Counter-clockwise seen from the side the normal faces (side x direction).
        m.indices.extend([a, b, c, b, d, c]);
    }
    m
}

/// A tube of diameter `width` with `sides` around, its rings carried along the polyline by
/// parallel transport (the rotation-minimizing frame), so it does not twist; open ends.
pub fn tube(points: &[(DVec3, DVec3)], width: f64, sides: u32) -> Mesh {
    let mut m = Mesh::default();
    let r = width / 2.0;
    let mut normal = points.first().map_or(DVec3::Y, |(_, d)| perpendicular(*d));
    let mut prev_d = points.first().map_or(DVec3::X, |(_, d)| *d);
    for (i, (p, d)) in points.iter().enumerate() {
        // Carry the frame: remove the part of the normal along the new direction.
        if d.dot(prev_d) < 1.0 - 1e-12 {
            normal = (normal - *d * normal.dot(*d)).try_normalize().unwrap_or_else(|| perpendicular(*d));
        }
        prev_d = *d;
        let binormal = d.cross(normal).normalize_or_zero();
        for k in 0..=sides {
            let a = k as f64 / sides as f64 * std::f64::consts::TAU;
            let n = normal * a.cos() + binormal * a.sin();
            m.positions.push((*p + n * r).as_vec3().to_array());
            m.normals.push(n.try_normalize().unwrap_or(DVec3::Y).as_vec3().to_array());
            m.uvs.push([k as f32 / sides as f32, i as f32 / (points.len() - 1).max(1) as f32]);
        }
    }
    let row = sides + 1;
    for i in 0..points.len().saturating_sub(1) as u32 {
        for k in 0..sides {
            let a = i * row + k;
            m.indices.extend([a, a + 1, a + row, a + 1, a + row + 1, a + row]);
        }
    }
    m
}
