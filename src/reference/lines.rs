//! Line drawing between integer pixel centres: DDA (a float step along the major axis,
//! rounding the minor) and Bresenham (an integer error term), all octants. Both draw a
//! segment and its reverse as the same pixels: each walks from the end that is first in a
//! fixed order (smaller major coordinate, then smaller minor), so ties round the same way.

use glam::{DVec2, IVec2};

/// The ends in walking order: along the major axis from its smaller coordinate.
fn ordered(a: IVec2, b: IVec2) -> (IVec2, IVec2) {
    let d = b - a;
    let key = |p: IVec2| if d.x.abs() >= d.y.abs() { (p.x, p.y) } else { (p.y, p.x) };
    if key(a) <= key(b) {
        (a, b)
    } else {
        (b, a)
    }
}

/// DDA: max(|dx|, |dy|) + 1 pixels, the minor coordinate rounded half up.
pub fn dda(a: IVec2, b: IVec2) -> Vec<IVec2> {
    let (a, b) = ordered(a, b);
    let d = b - a;
    let steps = d.x.abs().max(d.y.abs());
    if steps == 0 {
        return vec![a];
    }
    // (d i) / steps as one division: an exact half stays exact, so it rounds as it should.
    let at = |start: i32, delta: i32, i: i32| (start as f64 + (delta as f64 * i as f64) / steps as f64 + 0.5).floor() as i32;
    (0..=steps).map(|i| IVec2::new(at(a.x, d.x, i), at(a.y, d.y, i))).collect()
}

/// Bresenham: the same pixels as DDA by integers only (the error term decides the minor
/// step at each major step; an exact half rounds up, as DDA's floor(x + 0.5)).
pub fn bresenham(a: IVec2, b: IVec2) -> Vec<IVec2> {
    let (a, b) = ordered(a, b);
    let d = b - a;
    let x_major = d.x.abs() >= d.y.abs();
    let (major, minor) = if x_major { (d.x, d.y) } else { (d.y, d.x) };
    let (n, m) = (major.abs() as i64, minor.abs() as i64);
    let (step_major, step_minor) = (major.signum(), minor.signum());
    let mut out = Vec::with_capacity(n as usize + 1);
    // The minor offset at step i is round(i m / n) (half up for a positive step, as DDA
    // rounds a + d t half up: for a negative minor step, half rounds towards the start).
    for i in 0..=n {
        let num = 2 * i * m + n; // floor((i m / n) + 1/2) = floor((2 i m + n) / 2n)
        let mut k = num.div_euclid(2 * n.max(1));
        if step_minor < 0 && n > 0 && num % (2 * n) == 0 {
            // Exactly half: DDA's floor(a - i m / n + 1/2) stays at the nearer-to-start pixel.
            k -= 1;
        }
        let (dmaj, dmin) = (step_major * i as i32, step_minor * k as i32);
        out.push(if x_major { IVec2::new(a.x + dmaj, a.y + dmin) } else { IVec2::new(a.x + dmin, a.y + dmaj) });
    }
    out
}

