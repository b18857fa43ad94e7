//! Clipping. Segments against an axis-aligned rectangle by Cohen-Sutherland (region codes,
//! trivial accept and reject, one edge at a time) and by Liang-Barsky (the parametric
//! segment against four half-planes), which the tests hold to each other; polygons against
//! planes by Sutherland-Hodgman, in homogeneous clip space before the divide (so a polygon
//! crossing the eye plane clips correctly), with attributes interpolated along the cut edges.

use glam::{DVec2, DVec3, DVec4};

/// x0 <= x <= x1, y0 <= y <= y1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    pub min: DVec2,
    pub max: DVec2,
}

const LEFT: u8 = 1;
const RIGHT: u8 = 2;
const BOTTOM: u8 = 4;
const TOP: u8 = 8;

fn code(p: DVec2, r: &Rect) -> u8 {
    let mut c = 0;
    if p.x < r.min.x {
        c |= LEFT;
    } else if p.x > r.max.x {
        c |= RIGHT;
    }
    if p.y < r.min.y {
        c |= BOTTOM;
    } else if p.y > r.max.y {
        c |= TOP;
    }
    c
}

/// The part of segment a-b inside `r`, or `None`.
pub fn cohen_sutherland(mut a: DVec2, mut b: DVec2, r: &Rect) -> Option<(DVec2, DVec2)> {
    let (mut ca, mut cb) = (code(a, r), code(b, r));
    // Each pass moves one end onto an edge: at most four passes an end.
    for _ in 0..8 {
        if ca | cb == 0 {
            return Some((a, b));
        }
        if ca & cb != 0 {
            return None;
        }
        let out = if ca != 0 { ca } else { cb };
        let d = b - a;
        let p = if out & TOP != 0 {
            DVec2::new(a.x + d.x * (r.max.y - a.y) / d.y, r.max.y)
        } else if out & BOTTOM != 0 {
            DVec2::new(a.x + d.x * (r.min.y - a.y) / d.y, r.min.y)
        } else if out & RIGHT != 0 {
            DVec2::new(r.max.x, a.y + d.y * (r.max.x - a.x) / d.x)
        } else {
            DVec2::new(r.min.x, a.y + d.y * (r.min.x - a.x) / d.x)
        };
        if out == ca {
            a = p;
            ca = code(a, r);
        } else {
            b = p;
            cb = code(b, r);
        }
    }
    None
}

/// The part of segment a-b inside `r`, or `None`: a + t (b - a) for t in [t0, t1], each
/// half-plane p t <= q narrowing the range.
pub fn liang_barsky(a: DVec2, b: DVec2, r: &Rect) -> Option<(DVec2, DVec2)> {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-d.x, a.x - r.min.x), (d.x, r.max.x - a.x), (-d.y, a.y - r.min.y), (d.y, r.max.y - a.y)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
            continue;
        }
        let t = q / p;
        if p < 0.0 {
            t0 = t0.max(t);
        } else {
            t1 = t1.min(t);
        }
        if t0 > t1 {
            return None;
        }
    }
    // The ends themselves where the range is whole (no rounding of an inside point).
    let at = |t: f64, end: DVec2| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            end
        } else {
            a + d * t
        }
    };
    Some((at(t0, a), at(t1, b)))
}

/// A clip-space vertex and an attribute carried with it (interpolated linearly in clip
/// space, which is perspective-correct once divided).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipVertex {
    pub position: DVec4,
    pub attribute: DVec3,
}

/// The Vulkan view volume as planes n . (x, y, z, w) >= 0: -w <= x <= w, -w <= y <= w,
/// 0 <= z <= w. The same planes hold for reverse-Z (the near plane is then z = w).
pub const VIEW_VOLUME: [DVec4; 6] = [
    DVec4::new(1.0, 0.0, 0.0, 1.0),
    DVec4::new(-1.0, 0.0, 0.0, 1.0),
    DVec4::new(0.0, 1.0, 0.0, 1.0),
    DVec4::new(0.0, -1.0, 0.0, 1.0),
    DVec4::new(0.0, 0.0, 1.0, 0.0),
    DVec4::new(0.0, 0.0, -1.0, 1.0),
];

/// Sutherland-Hodgman: the polygon clipped by each plane in turn (kept where n . v >= 0).
pub fn sutherland_hodgman(polygon: &[ClipVertex], planes: &[DVec4]) -> Vec<ClipVertex> {
    let mut out = polygon.to_vec();
    for n in planes {
        if out.is_empty() {
            break;
        }
        let input = std::mem::take(&mut out);
        for i in 0..input.len() {
            let (a, b) = (input[i], input[(i + 1) % input.len()]);
            let (da, db) = (n.dot(a.position), n.dot(b.position));
            if da >= 0.0 {
                out.push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                let t = da / (da - db);
                out.push(ClipVertex {
                    position: a.position + (b.position - a.position) * t,
                    attribute: a.attribute + (b.attribute - a.attribute) * t,
                });
            }
        }
    }
    out
}

