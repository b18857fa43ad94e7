//! Rational B-splines (NURBS) of any degree, by de Boor's algorithm on homogeneous points:
//! with weights, circles and conics are exact. Checked on construction: at least degree + 1
//! control points, positive finite weights, a non-decreasing knot vector of the right
//! length, finite coordinates.

use glam::{DVec3, DVec4};

#[derive(Debug, Clone, PartialEq)]
pub struct Nurbs {
    pub degree: usize,
    /// Control points, each with its weight in w.
    points: Vec<DVec4>,
    pub knots: Vec<f64>,
}

impl Nurbs {
    /// The error names the problem (the caller names the key).
    pub fn new(degree: usize, points: &[DVec3], weights: &[f64], knots: &[f64]) -> Result<Nurbs, String> {
        if degree == 0 || degree > 7 {
            return Err(format!("degree {degree} is not in 1..=7"));
        }
        if points.len() < degree + 1 {
            return Err(format!("{} control points are too few for degree {degree} (at least {})", points.len(), degree + 1));
        }
        if weights.len() != points.len() {
            return Err(format!("{} weights for {} control points", weights.len(), points.len()));
        }
        if let Some(i) = points.iter().position(|p| !p.is_finite()) {
            return Err(format!("control point {i} is not finite"));
        }
        if let Some(i) = weights.iter().position(|w| !(*w > 0.0 && w.is_finite())) {
            return Err(format!("weight {i} is {}: weights must be positive and finite", weights[i]));
        }
        if knots.len() != points.len() + degree + 1 {
            return Err(format!(
                "{} knots; {} control points of degree {degree} need {}",
                knots.len(),
                points.len(),
                points.len() + degree + 1
            ));
        }
        if let Some(i) = knots.windows(2).position(|k| !(k[1] >= k[0]) || !k[0].is_finite() || !k[1].is_finite()) {
            return Err(format!("knots {i} and {} are not non-decreasing finite numbers", i + 1));
        }
        let (lo, hi) = (knots[degree], knots[points.len()]);
        if !(hi > lo) {
            return Err("the knot vector spans no parameter range".into());
        }
        let points = points.iter().zip(weights).map(|(p, w)| (*p * *w).extend(*w)).collect();
        Ok(Nurbs { degree, points, knots: knots.to_vec() })
    }

    /// The parameter range [knots[p], knots[n]].
    pub fn domain(&self) -> (f64, f64) {
        (self.knots[self.degree], self.knots[self.points.len()])
    }

    /// The point at parameter u (clamped to the domain).
    pub fn point(&self, u: f64) -> DVec3 {
        let p = self.degree;
        let (lo, hi) = self.domain();
        let u = u.clamp(lo, hi);
        // The span k with knots[k] <= u < knots[k + 1] (the last non-empty one at u = hi).
        let n = self.points.len();
        let mut k = p;
        while k + 1 < n && self.knots[k + 1] <= u {
            k += 1;
        }
        let mut d: Vec<DVec4> = (0..=p).map(|j| self.points[j + k - p]).collect();
        for r in 1..=p {
            for j in (r..=p).rev() {
                let i = j + k - p;
                let den = self.knots[i + p + 1 - r] - self.knots[i];
                let a = if den > 0.0 { (u - self.knots[i]) / den } else { 0.0 };
                d[j] = d[j - 1] * (1.0 - a) + d[j] * a;
            }
        }
        let h = d[p];
        h.truncate() / h.w
    }

    /// The unit circle of radius `r` in the xy plane about `c`: degree 2, nine control points
    /// on the square, weights 1 and sqrt(2)/2: exact, not an approximation.
    pub fn circle(c: DVec3, r: f64) -> Nurbs {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let corners = [(1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (-1.0, 1.0), (-1.0, 0.0), (-1.0, -1.0), (0.0, -1.0), (1.0, -1.0), (1.0, 0.0)];
        let points: Vec<DVec3> = corners.iter().map(|(x, y)| c + DVec3::new(*x, *y, 0.0) * r).collect();
        let weights = [1.0, s, 1.0, s, 1.0, s, 1.0, s, 1.0];
        let knots = [0.0, 0.0, 0.0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1.0, 1.0, 1.0];
        Nurbs::new(2, &points, &weights, &knots).unwrap_or_else(|e| unreachable!("the circle's own data: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nurbs_circle_is_exact() {
        let c = DVec3::new(1e3, -2.0, 0.5);
        let n = Nurbs::circle(c, 2.5);
        let worst = (0..=10_000).map(|i| ((n.point(i as f64 / 10_000.0) - c).length() - 2.5).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-12 * 1e3, "radius off by {worst}");
        assert!((n.point(0.125) - c - DVec3::new(2.5, 2.5, 0.0).normalize() * 2.5).length() < 1e-9, "45 degrees at u = 1/8");
    }

    #[test]
    fn unit_weights_and_a_bezier_knot_vector_give_the_bezier_curve() {
        let g = [DVec3::ZERO, DVec3::new(1.0, 2.0, 0.0), DVec3::new(3.0, 2.0, 1.0), DVec3::new(4.0, 0.0, 0.0)];
        let n = Nurbs::new(3, &g, &[1.0; 4], &[0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0]).unwrap();
        let b = crate::curves::Cubic::new(crate::curves::Basis::Bezier, g);
        for t in [0.0, 0.3, 0.5, 0.77, 1.0] {
            assert!((n.point(t) - b.point(t)).length() < 1e-12);
        }
    }

    #[test]
    fn bad_nurbs_are_refused_with_the_reason() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        let k = [0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0];
        assert!(Nurbs::new(3, &p[..3], &[1.0; 3], &k[..7]).unwrap_err().contains("too few"));
        assert!(Nurbs::new(3, &p, &[1.0, 0.0, 1.0, 1.0], &k).unwrap_err().contains("weight 1"));
        assert!(Nurbs::new(3, &p, &[1.0, -2.0, 1.0, 1.0], &k).unwrap_err().contains("positive"));
        assert!(Nurbs::new(3, &p, &[1.0; 4], &[0.0, 0.0, 0.0, 1.0, 0.5, 1.0, 1.0, 1.0]).unwrap_err().contains("non-decreasing"));
        assert!(Nurbs::new(3, &p, &[1.0; 4], &k[..7]).unwrap_err().contains("knots"));
        assert!(Nurbs::new(3, &[DVec3::ZERO, DVec3::NAN, DVec3::Y, DVec3::Z], &[1.0; 4], &k).unwrap_err().contains("point 1"));
        assert!(Nurbs::new(3, &p, &[1.0; 4], &[0.0; 8]).unwrap_err().contains("no parameter range"));
    }
}
