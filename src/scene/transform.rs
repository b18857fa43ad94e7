//! Placement in f64: object transforms, robust rotation about an arbitrary axis, normal
//! matrices. Everything is made camera-relative before it becomes f32 for the GPU.

use glam::{DMat3, DMat4, DQuat, DVec3};

use super::desc::{RotationDesc, ScaleDesc, TransformDesc};

/// Two unit vectors that with `n` (unit) form a right-handed orthonormal basis, without a
/// branch on which axis `n` is near (Duff et al. 2017, "Building an Orthonormal Basis,
/// Revisited"): no loss of precision when `n` is nearly parallel to any axis.
pub fn orthonormal_basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1.0f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let t = DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let s = DVec3::new(b, sign + n.y * n.y * a, -n.y);
    (t, s)
}

/// Rotation by `angle` radians about `axis` (any length > 0): change to a basis whose third
/// axis is `axis`, rotate about it, change back.
pub fn axis_angle(axis: DVec3, angle: f64) -> Option<DMat3> {
    let len = axis.length();
    if !(len > 0.0 && len.is_finite() && angle.is_finite()) {
        return None;
    }
    let w = axis / len;
    let (u, v) = orthonormal_basis(w);
    let basis = DMat3::from_cols(u, v, w);
    Some(basis * DMat3::from_rotation_z(angle) * basis.transpose())
}

fn finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// The rotation a description names; `Err` says what is wrong with it.
pub fn rotation(r: &RotationDesc) -> Result<DMat3, String> {
    let given = [r.euler.is_some(), r.axis.is_some() || r.angle.is_some(), r.quaternion.is_some()];
    if given.iter().filter(|g| **g).count() != 1 {
        return Err("give exactly one of euler, axis + angle, quaternion".into());
    }
    if let Some([x, y, z]) = r.euler {
        if !finite(&[x, y, z]) {
            return Err("euler angles must be finite".into());
        }
        return Ok(DMat3::from_rotation_z(z.to_radians())
            * DMat3::from_rotation_y(y.to_radians())
            * DMat3::from_rotation_x(x.to_radians()));
    }
    if let Some(q) = r.quaternion {
        let q = DQuat::from_xyzw(q[0], q[1], q[2], q[3]);
        let len = q.length();
        if !(len > 0.0 && len.is_finite()) {
            return Err("quaternion must be finite and non-zero".into());
        }
        return Ok(DMat3::from_quat(q / len));
    }
    let (Some(axis), Some(angle)) = (r.axis, r.angle) else {
        return Err("axis and angle go together".into());
    };
    axis_angle(DVec3::from(axis), angle.to_radians()).ok_or_else(|| "axis must be finite and non-zero, angle finite".into())
}

/// The object-to-world matrix of a description: translate * rotate * scale, or its matrix.
pub fn matrix(t: &TransformDesc) -> Result<DMat4, String> {
    if let Some(rows) = t.matrix {
        if t.rotate.is_some() || t.translate != [0.0; 3] || t.scale != ScaleDesc::Uniform(1.0) {
            return Err("matrix replaces translate, rotate and scale: give one or the others".into());
        }
        let m = DMat4::from_cols_array_2d(&rows).transpose();
        if !m.is_finite() {
            return Err("matrix has a NaN or infinite entry".into());
        }
        return Ok(m);
    }
    if !finite(&t.translate) {
        return Err("translate has a NaN or infinite component".into());
    }
    let scale = match t.scale {
        ScaleDesc::Uniform(s) => DVec3::splat(s),
        ScaleDesc::PerAxis(s) => DVec3::from(s),
    };
    if !scale.is_finite() {
        return Err("scale has a NaN or infinite component".into());
    }
    let rot = match &t.rotate {
        Some(r) => rotation(r)?,
        None => DMat3::IDENTITY,
    };
    Ok(DMat4::from_translation(DVec3::from(t.translate)) * DMat4::from_mat3(rot) * DMat4::from_scale(scale))
}

