//! Coverage masks: how series are rasterised for the PNG.
//!
//! plotters strokes a polyline wider than one pixel by turning the whole path
//! into a single polygon (`plotters_backend::rasterizer::polygonize`) whose
//! vertices are the intersections of the offset lines of consecutive segments.
//! At an acute turn the inner intersection lies arbitrarily far away (it is only
//! capped on the outer side), and the dense zig-zags of long time courses are
//! nothing but acute turns: the polygon then reaches far outside the plotting
//! area, across titles and other panels, and filling it is slow.
//!
//! Series are therefore rasterised here instead, into a [`Mask`] of the
//! panel's pixels: every segment is a convex quadrilateral, every joint a disc
//! (round joins), every marker a stamp. Since one series is drawn in one opaque
//! colour, the union of all its shapes is the picture; it is handed to plotters
//! as horizontal runs of pixels. Anything outside the mask is never drawn, so a
//! series cannot leave its panel, and the number of primitives is bounded by
//! the mask's size whatever the number of points.
//!
//! Coordinates are pixel coordinates with pixel `(i, j)` centred on the
//! integer point `(i, j)` (as plotters addresses pixels); a shape covers the
//! pixels whose centres lie inside it.

/// A rectangular set of pixels, `[x0, x0 + w) x [y0, y0 + h)`, one bit each.
pub(crate) struct Mask {
    x0: i32,
    y0: i32,
    w: usize,
    h: usize,
    /// 64-bit words per row.
    stride: usize,
    bits: Vec<u64>,
    /// Per row the covered column range (local, inclusive), for fast scans.
    rows: Vec<Option<(usize, usize)>>,
}

impl Mask {
    /// An empty mask of pixels `x0..x1` times `y0..y1` (exclusive ends).
    pub fn new(x0: i32, y0: i32, x1: i32, y1: i32) -> Self {
        let w = (x1 - x0).max(0) as usize;
        let h = (y1 - y0).max(0) as usize;
        let stride = w.div_ceil(64);
        Mask { x0, y0, w, h, stride, bits: vec![0; stride * h], rows: vec![None; h] }
    }

    /// Covers pixels `xa..=xb` of row `y` (global coordinates), clipped.
    pub fn span(&mut self, y: i64, xa: i64, xb: i64) {
        let j = y - i64::from(self.y0);
        if j < 0 || j >= self.h as i64 || self.w == 0 {
            return;
        }
        let a = (xa - i64::from(self.x0)).max(0);
        let b = (xb - i64::from(self.x0)).min(self.w as i64 - 1);
        if a > b {
            return;
        }
        let (j, a, b) = (j as usize, a as usize, b as usize);
        let row = &mut self.bits[j * self.stride..(j + 1) * self.stride];
        let (wa, wb) = (a / 64, b / 64);
        let lo_mask = !0u64 << (a % 64);
        let hi_mask = !0u64 >> (63 - b % 64);
        if wa == wb {
            row[wa] |= lo_mask & hi_mask;
        } else {
            row[wa] |= lo_mask;
            row[wa + 1..wb].fill(!0);
            row[wb] |= hi_mask;
        }
        self.rows[j] = Some(match self.rows[j] {
            None => (a, b),
            Some((lo, hi)) => (lo.min(a), hi.max(b)),
        });
    }

