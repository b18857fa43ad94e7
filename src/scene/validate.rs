//! SceneDesc -> Scene: every value checked, meshes loaded once each, errors naming the
//! file and the key (`objects[3].material: no material named "rd"`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use glam::{DMat4, DVec3};

use super::camera::Camera;
use super::desc::*;
use super::environment::{self, CubeMap};
use super::mesh::{Bounds, Mesh};
use super::render_settings::Integrator;
use super::texture::{self, TextureData};
use super::{load, surface, transform};
use crate::error::{Error, Result};

/// A material with its parameters resolved (roughness from gloss, ambient from diffuse).
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    pub name: String,
    pub desc: MaterialDesc,
    pub ambient: [f32; 3],
    pub roughness: f32,
    /// Diffuse, normal and bump maps, in that order: an index into `Scene::textures` and
    /// how it is sampled.
    pub maps: [Option<MapRef>; 4],
}

#[derive(Debug, Clone, PartialEq)]
pub struct MapRef {
    pub texture: usize,
    pub sampling: TextureDesc,
}

/// Map slots, in `Material::maps` order.
pub const MAP_SLOTS: [&str; 4] = ["diffuse_map", "normal_map", "bump_map", "displacement_map"];
/// The slot of the displacement map in `Material::maps`.
pub const DISPLACEMENT_SLOT: usize = 3;

/// A group of billboards, checked, with its positions generated.
#[derive(Debug, Clone, PartialEq)]
pub struct Billboards {
    pub texture: TextureData,
    pub facing: BillboardFacing,
    pub alpha: AlphaMode,
    pub size: [f32; 2],
    pub color: [f32; 3],
    /// World positions, f64 like all placement.
    pub positions: Vec<DVec3>,
}

/// The largest billboard group: 2^22 quads.
pub const MAX_BILLBOARDS: usize = 1 << 22;

/// A small, fast, reproducible generator (SplitMix64) for scattering.
fn splitmix(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

fn check_billboards(c: &Ctx, i: usize, b: &BillboardsDesc, base: &Path) -> Result<Billboards> {
    let key = |k: &str| format!("billboards[{i}].{k}");
    if !(b.size.iter().all(|v| v.is_finite() && *v > 0.0)) {
        return Err(c.err(key("size"), "width and height must be positive and finite"));
    }
    color(c, key("color"), b.color)?;
    let mut positions: Vec<DVec3> = b.positions.iter().map(|p| DVec3::from(*p)).collect();
    if let Some((j, _)) = positions.iter().enumerate().find(|(_, p)| !p.is_finite()) {
        return Err(c.err(format!("billboards[{i}].positions[{j}]"), "has a NaN or infinite component"));
    }
    if let Some(s) = &b.scatter {
        let (lo, hi) = (DVec3::from(s.min), DVec3::from(s.max));
        if !lo.is_finite() || !hi.is_finite() || lo.cmpgt(hi).any() {
            return Err(c.err(key("scatter"), "min and max must be finite with min <= max"));
        }
        let mut state = s.seed;
        for _ in 0..s.count {
            let t = DVec3::new(splitmix(&mut state), splitmix(&mut state), splitmix(&mut state));
            positions.push(lo + (hi - lo) * t);
        }
    }
    if positions.is_empty() || positions.len() > MAX_BILLBOARDS {
        return Err(c.err(key("positions"), format!("{} billboards; give 1 to {MAX_BILLBOARDS} (positions or scatter)", positions.len())));
    }
    let path = if b.texture.is_absolute() { b.texture.clone() } else { base.join(&b.texture) };
    let texture = texture::load(&path, ColorSpace::Srgb).map_err(|p| c.err(key("texture"), p))?;
    Ok(Billboards { texture, facing: b.facing, alpha: b.alpha, size: b.size, color: b.color, positions })
}

/// An image loaded once however many maps use it.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    pub path: PathBuf,
    pub data: TextureData,
    /// As the map that loaded it asked; one file can be loaded once per colour space.
    pub space: ColorSpace,
    /// Some map samples it with mipmaps: build the chain.
    pub mipmapped: bool,
}

