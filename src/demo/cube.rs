use ash::vk;
use glam::{Mat4, Vec3};

use super::Vertex;
use crate::error::Result;
use crate::gpu::shader;
use crate::gpu::{Context, CullMode, DepthTest};
use crate::math;
use crate::render::passes::colored_mesh::{MeshDraw, MeshDrawDesc};
use crate::render::{Pass, TargetDesc};

/// Face colours, in the order of `FACE_NORMALS`: saturated so that they survive sRGB
/// encoding exactly, and a test can tell every face apart by its pixels.
pub const FACE_COLORS: [[u8; 3]; 6] = [
    [255, 0, 0],   // +X red
    [0, 255, 255], // -X cyan
    [0, 255, 0],   // +Y green
    [255, 0, 255], // -Y magenta
    [0, 0, 255],   // +Z blue
    [255, 255, 0], // -Z yellow
];

/// Outward normals and, per face, two edge directions u, v with u x v = normal, so the
/// corners (-u-v, +u-v, +u+v, -u+v) wind counter-clockwise seen from outside.
const FACES: [(Vec3, Vec3, Vec3); 6] = [
    (Vec3::X, Vec3::Y, Vec3::Z),
    (Vec3::NEG_X, Vec3::Z, Vec3::Y),
    (Vec3::Y, Vec3::Z, Vec3::X),
    (Vec3::NEG_Y, Vec3::X, Vec3::Z),
    (Vec3::Z, Vec3::X, Vec3::Y),
    (Vec3::NEG_Z, Vec3::Y, Vec3::X),
];

const EYE: Vec3 = Vec3::new(0.0, 0.0, 5.0);

#[derive(Debug, Clone, Copy)]
pub struct CubeOptions {
    pub cull: CullMode,
    pub depth_test: bool,
    /// Rotation about y, then about x, in degrees.
    pub yaw_degrees: f32,
    pub pitch_degrees: f32,
}

impl Default for CubeOptions {
    fn default() -> Self {
        CubeOptions { cull: CullMode::Back, depth_test: true, yaw_degrees: 35.0, pitch_degrees: 25.0 }
    }
}

/// A unit cube (side 2) with one flat colour per face, seen from +z.
pub struct Cube {
    draw: MeshDraw,
    options: CubeOptions,
    aspect: f32,
}

fn geometry() -> (Vec<Vertex>, Vec<u32>) {
    let mut vertices = Vec::new();
    let mut indices = Vec::new();
    for (face, (n, u, v)) in FACES.iter().enumerate() {
        let color = FACE_COLORS[face].map(|c| c as f32 / 255.0);
        let base = vertices.len() as u32;
        for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let p = *n + *u * su + *v * sv;
            vertices.push(Vertex { position: p.to_array(), color, uv: [(su + 1.0) / 2.0, (sv + 1.0) / 2.0] });
        }
        indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    (vertices, indices)
}

impl Cube {
    pub fn new(ctx: &Context, target: &TargetDesc, options: CubeOptions) -> Result<Cube> {
        let (vertices, indices) = geometry();
        let draw = MeshDraw::new(
            ctx,
            target,
            MeshDrawDesc {
                name: "cube",
                fragment: shader::COLOR_FRAG,
                cull: options.cull,
                depth: if options.depth_test { DepthTest::ReverseZ { write: true } } else { DepthTest::Off },
                vertices: &vertices,
                indices: &indices,
                texture: None,
                lines: None,
            },
        )?;
        let mut cube = Cube { draw, options, aspect: target.width as f32 / target.height as f32 };
        cube.set_rotation(options.yaw_degrees, options.pitch_degrees)?;
        Ok(cube)
    }

    fn model(&self) -> Mat4 {
        Mat4::from_rotation_x(self.options.pitch_degrees.to_radians()) * Mat4::from_rotation_y(self.options.yaw_degrees.to_radians())
    }

    /// Rotates the cube for the next render (no pipeline or buffer is rebuilt).
    pub fn set_rotation(&mut self, yaw_degrees: f32, pitch_degrees: f32) -> Result<()> {
        self.options.yaw_degrees = yaw_degrees;
        self.options.pitch_degrees = pitch_degrees;
        let view = math::look_at(EYE, Vec3::ZERO, Vec3::Y)?;
        let proj = math::perspective_reverse_z(45f32.to_radians(), self.aspect, 0.1)?;
        self.draw.set_transform(proj * view * self.model())
    }

    /// Which faces face the eye, from geometry alone: what a correct picture must show.
    pub fn front_faces(&self) -> [bool; 6] {
        let model = self.model();
        FACES.map(|(n, _, _)| {
            let center = model.transform_point3(n);
            let normal = model.transform_vector3(n);
            normal.dot(EYE - center) > 0.0
        })
    }
}

impl Pass for Cube {
    fn name(&self) -> &str {
        "cube"
    }
    fn record(&self, dev: &ash::Device, cmd: vk::CommandBuffer) -> Result<()> {
        self.draw.record(dev, cmd);
        Ok(())
    }
}
