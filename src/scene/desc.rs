//! What the user writes: the scene description as plain serde values. The file formats
//! (TOML, JSON) are serde over these types, so a program can build them directly.
//! Nothing here is checked beyond types; `validate` turns a `SceneDesc` into a `Scene`.

use std::collections::BTreeMap;
use std::path::PathBuf;

use super::mesh_desc::MeshDesc;
pub use super::texture::ColorSpace;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    #[serde(default)]
    pub output: OutputDesc,
    #[serde(default)]
    pub camera: CameraDesc,
    /// By name; objects refer to them.
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialDesc>,
    #[serde(default)]
    pub lights: Vec<LightDesc>,
    #[serde(default)]
    pub objects: Vec<ObjectDesc>,
    /// What reflective and refractive materials see, and the skybox.
    #[serde(default)]
    pub environment: Option<EnvironmentDesc>,
    /// Groups of textured quads that turn to face the camera.
    #[serde(default)]
    pub billboards: Vec<BillboardsDesc>,
    /// Particle emitters, simulated on the GPU in the steps `simulation` gives.
    #[serde(default)]
    pub particles: Vec<super::particles::ParticlesDesc>,
    #[serde(default)]
    pub simulation: super::particles::SimulationDesc,
    /// The integrator (raster or ray traced) and its settings.
    #[serde(default)]
    pub render: super::render_settings::RenderDesc,
    /// How radiosity meshes and solves the scene (`render.integrator = "radiosity"`).
    #[serde(default)]
    pub radiosity: super::render_settings::RadiosityDesc,
    /// How bicubic patches are cut on the GPU (adaptive levels, culling).
    #[serde(default)]
    pub tessellation: super::render_settings::TessellationDesc,
    /// Curves: cubic segments of every classic form and NURBS, drawn as lines, ribbons or
    /// tubes.
    #[serde(default)]
    pub curves: Vec<crate::curves::CurveDesc>,
    /// Rooms (boxes and the objects in them) for portal culling.
    #[serde(default)]
    pub cells: Vec<super::cells::CellDesc>,
    /// Convex openings joining two cells.
    #[serde(default)]
    pub portals: Vec<super::cells::PortalDesc>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BillboardFacing {
    /// Parallel to the image plane (impostors, sprites).
    #[default]
    View,
    /// Upright, turning about world y only (trees).
    Axis,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AlphaMode {
    /// Texels with alpha below 0.5 are discarded; drawn with the opaque objects.
    #[default]
    Test,
    /// Blended, drawn after opaque objects, sorted back to front.
    Blend,
}

/// Billboards at explicit positions, or `scatter`ed in a box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BillboardsDesc {
    /// An RGBA image (sRGB colour, linear alpha).
    pub texture: PathBuf,
    pub facing: BillboardFacing,
    pub alpha: AlphaMode,
    /// Width and height in world units; the quad's bottom centre sits on its position for
    /// `axis`, its centre for `view`.
    pub size: [f32; 2],
    pub positions: Vec<[f64; 3]>,
    pub scatter: Option<ScatterDesc>,
    /// Multiplies the texture.
    pub color: [f32; 3],
}

impl Default for BillboardsDesc {
    fn default() -> Self {
        BillboardsDesc {
            texture: PathBuf::new(),
            facing: BillboardFacing::View,
            alpha: AlphaMode::Test,
            size: [1.0, 1.0],
            positions: Vec::new(),
            scatter: None,
            color: [1.0, 1.0, 1.0],
        }
    }
}

/// `count` positions spread uniformly in the box from `min` to `max`, reproducibly by `seed`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScatterDesc {
    pub count: u32,
    pub min: [f64; 3],
    pub max: [f64; 3],
    #[serde(default)]
    pub seed: u64,
}

/// At most one of `faces` and `equirect`; neither is a procedural sky.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvironmentDesc {
    /// Six square images: +x, -x, +y, -y, +z, -z.
    pub faces: Option<[PathBuf; 6]>,
    /// A longitude-latitude image (Radiance HDR or OpenEXR for real light).
    pub equirect: Option<PathBuf>,
    /// Cube face size for `equirect` and the procedural sky.
    pub size: u32,
    /// Draw the environment behind everything.
    pub skybox: bool,
}