impl Material {
    pub fn transparent(&self) -> bool {
        self.desc.opacity < 1.0
    }
    pub fn has_maps(&self) -> bool {
        self.maps.iter().any(Option::is_some)
    }

    /// How far displacement may move the surface off its mesh (0 without a displacement map).
    pub fn displacement_reach(&self) -> f32 {
        match self.maps[DISPLACEMENT_SLOT] {
            Some(_) => super::displace::reach(self.desc.displacement_scale, self.desc.displacement_midlevel),
            None => 0.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    /// Colour times intensity, linear.
    pub radiance: [f32; 3],
    pub position: DVec3,
    /// Unit direction the light travels.
    pub direction: DVec3,
    pub attenuation: [f32; 3],
    pub cos_inner: f32,
    pub cos_outer: f32,
    pub outer_angle_degrees: f32,
    pub exponent: f32,
    pub shadow: bool,
    pub shadow_resolution: u32,
}

impl Light {
    /// A spot of zero width (`outer_angle = 0`): it lights nothing and casts no shadow.
    pub fn lights_nothing(&self) -> bool {
        self.kind == LightKind::Spot && self.outer_angle_degrees == 0.0
    }
}

/// A light that an emitter added (`Scene::emitter_lights`).
#[derive(Debug, Clone, PartialEq)]
pub struct EmitterLight {
    /// Its index in `Scene::lights`.
    pub light: usize,
    /// The emitting object (and instance) it stands for.
    pub object: String,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    pub name: String,
    pub mesh: usize,
    pub material: usize,
    /// Object to world, in f64; one per instance.
    pub transforms: Vec<DMat4>,
}

#[derive(Debug, Clone)]
pub struct Scene {
    /// The file the scene came from, or "scene" when built in code; used in errors.
    pub source: String,
    pub output: OutputDesc,
    pub camera: Camera,
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    pub meshes: Vec<Mesh>,
    /// MikkTSpace tangents, only for meshes drawn with a normal map.
    pub tangents: Vec<Option<Vec<[f32; 4]>>>,
    pub bounds: Vec<Bounds>,
    pub textures: Vec<Texture>,
    pub objects: Vec<Object>,
    /// The environment cube map, when a material reflects or refracts or a skybox is asked.
    pub environment: Option<CubeMap>,
    pub skybox: bool,
    pub billboards: Vec<Billboards>,
    pub particles: Vec<super::particles::Emitter>,
    pub simulation: super::particles::SimulationDesc,
    /// The integrator and its settings, checked.
    pub render: super::render_settings::RenderDesc,
    /// Radiosity's meshing and solver settings, checked.
    pub radiosity: super::render_settings::RadiosityDesc,
    /// Every curve; the rasterizer's line pass draws the line curves and control polygons
    /// (ribbons and tubes are meshes among the objects).
    pub curves: Vec<crate::curves::Curve>,
    /// How the rasterizer tessellates patches, checked.
    pub tessellation: super::render_settings::TessellationDesc,
    /// Cells and portals for portal culling (empty: none).
    pub cells: super::cells::Cells,
    /// The lights that flat emitters added for the rasterizer or Whitted (their far-field
    /// spots, at the end of `lights`), and which object each stands for.
    pub emitter_lights: Vec<EmitterLight>,
    /// What the scene's checks found suspicious but not wrong (also logged as warnings).
    pub warnings: Vec<String>,
    /// Time spent reading files and building meshes.
    pub load_time: Duration,
}

/// What was only known once built (OBJ files, implicit surfaces, curves' tubes) within
/// `render.max_triangles` too, before anything goes to the device.
fn check_built_triangles(c: &Ctx, meshes: &[Mesh], objects: &[Object]) -> Result<()> {
    let triangles = |m: &Mesh| m.indices.len() as u64 / 3;
    let total: u64 = meshes.iter().map(triangles).sum();
    if total <= c.max_triangles {
        return Ok(());
    }
    let (largest, n) = meshes.iter().enumerate().map(|(i, m)| (i, triangles(m))).max_by_key(|x| x.1).unwrap_or((0, 0));
    let name = objects.iter().find(|o| o.mesh == largest).map_or("?", |o| o.name.as_str());
    Err(c.err(
        "render.max_triangles",
        format!(
            "the scene's meshes have {total} triangles (the largest, {name}'s, {n}), beyond the limit of {}; raise it or simplify",
            c.max_triangles
        ),
    ))
}

pub(super) struct Ctx<'a> {
    pub(super) file: &'a str,
    /// `render.max_triangles`, for the mesh loaders.
    pub(super) max_triangles: u64,
}

impl Ctx<'_> {
    pub(super) fn err(&self, key: impl Into<String>, problem: impl Into<String>) -> Error {
        Error::Scene { file: self.file.into(), key: key.into(), problem: problem.into() }
    }
}

