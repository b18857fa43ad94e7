//! The sRGB transfer functions (IEC 61966-2-1) and luminance, pure: used by the GPU layer's
//! CPU mip fallback, the scene's height maps and environment maps, the output encoder,
//! emitters and error metrics.

/// An sRGB-encoded value in [0, 1] to linear.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The luminance of linear sRGB (Rec. 709 weights), as the shaders weigh it too.
pub fn luminance(c: [f64; 3]) -> f64 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// A linear value to sRGB encoding; clamped to [0, 1], NaN to 0.
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    if c <= 0.003_130_8 {
        c * 12.92
    } else if c >= 1.0 {
        1.0 // the formula gives 0.99999994 in f32
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// An 8-bit sRGB image to linear float (alpha linear already): how pixels read back from an
/// sRGB target and environment faces loaded from 8-bit files become radiance.
pub fn srgb8_to_linear(img: &image::RgbaImage) -> image::Rgba32FImage {
    image::Rgba32FImage::from_fn(img.width(), img.height(), |x, y| {
        let p = img.get_pixel(x, y).0;
        let f = |v: u8| srgb_to_linear(v as f32 / 255.0);
        image::Rgba([f(p[0]), f(p[1]), f(p[2]), p[3] as f32 / 255.0])
    })
}
