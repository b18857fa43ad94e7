//! What a scene file says about a mesh (`objects[].mesh`): exactly one source (an OBJ file,
//! a primitive, polygons, Bezier patches, a control grid, a height field, an implicit
//! surface) and how its texture coordinates are made. Loaded by `mesh_sources`.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Primitive {
    /// Also `quad`.
    #[serde(alias = "quad")]
    Plane,
    /// Radius 1 in xz facing +y, `segments` around.
    Disc,
    Cube,
    Sphere,
    Cylinder,
    Cone,
    Torus,
}

/// Exactly one of `obj`, `primitive`, `polygons`, `patches`, `control_grid`, `height_field` and
/// `implicit`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeshDesc {
    /// An OBJ file; relative paths resolve against the scene file's folder.
    pub obj: Option<PathBuf>,
    pub primitive: Option<Primitive>,
    /// Planar convex polygons given by their corners, counter-clockwise seen from the front
    /// (the side they face, emit to and are lit on); each becomes a triangle fan with its
    /// flat normal.
    pub polygons: Vec<Vec<[f64; 3]>>,
    /// Bicubic Bezier patches in Newell's format (the teaset's `.bpt` files), evaluated on
    /// the CPU at load on a (patch_level + 1)^2 grid each, normals from the derivatives.
    pub patches: Option<PathBuf>,
    /// A grid of control points (rows of [x, y, z]) made into bicubic patches by
    /// `patch_basis`.
    pub control_grid: Vec<Vec<[f64; 3]>>,
    /// An explicit surface y = height * f(x, z), from a built-in function or an image.
    pub height_field: Option<super::height_field::HeightFieldDesc>,
    /// An implicit surface f(x, y, z) = 0, polygonized by surface nets.
    pub implicit: Option<super::implicit::ImplicitDesc>,
    /// How `patches` and `control_grid` read their points: `bezier` (default) or `bspline`.
    pub patch_basis: super::patches::PatchBasis,
    /// Which way patches face: `auto` (outward by the enclosed volume's sign; a control
    /// grid as given), `as_given` or `flipped`.
    pub patch_orientation: super::patches::PatchOrientation,
    /// Patches: segments per side of each patch, 1..=64 (the CPU's level, and the GPU's
    /// uniform level where `[tessellation] target_px` is not set).
    pub patch_level: u32,
    /// Around the axis (sphere, cylinder, cone, torus).
    pub segments: u32,
    /// Along the axis (sphere latitude bands, torus tube).
    pub rings: u32,
    /// Torus tube radius (the ring radius is 1).
    pub minor_radius: f32,
    /// Texture coordinates: the mesh's own, or made by a projector function from the
    /// object-space positions.
    pub uv: UvSource,
}

impl Default for MeshDesc {
    fn default() -> Self {
        MeshDesc {
            obj: None,
            primitive: None,
            polygons: Vec::new(),
            patches: None,
            control_grid: Vec::new(),
            height_field: None,
            implicit: None,
            patch_basis: Default::default(),
            patch_orientation: Default::default(),
            patch_level: 8,
            segments: 32,
            rings: 16,
            minor_radius: 0.25,
            uv: UvSource::Mesh,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UvSource {
    /// From the OBJ file or the primitive.
    #[default]
    Mesh,
    /// u = x, v = z over the mesh's bounding box: an image projected from above, its top
    /// towards -z.
    Planar,
    /// Each vertex projected along the axis its normal is nearest to.
    Box,
    /// Longitude and latitude about the bounding-box centre.
    Spherical,
    /// Angle about y and height.
    Cylindrical,
}
