//! Small dense linear algebra for the analysis: column-major square matrices of the state
//! dimension (monodromy matrices, tangent bases). Sizes are that of the state vector, so
//! plain O(n³) algorithms are enough; only the non-symmetric eigenvalue problem goes to faer.

use super::AnalysisError;

/// A dense column-major matrix: entry `(i, j)` is `data[j * rows + i]`, so column `j` (a
/// tangent vector) is the contiguous slice `data[j * rows..(j + 1) * rows]`.
#[derive(Debug, Clone, PartialEq)]
pub struct DMat {
    pub rows: usize,
    pub cols: usize,
    pub data: Vec<f64>,
}

impl DMat {
    pub fn zeros(rows: usize, cols: usize) -> Self {
        DMat { rows, cols, data: vec![0.0; rows * cols] }
    }

    pub fn identity(n: usize) -> Self {
        let mut m = Self::zeros(n, n);
        for i in 0..n {
            m.data[i * n + i] = 1.0;
        }
        m
    }

    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.data[j * self.rows + i]
    }

    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        self.data[j * self.rows + i] = v;
    }

    pub fn col(&self, j: usize) -> &[f64] {
        &self.data[j * self.rows..(j + 1) * self.rows]
    }

    /// `self · other`.
    pub fn mul(&self, other: &DMat) -> DMat {
        assert_eq!(self.cols, other.rows);
        let mut out = DMat::zeros(self.rows, other.cols);
        for j in 0..other.cols {
            for k in 0..self.cols {
                let b = other.get(k, j);
                if b != 0.0 {
                    for i in 0..self.rows {
                        out.data[j * self.rows + i] += self.data[k * self.rows + i] * b;
                    }
                }
            }
        }
        out
    }

    /// Largest absolute entry (for relative comparisons).
    pub fn max_abs(&self) -> f64 {
        self.data.iter().fold(0.0, |a, &b| a.max(b.abs()))
    }

    /// `self + s·I` (square).
    pub fn plus_identity(&self, s: f64) -> DMat {
        let mut m = self.clone();
        for i in 0..self.rows.min(self.cols) {
            m.data[i * self.rows + i] += s;
        }
        m
    }
}

/// LU factorisation with partial pivoting of a square matrix; `None` if exactly singular.
struct Lu {
    n: usize,
    a: Vec<f64>,
    piv: Vec<usize>,
    sign: f64,
}

fn lu(m: &DMat) -> Option<Lu> {
    let n = m.rows;
    assert_eq!(n, m.cols);
    // Row-major copy for row swaps.
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            a[i * n + j] = m.get(i, j);
        }
    }
    let mut piv: Vec<usize> = (0..n).collect();
    let mut sign = 1.0;
    for k in 0..n {
        let p = (k..n).max_by(|&x, &y| a[x * n + k].abs().total_cmp(&a[y * n + k].abs()))?;
        if a[p * n + k] == 0.0 || !a[p * n + k].is_finite() {
            return None;
        }
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
            piv.swap(k, p);
            sign = -sign;
        }
        let d = a[k * n + k];
        for i in k + 1..n {
            let f = a[i * n + k] / d;
            a[i * n + k] = f;
            for j in k + 1..n {
                a[i * n + j] -= f * a[k * n + j];
            }
        }
    }
    Some(Lu { n, a, piv, sign })
}

impl Lu {
    fn solve(&self, b: &[f64]) -> Vec<f64> {
        let n = self.n;
        let mut x: Vec<f64> = self.piv.iter().map(|&p| b[p]).collect();
        for i in 0..n {
            for j in 0..i {
                x[i] -= self.a[i * n + j] * x[j];
            }
        }
        for i in (0..n).rev() {
            for j in i + 1..n {
                x[i] -= self.a[i * n + j] * x[j];
            }
            x[i] /= self.a[i * n + i];
        }
        x
    }

    fn det(&self) -> f64 {
        (0..self.n).fold(self.sign, |d, i| d * self.a[i * self.n + i])
    }
}

/// Solves `m x = b`.
pub fn solve(m: &DMat, b: &[f64], what: &'static str) -> Result<Vec<f64>, AnalysisError> {
    let f = lu(m).ok_or(AnalysisError::Singular(what))?;
    let x = f.solve(b);
    if x.iter().all(|v| v.is_finite()) {
        Ok(x)
    } else {
        Err(AnalysisError::Singular(what))
    }
}

/// Determinant (0 for an exactly singular matrix).
pub fn det(m: &DMat) -> f64 {
    lu(m).map_or(0.0, |f| f.det())
}

