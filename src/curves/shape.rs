//! Curves as scene content: `[[curves]]` (what the user wrote) checked into a `Curve`, a
//! chain of cubic segments of one form or a NURBS, with how it is drawn. Flattening to a
//! screen tolerance and dashes are pure functions here; the rasterizer draws lines from
//! `Curve::lines` every frame, and the scene makes ribbon and tube meshes of the flattened
//! points once at load for its camera (`scene::curve_meshes`).

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use super::flatten::flatten;
use super::{Basis, Cubic, Nurbs};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CurveBasis {
    /// Segments through 4 points each (t = 0, 1/3, 2/3, 1), sharing ends: 3k + 1 points; C0.
    Interpolating,
    /// Points and tangents alternating (p0, t0, p1, t1, ...): 2k points, k >= 2; C1.
    Hermite,
    /// Control points, 3k + 1, sharing ends; C0 (G1 where the points either side of a joint
    /// are collinear).
    Bezier,
    /// Uniform cubic B-spline on a sliding window of 4: n >= 4 points, n - 3 segments; C2.
    Bspline,
    /// Cardinal spline through the inner points, n >= 4; C1. `tension` 0 is Catmull-Rom.
    #[default]
    CatmullRom,
    /// Rational B-spline of `degree`, `weights` (default 1) and `knots` (default clamped
    /// uniform): circles and conics exactly.
    Nurbs,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CurveStyle {
    /// Vulkan line primitives, `width` in pixels, unlit in `color`.
    #[default]
    Line,
    /// A strip `width` wide (world units) that faces the camera, lit by `material`.
    Ribbon,
    /// A tube of diameter `width` (world units), lit by `material`.
    Tube,
}

/// How line primitives are rasterized (VK_EXT_line_rasterization, where the device has it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LineMode {
    /// The device's default (on lavapipe: parallelograms, as rectangular).
    #[default]
    Default,
    Rectangular,
    Bresenham,
    /// Antialiased: coverage in alpha, blended.
    Smooth,
}

/// One `[[curves]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CurveDesc {
    pub name: Option<String>,
    pub basis: CurveBasis,
    pub points: Vec<[f64; 3]>,
    /// Cardinal splines: 0 is Catmull-Rom, 1 straight lines.
    pub tension: f64,
    /// NURBS.
    pub degree: u32,
    pub weights: Vec<f64>,
    pub knots: Vec<f64>,
    pub style: CurveStyle,
    /// Lines: pixels (default 2); ribbons and tubes: world units (default 0.05).
    pub width: Option<f64>,
    /// Lines and control polygons, linear RGB.
    pub color: [f32; 3],
    /// Ribbons and tubes: the material they are lit with.
    pub material: Option<String>,
    /// [on, off] lengths, in the width's units (pixels for lines, world units else).
    pub dash: Option<[f64; 2]>,
    /// The drawn polyline stays within this many pixels of the true curve.
    pub tolerance_px: f64,
    /// Also draw the control polygon and points (lines of `control_color`).
    pub show_control: bool,
    pub control_color: [f32; 3],
    pub line_mode: LineMode,
    /// Tubes: sides around.
    pub sides: u32,
}

