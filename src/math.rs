//! Projection matrices in Vulkan's conventions: clip-space y points down, depth is 0..1.
//! Ashlar uses reverse-Z (near maps to depth 1, far to 0), which spreads float32 depth
//! precision evenly in relative terms.

use glam::{Mat4, Vec3};

use crate::error::{Error, Result};

/// Flips y so that world "up" is up in the picture under Vulkan's y-down clip space.
const FLIP_Y: Mat4 = Mat4::from_cols_array(&[1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);

/// A right-handed perspective projection with reverse-Z and an infinite far plane.
pub fn perspective_reverse_z(fov_y_radians: f32, aspect: f32, near: f32) -> Result<Mat4> {
    if !(fov_y_radians > 0.0 && fov_y_radians < std::f32::consts::PI) {
        return Err(Error::invalid("camera fov", format!("{} degrees is not in (0, 180)", fov_y_radians.to_degrees())));
    }
    if !(near > 0.0 && near.is_finite()) {
        return Err(Error::invalid("camera near", format!("{near} must be positive and finite")));
    }
    if !(aspect > 0.0 && aspect.is_finite()) {
        return Err(Error::invalid("camera aspect", format!("{aspect} must be positive and finite")));
    }
    Ok(FLIP_Y * Mat4::perspective_infinite_reverse_rh(fov_y_radians, aspect, near))
}

/// A right-handed view matrix looking from `eye` at `target`.
pub fn look_at(eye: Vec3, target: Vec3, up: Vec3) -> Result<Mat4> {
    let dir = target - eye;
    if !(dir.length_squared() > 0.0) || !eye.is_finite() || !target.is_finite() {
        return Err(Error::invalid("camera", "eye and target must be finite and distinct"));
    }
    if !(dir.normalize().cross(up).length_squared() > 1e-12) {
        return Err(Error::invalid("camera up", "up must be non-zero and not parallel to the view direction"));
    }
    Ok(Mat4::look_at_rh(eye, target, up))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec4;

    #[test]
    fn reverse_z_maps_near_to_one_and_far_to_zero() {
        let p = perspective_reverse_z(60f32.to_radians(), 1.0, 0.1).unwrap();
        let near = p * Vec4::new(0.0, 0.0, -0.1, 1.0);
        let far = p * Vec4::new(0.0, 0.0, -1e9, 1.0);
        assert!((near.z / near.w - 1.0).abs() < 1e-6);
        assert!((far.z / far.w).abs() < 1e-6);
    }

    #[test]
    fn world_up_is_clip_y_negative() {
        let p = perspective_reverse_z(60f32.to_radians(), 1.0, 0.1).unwrap();
        let up = p * Vec4::new(0.0, 1.0, -2.0, 1.0);
        assert!(up.y / up.w < 0.0, "up must map to the top of the image (negative clip y)");
    }

    #[test]
    fn bad_cameras_are_errors() {
        assert!(perspective_reverse_z(0.0, 1.0, 0.1).is_err());
        assert!(perspective_reverse_z(std::f32::consts::PI, 1.0, 0.1).is_err());
        assert!(perspective_reverse_z(1.0, 1.0, 0.0).unwrap_err().to_string().contains("near"));
        assert!(look_at(Vec3::ZERO, Vec3::Z, Vec3::Z).unwrap_err().to_string().contains("parallel"));
        assert!(look_at(Vec3::ZERO, Vec3::ZERO, Vec3::Y).is_err());
    }
}