/// The pixels Vulkan's Bresenham-mode rule gives a line from `a` to `b` (framebuffer
/// coordinates, y down): the ends snapped to `subpixel_bits`, then a pixel is produced when
/// the segment meets the open diamond |x - cx| + |y - cy| < 1/2 about its centre and leaves it
/// again, that is, when it meets the diamond and `b` is not inside it ("diamond exit": a line
/// strip's pixels are then each drawn once). Exact: integers in sub-pixel units, the
/// segment's parameter interval inside the diamond compared as fractions.
pub fn diamond_exit(a: DVec2, b: DVec2, subpixel_bits: u32, width: u32, height: u32) -> Vec<IVec2> {
    let one = 1i64 << subpixel_bits;
    let half = one / 2;
    let snap = |p: DVec2| [(p.x * one as f64).round() as i64, (p.y * one as f64).round() as i64];
    let (a, b) = (snap(a), snap(b));
    let d = [b[0] - a[0], b[1] - a[1]];
    let lo = |c: usize| (a[c].min(b[c]).div_euclid(one) - 1).max(0);
    let hi = |c: usize, n: u32| (a[c].max(b[c]).div_euclid(one) + 1).min(n as i64 - 1);
    let mut out = Vec::new();
    for py in lo(1)..=hi(1, height) {
        for px in lo(0)..=hi(0, width) {
            let c = [px * one + half, py * one + half];
            if (b[0] - c[0]).abs() + (b[1] - c[1]).abs() < half {
                continue;
            }
            // t in (t0, t1) with t0 = n0 / d0, t1 = n1 / d1 (positive denominators).
            let (mut n0, mut d0, mut n1, mut d1) = (0i128, 1i128, 1i128, 1i128);
            let mut empty = false;
            for (sx, sy) in [(1i64, 1i64), (1, -1), (-1, 1), (-1, -1)] {
                // sx (x - cx) + sy (y - cy) < half along a + t d: p t < q.
                let q = (half - sx * (a[0] - c[0]) - sy * (a[1] - c[1])) as i128;
                let p = (sx * d[0] + sy * d[1]) as i128;
                if p == 0 {
                    empty |= q <= 0;
                } else if p > 0 {
                    // t < q / p: lower t1 to it when q / p < n1 / d1.
                    if q * d1 < n1 * p {
                        (n1, d1) = (q, p);
                    }
                } else if q * d0 < n0 * p {
                    // t > q / p with p < 0: t > (-q) / (-p); raise t0 when that is larger.
                    (n0, d0) = (-q, -p);
                }
            }
            if !empty && n0 * d1 < n1 * d0 {
                out.push(IVec2::new(px as i32, py as i32));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_octant_both_directions_the_same_pixels() {
        let mut checked = 0;
        for dx in -9..=9 {
            for dy in -9..=9 {
                let (a, b) = (IVec2::new(3, -2), IVec2::new(3 + dx, -2 + dy));
                let line = bresenham(a, b);
                let mut back = bresenham(b, a);
                back.sort_by_key(|p| (p.x, p.y));
                let mut fwd = line.clone();
                fwd.sort_by_key(|p| (p.x, p.y));
                assert_eq!(fwd, back, "{a} -> {b}");
                // One pixel per major step, both ends in, 8-connected.
                assert_eq!(line.len() as i32, dx.abs().max(dy.abs()) + 1);
                assert!(line.contains(&a) && line.contains(&b));
                for w in line.windows(2) {
                    let s = (w[1] - w[0]).abs();
                    assert!(s.x <= 1 && s.y <= 1 && s != IVec2::ZERO, "{a} -> {b}: {line:?}");
                }
                // The integer walk is DDA's pixels exactly.
                let mut d = dda(a, b);
                d.sort_by_key(|p| (p.x, p.y));
                assert_eq!(fwd, d, "{a} -> {b}: Bresenham against DDA");
                checked += 1;
            }
        }
        assert_eq!(checked, 19 * 19);
    }

    /// Diamond exit: a horizontal line through pixel centres from x = 2.5 to 7.5 draws
    /// pixels 2 to 6 (the last diamond, holding the end, is not left); a strip of two such
    /// segments draws the joint's pixel once.
    #[test]
    fn diamond_exit_is_half_open() {
        let row = |a: f64, b: f64| diamond_exit(DVec2::new(a, 4.5), DVec2::new(b, 4.5), 8, 16, 16);
        let xs: Vec<i32> = row(2.5, 7.5).iter().map(|p| p.x).collect();
        assert_eq!(xs, vec![2, 3, 4, 5, 6]);
        let mut both: Vec<i32> = row(2.5, 5.5).iter().chain(&row(5.5, 7.5)).map(|p| p.x).collect();
        both.sort();
        assert_eq!(both, vec![2, 3, 4, 5, 6]);
        // Reversed, the other end is left out.
        let xs: Vec<i32> = row(7.5, 2.5).iter().map(|p| p.x).collect();
        assert_eq!(xs, vec![3, 4, 5, 6, 7]);
    }

    /// Each pixel is within half a pixel of the true line along the minor axis.
    #[test]
    fn pixels_stay_within_half_a_pixel_of_the_line() {
        let (a, b) = (IVec2::new(-40, 7), IVec2::new(173, 61));
        for p in bresenham(a, b) {
            let t = (p.x - a.x) as f64 / (b.x - a.x) as f64;
            let y = a.y as f64 + t * (b.y - a.y) as f64;
            assert!((p.y as f64 - y).abs() <= 0.5, "{p}");
        }
        assert_eq!(bresenham(a, a), vec![a]);
    }
}
