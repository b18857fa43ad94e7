//! The opaque surfaces of a scene rasterized twice, by the device and by `reference` (the
//! CPU's plain-Rust rasterizer), from the same clip-space numbers, and compared pixel for
//! pixel: which triangle is in front (coverage and the depth test) and the depth it has
//! there. Flat and unlit parts, and lit ones too: coverage and depth do not depend on the
//! shading model. `ashlar harness --reference-raster` runs it for every scene.
//!
//! The device draws the triangles with the depth test on (reverse-Z, one sample a pixel);
//! each vertex carries its triangle's id (flat) and its clip z and w, so the fragment's colour
//! is the id and z/w as the rasterizer interpolated them (two perspective-correct attributes whose
//! quotient is the screen-linear depth): the depth is compared as interpolated, not read from
//! the depth buffer. Every pixel that differs is explained or counted as not: a tie (the
//! pixel centre within 1/64 px of an edge of either triangle, where snapping to 8 sub-pixel
//! bits or f32 rounding may go either way), or two surfaces at the same depth there.

use glam::{DMat4, DVec2, DVec3, DVec4, Mat4, Vec4};
use serde::{Deserialize, Serialize};

use ashlar::error::Result;
use ashlar::gpu::shader;
use ashlar::gpu::{ColorFormat, Context, CullMode, DepthTest};
use ashlar::reference::clip::{sutherland_hodgman, ClipVertex, VIEW_VOLUME};
use ashlar::reference::triangle::{Cull, DepthCompare, Target};
use ashlar::render::passes::colored_mesh::{MeshDraw, MeshDrawDesc, Vertex};
use ashlar::render::{Pass, Renderer, TargetDesc};
use ashlar::scene::{DepthMapping, Projection, Scene};

/// How the two rasterizations agree.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Agreement {
    pub width: u32,
    pub height: u32,
    pub triangles: usize,
    /// Objects compared, and those left out (transparent, displaced or wireframe) with the
    /// reason.
    pub objects: usize,
    pub left_out: Vec<String>,
    /// Pixels either covers, and of those the pixels where both name the same triangle.
    pub covered: usize,
    pub matching: usize,
    /// Differing pixels within 1/64 px of an edge, and where both triangles cover the pixel
    /// at depths within 1e-6 of each other (the depth test's tie).
    pub edge_ties: usize,
    pub depth_ties: usize,
    /// The farthest an edge tie's pixel centre is from the nearer triangle's edge, in pixels.
    pub max_tie_distance_px: f64,
    /// Differing pixels neither explains (each listed, at most 20, as x, y, device id, reference id).
    pub unexplained: usize,
    pub unexplained_pixels: Vec<(u32, u32, u32, u32)>,
    /// The largest |device depth - reference depth| where both name the same triangle.
    pub max_depth_difference: f64,
}

impl Agreement {
    pub fn match_fraction(&self) -> f64 {
        if self.covered == 0 {
            1.0
        } else {
            self.matching as f64 / self.covered as f64
        }
    }
}

impl std::fmt::Display for Agreement {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "reference raster: {} triangles of {} objects, {} of {} covered pixels match ({:.4}%), {} edge ties (within {:.1e} px), {} depth ties, {} unexplained; depth within {:.2e}",
            self.triangles,
            self.objects,
            self.matching,
            self.covered,
            100.0 * self.match_fraction(),
            self.edge_ties,
            self.max_tie_distance_px,
            self.depth_ties,
            self.unexplained,
            self.max_depth_difference
        )?;
        if !self.left_out.is_empty() {
            write!(f, "; left out: {}", self.left_out.join(", "))?;
        }
        Ok(())
    }
}

struct Draws(Vec<MeshDraw>);

impl Pass for Draws {
    fn name(&self) -> &str {
        "reference comparison"
    }
    fn record(&self, dev: &ashlar::ash::Device, cmd: ashlar::ash::vk::CommandBuffer) -> Result<()> {
        self.0.iter().for_each(|d| d.record(dev, cmd));
        Ok(())
    }
}

/// A triangle as both rasterizers get it: three (a, b, c) that the matrix `to_clip` makes
/// clip coordinates of, and whether its back face is culled.
struct Tri {
    p: [[f32; 3]; 3],
    cull: bool,
}