fn finite3(v: [f32; 3]) -> bool {
    v.iter().all(|c| c.is_finite())
}

fn color(c: &Ctx, key: String, v: [f32; 3]) -> Result<[f32; 3]> {
    if !finite3(v) || v.iter().any(|c| *c < 0.0) {
        return Err(c.err(key, format!("{v:?} must be finite and non-negative")));
    }
    Ok(v)
}

impl Scene {
    /// Reads and checks a scene file; relative mesh paths resolve against its folder.
    pub fn load(path: &Path) -> Result<Scene> {
        let start = Instant::now();
        let desc = load::read_scene_file(path)?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut scene = Scene::from_desc(&desc, &base, &path.display().to_string())?;
        scene.load_time = start.elapsed();
        Ok(scene)
    }

    /// Checks a description built in code (or read elsewhere). `base` is the folder that
    /// relative mesh paths resolve against; `source` names the scene in errors.
    pub fn from_desc(desc: &SceneDesc, base: &Path, source: &str) -> Result<Scene> {
        let start = Instant::now();
        let c = Ctx { file: source, max_triangles: desc.render.max_triangles };
        let output = check_output(&c, &desc.output)?;
        desc.render.check().map_err(|(k, p)| c.err(k, p))?;
        desc.radiosity.check().map_err(|(k, p)| c.err(k, p))?;
        desc.tessellation.check().map_err(|(k, p)| c.err(k, p))?;
        let camera = Camera::from_desc(&desc.camera).map_err(|(k, p)| c.err(k, p))?;

        let mut materials = Vec::new();
        let mut material_index = HashMap::new();
        let mut textures: Vec<Texture> = Vec::new();
        for (name, m) in &desc.materials {
            material_index.insert(name.clone(), materials.len());
            let mut mat = check_material(&c, name, m)?;
            let slots = [&m.diffuse_map, &m.normal_map, &m.bump_map, &m.displacement_map];
            for (slot, t) in slots.iter().enumerate() {
                let Some(t) = t else { continue };
                let key = format!("materials.{name}.{}", MAP_SLOTS[slot]);
                check_sampling(&c, &key, t)?;
                if m.model == ShadingModel::Unlit && (slot == 1 || slot == 2) {
                    return Err(c.err(key, "unlit materials are not lit, so a normal or bump map would do nothing"));
                }
                if m.model == ShadingModel::Gouraud {
                    return Err(c.err(key, "gouraud lights vertices, so it cannot use texture maps; use phong or blinn_phong"));
                }
                if slot == DISPLACEMENT_SLOT && m.normal_map.is_some() {
                    return Err(c.err(key, "a displaced surface cannot also take a normal map (its tangents move); use a bump map"));
                }
                let space = t.color_space.unwrap_or(if slot == 0 { ColorSpace::Srgb } else { ColorSpace::Linear });
                let path = if t.file.is_absolute() { t.file.clone() } else { base.join(&t.file) };
                let index = match textures.iter().position(|x| x.path == path && x.space == space) {
                    Some(i) => i,
                    None => {
                        let data = texture::load(&path, space).map_err(|p| c.err(format!("{key}.file"), p))?;
                        textures.push(Texture { path, data, space, mipmapped: false });
                        textures.len() - 1
                    }
                };
                textures[index].mipmapped |= t.mipmap != MipMode::None;
                mat.maps[slot] = Some(MapRef { texture: index, sampling: t.clone() });
            }
            materials.push(mat);
        }
        let mut lights = desc.lights.iter().enumerate().map(|(i, l)| check_light(&c, i, l)).collect::<Result<Vec<_>>>()?;

        let mut meshes = Vec::new();
        let mut mesh_index: HashMap<String, usize> = HashMap::new();
        let mut objects = Vec::new();
        let mut preloaded = super::mesh_sources::preload_meshes(&c, desc, base)?;
        for (i, o) in desc.objects.iter().enumerate() {
            let key = |k: &str| format!("objects[{i}].{k}");
            let material = *material_index.get(&o.material).ok_or_else(|| {
                let known: Vec<_> = desc.materials.keys().map(String::as_str).collect();
                c.err(key("material"), format!("no material named {:?} (materials: {})", o.material, known.join(", ")))
            })?;
            let (mut cache_key, mesh) = super::mesh_sources::mesh_source(&c, &key("mesh"), &o.mesh, base)?;
            cache_key.push_str(&format!(":{:?}", o.mesh.uv));
            let mesh = match mesh_index.get(&cache_key) {
                Some(&m) => m,
                None => {
                    let m = match preloaded.remove(&cache_key) {
                        Some(loaded) => loaded?,
                        None => {
                            let mut m = mesh()?;
                            m.ensure_normals();
                            surface::project_uvs(&mut m, o.mesh.uv);
                            m
                        }
                    };
                    meshes.push(m);
                    mesh_index.insert(cache_key, meshes.len() - 1);
                    meshes.len() - 1
                }
            };
            let base_m = transform::matrix(&o.transform).map_err(|p| c.err(key("transform"), p))?;
            let transforms = if o.instances.is_empty() {
                vec![base_m]
            } else {
                o.instances
                    .iter()
                    .enumerate()
                    .map(|(j, t)| transform::matrix(t).map(|m| base_m * m).map_err(|p| c.err(format!("objects[{i}].instances[{j}]"), p)))
                    .collect::<Result<Vec<_>>>()?
            };
            for (j, t) in transforms.iter().enumerate() {
                if transform::normal_matrix(t).is_none() {
                    let k = if o.instances.is_empty() { key("transform") } else { format!("objects[{i}].instances[{j}]") };
                    return Err(c.err(k, "the transform is singular (a zero scale?): normals are undefined"));
                }
            }
            let mat = &materials[material];
            if mat.has_maps() && meshes[mesh].uvs.is_empty() {
                let slot = mat.maps.iter().position(Option::is_some).map_or("a map", |s| MAP_SLOTS[s]);
                return Err(c.err(
                    key("mesh"),
                    format!("material {:?} has a {slot}, but the mesh has no texture coordinates (set mesh.uv to a projector)", o.material),
                ));
            }
            let name = o.name.clone().unwrap_or_else(|| format!("objects[{i}]"));
            objects.push(Object { name, mesh, material, transforms });
        }
        let curves = super::curve_meshes::add(&c, desc, &camera, &material_index, &mut meshes, &mut objects)?;
        check_built_triangles(&c, &meshes, &objects)?;
        let names: Vec<String> = objects.iter().map(|o| o.name.clone()).collect();
        let cells = super::cells::check(&desc.cells, &desc.portals, &names).map_err(|(k, p)| c.err(k, p))?;
        // The rasterizer and the Whitted tracer do not sample area lights: each flat emitter
        // lights their scenes as the spot light its far field is, unless its material says
        // it is only seen (`far_field_light = false`).
        let mut emitter_lights = Vec::new();
        let mut warnings = Vec::new();
        if matches!(desc.render.integrator, Integrator::Raster | Integrator::Whitted) {
            let explicit = lights.len();
            for o in objects.iter().filter(|o| materials[o.material].desc.far_field_light) {
                for (j, t) in o.transforms.iter().enumerate() {
                    let Some(l) = super::far_field::emitter_as_spot(&meshes[o.mesh], t, &materials[o.material].desc) else { continue };
                    let light = check_light(&c, lights.len(), &l)
                        .map_err(|e| c.err(format!("objects.{}", o.name), format!("as a light for {:?}: {e}", desc.render.integrator)))?;
                    let object = if o.transforms.len() > 1 { format!("{} (instance {j})", o.name) } else { o.name.clone() };
                    for (k, e) in lights[..explicit].iter().enumerate() {
                        if matches!(e.kind, LightKind::Point | LightKind::Spot)
                            && super::far_field::within_extent(&meshes[o.mesh], t, e.position)
                        {
                            warnings.push(format!(
                                "lights[{k}] sits within the emitter {object:?}, which also lights this {} scene as its far-field spot \
                                 light: that lamp's light is counted twice (set far_field_light = false on material {:?} to keep only lights[{k}])",
                                format!("{:?}", desc.render.integrator).to_lowercase(),
                                materials[o.material].name
                            ));
                        }
                    }
                    emitter_lights.push(EmitterLight { light: lights.len(), object });
                    lights.push(light);
                }
            }
        }
        for w in &warnings {
            log::warn!("{source}: {w}");
        }
        let billboards = desc.billboards.iter().enumerate().map(|(i, b)| check_billboards(&c, i, b, base)).collect::<Result<Vec<_>>>()?;
        super::particles::check_simulation(&desc.simulation).map_err(|(k, p)| c.err(format!("simulation.{k}"), p))?;
        let particles = desc
            .particles
            .iter()
            .enumerate()
            .map(|(i, p)| super::particles::check(p, &desc.simulation, base).map_err(|(k, e)| c.err(format!("particles[{i}].{k}"), e)))
            .collect::<Result<Vec<_>>>()?;
        let bounds = meshes.iter().map(Mesh::bounds).collect();
        let env_used = objects.iter().any(|o| materials[o.material].desc.environment != EnvironmentMode::None);
        let env_desc = desc.environment.clone().unwrap_or_default();
        let skybox = desc.environment.as_ref().is_some_and(|e| e.skybox);
        let environment = if env_used || skybox {
            if !(1..=4096).contains(&env_desc.size) {
                return Err(c.err("environment.size", format!("{} is not in 1..=4096", env_desc.size)));
            }
            let cube = match (&env_desc.faces, &env_desc.equirect) {
                (Some(_), Some(_)) => return Err(c.err("environment", "give faces or equirect, not both")),
                (Some(f), None) => {
                    let paths: Vec<PathBuf> = f.iter().map(|p| base.join(p)).collect();
                    let refs: [&Path; 6] = [&paths[0], &paths[1], &paths[2], &paths[3], &paths[4], &paths[5]];
                    environment::from_faces(&refs).map_err(|p| c.err("environment.faces", p))?
                }
                (None, Some(e)) => {
                    environment::from_equirect(&base.join(e), env_desc.size).map_err(|p| c.err("environment.equirect", p))?
                }
                (None, None) => {
                    let sun =
                        lights.iter().find(|l| l.kind == LightKind::Directional).map_or(DVec3::new(-0.3, -1.0, -0.4), |l| l.direction);
                    environment::procedural_sky(env_desc.size, sun.as_vec3())
                }
            };
            Some(cube)
        } else {
            None
        };
        if desc.render.ray_traced() || desc.render.integrator == Integrator::Radiosity {
            check_traceable(&c, desc, &objects, &materials)?;
        }
        if desc.render.integrator == Integrator::Radiosity {
            let emits = objects.iter().any(|o| !o.transforms.is_empty() && materials[o.material].desc.emits());
            if !emits {
                return Err(c.err(
                    "render.integrator",
                    "radiosity needs an emitter (a material with emissive > 0): its light comes from emissive surfaces only",
                ));
            }
        }
        let mut tangents: Vec<Option<Vec<[f32; 4]>>> = vec![None; meshes.len()];
        for o in &objects {
            if materials[o.material].maps[1].is_some() && tangents[o.mesh].is_none() {
                let t = surface::tangents(&meshes[o.mesh])
                    .ok_or_else(|| c.err(format!("objects.{}", o.name), "tangent generation failed for the normal map"))?;
                tangents[o.mesh] = Some(t);
            }
        }
        Ok(Scene {
            source: source.into(),
            output,
            camera,
            materials,
            lights,
            meshes,
            tangents,
            bounds,
            textures,
            objects,
            environment,
            skybox,
            billboards,
            particles,
            simulation: desc.simulation,
            render: desc.render.clone(),
            radiosity: desc.radiosity.clone(),
            tessellation: desc.tessellation.clone(),
            curves,
            cells,
            emitter_lights,
            warnings,
            load_time: start.elapsed(),
        })
    }

