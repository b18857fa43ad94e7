//! The view frustum as planes, for culling: the camera's, or narrowed to what a portal lets
//! through (`portals`). Pure geometry in view space; the frame's culling and portal
//! culling both use it.

use glam::DVec3;

use crate::scene::{Camera, Projection};

/// Planes `n . p + d >= 0` bounding what the camera sees, in view space: the near and far
/// planes, then the sides (through the eye for a perspective camera). Portal culling
/// narrows the sides to what a portal lets through.
#[derive(Debug, Clone, PartialEq)]
pub struct Frustum {
    planes: Vec<(DVec3, f64)>,
    depth_planes: usize,
}

impl Frustum {
    pub fn new(camera: &Camera, aspect: f64) -> Frustum {
        let mut planes = vec![(DVec3::NEG_Z, -camera.near)];
        if let Some(far) = camera.far {
            planes.push((DVec3::Z, far));
        }
        let depth_planes = planes.len();
        match camera.projection {
            Projection::Perspective => {
                let ty = (camera.fov_y_degrees.to_radians() / 2.0).tan();
                let tx = ty * aspect;
                // Side planes through the eye; inward normals, normalized.
                for n in [DVec3::new(-1.0, 0.0, -tx), DVec3::new(1.0, 0.0, -tx), DVec3::new(0.0, -1.0, -ty), DVec3::new(0.0, 1.0, -ty)] {
                    planes.push((n.normalize(), 0.0));
                }
            }
            Projection::Orthographic => {
                let (hx, hy) = (camera.height * aspect / 2.0, camera.height / 2.0);
                planes.extend([(DVec3::NEG_X, hx), (DVec3::X, hx), (DVec3::NEG_Y, hy), (DVec3::Y, hy)]);
            }
        }
        Frustum { planes, depth_planes }
    }

    /// Whether a sphere (view space) may be visible.
    pub fn sees(&self, center: DVec3, radius: f64) -> bool {
        self.planes.iter().all(|(n, d)| n.dot(center) + d >= -radius)
    }

    /// The side planes.
    pub fn sides(&self) -> &[(DVec3, f64)] {
        &self.planes[self.depth_planes..]
    }

    /// The same near and far planes with other sides.
    pub fn with_sides(&self, sides: impl IntoIterator<Item = (DVec3, f64)>) -> Frustum {
        let mut planes = self.planes[..self.depth_planes].to_vec();
        planes.extend(sides);
        Frustum { planes, depth_planes: self.depth_planes }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::CameraDesc;

    #[test]
    fn frustum_keeps_what_is_in_front_and_drops_what_is_not() {
        let cam = Camera::from_desc(&CameraDesc::default()).unwrap();
        let f = Frustum::new(&cam, 1.0);
        assert!(f.sees(DVec3::new(0.0, 0.0, -5.0), 1.0));
        assert!(!f.sees(DVec3::new(0.0, 0.0, 5.0), 1.0), "behind the eye");
        assert!(!f.sees(DVec3::new(100.0, 0.0, -5.0), 1.0), "far to the right");
        assert!(f.sees(DVec3::new(2.5, 0.0, -5.0), 1.0), "straddles the right plane");
        assert!(!f.sees(DVec3::new(0.0, 0.0, -0.01), 0.005), "in front of the near plane");
    }
}