/// Compares the device with the reference on `scene`'s opaque objects (billboards,
/// particles and line curves are not triangles of objects and are not drawn), at the scene's
/// output size, one sample a pixel.
pub fn compare(ctx: &Context, scene: &Scene) -> Result<Agreement> {
    let (w, h) = (scene.output.width, scene.output.height);
    let cam = &scene.camera;
    let proj = cam.projection_matrix(w as f64 / h as f64).as_dmat4();
    let reverse = cam.depth == DepthMapping::ReverseZ;
    let ortho = cam.projection == Projection::Orthographic;
    // Three numbers a vertex and an exact matrix to clip space. Perspective: (x, y, w), z
    // being linear in w (z = k w + b; conventional depth turned into reverse-Z by z' = w - z,
    // so that one depth test serves). Orthographic: (x, y, z), w = 1.
    let (k, b) = if reverse { (-proj.z_axis.z, proj.w_axis.z) } else { (1.0 + proj.z_axis.z, -proj.w_axis.z) };
    let (k, b) = (k as f32, b as f32);
    let to_clip =
        if ortho { Mat4::IDENTITY } else { Mat4::from_cols(Vec4::X, Vec4::Y, Vec4::new(0.0, 0.0, k, 1.0), Vec4::new(0.0, 0.0, b, 0.0)) };
    let view = cam.view_relative();
    let mut out = Agreement { width: w, height: h, ..Agreement::default() };
    let mut tris = Vec::new();
    for o in &scene.objects {
        let m = &scene.materials[o.material];
        let d = &m.desc;
        let why: Option<String> = if m.transparent() {
            Some("transparent".into())
        } else if d.displacement_map.is_some() {
            Some("displaced".into())
        } else if d.wireframe {
            Some("wireframe".into())
        } else {
            None
        };
        if let Some(why) = why {
            out.left_out.push(format!("{} ({why})", o.name));
            continue;
        }
        out.objects += 1;
        let mesh = &scene.meshes[o.mesh];
        for t in &o.transforms {
            let mirrored = ashlar::render::frame::mirrors(t);
            let model: DMat4 = proj * view * DMat4::from_translation(-cam.eye) * *t;
            for f in mesh.indices.chunks_exact(3) {
                let mut p = [0, 1, 2].map(|i| {
                    let c = model * DVec3::from_array(mesh.positions[f[i] as usize].map(|x| x as f64)).extend(1.0);
                    let z = if reverse { c.z } else { c.w - c.z };
                    if ortho {
                        [c.x as f32, c.y as f32, z as f32]
                    } else {
                        [c.x as f32, c.y as f32, c.w as f32]
                    }
                });
                if mirrored {
                    p.swap(1, 2);
                }
                tris.push(Tri { p, cull: !d.double_sided });
            }
        }
    }
    out.triangles = tris.len();
    // Culled triangles first, then double-sided ones: the same order for both.
    tris.sort_by_key(|t| !t.cull);
    let clip = |p: [f32; 3]| -> DVec4 {
        if ortho {
            DVec4::new(p[0] as f64, p[1] as f64, p[2] as f64, 1.0)
        } else {
            // z = k w + b in f32, as the device computes it from the same numbers.
            DVec4::new(p[0] as f64, p[1] as f64, (k * p[2] + b) as f64, p[2] as f64)
        }
    };

    // The reference.
    let mut reference = Target::new(w, h, 1, DepthCompare::Greater);
    for (i, t) in tris.iter().enumerate() {
        let v = t.p.map(|p| ClipVertex { position: clip(p), attribute: DVec3::ZERO });
        reference.draw(v, i as u32 + 1, if t.cull { Cull::Back } else { Cull::None });
    }

    // The device: ids and z, w in a float target.
    let desc = TargetDesc::new(w, h).format(ColorFormat::Rgba32F).samples(1);
    let mut r = Renderer::new(ctx, desc)?;
    r.clear = [0.0; 4];
    let mut draws = Vec::new();
    for cull in [true, false] {
        let vertices: Vec<Vertex> = tris
            .iter()
            .enumerate()
            .filter(|(_, t)| t.cull == cull)
            .flat_map(|(i, t)| {
                t.p.map(|p| {
                    let c = clip(p);
                    Vertex { position: p, color: [0.0, c.z as f32, c.w as f32], uv: [(i + 1) as f32, 0.0] }
                })
            })
            .collect();
        if vertices.is_empty() {
            continue;
        }
        let indices: Vec<u32> = (0..vertices.len() as u32).collect();
        let mut d = MeshDraw::new(
            ctx,
            &r.desc(),
            MeshDrawDesc {
                name: "reference comparison",
                fragment: shader::REFERENCE_IDS_FRAG,
                cull: if cull { CullMode::Back } else { CullMode::None },
                depth: DepthTest::ReverseZ { write: true },
                vertices: &vertices,
                indices: &indices,
                texture: None,
                lines: None,
            },
        )?;
        d.set_transform(to_clip)?;
        draws.push(d);
    }
    r.render(&[&Draws(draws)])?;
    let device = r.rgba32f()?;

    for (i, px) in device.pixels().enumerate() {
        let g = px.0[0].round() as u32;
        let c = reference.id[i];
        if g == 0 && c == 0 {
            continue;
        }
        out.covered += 1;
        if g == c {
            out.matching += 1;
            let depth = px.0[1] as f64 / px.0[2] as f64;
            out.max_depth_difference = out.max_depth_difference.max((depth - reference.depth[i] as f64).abs());
            continue;
        }
        let (x, y) = (i as u32 % w, i as u32 / w);
        let centre = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
        let nearest = [g, c]
            .iter()
            .filter(|&&id| id > 0)
            .map(|&id| edge_distance(&tris[id as usize - 1], &clip, centre, w, h))
            .fold(f64::INFINITY, f64::min);
        let near_edge = nearest < 1.0 / 64.0;
        let depths = [g, c].map(|id| (id > 0).then(|| depth_at(&tris[id as usize - 1], &clip, centre, w, h)).flatten());
        if near_edge {
            out.edge_ties += 1;
            out.max_tie_distance_px = out.max_tie_distance_px.max(nearest);
        } else if let [Some(a), Some(b)] = depths {
            if (a - b).abs() <= 1e-6 {
                out.depth_ties += 1;
            } else {
                unexplained(&mut out, x, y, g, c);
            }
        } else {
            unexplained(&mut out, x, y, g, c);
        }
    }
    Ok(out)
}

