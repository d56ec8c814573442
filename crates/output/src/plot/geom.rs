//! Pixel geometry of series: clipping, gap handling and decimation.
//!
//! plotters does not clip to the plotting area, so anything outside the axis
//! ranges would be drawn over the labels; everything is therefore clipped here,
//! in pixel space. Decimation keeps huge series fast and SVG files small while
//! being lossless at pixel resolution:
//! * polylines: within one pixel column only the first, lowest, highest and last
//!   point of a consecutive run are kept (the "M4" scheme);
//! * markers: only one marker per pixel is kept, since identical markers at the
//!   same pixel produce identical output.

/// Pixel rectangle of a plotting area (`x0 < x1`, `y0 < y1`, y grows downwards).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl Rect {
    pub fn width(&self) -> f64 {
        self.x1 - self.x0
    }
    pub fn height(&self) -> f64 {
        self.y1 - self.y0
    }
    pub fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }
    pub fn overlaps(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
    pub fn expanded(&self, d: f64) -> Rect {
        Rect { x0: self.x0 - d, y0: self.y0 - d, x1: self.x1 + d, y1: self.y1 + d }
    }
}

/// Affine map from data to pixel coordinates.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Mapping {
    pub rect: Rect,
    pub x: (f64, f64),
    pub y: (f64, f64),
}

impl Mapping {
    pub fn px(&self, x: f64) -> f64 {
        let (lo, hi) = self.x;
        self.rect.x0 + (x / 2.0 - lo / 2.0) / (hi / 2.0 - lo / 2.0) * self.rect.width()
    }
    pub fn py(&self, y: f64) -> f64 {
        let (lo, hi) = self.y;
        self.rect.y1 - (y / 2.0 - lo / 2.0) / (hi / 2.0 - lo / 2.0) * self.rect.height()
    }
    /// Maps a data point; `None` when it is not finite (before or after mapping).
    pub fn point(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
        let p = (self.px(x), self.py(y));
        (p.0.is_finite() && p.1.is_finite()).then_some(p)
    }
}

/// Clips segment `a-b` to `r` (Liang–Barsky). Returns the visible part.
pub(crate) fn clip_segment(a: (f64, f64), b: (f64, f64), r: &Rect) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [(-dx, a.0 - r.x0), (dx, r.x1 - a.0), (-dy, a.1 - r.y0), (dy, r.y1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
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
    }
    Some(((a.0 + t0 * dx, a.1 + t0 * dy), (a.0 + t1 * dx, a.1 + t1 * dy)))
}

/// Turns a data polyline into clipped, decimated pixel polylines. Non-finite
/// values break the line (gaps), and so does leaving the plotting area.
///
/// `col` is the width of a decimation column in pixels (1 for the bitmap;
/// one output pixel for SVG). Within a column at most four points of a run are
/// kept, so a run has at most `4 * (columns it spans)` points however many
/// data points it had.
pub(crate) fn polylines(x: &[f64], y: &[f64], map: &Mapping, col: f64) -> Vec<Vec<(f64, f64)>> {
    let rect = map.rect;
    let col = if col.is_finite() && col > 0.0 { col } else { 1.0 };
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current = M4::new(col);
    let mut prev: Option<(f64, f64)> = None;
    for (&xi, &yi) in x.iter().zip(y) {
        let Some(p) = map.point(xi, yi) else {
            current.flush_into(&mut runs);
            prev = None;
            continue;
        };
        match prev {
            None => {
                if rect.contains(p) {
                    current.push(p);
                }
            }
            // Both ends inside (the common case): nothing to clip.
            Some(q) if rect.contains(q) && rect.contains(p) => {
                if current.last != Some(q) {
                    current.flush_into(&mut runs);
                    current.push(q);
                }
                current.push(p);
            }
            Some(q) => match clip_segment(q, p, &rect) {
                None => current.flush_into(&mut runs),
                Some((a, b)) => {
                    if current.last != Some(a) {
                        current.flush_into(&mut runs);
                        current.push(a);
                    }
                    current.push(b);
                    if b != p {
                        // Left the area: the next visible piece starts a new run.
                        current.flush_into(&mut runs);
                    }
                }
            },
        }
        prev = Some(p);
    }
    current.flush_into(&mut runs);
    runs
}