/// Twice the signed area of a 2D polygon (counter-clockwise positive).
pub fn area2(points: &[DVec2]) -> f64 {
    (0..points.len()).map(|i| points[i].perp_dot(points[(i + 1) % points.len()])).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect() -> Rect {
        Rect { min: DVec2::new(-1.0, -2.0), max: DVec2::new(3.0, 1.0) }
    }

    /// A deterministic sequence in [-1, 1).
    fn rng(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    fn close(a: Option<(DVec2, DVec2)>, b: Option<(DVec2, DVec2)>) -> bool {
        match (a, b) {
            (None, None) => true,
            (Some((a0, a1)), Some((b0, b1))) => a0.distance(b0) < 1e-9 && a1.distance(b1) < 1e-9,
            // A segment that only touches the rectangle may come back as a point from one.
            (Some((p, q)), None) | (None, Some((p, q))) => p.distance(q) < 1e-9,
        }
    }

    #[test]
    fn cohen_sutherland_and_liang_barsky_agree_and_reversal_gives_the_same_segment() {
        let r = rect();
        let mut seed = 7;
        let mut kept = 0;
        for _ in 0..20_000 {
            let a = DVec2::new(rng(&mut seed) * 6.0 + 1.0, rng(&mut seed) * 5.0 - 0.5);
            let b = DVec2::new(rng(&mut seed) * 6.0 + 1.0, rng(&mut seed) * 5.0 - 0.5);
            let cs = cohen_sutherland(a, b, &r);
            let lb = liang_barsky(a, b, &r);
            assert!(close(cs, lb), "{a} {b}: {cs:?} vs {lb:?}");
            let back = liang_barsky(b, a, &r).map(|(p, q)| (q, p));
            assert!(close(lb, back), "{a} {b} reversed: {lb:?} vs {back:?}");
            let back = cohen_sutherland(b, a, &r).map(|(p, q)| (q, p));
            assert!(close(cs, back), "{a} {b} reversed (CS): {cs:?} vs {back:?}");
            if let Some((p, q)) = lb {
                kept += 1;
                for e in [p, q] {
                    assert!(e.x >= r.min.x - 1e-9 && e.x <= r.max.x + 1e-9 && e.y >= r.min.y - 1e-9 && e.y <= r.max.y + 1e-9);
                }
            }
        }
        assert!(kept > 5000 && kept < 19000, "{kept}");
    }

    #[test]
    fn degenerate_segments_clip_sensibly() {
        let r = rect();
        let inside = DVec2::new(0.5, 0.0);
        let outside = DVec2::new(5.0, 5.0);
        for clip in [cohen_sutherland, liang_barsky] {
            // Zero length: kept inside, dropped outside.
            assert_eq!(clip(inside, inside, &r), Some((inside, inside)));
            assert_eq!(clip(outside, outside, &r), None);
            // On an edge, and parallel to one just outside.
            let on = clip(DVec2::new(-3.0, 1.0), DVec2::new(5.0, 1.0), &r).unwrap();
            assert!(on.0.distance(DVec2::new(-1.0, 1.0)) < 1e-12 && on.1.distance(DVec2::new(3.0, 1.0)) < 1e-12);
            assert_eq!(clip(DVec2::new(-3.0, 1.5), DVec2::new(5.0, 1.5), &r), None);
            // Wholly inside: unchanged, bit for bit.
            let (a, b) = (DVec2::new(0.1, -0.3), DVec2::new(2.7, 0.9));
            assert_eq!(clip(a, b, &r), Some((a, b)));
        }
    }

    fn poly(points: &[(f64, f64)]) -> Vec<ClipVertex> {
        points.iter().map(|&(x, y)| ClipVertex { position: DVec4::new(x, y, 0.5, 1.0), attribute: DVec3::new(x, y, 0.0) }).collect()
    }

    fn area(p: &[ClipVertex]) -> f64 {
        area2(&p.iter().map(|v| v.position.truncate().truncate() / v.position.w).collect::<Vec<_>>()) / 2.0
    }

    #[test]
    fn polygons_inside_outside_touching_and_collinear() {
        let inside = poly(&[(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]);
        assert_eq!(sutherland_hodgman(&inside, &VIEW_VOLUME), inside);
        let outside = poly(&[(1.5, 0.0), (2.5, 0.0), (2.0, 1.0)]);
        assert!(sutherland_hodgman(&outside, &VIEW_VOLUME).is_empty());
        // Touching the volume at one vertex: nothing of area is left.
        let touching = poly(&[(1.0, 0.0), (2.0, -0.5), (2.0, 0.5)]);
        assert!(area(&sutherland_hodgman(&touching, &VIEW_VOLUME)).abs() < 1e-12);
        // Collinear: stays of zero area.
        let line = poly(&[(-2.0, 0.0), (0.0, 0.0), (2.0, 0.0)]);
        assert!(area(&sutherland_hodgman(&line, &VIEW_VOLUME)).abs() < 1e-12);
        // A large square clipped to the volume is the volume's face, area 4, and its
        // attribute (x, y) is x, y at every new vertex.
        let big = poly(&[(-3.0, -3.0), (3.0, -3.0), (3.0, 3.0), (-3.0, 3.0)]);
        let c = sutherland_hodgman(&big, &VIEW_VOLUME);
        assert!((area(&c) - 4.0).abs() < 1e-12, "{}", area(&c));
        assert!(c.iter().all(|v| (v.attribute.truncate() - v.position.truncate().truncate()).length() < 1e-12));
    }

    /// A triangle crossing the near plane (reverse-Z: z = w) and the eye plane (w = 0): the
    /// part in front is kept, every vertex inside the volume.
    #[test]
    fn the_near_and_eye_planes_clip_in_homogeneous_space() {
        let v = |x: f64, y: f64, z: f64, w: f64| ClipVertex { position: DVec4::new(x, y, z, w), attribute: DVec3::ZERO };
        let tri = [v(0.0, 0.5, 0.2, 1.0), v(-0.5, -0.5, 0.5, 2.0), v(0.5, -0.5, 1.0, -0.5)];
        let c = sutherland_hodgman(&tri, &VIEW_VOLUME);
        assert!(c.len() >= 3);
        for p in &c {
            let q = p.position;
            assert!(q.w > 0.0 && q.x.abs() <= q.w + 1e-12 && q.y.abs() <= q.w + 1e-12 && q.z >= -1e-12 && q.z <= q.w + 1e-12, "{q}");
        }
    }
}
