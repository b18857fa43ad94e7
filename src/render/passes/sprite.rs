//! Sprites for billboards and particles: an RGBA image with its mip chain and a
//! clamp-to-edge sampler, listed in the statistics.

use crate::error::Result;
use crate::gpu::sampler::Wrap;
use crate::gpu::{upload, Commands, Context, Image, Sampler, SamplerDesc};
use crate::render::stats::RenderStats;
use crate::scene::texture::TextureData;

pub fn upload(ctx: &Context, commands: &mut Commands, t: &TextureData, name: &str, stats: &mut RenderStats) -> Result<(Image, Sampler)> {
    let dev = ctx.device();
    let (image, path) = upload::mipmapped_texture(dev, commands, t.width, t.height, t.format, &t.pixels, true, name)?;
    stats
        .resources
        .push((format!("{name} sprite {}x{}, {} levels ({path:?})", t.width, t.height, image.desc.mip_levels), t.pixels.len() as u64));
    let sampler = Sampler::new(dev, SamplerDesc { wrap: Wrap::ClampToEdge, ..Default::default() }, name)?;
    Ok((image, sampler))
}
