//! Cubic curve segments in the classic forms, all through one evaluator: p(t) = T M G with
//! T = (t^3, t^2, t, 1), M the form's 4x4 basis matrix and G its four geometry points. A new
//! form is one matrix. Continuity of a polyline of segments sharing geometry as each form
//! is used: interpolating C0 (C1 only by construction of the points), Hermite C1 (shared
//! end point and tangent), Bezier C0 (G1 / C1 when the control points either side of a
//! joint are collinear / equally spaced), uniform B-spline C2 (segments on a sliding window
//! of points), Catmull-Rom C1 (sliding window; passes through the inner points).

use glam::DVec3;

/// The forms of a cubic segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Basis {
    /// Through all four points, at t = 0, 1/3, 2/3, 1 (the seed's interpolating curve).
    Interpolating,
    /// Geometry: p0, p1, the tangents at p0 and p1.
    Hermite,
    /// Geometry: four control points; through the first and the last.
    Bezier,
    /// Uniform cubic B-spline: approximates, C2 along a sliding window.
    BSpline,
    /// Cardinal spline through p1 and p2, tangents (1 - tension) (p2 - p0) / 2 and
    /// (1 - tension) (p3 - p1) / 2; tension 0 is Catmull-Rom.
    CatmullRom { tension: f64 },
}

/// Row-major 4x4: p(t) = [t^3 t^2 t 1] M [g0 g1 g2 g3]^T.
pub type Matrix = [[f64; 4]; 4];

impl Basis {
    pub fn matrix(self) -> Matrix {
        match self {
            // The inverse of the power-basis matrix sampled at t = 0, 1/3, 2/3, 1.
            Basis::Interpolating => [[-4.5, 13.5, -13.5, 4.5], [9.0, -22.5, 18.0, -4.5], [-5.5, 9.0, -4.5, 1.0], [1.0, 0.0, 0.0, 0.0]],
            Basis::Hermite => [[2.0, -2.0, 1.0, 1.0], [-3.0, 3.0, -2.0, -1.0], [0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, 0.0]],
            Basis::Bezier => [[-1.0, 3.0, -3.0, 1.0], [3.0, -6.0, 3.0, 0.0], [-3.0, 3.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]],
            Basis::BSpline => {
                let s = 1.0 / 6.0;
                [[-s, 3.0 * s, -3.0 * s, s], [3.0 * s, -6.0 * s, 3.0 * s, 0.0], [-3.0 * s, 0.0, 3.0 * s, 0.0], [s, 4.0 * s, s, 0.0]]
            }
            Basis::CatmullRom { tension } => {
                let s = (1.0 - tension) / 2.0;
                [[-s, 2.0 - s, s - 2.0, s], [2.0 * s, s - 3.0, 3.0 - 2.0 * s, -s], [-s, 0.0, s, 0.0], [0.0, 1.0, 0.0, 0.0]]
            }
        }
    }
}

/// One cubic segment: a form and its four geometry points (for Hermite, two points and two
/// tangents).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cubic {
    pub basis: Basis,
    pub geometry: [DVec3; 4],
    /// M G, the power-basis coefficients of t^3, t^2, t, 1.
    coefficients: [DVec3; 4],
}

impl Cubic {
    pub fn new(basis: Basis, geometry: [DVec3; 4]) -> Cubic {
        let m = basis.matrix();
        let coefficients = m.map(|row| (0..4).map(|k| geometry[k] * row[k]).sum());
        Cubic { basis, geometry, coefficients }
    }

    /// p(t), by Horner's rule on the power basis.
    pub fn point(&self, t: f64) -> DVec3 {
        let [a, b, c, d] = self.coefficients;
        ((a * t + b) * t + c) * t + d
    }

    /// dp/dt.
    pub fn tangent(&self, t: f64) -> DVec3 {
        let [a, b, c, _] = self.coefficients;
        (a * (3.0 * t) + b * 2.0) * t + c
    }

    /// d2p/dt2.
    pub fn second_derivative(&self, t: f64) -> DVec3 {
        let [a, b, _, _] = self.coefficients;
        a * (6.0 * t) + b * 2.0
    }

    /// The same curve as a Bezier segment: its control points, p0, p0 + p'(0)/3,
    /// p1 - p'(1)/3, p1 (for drawing control polygons and exact conversion).
    pub fn to_bezier(&self) -> [DVec3; 4] {
        let (p0, p1) = (self.point(0.0), self.point(1.0));
        [p0, p0 + self.tangent(0.0) / 3.0, p1 - self.tangent(1.0) / 3.0, p1]
    }

