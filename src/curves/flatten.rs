//! Adaptive flattening of cubic segments to a tolerance in the space a map sends them to
//! (object units, or pixels through a camera's projection): de Casteljau subdivision of
//! the Bezier form until both inner control points lie within the tolerance of the chord.
//! By the convex-hull property the curve then lies within the tolerance of that chord, so
//! the polyline never strays further than the tolerance from the curve: a bound, not an
//! estimate. Exact for affine maps (orthographic views, 2D); for a perspective view the
//! projected control points are those of the projected curve to first order.

use glam::{DVec2, DVec3};

use super::Cubic;

/// Subdivision stops here whatever the tolerance (2^20 pieces): a non-finite map or a zero
/// tolerance still ends.
const MAX_DEPTH: u32 = 20;

fn distance_to_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 { ((p - a).dot(ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    (p - (a + ab * t)).length()
}

/// The parameters of the polyline's vertices, from 0 to 1, for `curve` drawn through `map`
/// (to 2D: pixels, or x and y of object space) within `tolerance`.
pub fn flatten(curve: &Cubic, map: impl Fn(DVec3) -> DVec2, tolerance: f64) -> Vec<f64> {
    let b = curve.to_bezier().map(&map);
    let mut out = vec![0.0];
    split(b, 0.0, 1.0, tolerance, 0, &mut out);
    out
}

fn split(b: [DVec2; 4], t0: f64, t1: f64, tol: f64, depth: u32, out: &mut Vec<f64>) {
    let flat = distance_to_segment(b[1], b[0], b[3]).max(distance_to_segment(b[2], b[0], b[3]));
    if flat <= tol || depth >= MAX_DEPTH || !flat.is_finite() {
        out.push(t1);
        return;
    }
    // De Casteljau at 1/2.
    let m01 = (b[0] + b[1]) * 0.5;
    let m12 = (b[1] + b[2]) * 0.5;
    let m23 = (b[2] + b[3]) * 0.5;
    let m012 = (m01 + m12) * 0.5;
    let m123 = (m12 + m23) * 0.5;
    let mid = (m012 + m123) * 0.5;
    let tm = 0.5 * (t0 + t1);
    split([b[0], m01, m012, mid], t0, tm, tol, depth + 1, out);
    split([mid, m123, m23, b[3]], tm, t1, tol, depth + 1, out);
}

/// The farthest that `curve`, densely sampled (`samples` points), strays from the polyline
/// at parameters `ts`, in the map's space: what the tests hold `flatten` to.
pub fn deviation(curve: &Cubic, map: impl Fn(DVec3) -> DVec2, ts: &[f64], samples: usize) -> f64 {
    let poly: Vec<DVec2> = ts.iter().map(|t| map(curve.point(*t))).collect();
    (0..=samples)
        .map(|i| {
            let t = i as f64 / samples as f64;
            let p = map(curve.point(t));
            // The piece of the polyline whose parameter range holds t.
            let k = ts.partition_point(|x| *x <= t).clamp(1, ts.len() - 1);
            distance_to_segment(p, poly[k - 1], poly[k])
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curves::Basis;

    fn xy(p: DVec3) -> DVec2 {
        p.truncate()
    }

    fn curves() -> Vec<(&'static str, Cubic)> {
        let v = |x: f64, y: f64| DVec3::new(x, y, 0.0);
        vec![
            ("s-curve", Cubic::new(Basis::Bezier, [v(0.0, 0.0), v(10.0, 40.0), v(30.0, -40.0), v(40.0, 0.0)])),
            ("cusp", Cubic::new(Basis::Bezier, [v(0.0, 0.0), v(40.0, 40.0), v(0.0, 40.0), v(40.0, 0.0)])),
            ("loop", Cubic::new(Basis::Bezier, [v(0.0, 0.0), v(60.0, 40.0), v(-20.0, 40.0), v(40.0, 0.0)])),
            ("coincident", Cubic::new(Basis::Bezier, [v(0.0, 0.0), v(0.0, 0.0), v(40.0, 10.0), v(40.0, 10.0)])),
            ("catmull-rom", Cubic::new(Basis::CatmullRom { tension: 0.0 }, [v(-20.0, 5.0), v(0.0, 0.0), v(30.0, 30.0), v(50.0, -10.0)])),
            ("b-spline", Cubic::new(Basis::BSpline, [v(0.0, 0.0), v(20.0, 50.0), v(40.0, -50.0), v(60.0, 0.0)])),
        ]
    }

    #[test]
    fn the_polyline_stays_within_the_tolerance_of_the_curve() {
        for (name, c) in curves() {
            for tol in [1.0, 0.25, 0.01] {
                let ts = flatten(&c, xy, tol);
                let dev = deviation(&c, xy, &ts, 20_000);
                assert!(dev <= tol + 1e-9, "{name} at {tol}: {dev} with {} pieces", ts.len() - 1);
            }
        }
    }

    /// Pieces adapt: a straight cubic is one; for a smooth curve the count grows as
    /// tolerance^(-1/2) (a quarter of the tolerance, about twice the pieces); scale and
    /// tolerance together change nothing; a curve seen end-on is one piece.
    #[test]
    fn the_piece_count_adapts_to_curvature_scale_and_view() {
        let line = Cubic::new(Basis::Bezier, [DVec3::ZERO, DVec3::X, DVec3::X * 2.0, DVec3::X * 3.0]);
        assert_eq!(flatten(&line, xy, 1e-6).len(), 2);
        let (_, s) = &curves()[0];
        let coarse = flatten(s, xy, 0.4).len() - 1;
        let fine = flatten(s, xy, 0.1).len() - 1;
        assert!((1.5..=2.8).contains(&(fine as f64 / coarse as f64)), "{coarse} -> {fine}");
        for scale in [1e-6, 1e6] {
            let big = Cubic::new(Basis::Bezier, s.geometry.map(|g| g * scale));
            assert_eq!(flatten(&big, xy, 0.1 * scale).len() - 1, fine, "scale {scale}");
        }
        let along_z =
            Cubic::new(Basis::Bezier, [DVec3::ZERO, DVec3::new(0.0, 0.0, 1.0), DVec3::new(0.0, 0.0, 5.0), DVec3::new(0.0, 0.0, 9.0)]);
        assert_eq!(flatten(&along_z, xy, 0.25).len(), 2, "end-on: a point on screen");
        let nan = Cubic::new(Basis::Bezier, [DVec3::ZERO, DVec3::NAN, DVec3::X, DVec3::Y]);
        assert!(flatten(&nan, xy, 0.25).len() >= 2, "a non-finite curve still ends");
    }
}