    /// Covers the pixels whose centres lie in the convex polygon `poly`.
    pub fn convex(&mut self, poly: &[(f64, f64)]) {
        if poly.is_empty() || poly.iter().any(|p| !(p.0.is_finite() && p.1.is_finite())) {
            return;
        }
        let (ylo, yhi) = poly.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.1), b.max(p.1)));
        let top = ylo.ceil().max(f64::from(self.y0)) as i64;
        let bottom = yhi.floor().min(f64::from(self.y0) + self.h as f64 - 1.0) as i64;
        for y in top..=bottom {
            let yf = y as f64;
            let (mut xa, mut xb) = (f64::INFINITY, f64::NEG_INFINITY);
            for k in 0..poly.len() {
                let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
                if (p.1 - yf) * (q.1 - yf) > 0.0 {
                    continue; // Edge entirely above or below the row.
                }
                if p.1 == q.1 {
                    xa = xa.min(p.0.min(q.0));
                    xb = xb.max(p.0.max(q.0));
                } else {
                    let x = p.0 + (yf - p.1) * (q.0 - p.0) / (q.1 - p.1);
                    xa = xa.min(x);
                    xb = xb.max(x);
                }
            }
            if xa <= xb {
                self.span(y, clamp_i64(xa.ceil()), clamp_i64(xb.floor()));
            }
        }
    }

    /// Covers the pixels whose centres lie within `r` of `c`.
    pub fn disc(&mut self, c: (f64, f64), r: f64) {
        if !(c.0.is_finite() && c.1.is_finite() && r >= 0.0) {
            return;
        }
        let top = (c.1 - r).ceil().max(f64::from(self.y0)) as i64;
        let bottom = (c.1 + r).floor().min(f64::from(self.y0) + self.h as f64 - 1.0) as i64;
        for y in top..=bottom {
            let dy = y as f64 - c.1;
            let half = (r * r - dy * dy).max(0.0).sqrt();
            self.span(y, clamp_i64((c.0 - half).ceil()), clamp_i64((c.0 + half).floor()));
        }
    }

    /// Covers the pixels of `stamp` placed at the integer point `at`.
    pub fn stamp(&mut self, stamp: &Stamp, at: (i32, i32)) {
        for &(dy, a, b) in &stamp.spans {
            let y = i64::from(at.1) + i64::from(dy);
            self.span(y, i64::from(at.0) + i64::from(a), i64::from(at.0) + i64::from(b));
        }
    }

    /// Maximal horizontal runs of covered pixels: `(y, x_first, x_last)`,
    /// global coordinates, row by row.
    pub fn runs(&self) -> Vec<(i32, i32, i32)> {
        let mut out = Vec::new();
        for (j, range) in self.rows.iter().enumerate() {
            let Some((lo, hi)) = *range else { continue };
            let row = &self.bits[j * self.stride..(j + 1) * self.stride];
            let bit = |i: usize| row[i / 64] >> (i % 64) & 1 == 1;
            let mut i = lo;
            while i <= hi {
                // Skip empty words, then single bits.
                if i % 64 == 0 && row[i / 64] == 0 {
                    i += 64;
                    continue;
                }
                if !bit(i) {
                    i += 1;
                    continue;
                }
                let start = i;
                while i <= hi && bit(i) {
                    if i % 64 == 0 && i + 63 <= hi && row[i / 64] == !0 {
                        i += 64;
                    } else {
                        i += 1;
                    }
                }
                out.push((self.y0 + j as i32, self.x0 + start as i32, self.x0 + i as i32 - 1));
            }
        }
        out
    }
}

fn clamp_i64(v: f64) -> i64 {
    v.clamp(-1e15, 1e15) as i64
}

/// The pixels of one shape around the origin, as `(dy, dx_first, dx_last)`
/// runs; stamping a precomputed shape keeps 10⁶ markers cheap.
pub(crate) struct Stamp {
    spans: Vec<(i32, i32, i32)>,
}

impl Stamp {
    /// The pixels covered by `draw` on a mask around the origin that reaches
    /// `reach` pixels in every direction.
    fn from_mask(reach: f64, draw: impl FnOnce(&mut Mask)) -> Self {
        let r = reach.ceil().clamp(0.0, 10_000.0) as i32 + 1;
        let mut m = Mask::new(-r, -r, r + 1, r + 1);
        draw(&mut m);
        Stamp { spans: m.runs() }
    }

    /// A single pixel.
    pub fn pixel() -> Self {
        Stamp { spans: vec![(0, 0, 0)] }
    }

    /// A disc of radius `r`.
    pub fn disc(r: f64) -> Self {
        Self::from_mask(r, |m| m.disc((0.0, 0.0), r))
    }

    /// A convex polygon given relative to the origin.
    pub fn convex(poly: &[(f64, f64)]) -> Self {
        let reach = poly.iter().fold(0.0f64, |a, p| a.max(p.0.abs()).max(p.1.abs()));
        Self::from_mask(reach, |m| m.convex(poly))
    }
}

/// Covers a polyline of width `width` with round joins and butt ends. A
/// polyline whose points all coincide is a dot of diameter `width`.
pub(crate) fn stroke(mask: &mut Mask, run: &[(f64, f64)], width: f64) {
    let hw = 0.5 * width.max(1.0);
    let Some(&first) = run.first() else { return };
    if run.iter().all(|&p| p == first) {
        mask.disc(first, hw);
        return;
    }
    let mut prev: Option<(f64, f64)> = None;
    for (k, &b) in run.iter().enumerate() {
        let Some(a) = prev else {
            prev = Some(b);
            continue;
        };
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = dx.hypot(dy);
        if len == 0.0 {
            continue;
        }
        let (nx, ny) = (-dy / len * hw, dx / len * hw);
        mask.convex(&[(a.0 + nx, a.1 + ny), (b.0 + nx, b.1 + ny), (b.0 - nx, b.1 - ny), (a.0 - nx, a.1 - ny)]);
        // Round join at b unless b ends the line; 1 px lines need none.
        if hw > 0.75 && k + 1 < run.len() {
            mask.disc(b, hw);
        }
        prev = Some(b);
    }
}

