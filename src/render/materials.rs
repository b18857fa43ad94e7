//! What a scene's materials sample on the GPU: the textures drawn materials use (each
//! uploaded once, with its mip chain where a map samples it with mipmaps) and each such
//! material's descriptor set of maps (set 1) with its samplers.

use super::plan::{FramePlan, PipelineKey};
use super::stats::RenderStats;
use crate::error::{Error, Result};
use crate::gpu::descriptor::{DescriptorSets, Resource};
use crate::gpu::sampler::{Border, Filter, Wrap};
use crate::gpu::{upload, Commands, Context, Image, Pipeline, Sampler, SamplerDesc};
use crate::scene::{BorderColor, FilterMode, MapRef, Material, MipMode, Scene, TextureDesc, WrapMode, DISPLACEMENT_SLOT, MAP_SLOTS};

/// A material's maps: their descriptor set (set 1) and samplers. The images live in the
/// renderer's texture list.
pub struct MaterialMaps {
    pub sets: DescriptorSets,
    _samplers: Vec<Sampler>,
}

fn sampler_desc(t: &TextureDesc) -> SamplerDesc {
    let filter = |f: FilterMode| if f == FilterMode::Nearest { Filter::Nearest } else { Filter::Linear };
    SamplerDesc {
        mag: filter(t.mag_filter),
        min: filter(t.min_filter),
        mipmap: if t.mipmap == MipMode::Linear { Filter::Linear } else { Filter::Nearest },
        wrap: match t.wrap {
            WrapMode::Repeat => Wrap::Repeat,
            WrapMode::MirroredRepeat => Wrap::MirroredRepeat,
            WrapMode::ClampToEdge => Wrap::ClampToEdge,
            WrapMode::ClampToBorder => Wrap::ClampToBorder,
        },
        anisotropy: t.anisotropy,
        compare: None,
        border: match t.border {
            BorderColor::TransparentBlack => Border::TransparentBlack,
            BorderColor::Black => Border::Black,
            BorderColor::White => Border::White,
        },
        base_level_only: t.mipmap == MipMode::None,
    }
}

/// A material's maps that are sampled on the GPU: the displacement map only when tessellating.
fn gpu_maps(m: &Material, tessellate: bool) -> Vec<(usize, MapRef)> {
    m.maps
        .iter()
        .enumerate()
        .filter_map(|(slot, r)| r.clone().filter(|_| tessellate || slot != DISPLACEMENT_SLOT).map(|r| (slot, r)))
        .collect()
}

/// Per material, whether some object draws with it.
pub fn used(scene: &Scene) -> Vec<bool> {
    (0..scene.materials.len()).map(|i| scene.objects.iter().any(|o| o.material == i)).collect()
}

/// The key of the first map that samples texture `ti`, for errors.
fn map_key(scene: &Scene, ti: usize) -> String {
    scene
        .materials
        .iter()
        .find_map(|m| {
            m.maps
                .iter()
                .enumerate()
                .find_map(|(slot, r)| r.as_ref().filter(|r| r.texture == ti).map(|_| format!("materials.{}.{}", m.name, MAP_SLOTS[slot])))
        })
        .unwrap_or_else(|| "materials".into())
}

/// Uploads each texture that a drawn material samples, once; `None` for the others.
pub fn upload_textures(
    ctx: &Context,
    scene: &Scene,
    used: &[bool],
    tessellate: bool,
    commands: &mut Commands,
    stats: &mut RenderStats,
) -> Result<Vec<Option<Image>>> {
    let dev = ctx.device();
    let mut textures = Vec::new();
    for (ti, t) in scene.textures.iter().enumerate() {
        let needed = scene.materials.iter().zip(used).any(|(m, u)| *u && gpu_maps(m, tessellate).iter().any(|(_, r)| r.texture == ti));
        if !needed {
            textures.push(None);
            continue;
        }
        let d = &t.data;
        let limit = ctx.info().max_image_dimension_2d;
        if d.width > limit || d.height > limit {
            return Err(Error::Scene {
                file: scene.source.clone(),
                key: map_key(scene, ti),
                problem: format!("{} is {}x{}, above the device limit maxImageDimension2D = {limit}", t.path.display(), d.width, d.height),
            });
        }
        let name = t.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let (img, path) = upload::mipmapped_texture(dev, commands, d.width, d.height, d.format, &d.pixels, t.mipmapped, &name)?;
        stats.resources.push((
            format!("texture {name} {}x{} {:?}, {} levels ({path:?})", d.width, d.height, d.format, img.desc.mip_levels),
            img.memory_size(),
        ));
        textures.push(Some(img));
    }
    Ok(textures)
}

/// Set 1 of each drawn material with maps, from the layout of its forward pipeline
/// (`pipelines[i]` built for `plan.pipelines[i]`); `None` for the others.
pub fn material_maps(
    ctx: &Context,
    scene: &Scene,
    plan: &FramePlan,
    pipelines: &[&Pipeline],
    used: &[bool],
    textures: &[Option<Image>],
    tessellate: bool,
) -> Result<Vec<Option<MaterialMaps>>> {
    let dev = ctx.device();
    let mut material_maps = Vec::new();
    for (mi, m) in scene.materials.iter().enumerate() {
        let pipeline = plan
            .pipelines
            .iter()
            .position(|k| PipelineKey { patches: false, ..*k } == PipelineKey::of(m))
            .filter(|p| used[mi] && plan.pipelines[*p].has_map_set(tessellate));
        let Some(pi) = pipeline else {
            material_maps.push(None);
            continue;
        };
        let layout = pipelines[pi]
            .set_layouts
            .get(1)
            .ok_or_else(|| Error::LayoutMismatch(format!("pipeline {} has no set 1 for maps", plan.pipelines[pi].name())))?;
        let sets = DescriptorSets::new(dev, layout, 1, &format!("material {} maps", m.name))?;
        let mut samplers = Vec::new();
        for (slot, map) in gpu_maps(m, tessellate) {
            samplers.push((slot, Sampler::new(dev, sampler_desc(&map.sampling), &format!("{} {}", m.name, MAP_SLOTS[slot]))?, map.texture));
        }
        let mut writes = Vec::new();
        for (slot, sampler, texture) in &samplers {
            let image = textures[*texture].as_ref().ok_or_else(|| Error::invalid("texture", "a used texture was not uploaded"))?;
            writes.push((*slot as u32, Resource::Texture(image, sampler)));
        }
        sets.write(0, &writes)?;
        material_maps.push(Some(MaterialMaps { sets, _samplers: samplers.into_iter().map(|(_, s, _)| s).collect() }));
    }
    Ok(material_maps)
}