    /// Replaces the camera (for rendering the same scene from elsewhere).
    pub fn set_camera(&mut self, desc: &CameraDesc) -> Result<()> {
        let c = Ctx { file: &self.source, max_triangles: self.render.max_triangles };
        self.camera = Camera::from_desc(desc).map_err(|(k, p)| c.err(k, p))?;
        Ok(())
    }

    /// Replaces light `index`; whether it casts a shadow cannot change after loading.
    pub fn set_light(&mut self, index: usize, desc: &LightDesc) -> Result<()> {
        let c = Ctx { file: &self.source, max_triangles: self.render.max_triangles };
        let old = self.lights.get(index).ok_or_else(|| c.err(format!("lights[{index}]"), "no such light"))?;
        let new = check_light(&c, index, desc)?;
        if new.shadow != old.shadow || new.kind != old.kind {
            return Err(c.err(format!("lights[{index}]"), "a light's kind and shadow flag are fixed when the scene is loaded"));
        }
        self.lights[index] = new;
        Ok(())
    }

    pub fn instance_count(&self) -> usize {
        self.objects.iter().map(|o| o.transforms.len()).sum()
    }
}

/// What the ray tracer cannot draw yet is refused by name, rather than left out silently.
fn check_traceable(c: &Ctx, desc: &SceneDesc, objects: &[Object], materials: &[Material]) -> Result<()> {
    let integrator = format!("{:?}", desc.render.integrator).to_lowercase();
    if objects.is_empty() {
        return Err(c.err("objects", format!("the scene has no geometry for render.integrator = {integrator} to trace")));
    }
    if !desc.billboards.is_empty() {
        return Err(c.err("billboards", format!("billboards are drawn by the rasterizer only, not by render.integrator = {integrator}")));
    }
    if !desc.particles.is_empty() {
        return Err(c.err("particles", format!("particles are drawn by the rasterizer only, not by render.integrator = {integrator}")));
    }
    for o in objects {
        let m = &materials[o.material];
        if let Some(slot) = m.maps.iter().position(Option::is_some) {
            return Err(c.err(
                format!("materials.{}.{}", m.name, MAP_SLOTS[slot]),
                format!("texture maps are not sampled by render.integrator = {integrator} yet (procedural patterns are)"),
            ));
        }
    }
    Ok(())
}