/// Eigenvalues `(re, im)` of a square matrix, by decreasing modulus.
pub fn eigenvalues(m: &DMat) -> Result<Vec<(f64, f64)>, AnalysisError> {
    let n = m.rows;
    let ev: Vec<(f64, f64)> = if n == 1 {
        vec![(m.get(0, 0), 0.0)]
    } else if n == 2 {
        // Closed form: exact for the 2×2 maps of the examples, and no iteration.
        let (a, b, c, d) = (m.get(0, 0), m.get(0, 1), m.get(1, 0), m.get(1, 1));
        let tr = a + d;
        let dt = a * d - b * c;
        let disc = 0.25 * tr * tr - dt;
        if disc >= 0.0 {
            // Avoid cancellation: the larger root first, the other from the product.
            let s = disc.sqrt();
            let r1 = 0.5 * tr + s.copysign(tr);
            let r2 = if r1 != 0.0 { dt / r1 } else { 0.5 * tr - s.copysign(tr) };
            vec![(r1, 0.0), (r2, 0.0)]
        } else {
            let s = (-disc).sqrt();
            vec![(0.5 * tr, s), (0.5 * tr, -s)]
        }
    } else {
        let fm = faer::Mat::<f64>::from_fn(n, n, |i, j| m.get(i, j));
        fm.eigenvalues()
            .map_err(|_| AnalysisError::Singular("the eigenvalue problem of the monodromy matrix"))?
            .into_iter()
            .map(|z| (z.re, z.im))
            .collect()
    };
    let mut ev = ev;
    ev.sort_by(|x, y| (y.0.hypot(y.1)).total_cmp(&x.0.hypot(x.1)));
    Ok(ev)
}

/// Modified Gram–Schmidt on the `k` columns of length `n` stored contiguously in `v`:
/// orthonormalises them in place and writes the norms (the diagonal of R) into `r`.
pub fn gram_schmidt(v: &mut [f64], n: usize, r: &mut [f64]) {
    let k = r.len();
    for j in 0..k {
        for i in 0..j {
            let (head, tail) = v.split_at_mut(j * n);
            let qi = &head[i * n..(i + 1) * n];
            let vj = &mut tail[..n];
            let d: f64 = qi.iter().zip(vj.iter()).map(|(a, b)| a * b).sum();
            for (x, q) in vj.iter_mut().zip(qi) {
                *x -= d * q;
            }
        }
        let vj = &mut v[j * n..(j + 1) * n];
        let norm = vj.iter().map(|x| x * x).sum::<f64>().sqrt();
        r[j] = norm;
        if norm > 0.0 {
            vj.iter_mut().for_each(|x| *x /= norm);
        }
    }
}

pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_det_and_eigenvalues() {
        let mut m = DMat::zeros(3, 3);
        let vals = [[2.0, 1.0, 0.0], [1.0, 3.0, 1.0], [0.0, 1.0, 4.0]];
        for i in 0..3 {
            for j in 0..3 {
                m.set(i, j, vals[i][j]);
            }
        }
        // det by cofactors: 2(12−1) − 1(4−0) = 18.
        assert!((det(&m) - 18.0).abs() < 1e-12);
        let x = solve(&m, &[1.0, 2.0, 3.0], "test").unwrap();
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| vals[i][j] * x[j]).sum();
            assert!((r - [1.0, 2.0, 3.0][i]).abs() < 1e-12);
        }
        // Eigenvalues of the symmetric tridiagonal matrix multiply to the determinant.
        let ev = eigenvalues(&m).unwrap();
        let prod: f64 = ev.iter().map(|e| e.0).product();
        assert!((prod - 18.0).abs() < 1e-9, "{ev:?}");
        // Rotation by 0.3 scaled by 0.5: complex pair of modulus 0.5.
        let mut r = DMat::zeros(2, 2);
        let (c, s) = (0.5 * 0.3f64.cos(), 0.5 * 0.3f64.sin());
        r.set(0, 0, c);
        r.set(0, 1, -s);
        r.set(1, 0, s);
        r.set(1, 1, c);
        let ev = eigenvalues(&r).unwrap();
        assert!((ev[0].0.hypot(ev[0].1) - 0.5).abs() < 1e-14 && (ev[0].1.abs() - s).abs() < 1e-14);
    }

    #[test]
    fn gram_schmidt_orthonormalises() {
        let mut v = vec![1.0, 1.0, 0.0, 1.0, 0.0, 1.0];
        let mut r = [0.0; 2];
        gram_schmidt(&mut v, 3, &mut r);
        assert!((r[0] - 2f64.sqrt()).abs() < 1e-15);
        let d: f64 = (0..3).map(|i| v[i] * v[3 + i]).sum();
        assert!(d.abs() < 1e-15 && (norm(&v[3..]) - 1.0).abs() < 1e-15);
        // |v1 ∧ v2| = r0·r1 = |(1,1,0) × (1,0,1)| = |(1,−1,−1)| = √3.
        assert!((r[0] * r[1] - 3f64.sqrt()).abs() < 1e-14);
    }
}