impl Default for EnvironmentDesc {
    fn default() -> Self {
        EnvironmentDesc { faces: None, equirect: None, size: 256, skybox: true }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnvironmentMode {
    #[default]
    None,
    /// Adds specular x environment(R), R = reflect(I, N).
    Reflect,
    /// Adds diffuse x environment(T), T by Snell's law with `ior`.
    Refract,
    /// Both, mixed by Fresnel-Schlick with F0 from `ior`.
    Fresnel,
}

impl EnvironmentMode {
    /// The shaders' `ENV_*` value.
    pub fn id(self) -> u32 {
        use crate::shader_ids::*;
        match self {
            EnvironmentMode::None => ENV_NONE,
            EnvironmentMode::Reflect => ENV_REFLECT,
            EnvironmentMode::Refract => ENV_REFRACT,
            EnvironmentMode::Fresnel => ENV_FRESNEL,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutputFormat {
    /// 8-bit RGBA, sRGB-encoded.
    #[default]
    Srgb8,
    /// Linear 32-bit float RGBA (write .exr or .hdr).
    Hdr,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Tonemap {
    /// Clamp to [0, 1].
    #[default]
    None,
    /// c / (1 + c)
    Reinhard,
    /// Narkowicz's fit of the ACES filmic curve.
    Aces,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Encoding {
    /// The exact sRGB transfer function (by the framebuffer format when possible).
    #[default]
    Srgb,
    /// A pure power law, c^(1/2.2).
    Gamma22,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputDesc {
    pub width: u32,
    pub height: u32,
    /// MSAA samples: 1 or a count the device offers (lavapipe: 4).
    pub msaa: u32,
    /// Render this many times larger in each direction and filter down: 1, 2, 4 or 8.
    pub supersampling: u32,
    /// Linear RGB or RGBA.
    pub background: Vec<f32>,
    pub format: OutputFormat,
    /// For 8-bit output: how linear values above 1 are brought into range.
    pub tonemap: Tonemap,
    /// Linear scale applied before tone mapping (with `auto_exposure`, on top of it).
    pub exposure: f32,
    /// For 8-bit output: scale each frame so that its mean log2 luminance is middle grey
    /// (0.18), measured on the GPU from the frame's luminance histogram.
    pub auto_exposure: bool,
    pub encoding: Encoding,
}

impl Default for OutputDesc {
    fn default() -> Self {
        OutputDesc {
            width: 800,
            height: 600,
            msaa: 1,
            supersampling: 1,
            background: vec![0.0, 0.0, 0.0, 1.0],
            format: OutputFormat::Srgb8,
            tonemap: Tonemap::None,
            exposure: 1.0,
            auto_exposure: false,
            encoding: Encoding::Srgb,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Projection {
    #[default]
    Perspective,
    Orthographic,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DepthMapping {
    /// near -> 1, far -> 0: float32 precision spread evenly in relative terms.
    #[default]
    ReverseZ,
    /// near -> 0, far -> 1: kept to show why reverse-Z is the default.
    Conventional,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraDesc {
    pub projection: Projection,
    pub eye: [f64; 3],
    pub target: [f64; 3],
    pub up: [f64; 3],
    /// A camera-to-world matrix (rows), instead of eye/target/up.
    pub transform: Option<[[f64; 4]; 4]>,
    /// Perspective: vertical field of view in degrees, in (0, 180).
    pub fov_y: f64,
    pub near: f64,
    /// Perspective: absent means an infinite far plane. Orthographic: required.
    pub far: Option<f64>,
    /// Orthographic: the height of the view volume in world units.
    pub height: Option<f64>,
    pub depth: DepthMapping,
}

impl Default for CameraDesc {
    fn default() -> Self {
        CameraDesc {
            projection: Projection::Perspective,
            eye: [0.0, 0.0, 5.0],
            target: [0.0, 0.0, 0.0],
            up: [0.0, 1.0, 0.0],
            transform: None,
            fov_y: 45.0,
            near: 0.1,
            far: None,
            height: None,
            depth: DepthMapping::ReverseZ,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShadingModel {
    /// The diffuse colour, no lighting.
    Unlit,
    /// Blinn-Phong with the face normal: one normal per triangle.
    Flat,
    /// The Phong model evaluated per vertex, colours interpolated.
    Gouraud,
    /// Per fragment, specular from the reflection vector: (R.V)^n.
    Phong,
    /// Per fragment, specular from the halfway vector: (N.H)^n.
    #[default]
    BlinnPhong,
    /// Diffuse only: kd max(0, N.L).
    Lambert,
    /// Ward's anisotropic specular, alpha_x and alpha_y along the surface tangent.
    Ward,
    /// Wrapped diffuse: max(0, (N.L + w) / (1 + w)).
    Wrap,
    /// Metallic-roughness, GGX / Cook-Torrance.
    Pbr,
}

impl ShadingModel {
    pub const ALL: [ShadingModel; 9] = [
        ShadingModel::Unlit,
        ShadingModel::Flat,
        ShadingModel::Gouraud,
        ShadingModel::Phong,
        ShadingModel::BlinnPhong,
        ShadingModel::Lambert,
        ShadingModel::Ward,
        ShadingModel::Wrap,
        ShadingModel::Pbr,
    ];
    /// The value of the `MODEL` specialization constant in the shaders.
    pub fn id(self) -> u32 {
        use crate::shader_ids::*;
        match self {
            ShadingModel::Unlit => MODEL_UNLIT,
            ShadingModel::Flat => MODEL_FLAT,
            ShadingModel::Gouraud => MODEL_GOURAUD,
            ShadingModel::Phong => MODEL_PHONG,
            ShadingModel::BlinnPhong => MODEL_BLINN_PHONG,
            ShadingModel::Lambert => MODEL_LAMBERT,
            ShadingModel::Ward => MODEL_WARD,
            ShadingModel::Wrap => MODEL_WRAP,
            ShadingModel::Pbr => MODEL_PBR,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            ShadingModel::Unlit => "unlit",
            ShadingModel::Flat => "flat",
            ShadingModel::Gouraud => "gouraud",
            ShadingModel::Phong => "phong",
            ShadingModel::BlinnPhong => "blinn_phong",
            ShadingModel::Lambert => "lambert",
            ShadingModel::Ward => "ward",
            ShadingModel::Wrap => "wrap",
            ShadingModel::Pbr => "pbr",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MaterialDesc {
    pub model: ShadingModel,
    /// Linear RGB colours. `ambient` is the reflectance for ambient light; absent, it is
    /// the diffuse colour.
    pub ambient: Option<[f32; 3]>,
    pub diffuse: [f32; 3],
    pub specular: [f32; 3],
    /// Phong / Blinn-Phong exponent, >= 0.
    pub shininess: f32,
    /// PBR roughness in [0, 1]; `gloss = 1 - roughness` is accepted instead.
    pub roughness: Option<f32>,
    pub gloss: Option<f32>,
    pub metallic: f32,
    /// Emitted radiance (linear RGB), times `emissive_strength`: the surface is an area light
    /// to the path tracer and radiosity (on the side its vertex normals face), and shows this
    /// colour to every integrator.
    #[serde(alias = "emission")]
    pub emissive: [f32; 3],
    #[serde(alias = "emission_strength")]
    pub emissive_strength: f32,
    /// Whether a flat emitter also lights the scene for the integrators that cannot sample
    /// area lights (the rasterizer and Whitted), as the spot light its far field is. False:
    /// it is only seen (a visible lamp panel over an explicit light). The path tracer and
    /// radiosity always take its light from the surface itself.
    pub far_field_light: bool,
    /// 1 is opaque; less is drawn blended, after opaque objects, back to front.
    pub opacity: f32,
    pub double_sided: bool,
    /// Rasterizer: draw the triangles' edges only (polygon mode LINE, fillModeNonSolid),
    /// shaded as the surface would be; the ray tracers draw the surface.
    pub wireframe: bool,
    /// Weight the specular term by Fresnel-Schlick (Phong, Blinn-Phong, Ward, Gouraud, flat).
    pub fresnel: bool,
    /// Wrap model: the wrap parameter w in [0, 1].
    pub wrap: f32,
    /// Ward model: roughness along the tangent and the bitangent.
    pub alpha_x: f32,
    pub alpha_y: f32,
    /// Multiplies `diffuse` (and its alpha multiplies `opacity`); sRGB by default.
    pub diffuse_map: Option<TextureDesc>,
    /// A tangent-space normal map (RGB = XYZ * 0.5 + 0.5, MikkTSpace); linear by default.
    /// Needs texture coordinates; tangents are generated.
    pub normal_map: Option<TextureDesc>,
    /// A grey height map for bump mapping (normals perturbed by its screen-space slope);
    /// linear by default.
    pub bump_map: Option<TextureDesc>,
    /// Height of a bump map's white, in object units.
    pub bump_scale: f32,
    /// Scales the normal map's x and y (0 flattens it).
    pub normal_scale: f32,
    /// A grey height map that moves vertices along the normal (on a mesh subdivided by
    /// tessellation shaders, or on the CPU where the device has none): silhouettes change.
    /// Linear by default; needs texture coordinates.
    pub displacement_map: Option<TextureDesc>,
    /// Object units a height of 1 moves a vertex; heights are measured from `displacement_midlevel`.
    pub displacement_scale: f32,
    pub displacement_midlevel: f32,
    /// Each triangle is cut into about level^2 triangles before displacement, 1..=64.
    pub tessellation: u32,
    /// A pattern computed on the GPU from the object-space position; it multiplies
    /// `diffuse` like a diffuse map.
    pub procedural: Option<ProceduralDesc>,
    /// Environment mapping: reflection, refraction, or both by Fresnel.
    pub environment: EnvironmentMode,
    /// Index of refraction for `refract` and `fresnel` (glass 1.5, water 1.33).
    pub ior: f32,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProceduralDesc {
    pub kind: super::procedural::ProceduralKind,
    /// Object-space positions are multiplied by this before evaluation (pattern frequency).
    pub scale: f32,
    /// fBm octaves (noise, marble, wood), 1..=12.
    pub octaves: u32,
    /// How much fBm bends marble's stripes and wood's rings.
    pub turbulence: f32,
    /// Linear RGB at 0 and at 1 of the pattern.
    pub colors: [[f32; 3]; 2],
}

impl Default for ProceduralDesc {
    fn default() -> Self {
        ProceduralDesc {
            kind: super::procedural::ProceduralKind::Checker,
            scale: 4.0,
            octaves: 5,
            turbulence: 1.0,
            colors: [[0.1, 0.1, 0.1], [0.9, 0.9, 0.9]],
        }
    }
}

impl MaterialDesc {
    /// The emitted radiance: `emissive` x `emissive_strength`.
    pub fn emission(&self) -> [f32; 3] {
        self.emissive.map(|e| e * self.emissive_strength)
    }

    /// Whether the material emits at all (an area light).
    pub fn emits(&self) -> bool {
        self.emission().iter().any(|e| *e > 0.0)
    }
}

impl Default for MaterialDesc {
    fn default() -> Self {
        MaterialDesc {
            model: ShadingModel::BlinnPhong,
            ambient: None,
            diffuse: [0.8, 0.8, 0.8],
            specular: [0.5, 0.5, 0.5],
            shininess: 32.0,
            roughness: None,
            gloss: None,
            metallic: 0.0,
            emissive: [0.0, 0.0, 0.0],
            emissive_strength: 1.0,
            far_field_light: true,
            opacity: 1.0,
            double_sided: false,
            wireframe: false,
            fresnel: false,
            wrap: 0.5,
            alpha_x: 0.2,
            alpha_y: 0.2,
            diffuse_map: None,
            normal_map: None,
            bump_map: None,
            bump_scale: 0.02,
            normal_scale: 1.0,
            displacement_map: None,
            displacement_scale: 0.1,
            displacement_midlevel: 0.0,
            tessellation: 16,
            procedural: None,
            environment: EnvironmentMode::None,
            ior: 1.5,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WrapMode {
    #[default]
    Repeat,
    MirroredRepeat,
    ClampToEdge,
    ClampToBorder,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BorderColor {
    #[default]
    TransparentBlack,
    Black,
    White,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FilterMode {
    Nearest,
    #[default]
    Linear,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MipMode {
    /// Only the base level: no mip chain is built.
    None,
    Nearest,
    /// Trilinear between levels.
    #[default]
    Linear,
}

/// An image texture and how it is sampled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TextureDesc {
    /// PNG, JPEG, Radiance HDR or OpenEXR; relative to the scene file's folder.
    pub file: PathBuf,
    /// Absent: sRGB for `diffuse_map`, linear for data maps.
    pub color_space: Option<ColorSpace>,
    pub wrap: WrapMode,
    /// With `clamp_to_border`.
    pub border: BorderColor,
    pub mag_filter: FilterMode,
    pub min_filter: FilterMode,
    pub mipmap: MipMode,
    /// 1 is off; up to 16, clamped to the device's limit.
    pub anisotropy: f32,
    /// Texture coordinates are multiplied by this (tiling).
    pub scale: [f32; 2],
}

impl Default for TextureDesc {
    fn default() -> Self {
        TextureDesc {
            file: PathBuf::new(),
            color_space: None,
            wrap: WrapMode::Repeat,
            border: BorderColor::TransparentBlack,
            mag_filter: FilterMode::Linear,
            min_filter: FilterMode::Linear,
            mipmap: MipMode::Linear,
            anisotropy: 1.0,
            scale: [1.0, 1.0],
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LightKind {
    Ambient,
    #[default]
    Directional,
    Point,
    Spot,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LightDesc {
    pub kind: LightKind,
    pub color: [f32; 3],
    pub intensity: f32,
    /// Point and spot lights.
    pub position: [f64; 3],
    /// Directional and spot lights: the direction the light travels.
    pub direction: [f64; 3],
    /// Point and spot: 1 / (a + b d + c d^2).
    pub attenuation: [f32; 3],
    /// Spot: full intensity inside the inner cone, none outside the outer (degrees).
    pub inner_angle: f32,
    pub outer_angle: f32,
    /// Spot: the exponent P of the falloff max(-R.L, 0)^P.
    pub exponent: f32,
    /// Directional and spot lights: render a shadow map for this light.
    pub shadow: bool,
    pub shadow_resolution: u32,
}

impl Default for LightDesc {
    fn default() -> Self {
        LightDesc {
            kind: LightKind::Directional,
            color: [1.0, 1.0, 1.0],
            intensity: 1.0,
            position: [0.0, 0.0, 0.0],
            direction: [0.0, -1.0, 0.0],
            attenuation: [1.0, 0.0, 0.0],
            inner_angle: 20.0,
            outer_angle: 30.0,
            exponent: 1.0,
            shadow: false,
            shadow_resolution: 2048,
        }
    }
}

/// Exactly one of `euler`, `axis` + `angle`, `quaternion`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotationDesc {
    /// Degrees about x, then y, then z (R = Rz Ry Rx).
    pub euler: Option<[f64; 3]>,
    pub axis: Option<[f64; 3]>,
    /// Degrees, with `axis`.
    pub angle: Option<f64>,
    /// [x, y, z, w]; normalized on load.
    pub quaternion: Option<[f64; 4]>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ScaleDesc {
    Uniform(f64),
    PerAxis([f64; 3]),
}

impl Default for ScaleDesc {
    fn default() -> Self {
        ScaleDesc::Uniform(1.0)
    }
}

/// translate * rotate * scale, or a full matrix (rows) instead.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TransformDesc {
    pub translate: [f64; 3],
    pub rotate: Option<RotationDesc>,
    pub scale: ScaleDesc,
    pub matrix: Option<[[f64; 4]; 4]>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    #[serde(default)]
    pub name: Option<String>,
    pub mesh: MeshDesc,
    pub material: String,
    #[serde(default)]
    pub transform: TransformDesc,
    /// Instancing: when given, the mesh is drawn once per transform here, each applied
    /// after `transform`.
    #[serde(default)]
    pub instances: Vec<TransformDesc>,
}
