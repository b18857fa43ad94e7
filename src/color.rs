//! The sRGB transfer functions (IEC 61966-2-1) and luminance, pure: used by the GPU layer's
//! CPU mip fallback, the scene's height maps, the output encoder, emitters and error metrics.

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
