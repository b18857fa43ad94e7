//! The camera: placement in f64, a view rotation with the eye at the origin (everything
//! is drawn camera-relative), and a projection in Vulkan's conventions.

use glam::{DMat3, DMat4, DVec3, Mat4};

use super::desc::{CameraDesc, DepthMapping, Projection};
use super::transform::orthonormal_basis;
use crate::math;

#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    pub eye: DVec3,
    /// World to view, without translation: view = rotation * (world - eye).
    pub rotation: DMat3,
    pub projection: Projection,
    pub depth: DepthMapping,
    pub fov_y_degrees: f64,
    pub near: f64,
    pub far: Option<f64>,
    pub height: f64,
}

fn vec3(v: [f64; 3], what: &str) -> Result<DVec3, (String, String)> {
    let v = DVec3::from(v);
    if v.is_finite() {
        Ok(v)
    } else {
        Err((format!("camera.{what}"), "has a NaN or infinite component".into()))
    }
}

/// A look-at rotation. If `up` is parallel to the view direction, a valid up is chosen
/// from a robust basis of the view direction (and a warning logged) rather than NaN.
pub fn look_at_rotation(eye: DVec3, target: DVec3, up: DVec3) -> Result<DMat3, (String, String)> {
    let dir = target - eye;
    if !(dir.length() > 0.0) {
        return Err(("camera.target".into(), "equals the eye: there is no view direction".into()));
    }
    if !(up.length() > 0.0) {
        return Err(("camera.up".into(), "is the zero vector".into()));
    }
    let f = dir.normalize();
    let mut side = f.cross(up.normalize());
    if side.length() < 1e-9 {
        let (t, _) = orthonormal_basis(f);
        log::warn!("camera.up is parallel to the view direction; using {t:?} as up");
        side = f.cross(t);
    }
    let r = side.normalize();
    let u = r.cross(f);
    // Rows r, u, -f: the view looks down -z.
    Ok(DMat3::from_cols(r, u, -f).transpose())
}

impl Camera {
    pub fn from_desc(d: &CameraDesc) -> Result<Camera, (String, String)> {
        let key = |k: &str| format!("camera.{k}");
        if !(d.near > 0.0 && d.near.is_finite()) {
            return Err((key("near"), format!("{} must be positive and finite", d.near)));
        }
        if let Some(far) = d.far {
            if !(far > d.near && far.is_finite()) {
                return Err((key("far"), format!("{far} must be finite and beyond near ({})", d.near)));
            }
        }
        let (eye, rotation) = match d.transform {
            Some(rows) => {
                let m = DMat4::from_cols_array_2d(&rows).transpose();
                if !m.is_finite() {
                    return Err((key("transform"), "has a NaN or infinite entry".into()));
                }
                let r = DMat3::from_mat4(m);
                if !(r.determinant().abs() > 1e-12) {
                    return Err((key("transform"), "is singular".into()));
                }
                (m.w_axis.truncate(), r.inverse())
            }
            None => {
                let eye = vec3(d.eye, "eye")?;
                (eye, look_at_rotation(eye, vec3(d.target, "target")?, vec3(d.up, "up")?)?)
            }
        };
        let mut height = 0.0;
        match d.projection {
            Projection::Perspective => {
                if !(d.fov_y > 0.0 && d.fov_y < 180.0) {
                    return Err((key("fov_y"), format!("{} degrees is not in (0, 180)", d.fov_y)));
                }
                if d.far.is_none() && d.depth == DepthMapping::Conventional {
                    return Err((key("far"), "conventional depth needs a finite far plane".into()));
                }
            }
            Projection::Orthographic => {
                height = d.height.ok_or_else(|| (key("height"), "an orthographic camera needs its view height".into()))?;
                if !(height > 0.0 && height.is_finite()) {
                    return Err((key("height"), format!("{height} must be positive and finite")));
                }
                if d.far.is_none() {
                    return Err((key("far"), "an orthographic camera needs a far plane".into()));
                }
            }
        }
        Ok(Camera { eye, rotation, projection: d.projection, depth: d.depth, fov_y_degrees: d.fov_y, near: d.near, far: d.far, height })
    }

    pub fn reverse_z(&self) -> bool {
        self.depth == DepthMapping::ReverseZ
    }

    pub fn projection_matrix(&self, aspect: f64) -> Mat4 {
        match self.projection {
            Projection::Perspective => math::perspective(self.fov_y_degrees.to_radians(), aspect, self.near, self.far, self.reverse_z()),
            Projection::Orthographic => {
                math::orthographic(self.height, aspect, self.near, self.far.unwrap_or(self.near + 1.0), self.reverse_z())
            }
        }
    }

