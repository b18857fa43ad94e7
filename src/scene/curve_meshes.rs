//! `[[curves]]` at load: each checked; ribbons and tubes become meshes among the objects
//! (flattened for the scene's camera, ribbons turned to face it), lit by their material;
//! line curves and control polygons stay curves, which the rasterizer's line pass flattens
//! every frame for the camera of that frame.

use std::collections::HashMap;

use glam::DMat4;

use super::desc::SceneDesc;
use super::mesh::Mesh;
use super::validate::{Ctx, Object};
use super::{Camera, Integrator};
use crate::curves::shape::{dashes, ribbon, tube};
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
