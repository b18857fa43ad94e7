//! `[render]`: which integrator makes the picture (the rasterizer, or rays traced in compute
//! shaders) and the knobs of ray tracing. The same scene file serves both.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// The forward rasterizer with shadow maps.
    #[default]
    Raster,
    /// Whitted ray tracing: hard shadows by shadow rays, mirror reflection, refraction.
    Whitted,
    /// Path tracing: the BSDFs sampled for indirect light, lights sampled directly.
    Path,
    /// Radiosity: diffuse light exchanged between patches by progressive refinement on the
    /// CPU, solved once, shown by the rasterizer (Gouraud) from any camera.
    Radiosity,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Acceleration {
    /// A bounding volume hierarchy of boxes (binned SAH).
    #[default]
    Bvh,
    /// A hierarchy of bounding spheres (the BVH's tree, each node's sphere around its vertices).
    Spheres,
    /// A uniform grid per mesh, walked by 3D-DDA.
    Grid,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PixelFilter {
    /// Samples spread over the pixel, weighted equally.
    #[default]
    Box,
    /// Samples spread over 3x3 pixels around the pixel, weighted by a Gaussian (sigma 0.5 px).
    Gaussian,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FresnelTerm {
    /// The exact dielectric Fresnel equations (unpolarized light).
    #[default]
    Exact,
    /// Schlick's approximation, F0 + (1 - F0)(1 - cos)^5.
    Schlick,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LightSampling {
    /// Area lights sampled directly and found by BSDF sampling, the two weighted by the
    /// power heuristic (multiple importance sampling).
    #[default]
    Mis,
    /// Area lights only found by BSDF sampling (for comparison: noisy for small lights).
    Bsdf,
    /// Area lights only sampled directly (for comparison: noisy on glossy surfaces).
    Lights,
}

/// The largest `max_depth`: the shader keeps one pending ray per level.
pub const MAX_DEPTH: u32 = 16;
/// The largest `samples_per_pixel` and `max_samples_per_pixel` (counts are exact in the
/// shader's f32 to 2^24).
pub const MAX_SAMPLES_PER_PIXEL: u32 = 1 << 20;
/// The epsilon of the relative MSE, (x - y)^2 / (y^2 + eps), that error estimates and
/// `target_error` use: it keeps dark pixels from dominating.
pub const REL_MSE_EPSILON: f64 = 1e-2;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderDesc {
    pub integrator: Integrator,
    /// Ray tracing: the bottom-level structure per mesh (the top level over instances is a BVH).
    pub acceleration: Acceleration,
    /// Ray tracing: rays in a path from the eye, the primary ray counting as 1: 1 is local
    /// shading with shadows, 2 adds one bounce of reflection and refraction, ... (1..=16).
    pub max_depth: u32,
    /// Ray tracing: stratified jittered samples per pixel; 1 samples the centre. With
    /// `target_error`, the samples every pixel gets first.
    pub samples_per_pixel: u32,
    /// Path tracing: adaptive sampling until the picture's estimated relative MSE (from each
    /// pixel's own variance) is at most this, spending samples where the estimate is high.
    pub target_error: Option<f64>,
    /// Adaptive sampling: no pixel gets more samples than this.
    pub max_samples_per_pixel: u32,
    pub filter: PixelFilter,
    pub fresnel: FresnelTerm,
    /// Path tracing: how area lights (emissive surfaces) are sampled.
    pub light_sampling: LightSampling,
    /// Ray tracing: scale down any sample whose brightest channel passes this (fireflies).
    /// Biased (it removes energy); off when absent.
    pub clamp: Option<f32>,
    /// Ray tracing: the side of a square tile of pixels traced by one submission; absent,
    /// chosen so that a tile traces about 2^20 samples.
    pub tile: Option<u32>,
    /// Ray tracing: changes the random numbers (jitter, paths); the same seed gives the same
    /// picture bit for bit.
    pub seed: u32,
    /// Rasterizer, in a scene with `[[cells]]`: leave out the objects of cells that no
    /// portal chain from the camera's cell lets it see. Off: frustum culling only.
    pub portal_culling: bool,
    /// The most triangles the scene's distinct meshes may have together (instances are free):
    /// primitives, grids and polygons are counted before anything is built, OBJ and patch
    /// files as they are read, the rest once built. It bounds the memory a scene file can ask
    /// for; raise it for a scene that needs more.
    pub max_triangles: u64,
}

/// `render.max_triangles` by default: 2^26 triangles, some 2 GB of meshes on the CPU.
pub const DEFAULT_MAX_TRIANGLES: u64 = 1 << 26;

impl Default for RenderDesc {
    fn default() -> Self {
        RenderDesc {
            integrator: Integrator::Raster,
            acceleration: Acceleration::Bvh,
            max_depth: 5,
            samples_per_pixel: 1,
            target_error: None,
            max_samples_per_pixel: 16384,
            filter: PixelFilter::Box,
            fresnel: FresnelTerm::Exact,
            light_sampling: LightSampling::Mis,
            clamp: None,
            tile: None,
            seed: 0,
            portal_culling: true,
            max_triangles: DEFAULT_MAX_TRIANGLES,
        }
    }
}

/// `[tessellation]`: how the rasterizer cuts bicubic patches on the GPU.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TessellationDesc {
    /// Adaptive: each patch edge (and inner row) is cut so that its chords stray at most this
    /// many pixels from the curve on screen, by the bound from the second differences of its
    /// projected control points; absent, every patch is cut at its mesh's `patch_level`.
    pub target_px: Option<f64>,
    /// The most segments an edge gets, 1..=64 (and at most what the device allows).
    pub max_level: u32,
    /// Patches whose control points all lie outside one side of the view volume are
    /// dropped before tessellation (exact: a patch lies in the hull of its points).
    pub cull: bool,
}

impl Default for TessellationDesc {
    fn default() -> Self {
        TessellationDesc { target_px: None, max_level: 64, cull: true }
    }
}

impl TessellationDesc {
    /// Checks the values; the error is (key under `tessellation.`, problem).
    pub fn check(&self) -> Result<(), (String, String)> {
        let fail = |k: &str, p: String| Err((format!("tessellation.{k}"), p));
        if let Some(t) = self.target_px {
            if !(t >= 0.01 && t.is_finite()) {
                return fail("target_px", format!("{t} must be finite and at least 0.01 pixels"));
            }
        }
        if !(1..=64).contains(&self.max_level) {
            return fail("max_level", format!("{} is not in 1..=64", self.max_level));
        }
        Ok(())
    }
}

/// `[radiosity]`: how `render.integrator = "radiosity"` meshes and solves the scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RadiosityDesc {
    /// Triangles are cut (each into 4, recursively) until no patch is larger than this, in
    /// the scene's units squared; absent, 1/1000 of the scene's total area.
    pub max_patch_area: Option<f64>,
    /// A scene that needs more patches than this is an error (raise it, or max_patch_area).
    pub max_patches: u32,
    /// Stop when the unshot energy is at most this fraction of the emitted (0 < t < 1).
    pub tolerance: f64,
    /// Stop after this many shooting steps at the latest.
    pub max_iterations: u32,
    /// Shadow rays (points on the shooting patch) per receiving vertex and step, 1..=64.
    pub shadow_rays: u32,
}

impl Default for RadiosityDesc {
    fn default() -> Self {
        RadiosityDesc { max_patch_area: None, max_patches: 20_000, tolerance: 1e-3, max_iterations: 100_000, shadow_rays: 4 }
    }
}

impl RadiosityDesc {
    /// Checks the values; the error is (key under `radiosity.`, problem).
    pub fn check(&self) -> Result<(), (String, String)> {
        let fail = |k: &str, p: String| Err((format!("radiosity.{k}"), p));
        if let Some(a) = self.max_patch_area {
            if !(a > 0.0 && a.is_finite()) {
                return fail("max_patch_area", format!("{a} must be positive and finite"));
            }
        }
        if !(1..=1_000_000).contains(&self.max_patches) {
            return fail("max_patches", format!("{} is not in 1..=1000000", self.max_patches));
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return fail("tolerance", format!("{} is not in (0, 1)", self.tolerance));
        }
        if self.max_iterations == 0 {
            return fail("max_iterations", "must be at least 1".into());
        }
        if !(1..=64).contains(&self.shadow_rays) {
            return fail("shadow_rays", format!("{} is not in 1..=64", self.shadow_rays));
        }
        Ok(())
    }
}

impl RenderDesc {
    /// Checks the values; the error is (key under `render.`, problem).
    pub fn check(&self) -> Result<(), (String, String)> {
        let fail = |k: &str, p: String| Err((format!("render.{k}"), p));
        if !(1..=1 << 32).contains(&self.max_triangles) {
            return fail("max_triangles", format!("{} is not in 1..=4294967296", self.max_triangles));
        }
        if !(1..=MAX_DEPTH).contains(&self.max_depth) {
            return fail("max_depth", format!("{} is not in 1..={MAX_DEPTH}", self.max_depth));
        }
        if !(1..=MAX_SAMPLES_PER_PIXEL).contains(&self.samples_per_pixel) {
            return fail("samples_per_pixel", format!("{} is not in 1..={MAX_SAMPLES_PER_PIXEL}", self.samples_per_pixel));
        }
        if let Some(e) = self.target_error {
            if !(e > 0.0 && e.is_finite()) {
                return fail("target_error", format!("{e} must be a positive finite relative MSE (such as 0.01)"));
            }
            if self.integrator != Integrator::Path {
                return fail("target_error", format!("adaptive sampling needs integrator = \"path\", not {:?}", self.integrator));
            }
            if !(self.samples_per_pixel..=MAX_SAMPLES_PER_PIXEL).contains(&self.max_samples_per_pixel) {
                return fail(
                    "max_samples_per_pixel",
                    format!(
                        "{} is not in samples_per_pixel ({})..={MAX_SAMPLES_PER_PIXEL}",
                        self.max_samples_per_pixel, self.samples_per_pixel
                    ),
                );
            }
        }
        if let Some(c) = self.clamp {
            if !(c > 0.0 && c.is_finite()) {
                return fail("clamp", format!("{c} must be positive and finite"));
            }
        }
        if let Some(t) = self.tile {
            if !(8..=4096).contains(&t) {
                return fail("tile", format!("{t} is not in 8..=4096 pixels"));
            }
        }
        Ok(())
    }

    /// Whitted or path tracing: pixels traced in compute shaders.
    pub fn ray_traced(&self) -> bool {
        matches!(self.integrator, Integrator::Whitted | Integrator::Path)
    }

    /// The tile side: `tile`, else about 2^20 samples per tile, a multiple of 8, and at
    /// least 64 (64 workgroups, so every core has work; a tile's submissions are bounded
    /// by their own sample count, not the tile's).
    pub fn tile_size(&self) -> u32 {
        self.tile.unwrap_or_else(|| {
            let side = ((1u64 << 20) as f64 / self.samples_per_pixel as f64).sqrt() as u32;
            (side / 8 * 8).clamp(64, 1024)
        })
    }
}