fn check_output(c: &Ctx, o: &OutputDesc) -> Result<OutputDesc> {
    if o.width == 0 || o.height == 0 {
        return Err(c.err("output", format!("width and height must be at least 1, not {}x{}", o.width, o.height)));
    }
    if ![1, 2, 4, 8].contains(&o.supersampling) {
        return Err(c.err("output.supersampling", format!("{} is not 1, 2, 4 or 8", o.supersampling)));
    }
    if !(o.background.len() == 3 || o.background.len() == 4) || !o.background.iter().all(|v| v.is_finite()) {
        return Err(c.err("output.background", "give 3 or 4 finite numbers (linear RGB or RGBA)"));
    }
    if !(o.exposure > 0.0 && o.exposure.is_finite()) {
        return Err(c.err("output.exposure", format!("{} must be positive and finite", o.exposure)));
    }
    Ok(o.clone())
}

fn check_material(c: &Ctx, name: &str, m: &MaterialDesc) -> Result<Material> {
    let key = |k: &str| format!("materials.{name}.{k}");
    let diffuse = color(c, key("diffuse"), m.diffuse)?;
    color(c, key("specular"), m.specular)?;
    color(c, key("emissive"), m.emissive)?;
    if !(m.emissive_strength >= 0.0 && m.emissive_strength.is_finite()) {
        return Err(c.err(key("emissive_strength"), format!("{} must be finite and >= 0", m.emissive_strength)));
    }
    if m.emissive.iter().any(|e| !(e * m.emissive_strength).is_finite()) {
        return Err(c.err(key("emissive_strength"), "emissive times emissive_strength overflows f32"));
    }
    let ambient = match m.ambient {
        Some(a) => color(c, key("ambient"), a)?,
        None => diffuse,
    };
    if !(m.shininess >= 0.0 && m.shininess.is_finite()) {
        return Err(c.err(key("shininess"), format!("{} must be finite and >= 0", m.shininess)));
    }
    let roughness = match (m.roughness, m.gloss) {
        (Some(_), Some(_)) => return Err(c.err(key("gloss"), "give roughness or gloss (= 1 - roughness), not both")),
        (Some(r), None) => r,
        (None, Some(g)) => 1.0 - g,
        (None, None) => 0.5,
    };
    let unit = [("roughness", roughness), ("metallic", m.metallic), ("opacity", m.opacity), ("wrap", m.wrap)];
    for (k, v) in unit {
        if !(0.0..=1.0).contains(&v) {
            return Err(c.err(key(k), format!("{v} is not in [0, 1]")));
        }
    }
    for (k, v) in [("alpha_x", m.alpha_x), ("alpha_y", m.alpha_y)] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(c.err(key(k), format!("{v} must be positive and finite")));
        }
    }
    for (k, v) in [("displacement_scale", m.displacement_scale), ("displacement_midlevel", m.displacement_midlevel)] {
        if !v.is_finite() {
            return Err(c.err(key(k), format!("{v} must be finite")));
        }
    }
    if !(1..=super::displace::MAX_LEVEL).contains(&m.tessellation) {
        return Err(c.err(key("tessellation"), format!("{} is not in 1..={}", m.tessellation, super::displace::MAX_LEVEL)));
    }
    if m.environment != EnvironmentMode::None && matches!(m.model, ShadingModel::Gouraud | ShadingModel::Unlit) {
        return Err(c.err(key("environment"), "environment mapping needs a per-fragment lit model (not gouraud or unlit)"));
    }
    if !(m.ior >= 1.0 && m.ior <= 100.0) {
        return Err(c.err(key("ior"), format!("{} is not in [1, 100]", m.ior)));
    }
    if let Some(p) = &m.procedural {
        if m.model == ShadingModel::Gouraud {
            return Err(
                c.err(key("procedural"), "gouraud lights vertices, so it cannot use a procedural texture; use phong or blinn_phong")
            );
        }
        if !(p.scale.is_finite() && p.scale > 0.0 && p.turbulence.is_finite()) {
            return Err(c.err(key("procedural"), "scale must be positive and finite, turbulence finite"));
        }
        if !(1..=12).contains(&p.octaves) {
            return Err(c.err(key("procedural.octaves"), format!("{} is not in 1..=12", p.octaves)));
        }
        for (i, col) in p.colors.iter().enumerate() {
            color(c, key(&format!("procedural.colors[{i}]")), *col)?;
        }
    }
    for (k, v) in [("bump_scale", m.bump_scale), ("normal_scale", m.normal_scale)] {
        if !v.is_finite() {
            return Err(c.err(key(k), format!("{v} must be finite")));
        }
    }
    Ok(Material { name: name.into(), desc: m.clone(), ambient, roughness, maps: [None, None, None, None] })
}

