//! Projection matrices in Vulkan's conventions: clip-space y points down, depth is 0..1.
//! Ashlar uses reverse-Z (near maps to depth 1, far to 0), which spreads float32 depth
//! precision evenly in relative terms.

use glam::{Mat4, Vec3};

use crate::error::{Error, Result};

/// Flips y so that world "up" is up in the picture under Vulkan's y-down clip space.
const FLIP_Y: Mat4 = Mat4::from_cols_array(&[1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);

/// A right-handed perspective projection (view looks down -z) in Vulkan's conventions.
/// `far: None` is an infinite far plane. `reverse`: near -> depth 1, far -> 0.
pub fn perspective(fov_y_radians: f64, aspect: f64, near: f64, far: Option<f64>, reverse: bool) -> Mat4 {
    let f = 1.0 / (fov_y_radians / 2.0).tan();
    // clip.z = a * z + b, clip.w = -z; solved for depth(-near) and depth(-far).
    let (a, b) = match (far, reverse) {
        (None, true) => (0.0, near),
        (None, false) => (-1.0, -near),
        (Some(far), true) => (near / (far - near), near * far / (far - near)),
        (Some(far), false) => (far / (near - far), near * far / (near - far)),
    };
    let m = glam::DMat4::from_cols_array(&[f / aspect, 0.0, 0.0, 0.0, 0.0, -f, 0.0, 0.0, 0.0, 0.0, a, -1.0, 0.0, 0.0, b, 0.0]);
    m.as_mat4()
}

/// A right-handed orthographic projection of a view volume `height` tall.
pub fn orthographic(height: f64, aspect: f64, near: f64, far: f64, reverse: bool) -> Mat4 {
    let (sx, sy) = (2.0 / (height * aspect), 2.0 / height);
    let (a, b) = if reverse { (1.0 / (far - near), far / (far - near)) } else { (-1.0 / (far - near), -near / (far - near)) };
    glam::DMat4::from_cols_array(&[sx, 0.0, 0.0, 0.0, 0.0, -sy, 0.0, 0.0, 0.0, 0.0, a, 0.0, 0.0, 0.0, b, 1.0]).as_mat4()
}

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
    fn general_projections_hit_their_planes() {
        let depth = |p: Mat4, z: f32| {
            let c = p * Vec4::new(0.0, 0.0, z, 1.0);
            c.z / c.w
        };
        let fov = 50f64.to_radians();
        for (reverse, near_d, far_d) in [(true, 1.0, 0.0), (false, 0.0, 1.0)] {
            let p = perspective(fov, 1.5, 0.5, Some(100.0), reverse);
            assert!((depth(p, -0.5) - near_d).abs() < 1e-6 && (depth(p, -100.0) - far_d).abs() < 1e-5);
            let o = orthographic(4.0, 1.5, 0.5, 100.0, reverse);
            assert!((depth(o, -0.5) - near_d).abs() < 1e-6 && (depth(o, -100.0) - far_d).abs() < 1e-5);
            let top = o * Vec4::new(0.0, 2.0, -1.0, 1.0);
            assert!((top.y + 1.0).abs() < 1e-6, "the top of the ortho volume is clip y = -1");
        }
        let inf = perspective(fov, 1.0, 0.1, None, true);
        let glam = FLIP_Y * Mat4::perspective_infinite_reverse_rh(fov as f32, 1.0, 0.1);
        assert!(inf.abs_diff_eq(glam, 1e-6));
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
