//! The end of every frame, whichever integrator drew it: the pixels from the device into
//! the caller's `Pixels`, as they are (8-bit or float) or tone mapped and encoded on the CPU,
//! reusing the caller's memory where it already has the output's size and kind.

use image::{Rgba32FImage, RgbaImage};

use super::plan::Post;
use crate::error::{Error, Result};
use crate::gpu::readback::Readback;
use crate::output::{self, Pixels};

/// Where a frame's pixels are on the host after its fence.
pub(crate) enum Source<'a> {
    /// A target's readback buffer (8-bit or float).
    Readback(&'a Readback),
    /// Float RGBA, row by row (a ray tracer's output buffer).
    Floats(&'a [f32]),
}

impl Source<'_> {
    fn floats_into(&self, img: &mut Rgba32FImage) -> Result<()> {
        match self {
            Source::Readback(r) => r.rgba32f_into(img),
            Source::Floats(f) if f.len() >= img.len() => {
                let n = img.len();
                img.copy_from_slice(&f[..n]);
                Ok(())
            }
            Source::Floats(f) => Err(Error::invalid("frame pixels", format!("{} floats, fewer than the output's {}", f.len(), img.len()))),
        }
    }
}

/// Delivers the frame in `src` (`w` x `h`) into `out` as `post` says. Float pixels on their
/// way to 8 bits go through `scratch`, kept by the renderer: no allocation per frame.
pub(crate) fn deliver(post: Post, (w, h): (u32, u32), src: Source<'_>, scratch: &mut Option<Rgba32FImage>, out: &mut Pixels) -> Result<()> {
    match (post, src, &mut *out) {
        (Post::None, Source::Readback(r), Pixels::Ldr(img)) if img.dimensions() == (w, h) => r.rgba8_into(img),
        (Post::None, Source::Readback(r), _) => {
            let mut img = RgbaImage::new(w, h);
            r.rgba8_into(&mut img)?;
            *out = Pixels::Ldr(img);
            Ok(())
        }
        // Float sources have no 8-bit form: as they are.
        (Post::None | Post::Hdr, src, Pixels::Hdr(img)) if img.dimensions() == (w, h) => src.floats_into(img),
        (Post::None | Post::Hdr, src, _) => {
            let mut img = Rgba32FImage::new(w, h);
            src.floats_into(&mut img)?;
            *out = Pixels::Hdr(img);
            Ok(())
        }
        (Post::Encode { tonemap, exposure, encoding }, src, out) => {
            let hdr = scratch.get_or_insert_with(|| Rgba32FImage::new(w, h));
            src.floats_into(hdr)?;
            match out {
                Pixels::Ldr(img) if img.dimensions() == (w, h) => output::encode_into(hdr, tonemap, exposure, encoding, img),
                out => *out = Pixels::Ldr(output::encode(hdr, tonemap, exposure, encoding)),
            }
            Ok(())
        }
    }
}