fn check_sampling(c: &Ctx, key: &str, t: &TextureDesc) -> Result<()> {
    if !(1.0..=16.0).contains(&t.anisotropy) {
        return Err(c.err(format!("{key}.anisotropy"), format!("{} is not in [1, 16]", t.anisotropy)));
    }
    if !t.scale.iter().all(|v| v.is_finite() && *v != 0.0) {
        return Err(c.err(format!("{key}.scale"), "must be finite and non-zero"));
    }
    if t.file.as_os_str().is_empty() {
        return Err(c.err(format!("{key}.file"), "is required"));
    }
    Ok(())
}

pub const MAX_INTENSITY: f32 = 1e30;

fn check_light(c: &Ctx, i: usize, l: &LightDesc) -> Result<Light> {
    let key = |k: &str| format!("lights[{i}].{k}");
    color(c, key("color"), l.color)?;
    // 1e30 times the largest BRDF peak (GGX at the roughness floor, ~2e6) and a colour of
    // 1 stays below f32's maximum (3.4e38), so output is finite by construction.
    if !(l.intensity >= 0.0 && l.intensity <= MAX_INTENSITY) || l.color.iter().any(|c| *c > 1e3) {
        return Err(c.err(key("intensity"), format!("{} must be in [0, 1e30] (and color components at most 1e3)", l.intensity)));
    }
    let position = DVec3::from(l.position);
    if !position.is_finite() {
        return Err(c.err(key("position"), "has a NaN or infinite component"));
    }
    let dir = DVec3::from(l.direction);
    let needs_dir = matches!(l.kind, LightKind::Directional | LightKind::Spot);
    if needs_dir && !(dir.length() > 0.0 && dir.is_finite()) {
        return Err(c.err(key("direction"), "must be finite and non-zero"));
    }
    if !finite3(l.attenuation) || l.attenuation.iter().any(|v| *v < 0.0) || l.attenuation.iter().sum::<f32>() <= 0.0 {
        return Err(c.err(key("attenuation"), format!("{:?}: a, b, c must be >= 0 and not all 0", l.attenuation)));
    }
    // outer = 0 is a cone of zero width, which lights nothing (and casts no shadow).
    if l.kind == LightKind::Spot && !(l.inner_angle >= 0.0 && l.inner_angle <= l.outer_angle && l.outer_angle < 89.0) {
        return Err(c.err(
            key("outer_angle"),
            format!("spot cone angles need 0 <= inner ({}) <= outer ({}) < 89 degrees", l.inner_angle, l.outer_angle),
        ));
    }
    if l.kind == LightKind::Spot && !(l.exponent >= 0.0 && l.exponent.is_finite()) {
        return Err(c.err(key("exponent"), format!("{} must be finite and >= 0", l.exponent)));
    }
    if l.shadow && !needs_dir {
        return Err(c.err(key("shadow"), format!("shadows are cast by directional and spot lights, not {:?}", l.kind)));
    }
    if l.shadow && !(16..=16384).contains(&l.shadow_resolution) {
        return Err(c.err(key("shadow_resolution"), format!("{} is not in 16..=16384", l.shadow_resolution)));
    }
    let s = l.intensity;
    Ok(Light {
        kind: l.kind,
        radiance: [l.color[0] * s, l.color[1] * s, l.color[2] * s],
        position,
        direction: if needs_dir { dir.normalize() } else { DVec3::NEG_Y },
        attenuation: l.attenuation,
        cos_inner: l.inner_angle.to_radians().cos(),
        cos_outer: l.outer_angle.to_radians().cos(),
        outer_angle_degrees: l.outer_angle,
        exponent: l.exponent,
        shadow: l.shadow,
        shadow_resolution: l.shadow_resolution,
    })
}