fn unexplained(out: &mut Agreement, x: u32, y: u32, device: u32, reference: u32) {
    out.unexplained += 1;
    if out.unexplained_pixels.len() < 20 {
        out.unexplained_pixels.push((x, y, device, reference));
    }
}

/// The triangle's visible part (clipped to the view volume) in pixels, with each corner's
/// depth, when it has area.
fn screen(t: &Tri, clip: &impl Fn([f32; 3]) -> DVec4, w: u32, h: u32) -> Vec<(DVec2, f64)> {
    let v = t.p.map(|p| ClipVertex { position: clip(p), attribute: DVec3::ZERO });
    sutherland_hodgman(&v, &VIEW_VOLUME)
        .iter()
        .map(|v| {
            let n = v.position / v.position.w;
            (DVec2::new((n.x * 0.5 + 0.5) * w as f64, (n.y * 0.5 + 0.5) * h as f64), n.z)
        })
        .collect()
}

/// How far a pixel centre is from the nearest edge of the triangle's visible part, in pixels.
fn edge_distance(t: &Tri, clip: &impl Fn([f32; 3]) -> DVec4, p: DVec2, w: u32, h: u32) -> f64 {
    let s = screen(t, clip, w, h);
    (0..s.len())
        .map(|i| {
            let (a, b) = (s[i].0, s[(i + 1) % s.len()].0);
            let ab = b - a;
            let u = ((p - a).dot(ab) / ab.length_squared().max(1e-300)).clamp(0.0, 1.0);
            (a + ab * u).distance(p)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The triangle's depth at a pixel centre (screen-linear), when the centre is inside it.
fn depth_at(t: &Tri, clip: &impl Fn([f32; 3]) -> DVec4, p: DVec2, w: u32, h: u32) -> Option<f64> {
    let s = screen(t, clip, w, h);
    for i in 1..s.len().saturating_sub(1) {
        let (a, b, c) = (s[0], s[i], s[i + 1]);
        let area = (b.0 - a.0).perp_dot(c.0 - a.0);
        if area.abs() < 1e-300 {
            continue;
        }
        let l1 = (p - a.0).perp_dot(c.0 - a.0) / area;
        let l2 = (b.0 - a.0).perp_dot(p - a.0) / area;
        let l0 = 1.0 - l1 - l2;
        if l0 >= -1e-9 && l1 >= -1e-9 && l2 >= -1e-9 {
            return Some(l0 * a.1 + l1 * b.1 + l2 * c.1);
        }
    }
    None
}