/// A point of a run with its sequence number.
type Numbered = (usize, (f64, f64));

/// Streaming M4 decimation of one run: within a pixel column only the first,
/// lowest, highest and last point (in their original order) are kept, which
/// leaves the drawn envelope unchanged. A single isolated point stays a 1-point
/// run, which the renderer draws as a dot so that it does not vanish.
struct M4 {
    col: f64,
    out: Vec<(f64, f64)>,
    /// The current column's index and its first, lowest, highest and last
    /// point as (sequence number, point).
    column: Option<(f64, [Numbered; 4])>,
    seq: usize,
    /// The last point pushed (before decimation).
    last: Option<(f64, f64)>,
}

impl M4 {
    fn new(col: f64) -> Self {
        M4 { col, out: Vec::new(), column: None, seq: 0, last: None }
    }

    fn push(&mut self, p: (f64, f64)) {
        self.last = Some(p);
        self.seq += 1;
        let c = (p.0 / self.col).floor();
        let s = (self.seq, p);
        match &mut self.column {
            Some((cc, k)) if *cc == c => {
                if p.1 < k[1].1 .1 {
                    k[1] = s;
                }
                if p.1 > k[2].1 .1 {
                    k[2] = s;
                }
                k[3] = s;
            }
            _ => {
                self.close_column();
                self.column = Some((c, [s; 4]));
            }
        }
    }

    fn close_column(&mut self) {
        if let Some((_, mut k)) = self.column.take() {
            k.sort_unstable_by_key(|&(n, _)| n);
            let mut last_seq = 0;
            for (n, p) in k {
                if n != last_seq {
                    self.out.push(p);
                    last_seq = n;
                }
            }
        }
    }

    fn flush_into(&mut self, runs: &mut Vec<Vec<(f64, f64)>>) {
        self.close_column();
        self.last = None;
        if !self.out.is_empty() {
            runs.push(std::mem::take(&mut self.out));
        }
    }
}

/// Pixel positions of markers inside the plotting area, at most one per square
/// cell of `cell` pixels (1: one per pixel). The first marker of a cell is kept
/// at its own position.
pub(crate) fn marker_points(x: &[f64], y: &[f64], map: &Mapping, cell: f64) -> Vec<(i32, i32)> {
    let r = map.rect;
    let cell = if cell.is_finite() && cell > 0.0 { cell } else { 1.0 };
    let (ox, oy) = ((r.x0 / cell).floor() as i64 - 1, (r.y0 / cell).floor() as i64 - 1);
    let w = ((r.x1 / cell).ceil() as i64 - ox + 2).max(1) as usize;
    let h = ((r.y1 / cell).ceil() as i64 - oy + 2).max(1) as usize;
    let mut seen = vec![0u64; (w * h).div_ceil(64)];
    let mut out = Vec::new();
    let inside = r.expanded(0.5);
    for (&xi, &yi) in x.iter().zip(y) {
        let Some(p) = map.point(xi, yi) else { continue };
        if !inside.contains(p) {
            continue;
        }
        let u = ((p.0 / cell).round() as i64 - ox).clamp(0, w as i64 - 1) as usize;
        let v = ((p.1 / cell).round() as i64 - oy).clamp(0, h as i64 - 1) as usize;
        let idx = v * w + u;
        let (word, bit) = (idx / 64, 1u64 << (idx % 64));
        if seen[word] & bit == 0 {
            seen[word] |= bit;
            out.push((p.0.round() as i32, p.1.round() as i32));
        }
    }
    out
}