/// Splits a polyline into dashes: `dash` pixels drawn, `gap` pixels left out,
/// starting with a dash. Non-positive lengths give the line unchanged.
pub(crate) fn dashes(run: &[(f64, f64)], dash: f64, gap: f64) -> Vec<Vec<(f64, f64)>> {
    if !(dash > 0.0 && gap > 0.0) || run.len() < 2 {
        return vec![run.to_vec()];
    }
    let mut out = Vec::new();
    let mut current = vec![run[0]];
    let mut solid = true;
    let mut left = dash; // Length left in the current dash or gap.
    for ab in run.windows(2) {
        let (mut a, b) = (ab[0], ab[1]);
        let mut len = (b.0 - a.0).hypot(b.1 - a.1);
        while len >= left {
            let t = left / len;
            let p = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            if solid {
                current.push(p);
                out.push(std::mem::take(&mut current));
            } else {
                current = vec![p];
            }
            solid = !solid;
            len -= left;
            left = if solid { dash } else { gap };
            a = p;
        }
        left -= len;
        if solid {
            current.push(b);
        }
    }
    if solid && current.len() > 1 {
        out.push(current);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn covered(m: &Mask) -> Vec<(i32, i32)> {
        m.runs().into_iter().flat_map(|(y, a, b)| (a..=b).map(move |x| (x, y))).collect()
    }

    #[test]
    fn shapes_cover_pixel_centres() {
        let mut m = Mask::new(0, 0, 10, 10);
        m.disc((5.0, 5.0), 1.0);
        assert_eq!(covered(&m), [(5, 4), (4, 5), (5, 5), (6, 5), (5, 6)]);
        let mut m = Mask::new(0, 0, 10, 10);
        m.convex(&[(1.5, 1.5), (3.5, 1.5), (3.5, 2.5), (1.5, 2.5)]);
        assert_eq!(covered(&m), [(2, 2), (3, 2)]);
        assert_eq!(Stamp::disc(2.0).spans.iter().map(|s| s.2 - s.1 + 1).sum::<i32>(), 13);
        assert_eq!(Stamp::pixel().spans, [(0, 0, 0)]);
    }

    #[test]
    fn nothing_outside_the_mask() {
        let mut m = Mask::new(10, 20, 30, 40);
        // A far-away thick zig-zag and huge shapes.
        stroke(&mut m, &[(-1e9, 25.0), (1e9, 30.0), (15.0, -1e12), (20.0, 1e12)], 6.0);
        m.disc((20.0, 30.0), 1e6);
        m.convex(&[(f64::NAN, 0.0), (1.0, 1.0), (2.0, 0.0)]);
        let px = covered(&m);
        assert_eq!(px.len(), 20 * 20);
        assert!(px.iter().all(|&(x, y)| (10..30).contains(&x) && (20..40).contains(&y)));
    }

    #[test]
    fn acute_zig_zag_stays_near_its_points() {
        // The case plotters' polygonize sends to y = 894 and y = -494.
        let mut m = Mask::new(0, -2000, 400, 2000);
        let run = [(100.0, 300.0), (100.0, 100.0), (101.0, 298.0), (101.0, 102.0), (102.0, 300.0)];
        stroke(&mut m, &run, 4.0);
        let px = covered(&m);
        assert!(!px.is_empty());
        assert!(px.iter().all(|&(x, y)| (98..=104).contains(&x) && (98..=302).contains(&y)), "{px:?}");
        // Each column of the zig-zag is drawn over its full height.
        for x in 100..=102 {
            assert!((102..=298).all(|y| px.contains(&(x, y))), "column {x}");
        }
    }

    #[test]
    fn runs_merge_and_split() {
        let mut m = Mask::new(0, 0, 20, 3);
        m.span(1, 2, 5);
        m.span(1, 6, 8);
        m.span(1, 12, 30);
        m.span(5, 0, 3);
        assert_eq!(m.runs(), [(1, 2, 8), (1, 12, 19)]);
    }

    #[test]
    fn runs_across_word_boundaries() {
        let mut m = Mask::new(-5, 0, 300, 2);
        m.span(0, 58, 59);
        m.span(0, 60, 200);
        m.span(0, 250, 250);
        m.span(0, 251, 5000);
        m.span(1, -100, 122);
        m.span(1, 123, 123);
        assert_eq!(m.runs(), [(0, 58, 200), (0, 250, 299), (1, -5, 123)]);
        assert_eq!(covered(&m).len(), 143 + 50 + 129);
    }

    #[test]
    fn dash_pattern() {
        let d = dashes(&[(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)], 4.0, 2.0);
        assert_eq!(
            d,
            vec![
                vec![(0.0, 0.0), (4.0, 0.0)],
                vec![(6.0, 0.0), (10.0, 0.0)],
                vec![(10.0, 2.0), (10.0, 6.0)],
                vec![(10.0, 8.0), (10.0, 10.0)],
            ]
        );
        assert_eq!(dashes(&[(0.0, 0.0), (1.0, 0.0)], 0.0, 2.0), vec![vec![(0.0, 0.0), (1.0, 0.0)]]);
    }
}