impl Default for CurveDesc {
    fn default() -> Self {
        CurveDesc {
            name: None,
            basis: CurveBasis::CatmullRom,
            points: Vec::new(),
            tension: 0.0,
            degree: 3,
            weights: Vec::new(),
            knots: Vec::new(),
            style: CurveStyle::Line,
            width: None,
            color: [1.0, 1.0, 1.0],
            material: None,
            dash: None,
            tolerance_px: 0.25,
            show_control: false,
            control_color: [0.5, 0.5, 0.5],
            line_mode: LineMode::Default,
            sides: 8,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    Cubics(Vec<Cubic>),
    Nurbs(Nurbs),
}

/// A checked curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    pub name: String,
    pub shape: Shape,
    pub style: CurveStyle,
    pub width: f64,
    pub color: [f32; 3],
    pub dash: Option<[f64; 2]>,
    pub tolerance_px: f64,
    /// The control polygon, when drawn.
    pub control: Option<(Vec<DVec3>, [f32; 3])>,
    pub line_mode: LineMode,
    pub sides: u32,
}

/// Clamped uniform knots: degree + 1 equal at each end, evenly spaced between.
pub fn clamped_uniform_knots(points: usize, degree: usize) -> Vec<f64> {
    let inner = points - degree;
    let mut k = vec![0.0; degree + 1];
    k.extend((1..inner).map(|i| i as f64 / inner as f64));
    k.extend(vec![1.0; degree + 1]);
    k
}

impl CurveDesc {
    /// The checked curve; the error is (key under the curve, problem).
    pub fn check(&self, name: String) -> Result<Curve, (String, String)> {
        let fail = |k: &str, p: String| Err((k.to_string(), p));
        let pts: Vec<DVec3> = self.points.iter().map(|p| DVec3::from(*p)).collect();
        if let Some(i) = pts.iter().position(|p| !p.is_finite()) {
            return fail("points", format!("point {i} is not finite"));
        }
        let n = pts.len();
        let window =
            |basis: Basis| -> Vec<Cubic> { (0..n - 3).map(|i| Cubic::new(basis, [pts[i], pts[i + 1], pts[i + 2], pts[i + 3]])).collect() };
        let shared = |basis: Basis| -> Vec<Cubic> {
            (0..(n - 1) / 3).map(|i| Cubic::new(basis, [pts[3 * i], pts[3 * i + 1], pts[3 * i + 2], pts[3 * i + 3]])).collect()
        };
        let shape = match self.basis {
            CurveBasis::Interpolating | CurveBasis::Bezier => {
                if n < 4 || (n - 1) % 3 != 0 {
                    return fail("points", format!("{n} points: a {:?} curve needs 3k + 1 (4, 7, 10, ...)", self.basis).to_lowercase());
                }
                Shape::Cubics(shared(if self.basis == CurveBasis::Bezier { Basis::Bezier } else { Basis::Interpolating }))
            }
            CurveBasis::Hermite => {
                if n < 4 || n % 2 != 0 {
                    return fail("points", format!("{n} points: a Hermite curve alternates points and tangents, 2k of them (k >= 2)"));
                }
                Shape::Cubics(
                    (0..n / 2 - 1)
                        .map(|i| Cubic::new(Basis::Hermite, [pts[2 * i], pts[2 * i + 2], pts[2 * i + 1], pts[2 * i + 3]]))
                        .collect(),
                )
            }
            CurveBasis::Bspline | CurveBasis::CatmullRom => {
                if n < 4 {
                    return fail(
                        "points",
                        format!(
                            "{n} points: a {} needs at least 4",
                            if self.basis == CurveBasis::Bspline { "B-spline" } else { "Catmull-Rom curve" }
                        ),
                    );
                }
                if !self.tension.is_finite() {
                    return fail("tension", format!("{} is not finite", self.tension));
                }
                Shape::Cubics(window(if self.basis == CurveBasis::Bspline {
                    Basis::BSpline
                } else {
                    Basis::CatmullRom { tension: self.tension }
                }))
            }
            CurveBasis::Nurbs => {
                let degree = self.degree as usize;
                let weights = if self.weights.is_empty() { vec![1.0; n] } else { self.weights.clone() };
                let knots =
                    if self.knots.is_empty() && n > degree && degree > 0 { clamped_uniform_knots(n, degree) } else { self.knots.clone() };
                Shape::Nurbs(Nurbs::new(degree, &pts, &weights, &knots).map_err(|p| ("points".to_string(), p))?)
            }
        };
        let width = self.width.unwrap_or(if self.style == CurveStyle::Line { 2.0 } else { 0.05 });
        if !(width > 0.0 && width.is_finite()) {
            return fail("width", format!("{width} must be positive and finite"));
        }
        if self.style == CurveStyle::Line && width > 64.0 {
            return fail("width", format!("{width} pixels is wider than lines go here (64); draw a ribbon"));
        }
        if !(self.tolerance_px >= 1e-3 && self.tolerance_px.is_finite()) {
            return fail("tolerance_px", format!("{} must be at least 0.001 pixels", self.tolerance_px));
        }
        if let Some([on, off]) = self.dash {
            if !(on > 0.0 && off >= 0.0 && on.is_finite() && off.is_finite()) {
                return fail("dash", format!("[{on}, {off}]: on must be positive, off not negative"));
            }
        }
        if self.style != CurveStyle::Line && self.material.is_none() {
            return fail("material", format!("a {:?} is lit: name its material", self.style).to_lowercase());
        }
        if !(3..=64).contains(&self.sides) {
            return fail("sides", format!("{} is not in 3..=64", self.sides));
        }
        if !self.color.iter().chain(&self.control_color).all(|c| c.is_finite() && *c >= 0.0) {
            return fail("color", "colours must be finite and not negative".into());
        }
        Ok(Curve {
            name,
            shape,
            style: self.style,
            width,
            color: self.color,
            dash: self.dash,
            tolerance_px: self.tolerance_px,
            control: self.show_control.then(|| (pts.clone(), self.control_color)),
            line_mode: self.line_mode,
            sides: self.sides,
        })
    }
}

/// Subdivision of a NURBS span stops here (2^16 pieces a span).
const NURBS_DEPTH: u32 = 16;

fn nurbs_split(c: &Nurbs, map: &dyn Fn(DVec3) -> DVec2, a: f64, b: f64, tol: f64, depth: u32, out: &mut Vec<f64>) {
    let (pa, pb) = (map(c.point(a)), map(c.point(b)));
    // The chord against the curve at three inner points (a rational span can swing out and
    // back between two samples; three keep an S within one span from passing unseen).
    let off = [0.25, 0.5, 0.75]
        .iter()
        .map(|s| {
            let p = map(c.point(a + (b - a) * s));
            let ab = pb - pa;
            let t = if ab.length_squared() > 0.0 { ((p - pa).dot(ab) / ab.length_squared()).clamp(0.0, 1.0) } else { 0.0 };
            (p - (pa + ab * t)).length()
        })
        .fold(0.0, f64::max);
    if off <= tol || depth >= NURBS_DEPTH || !off.is_finite() {
        out.push(b);
        return;
    }
    let m = 0.5 * (a + b);
    nurbs_split(c, map, a, m, tol, depth + 1, out);
    nurbs_split(c, map, m, b, tol, depth + 1, out);
}

impl Curve {
    /// The polyline through `map` (world to pixels) within the tolerance: world points and
    /// a direction along the curve at each (defined where the tangent vanishes).
    pub fn polyline(&self, map: &dyn Fn(DVec3) -> DVec2) -> Vec<(DVec3, DVec3)> {
        let mut out: Vec<(DVec3, DVec3)> = Vec::new();
        match &self.shape {
            Shape::Cubics(segments) => {
                for (k, s) in segments.iter().enumerate() {
                    let ts = flatten(s, map, self.tolerance_px);
                    let skip = usize::from(k > 0);
                    for t in &ts[skip..] {
                        let d = s.direction(*t).unwrap_or(DVec3::X);
                        out.push((s.point(*t), d));
                    }
                }
            }
            Shape::Nurbs(c) => {
                let (lo, hi) = c.domain();
                // Span by span: the curve is smooth inside each.
                let mut breaks: Vec<f64> = c.knots.iter().copied().filter(|k| *k > lo && *k < hi).collect();
                breaks.dedup();
                let mut ts = vec![lo];
                let mut a = lo;
                for b in breaks.into_iter().chain([hi]) {
                    nurbs_split(c, map, a, b, self.tolerance_px, 0, &mut ts);
                    a = b;
                }
                for (i, t) in ts.iter().enumerate() {
                    let h = (hi - lo) * 1e-6;
                    let (t0, t1) = ((t - h).max(lo), (t + h).min(hi));
                    let d = (c.point(t1) - c.point(t0)).try_normalize().unwrap_or_else(|| {
                        let j = if i + 1 < ts.len() { i + 1 } else { i.saturating_sub(1) };
                        (c.point(ts[j]) - c.point(*t)).try_normalize().unwrap_or(DVec3::X)
                    });
                    out.push((c.point(*t), d));
                }
            }
        }
        out
    }
}

/// Cuts a polyline into dashes of `on` then gaps of `off`, measured by `length` along it
/// (pixels on screen, or world units); each dash is its own polyline.
pub fn dashes<T: Copy>(points: &[(DVec3, T)], on: f64, off: f64, length: &dyn Fn(DVec3, DVec3) -> f64) -> Vec<Vec<(DVec3, T)>> {
    if off <= 0.0 || points.len() < 2 {
        return vec![points.to_vec()];
    }
    let mut out = Vec::new();
    let mut current: Vec<(DVec3, T)> = vec![points[0]];
    let (mut drawing, mut left) = (true, on);
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        let mut len = length(a.0, b.0);
        let mut start = a.0;
        while len > left {
            let cut = start + (b.0 - start) * (left / len);
            if drawing {
                current.push((cut, b.1));
                out.push(std::mem::take(&mut current));
            } else {
                current = vec![(cut, b.1)];
            }
            len -= left;
            start = cut;
            drawing = !drawing;
            left = if drawing { on } else { off };
        }
        left -= len;
        if drawing {
            current.push(b);
        }
    }
    if drawing && current.len() > 1 {
        out.push(current);
    }
    out
}
