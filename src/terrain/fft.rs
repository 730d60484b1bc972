//! A radix-2 complex FFT, in one and two dimensions, for the column top's
//! spectral continuation of the terrain ([`super::top`]). Sizes are powers of
//! two; the grids are at most [`super::top::MAX_SPECTRAL_SIZE`] a side, so a
//! plain iterative transform is fast enough (tens of milliseconds at load).

use rayon::prelude::*;

/// A complex number of two f64.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct C64 {
    pub re: f64,
    pub im: f64,
}

impl C64 {
    pub const ZERO: C64 = C64 { re: 0.0, im: 0.0 };

    #[inline]
    pub fn new(re: f64, im: f64) -> C64 {
        C64 { re, im }
    }

    #[inline]
    pub fn scale(self, s: f64) -> C64 {
        C64::new(self.re * s, self.im * s)
    }

    #[inline]
    fn mul(self, o: C64) -> C64 {
        C64::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
}

/// A transform of one power-of-two size, with its twiddle factors.
pub struct Plan {
    n: usize,
    /// Stage by stage (block lengths 2, 4, …, n), e^{−2πik/len} for
    /// k < len/2, contiguous: stage `len` starts at len/2 − 1.
    twiddle: Vec<C64>,
}

impl Plan {
    pub fn new(n: usize) -> Plan {
        assert!(n.is_power_of_two(), "FFT size {n} is not a power of two");
        let mut twiddle = Vec::with_capacity(n.saturating_sub(1));
        let mut len = 2;
        while len <= n {
            for k in 0..len / 2 {
                let t = -2.0 * std::f64::consts::PI * k as f64 / len as f64;
                twiddle.push(C64::new(t.cos(), t.sin()));
            }
            len *= 2;
        }
        Plan { n, twiddle }
    }

    /// In place: forward (X_k = Σ x_n e^{−2πikn/N}) or inverse (with 1/N,
    /// as the conjugate of the forward transform of the conjugate).
    pub fn run(&self, data: &mut [C64], inverse: bool) {
        let n = self.n;
        assert_eq!(data.len(), n);
        if n == 1 {
            return;
        }
        if inverse {
            for v in data.iter_mut() {
                v.im = -v.im;
            }
        }
        let bits = n.trailing_zeros();
        for i in 0..n {
            let j = i.reverse_bits() >> (usize::BITS - bits);
            if j > i {
                data.swap(i, j);
            }
        }
        let mut len = 2;
        while len <= n {
            let half = len / 2;
            let w = &self.twiddle[half - 1..len - 1];
            for block in data.chunks_exact_mut(len) {
                let (lo, hi) = block.split_at_mut(half);
                for ((a, b), w) in lo.iter_mut().zip(hi.iter_mut()).zip(w) {
                    let t = b.mul(*w);
                    *b = C64::new(a.re - t.re, a.im - t.im);
                    *a = C64::new(a.re + t.re, a.im + t.im);
                }
            }
            len *= 2;
        }
        if inverse {
            let s = 1.0 / n as f64;
            for v in data.iter_mut() {
                *v = C64::new(v.re * s, -v.im * s);
            }
        }
    }
}

/// In-place transform of `data` (length a power of two).
#[cfg(test)]
pub fn fft(data: &mut [C64], inverse: bool) {
    Plan::new(data.len()).run(data, inverse);
}

/// In-place 2D transform of a row-major `cols × rows` grid (both powers of
/// two): rows, then columns, these gathered in blocks of 16.
pub fn fft2(data: &mut [C64], cols: usize, rows: usize, inverse: bool) {
    assert_eq!(data.len(), cols * rows);
    let row_plan = Plan::new(cols);
    data.par_chunks_mut(cols)
        .for_each(|row| row_plan.run(row, inverse));
    if rows == 1 {
        return;
    }
    const B: usize = 16;
    let col_plan = Plan::new(rows);
    let blocks: Vec<Vec<C64>> = (0..cols.div_ceil(B))
        .into_par_iter()
        .map(|b| {
            let (c0, c1) = (b * B, ((b + 1) * B).min(cols));
            let mut out = vec![C64::ZERO; (c1 - c0) * rows];
            for r in 0..rows {
                for c in c0..c1 {
                    out[(c - c0) * rows + r] = data[r * cols + c];
                }
            }
            for col in out.chunks_exact_mut(rows) {
                col_plan.run(col, inverse);
            }
            out
        })
        .collect();
    for (b, block) in blocks.iter().enumerate() {
        let c0 = b * B;
        for (dc, col) in block.chunks_exact(rows).enumerate() {
            for (r, v) in col.iter().enumerate() {
                data[r * cols + c0 + dc] = *v;
            }
        }
    }
}

/// Angular wavenumber of FFT bin `i` of `n` on a grid of spacing `cell`
/// (negative frequencies in the upper half).
#[inline]
pub fn wavenumber(i: usize, n: usize, cell: f64) -> f64 {
    let f = if i <= n / 2 {
        i as f64
    } else {
        i as f64 - n as f64
    };
    2.0 * std::f64::consts::PI * f / (n as f64 * cell)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the direct sum, and back again, in one and two dimensions.
    #[test]
    fn the_transform_is_the_discrete_fourier_sum_and_inverts() {
        let n = 64;
        let x: Vec<C64> = (0..n)
            .map(|i| C64::new((i as f64 * 0.37).sin() + 0.1 * i as f64, (i as f64).cos()))
            .collect();
        let mut y = x.clone();
        fft(&mut y, false);
        for (k, yk) in y.iter().enumerate() {
            let mut s = C64::ZERO;
            for (j, xj) in x.iter().enumerate() {
                let t = -2.0 * std::f64::consts::PI * (k * j) as f64 / n as f64;
                s = C64::new(
                    s.re + xj.re * t.cos() - xj.im * t.sin(),
                    s.im + xj.re * t.sin() + xj.im * t.cos(),
                );
            }
            assert!((s.re - yk.re).abs() < 1e-9 && (s.im - yk.im).abs() < 1e-9);
        }
        fft(&mut y, true);
        for (a, b) in x.iter().zip(&y) {
            assert!((a.re - b.re).abs() < 1e-12 && (a.im - b.im).abs() < 1e-12);
        }
        let (cols, rows) = (16, 8);
        let g: Vec<C64> = (0..cols * rows)
            .map(|i| C64::new((i % 7) as f64, (i / 5) as f64))
            .collect();
        let mut h = g.clone();
        fft2(&mut h, cols, rows, false);
        // Bin (kx, ky) = (3, 2) by the direct sum.
        let (kx, ky) = (3usize, 2usize);
        let mut s = C64::ZERO;
        for r in 0..rows {
            for c in 0..cols {
                let t = -2.0
                    * std::f64::consts::PI
                    * ((kx * c) as f64 / cols as f64 + (ky * r) as f64 / rows as f64);
                let v = g[r * cols + c];
                s = C64::new(
                    s.re + v.re * t.cos() - v.im * t.sin(),
                    s.im + v.re * t.sin() + v.im * t.cos(),
                );
            }
        }
        let got = h[ky * cols + kx];
        assert!((s.re - got.re).abs() < 1e-9 && (s.im - got.im).abs() < 1e-9);
        fft2(&mut h, cols, rows, true);
        for (a, b) in g.iter().zip(&h) {
            assert!((a.re - b.re).abs() < 1e-12 && (a.im - b.im).abs() < 1e-12);
        }
    }
}
