//! The sRGB transfer functions (IEC 61966-2-1), pure: used by the GPU layer's CPU mip
//! fallback, the scene's height maps and the output encoder alike.

/// An sRGB-encoded value in [0, 1] to linear.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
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