/// The matrix that transforms normals: the inverse transpose of the upper 3x3, which stays
/// correct under non-uniform scale. `None` when the matrix is singular (a zero scale).
pub fn normal_matrix(m: &DMat4) -> Option<DMat3> {
    let m3 = DMat3::from_mat4(*m);
    let det = m3.determinant();
    if !(det.abs() > 1e-300) || !det.is_finite() {
        return None;
    }
    Some(m3.inverse().transpose())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_is_orthonormal_even_near_the_axes() {
        for n in [DVec3::Z, DVec3::NEG_Z, DVec3::X, DVec3::new(1e-12, 1e-12, -1.0).normalize(), DVec3::new(0.3, -0.4, 0.866).normalize()] {
            let (t, s) = orthonormal_basis(n);
            for (a, b) in [(t, s), (t, n), (s, n)] {
                assert!(a.dot(b).abs() < 1e-12, "{n:?}");
            }
            assert!((t.length() - 1.0).abs() < 1e-12 && (s.length() - 1.0).abs() < 1e-12);
            assert!((t.cross(s) - n).length() < 1e-12, "right-handed for {n:?}");
        }
    }

    #[test]
    fn axis_angle_matches_the_quaternion_and_leaves_the_axis_fixed() {
        let axis = DVec3::new(1.0, 2.0, -0.5);
        let r = axis_angle(axis, 0.7).unwrap();
        let q = DMat3::from_quat(DQuat::from_axis_angle(axis.normalize(), 0.7));
        assert!((r - q).to_cols_array().iter().all(|d| d.abs() < 1e-12));
        assert!((r * axis - axis).length() < 1e-12);
        assert!(axis_angle(DVec3::ZERO, 1.0).is_none());
        assert!(axis_angle(DVec3::new(f64::NAN, 0.0, 1.0), 1.0).is_none());
    }

    #[test]
    fn normal_matrix_keeps_normals_perpendicular_under_nonuniform_scale() {
        let m = DMat4::from_scale(DVec3::new(4.0, 1.0, 1.0)) * DMat4::from_rotation_z(0.3);
        let n = normal_matrix(&m).unwrap();
        // A surface with normal (1,1,0)/sqrt2 contains the tangent (1,-1,0).
        let (normal, tangent) = (DVec3::new(1.0, 1.0, 0.0), DVec3::new(1.0, -1.0, 0.0));
        let (n2, t2) = (n * normal, DMat3::from_mat4(m) * tangent);
        assert!(n2.dot(t2).abs() < 1e-12);
        assert!(normal_matrix(&DMat4::from_scale(DVec3::new(1.0, 0.0, 1.0))).is_none());
    }

    #[test]
    fn transforms_reject_nan_and_ambiguity() {
        let t = TransformDesc { translate: [f64::NAN, 0.0, 0.0], ..Default::default() };
        assert!(matrix(&t).unwrap_err().contains("NaN"));
        let t = TransformDesc { matrix: Some([[1.0, 0.0, 0.0, 0.0]; 4]), translate: [1.0, 0.0, 0.0], ..Default::default() };
        assert!(matrix(&t).unwrap_err().contains("one or the others"));
        let r = RotationDesc { euler: Some([0.0; 3]), quaternion: Some([0.0, 0.0, 0.0, 1.0]), ..Default::default() };
        assert!(rotation(&r).unwrap_err().contains("exactly one"));
        let rows = [[1.0, 0.0, 0.0, 5.0], [0.0, 1.0, 0.0, 6.0], [0.0, 0.0, 1.0, 7.0], [0.0, 0.0, 0.0, 1.0]];
        let m = matrix(&TransformDesc { matrix: Some(rows), ..Default::default() }).unwrap();
        assert_eq!(m.w_axis.truncate(), DVec3::new(5.0, 6.0, 7.0), "matrix rows as written");
    }
}