    /// A direction along the curve at t that stays defined where the tangent vanishes
    /// (coincident control points, cusps): the tangent, else the second derivative, else
    /// the chord; `None` for a curve that is a single point.
    pub fn direction(&self, t: f64) -> Option<DVec3> {
        let scale = self.geometry.iter().map(|g| g.abs().max_element()).fold(1.0, f64::max);
        let eps = 1e-12 * scale;
        [self.tangent(t), self.second_derivative(t), self.point(1.0) - self.point(0.0)]
            .into_iter()
            .find(|v| v.length() > eps)
            .map(|v| v.normalize())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts() -> [DVec3; 4] {
        [DVec3::new(0.0, 0.0, 0.0), DVec3::new(1.0, 2.0, 0.0), DVec3::new(3.0, 2.5, 1.0), DVec3::new(4.0, 0.0, -1.0)]
    }

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < 1e-12
    }

    #[test]
    fn each_form_has_its_defining_property() {
        let g = pts();
        let i = Cubic::new(Basis::Interpolating, g);
        for (k, t) in [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0].into_iter().enumerate() {
            assert!(close(i.point(t), g[k]), "interpolating through point {k}");
        }
        let b = Cubic::new(Basis::Bezier, g);
        assert!(close(b.point(0.0), g[0]) && close(b.point(1.0), g[3]));
        assert!(close(b.tangent(0.0), (g[1] - g[0]) * 3.0) && close(b.tangent(1.0), (g[3] - g[2]) * 3.0));
        let h = Cubic::new(Basis::Hermite, g);
        assert!(close(h.point(0.0), g[0]) && close(h.point(1.0), g[1]) && close(h.tangent(0.0), g[2]) && close(h.tangent(1.0), g[3]));
        let c = Cubic::new(Basis::CatmullRom { tension: 0.0 }, g);
        assert!(close(c.point(0.0), g[1]) && close(c.point(1.0), g[2]));
        assert!(close(c.tangent(0.0), (g[2] - g[0]) / 2.0) && close(c.tangent(1.0), (g[3] - g[1]) / 2.0));
        let s = Cubic::new(Basis::BSpline, g);
        assert!(close(s.point(0.0), (g[0] + g[1] * 4.0 + g[2]) / 6.0));
        // Every basis reproduces a constant (rows of M sum to 0, 0, 0, 1), except Hermite,
        // whose last two points are tangents.
        for basis in [Basis::Interpolating, Basis::Bezier, Basis::BSpline, Basis::CatmullRom { tension: 0.3 }] {
            let p = DVec3::new(2.0, -1.0, 5.0);
            let k = Cubic::new(basis, [p; 4]);
            assert!(close(k.point(0.37), p), "{basis:?}");
        }
    }

    /// Uniform B-spline segments on a sliding window meet with C2 continuity; Catmull-Rom
    /// with C1; and the Bezier form of any segment is the same curve.
    #[test]
    fn sliding_windows_join_smoothly_and_bezier_conversion_is_exact() {
        let p: Vec<DVec3> = (0..6).map(|k| DVec3::new(k as f64, ((k * k) % 5) as f64, (k % 2) as f64)).collect();
        for basis in [Basis::BSpline, Basis::CatmullRom { tension: 0.0 }] {
            let a = Cubic::new(basis, [p[0], p[1], p[2], p[3]]);
            let b = Cubic::new(basis, [p[1], p[2], p[3], p[4]]);
            assert!(close(a.point(1.0), b.point(0.0)) && close(a.tangent(1.0), b.tangent(0.0)), "{basis:?} C1");
            if basis == Basis::BSpline {
                assert!(close(a.second_derivative(1.0), b.second_derivative(0.0)), "B-spline C2");
            }
            let z = Cubic::new(Basis::Bezier, a.to_bezier());
            for t in [0.0, 0.2, 0.5, 0.9, 1.0] {
                assert!((z.point(t) - a.point(t)).length() < 1e-12, "{basis:?} as Bezier at {t}");
            }
        }
    }

    #[test]
    fn coincident_control_points_keep_a_direction() {
        let p = DVec3::new(1.0, 1.0, 0.0);
        let q = DVec3::new(3.0, 1.0, 0.0);
        // Zero tangent at t = 0: the second derivative points along the curve.
        let k = Cubic::new(Basis::Bezier, [p, p, q, q]);
        assert!(k.tangent(0.0).length() == 0.0);
        let d = k.direction(0.0).unwrap();
        assert!((d - DVec3::X).length() < 1e-9, "{d:?}");
        assert!(Cubic::new(Basis::Bezier, [p; 4]).direction(0.5).is_none(), "a point has no direction");
    }
}