    /// World points to pixels of a `width` x `height` picture (x right, y down from the top
    /// left), through the view and projection in f64: what curves are flattened in.
    pub fn pixel_map(&self, width: u32, height: u32) -> impl Fn(glam::DVec3) -> glam::DVec2 {
        let m = self.projection_matrix(width as f64 / height as f64).as_dmat4() * self.view_relative();
        let (eye, size) = (self.eye, glam::DVec2::new(width as f64, height as f64));
        move |p| {
            let c = m * (p - eye).extend(1.0);
            (glam::DVec2::new(c.x, c.y) / c.w * 0.5 + 0.5) * size
        }
    }

    /// View matrix for camera-relative positions (the eye is the origin).
    pub fn view_relative(&self) -> DMat4 {
        DMat4::from_mat3(self.rotation)
    }

    /// The direction the camera looks, in world space.
    pub fn forward(&self) -> DVec3 {
        -self.rotation.transpose().z_axis
    }

    /// How far a camera-relative point is from the viewer, for painter's sorts (larger is
    /// farther): the distance to the eye in perspective, the depth along the view axis in an
    /// orthographic view, where every view ray is parallel and the eye's position along the
    /// axis must not change the order.
    pub fn sort_distance(&self, rel: DVec3) -> f64 {
        self.ortho_axis().map_or_else(|| rel.length(), |axis| rel.dot(axis))
    }

    /// The view direction of an orthographic camera, along which every view ray runs
    /// (`None` in perspective, where rays leave the eye).
    pub fn ortho_axis(&self) -> Option<DVec3> {
        (self.projection == Projection::Orthographic).then(|| self.forward())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parallel_up_gives_a_valid_camera() {
        let r = look_at_rotation(DVec3::ZERO, DVec3::new(0.0, -10.0, 0.0), DVec3::Y).unwrap();
        assert!(r.is_finite() && (r.determinant() - 1.0).abs() < 1e-12);
        assert!((r * DVec3::NEG_Y - DVec3::NEG_Z).length() < 1e-12, "looks down -z in view space");
        assert!(look_at_rotation(DVec3::ZERO, DVec3::X, DVec3::ZERO).unwrap_err().0 == "camera.up");
    }

    /// Painter's sorts in an orthographic view go by depth along the axis: a point off to the
    /// side is nearer the eye but not nearer the view plane, and moving the eye back along
    /// the axis must not change the order.
    #[test]
    fn orthographic_sorts_follow_depth_not_distance() {
        let (side, ahead) = (DVec3::new(10.0, 0.0, -5.0), DVec3::new(0.0, 0.0, -8.0));
        let persp = Camera::from_desc(&CameraDesc { eye: [0.0; 3], target: [0.0, 0.0, -1.0], ..Default::default() }).unwrap();
        assert!(persp.sort_distance(side) > persp.sort_distance(ahead), "farther from the eye");
        for back in [0.0, 100.0] {
            let ortho = Camera::from_desc(&CameraDesc {
                projection: Projection::Orthographic,
                eye: [0.0, 0.0, back],
                target: [0.0, 0.0, back - 1.0],
                height: Some(30.0),
                far: Some(200.0),
                ..Default::default()
            })
            .unwrap();
            let rel = |p: DVec3| p - DVec3::new(0.0, 0.0, back);
            assert!(ortho.sort_distance(rel(ahead)) > ortho.sort_distance(rel(side)), "deeper along the axis");
        }
    }

    #[test]
    fn bad_cameras_name_the_key() {
        let bad = |d: CameraDesc| Camera::from_desc(&d).unwrap_err().0;
        let base = CameraDesc::default();
        assert_eq!(bad(CameraDesc { fov_y: 180.0, ..base.clone() }), "camera.fov_y");
        assert_eq!(bad(CameraDesc { fov_y: 0.0, ..base.clone() }), "camera.fov_y");
        assert_eq!(bad(CameraDesc { near: 0.0, ..base.clone() }), "camera.near");
        assert_eq!(bad(CameraDesc { far: Some(0.05), ..base.clone() }), "camera.far");
        assert_eq!(bad(CameraDesc { eye: [f64::NAN, 0.0, 0.0], ..base.clone() }), "camera.eye");
        assert_eq!(bad(CameraDesc { projection: Projection::Orthographic, far: Some(10.0), ..base.clone() }), "camera.height");
    }
}