/// Whether segment `a-b` touches rectangle `r`.
pub(crate) fn segment_hits(a: (f64, f64), b: (f64, f64), r: &Rect) -> bool {
    clip_segment(a, b, r).is_some()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> Mapping {
        Mapping { rect: Rect { x0: 0.0, y0: 0.0, x1: 100.0, y1: 100.0 }, x: (0.0, 1.0), y: (0.0, 1.0) }
    }

    fn rounded(l: &[Vec<(f64, f64)>]) -> Vec<Vec<(i32, i32)>> {
        l.iter().map(|r| r.iter().map(|p| (p.0.round() as i32, p.1.round() as i32)).collect()).collect()
    }

    #[test]
    fn nan_breaks_lines() {
        let x = [0.0, 0.5, f64::NAN, 0.6, 1.0];
        let y = [0.0, 0.5, 0.5, 0.6, 1.0];
        let l = polylines(&x, &y, &map(), 1.0);
        assert_eq!(rounded(&l), vec![vec![(0, 100), (50, 50)], vec![(60, 40), (100, 0)]]);
        // An isolated point between gaps is a 1-point run.
        let l = polylines(&[0.1, f64::NAN, 0.5, f64::NAN], &[0.1, 0.0, 0.5, 0.0], &map(), 1.0);
        assert_eq!(rounded(&l), vec![vec![(10, 90)], vec![(50, 50)]]);
    }

    #[test]
    fn clipping_leaves_and_reenters() {
        let x = [0.0, 0.5, 1.0];
        let y = [0.5, 2.0, 0.5];
        let l = rounded(&polylines(&x, &y, &map(), 1.0));
        assert_eq!(l.len(), 2);
        assert_eq!(l[0], vec![(0, 50), (17, 0)]);
        assert_eq!(l[1], vec![(83, 0), (100, 50)]);
        // Entirely outside.
        assert!(polylines(&[0.0, 1.0], &[2.0, 3.0], &map(), 1.0).is_empty());
    }

    #[test]
    fn decimation_is_bounded_per_column() {
        let n = 100_000;
        let x: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
        let y: Vec<f64> = (0..n).map(|i| 0.5 + 0.4 * (i as f64 * 0.37).sin()).collect();
        for col in [1.0, 4.0] {
            let l = polylines(&x, &y, &map(), col);
            let total: usize = l.iter().map(|r| r.len()).sum();
            // 100 px wide: 101 columns of width 1 (x = 100 is the last), 26 of width 4.
            let columns = (100.0 / col).floor() as usize + 1;
            assert!(total <= 4 * columns, "{col}: {total}");
            assert!(total >= 2 * columns, "{col}: {total}");
            // The envelope survives.
            let ys: Vec<f64> = l.iter().flatten().map(|p| p.1).collect();
            assert!((ys.iter().copied().fold(f64::INFINITY, f64::min) - 10.0).abs() < 1e-3);
            assert!((ys.iter().copied().fold(f64::NEG_INFINITY, f64::max) - 90.0).abs() < 1e-3);
            // Points stay in their order along x.
            assert!(l.iter().flatten().zip(l.iter().flatten().skip(1)).all(|(a, b)| a.0 <= b.0));
        }
    }

    #[test]
    fn decimation_keeps_the_order_within_a_column() {
        // First, then the maximum (y up = pixel y down), then the minimum, then last.
        let m = map();
        let x = [0.501, 0.502, 0.503, 0.504, 0.505, 0.506];
        let y = [0.5, 0.9, 0.6, 0.1, 0.4, 0.45];
        let l = rounded(&polylines(&x, &y, &m, 1.0));
        assert_eq!(l, vec![vec![(50, 50), (50, 10), (50, 90), (51, 55)]]);
    }

    #[test]
    fn markers_deduplicated_and_clipped() {
        let x = [0.1, 0.1001, 0.5, 2.0, f64::INFINITY];
        let y = [0.1, 0.1001, 0.5, 0.5, 0.5];
        assert_eq!(marker_points(&x, &y, &map(), 1.0), vec![(10, 90), (50, 50)]);
        let x = [0.1, 0.115, 0.5];
        let y = [0.1, 0.1, 0.5];
        assert_eq!(marker_points(&x, &y, &map(), 1.0).len(), 3);
        assert_eq!(marker_points(&x, &y, &map(), 4.0).len(), 2);
    }
}
