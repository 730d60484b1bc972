//! A sample point's neighbours as arrays, and the sample's sums over them
//! eight lanes at a time.
//!
//! Neighbour n adds into lane n mod [`LANES`], and the lanes are added in one
//! fixed order at the end, so the sums do not depend on the path
//! ([`Isa`]): x86-64's baseline takes them four at a time in SSE2's
//! registers, AVX2 eight at once, other targets' baseline as arrays the
//! compiler vectorises, all with the same operations in the same order and
//! no fused multiply-add.

use crate::sph::simd::Isa;
use glam::{Mat3, Vec3};

/// Lanes of the sums; the arrays are padded to a whole number of them.
const LANES: usize = 8;

type Lanes = [f32; LANES];

/// The fluid particles within the support of a sample point: positions
/// relative to the point, velocities and densities, one array per
/// component, padded to a whole number of lanes with particles at rest
/// outside the support, which weigh 0. The arrays only grow, so that a
/// sample allocates nothing once they hold its neighbours.
#[derive(Default)]
pub(super) struct Near {
    r: [Vec<f32>; 3],
    v: [Vec<f32>; 3],
    rho: Vec<f32>,
    /// The entries in use, padding included.
    len: usize,
}

impl Near {
    /// Holds the particles `js` of `pos`, `vel`, `density`, positions
    /// relative to `at`, and the padding `beyond` from it (outside the
    /// support).
    pub fn gather(
        &mut self,
        js: &[u32],
        (pos, vel, density): (&[Vec3], &[Vec3], &[f32]),
        at: Vec3,
        beyond: f32,
    ) {
        let n = js.len().div_ceil(LANES) * LANES;
        if self.rho.len() < n {
            for a in self.r.iter_mut().chain(self.v.iter_mut()) {
                a.resize(n, 0.0);
            }
            self.rho.resize(n, 0.0);
        }
        self.len = n;
        // Every slice cut to the length its loop runs over, so that the
        // compiler checks no bound per neighbour but the one index.
        let m = js.len();
        let (vel, density) = (&vel[..pos.len()], &density[..pos.len()]);
        let [rx, ry, rz] = &mut self.r;
        let [vx, vy, vz] = &mut self.v;
        let (rx, ry, rz) = (&mut rx[..n], &mut ry[..n], &mut rz[..n]);
        let (vx, vy, vz) = (&mut vx[..n], &mut vy[..n], &mut vz[..n]);
        let rho = &mut self.rho[..n];
        {
            let (rx, ry, rz) = (&mut rx[..m], &mut ry[..m], &mut rz[..m]);
            let (vx, vy, vz, rho) = (&mut vx[..m], &mut vy[..m], &mut vz[..m], &mut rho[..m]);
            for t in 0..m {
                let j = js[t] as usize;
                let (p, v) = (pos[j] - at, vel[j]);
                (rx[t], ry[t], rz[t]) = (p.x, p.y, p.z);
                (vx[t], vy[t], vz[t]) = (v.x, v.y, v.z);
                rho[t] = density[j];
            }
        }
        for t in m..n {
            (rx[t], ry[t], rz[t]) = (beyond, 0.0, 0.0);
            (vx[t], vy[t], vz[t]) = (0.0, 0.0, 0.0);
            rho[t] = 0.0;
        }
    }

    fn chunks(&self) -> usize {
        self.len / LANES
    }
}

/// Eight f32 lanes and the operations the sums use. Every implementation
/// rounds each lane as f32 arithmetic does, so that all give the same bits.
trait Wide: Copy {
    fn splat(x: f32) -> Self;
    fn load(a: &Lanes) -> Self;
    fn lanes(self) -> Lanes;
    fn add(self, o: Self) -> Self;
    fn sub(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    fn div(self, o: Self) -> Self;
    /// The lane where it is above 0, else 0 (NaN too).
    fn positive(self) -> Self;

    /// The lanes' sum, in one order on every path.
    #[inline(always)]
    fn total(self) -> f32 {
        let a = self.lanes();
        ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]))
    }
}

/// The baseline of targets other than x86-64: a loop per operation, which
/// the compiler vectorises as it can.
impl Wide for Lanes {
    #[inline(always)]
    fn splat(x: f32) -> Self {
        [x; LANES]
    }
    #[inline(always)]
    fn load(a: &Lanes) -> Self {
        *a
    }
    #[inline(always)]
    fn lanes(self) -> Lanes {
        self
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        lane_by_lane(|l| self[l] + o[l])
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        lane_by_lane(|l| self[l] - o[l])
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        lane_by_lane(|l| self[l] * o[l])
    }
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        lane_by_lane(|l| self[l] / o[l])
    }
    #[inline(always)]
    fn positive(self) -> Self {
        lane_by_lane(|l| if self[l] > 0.0 { self[l] } else { 0.0 })
    }
}

/// The lanes of `f`, written in a loop: `std::array::from_fn` was not
/// inlined, and the sums were not vectorised.
#[inline(always)]
fn lane_by_lane(f: impl Fn(usize) -> f32) -> Lanes {
    let mut out = [0.0; LANES];
    for (l, o) in out.iter_mut().enumerate() {
        *o = f(l);
    }
    out
}

/// AVX2's 256-bit registers. Its methods are called only from functions
/// compiled with AVX2 (`*_avx2`), into which they inline.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Avx(std::arch::x86_64::__m256);

#[cfg(target_arch = "x86_64")]
impl Wide for Avx {
    #[inline(always)]
    fn splat(x: f32) -> Self {
        // SAFETY (each method): only called where the CPU has AVX2.
        Avx(unsafe { std::arch::x86_64::_mm256_set1_ps(x) })
    }
    #[inline(always)]
    fn load(a: &Lanes) -> Self {
        Avx(unsafe { std::arch::x86_64::_mm256_loadu_ps(a.as_ptr()) })
    }
    #[inline(always)]
    fn lanes(self) -> Lanes {
        let mut a = [0.0; LANES];
        unsafe { std::arch::x86_64::_mm256_storeu_ps(a.as_mut_ptr(), self.0) };
        a
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Avx(unsafe { std::arch::x86_64::_mm256_add_ps(self.0, o.0) })
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Avx(unsafe { std::arch::x86_64::_mm256_sub_ps(self.0, o.0) })
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Avx(unsafe { std::arch::x86_64::_mm256_mul_ps(self.0, o.0) })
    }
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        Avx(unsafe { std::arch::x86_64::_mm256_div_ps(self.0, o.0) })
    }
    #[inline(always)]
    fn positive(self) -> Self {
        // maxps returns its second operand where either is NaN, and for
        // ±0 against +0: the arrays' `if d > 0 { d } else { 0 }`.
        Avx(unsafe {
            std::arch::x86_64::_mm256_max_ps(self.0, std::arch::x86_64::_mm256_setzero_ps())
        })
    }
}

/// `f` of each axis.
#[inline(always)]
fn axes<W>(f: impl Fn(usize) -> W) -> [W; 3] {
    [f(0), f(1), f(2)]
}

/// Each sum's total.
#[inline(always)]
fn totals<W: Wide, const N: usize>(a: &[W; N]) -> [f32; N] {
    let mut out = [0.0; N];
    for (o, a) in out.iter_mut().zip(a) {
        *o = a.total();
    }
    out
}

/// x86-64's baseline, SSE2: two 128-bit registers. SSE2 is part of every
/// x86-64 CPU, so these need no check; the compiler's own vectorisation of
/// the arrays (`Lanes`) left the baseline's sums 10% dearer than the scalar
/// sums they replaced.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Sse([std::arch::x86_64::__m128; 2]);

#[cfg(target_arch = "x86_64")]
impl Sse {
    #[inline(always)]
    fn each(
        self,
        o: Self,
        f: impl Fn(std::arch::x86_64::__m128, std::arch::x86_64::__m128) -> std::arch::x86_64::__m128,
    ) -> Self {
        Sse([f(self.0[0], o.0[0]), f(self.0[1], o.0[1])])
    }
}

#[cfg(target_arch = "x86_64")]
impl Wide for Sse {
    #[inline(always)]
    fn splat(x: f32) -> Self {
        // SAFETY (each method): SSE2 is in x86-64's baseline.
        let v = unsafe { std::arch::x86_64::_mm_set1_ps(x) };
        Sse([v, v])
    }
    #[inline(always)]
    fn load(a: &Lanes) -> Self {
        let p = a.as_ptr();
        Sse(unsafe {
            [
                std::arch::x86_64::_mm_loadu_ps(p),
                std::arch::x86_64::_mm_loadu_ps(p.add(4)),
            ]
        })
    }
    #[inline(always)]
    fn lanes(self) -> Lanes {
        let mut a = [0.0; LANES];
        let p = a.as_mut_ptr();
        unsafe {
            std::arch::x86_64::_mm_storeu_ps(p, self.0[0]);
            std::arch::x86_64::_mm_storeu_ps(p.add(4), self.0[1]);
        }
        a
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        self.each(o, |a, b| unsafe { std::arch::x86_64::_mm_add_ps(a, b) })
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        self.each(o, |a, b| unsafe { std::arch::x86_64::_mm_sub_ps(a, b) })
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        self.each(o, |a, b| unsafe { std::arch::x86_64::_mm_mul_ps(a, b) })
    }
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        self.each(o, |a, b| unsafe { std::arch::x86_64::_mm_div_ps(a, b) })
    }
    #[inline(always)]
    fn positive(self) -> Self {
        // As `Avx::positive`.
        self.each(self, |a, _| unsafe {
            std::arch::x86_64::_mm_max_ps(a, std::arch::x86_64::_mm_setzero_ps())
        })
    }
}

/// The baseline path's registers.
#[cfg(target_arch = "x86_64")]
type Baseline = Sse;
#[cfg(not(target_arch = "x86_64"))]
type Baseline = Lanes;

/// A chunk of neighbours in registers: positions, velocities, densities.
struct Chunk<W> {
    r: [W; 3],
    v: [W; 3],
    rho: W,
}

impl Near {
    /// Chunk `c` of [`LANES`] neighbours.
    #[inline(always)]
    fn load<W: Wide>(&self, c: usize) -> Chunk<W> {
        let o = c * LANES;
        let at = |a: &Vec<f32>| W::load(a[o..o + LANES].try_into().unwrap());
        Chunk {
            r: [at(&self.r[0]), at(&self.r[1]), at(&self.r[2])],
            v: [at(&self.v[0]), at(&self.v[1]), at(&self.v[2])],
            rho: at(&self.rho),
        }
    }
}

/// h² − r², 0 outside the support (the padding).
#[inline(always)]
fn inside<W: Wide>(h2: W, r: &[W; 3]) -> W {
    h2.sub(r[0].mul(r[0]).add(r[1].mul(r[1])).add(r[2].mul(r[2])))
        .positive()
}

/// `acc` += `x` · `y`.
#[inline(always)]
fn add_product<W: Wide>(acc: &mut W, x: W, y: W) {
    *acc = acc.add(x.mul(y));
}

/// Calls `body` compiled for the path `isa` (the baseline where the CPU
/// cannot take it).
macro_rules! on_path {
    ($isa:expr, $avx2:ident, $body:ident ($($arg:expr),*)) => {
        match $isa {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the CPU has AVX2 (`Isa::available`).
            Isa::Avx2 if $isa.available() => unsafe { $avx2($($arg),*) },
            _ => $body::<Baseline>($($arg),*),
        }
    };
}

/// Sums of the poly6 weight (h² − r²)³ (without its constant) over the
/// neighbours: Σw, Σw ρ, Σw v, Σw r.
pub(super) struct Shepard {
    pub w: f32,
    pub rho: f32,
    pub v: Vec3,
    pub r: Vec3,
}

pub(super) fn shepard(isa: Isa, near: &Near, h2: f32) -> Shepard {
    on_path!(isa, shepard_avx2, shepard_body(near, h2))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn shepard_avx2(near: &Near, h2: f32) -> Shepard {
    shepard_body::<Avx>(near, h2)
}

#[inline(always)]
fn shepard_body<W: Wide>(near: &Near, h2: f32) -> Shepard {
    let h2 = W::splat(h2);
    // Σw, Σwρ, Σw v, Σw r.
    let mut s = [W::splat(0.0); 8];
    for c in 0..near.chunks() {
        let n = near.load::<W>(c);
        let d = inside(h2, &n.r);
        let w = d.mul(d).mul(d);
        s[0] = s[0].add(w);
        add_product(&mut s[1], w, n.rho);
        for k in 0..3 {
            add_product(&mut s[2 + k], n.v[k], w);
            add_product(&mut s[5 + k], n.r[k], w);
        }
    }
    let t = totals(&s);
    Shepard {
        w: t[0],
        rho: t[1],
        v: Vec3::new(t[2], t[3], t[4]),
        r: Vec3::new(t[5], t[6], t[7]),
    }
}

/// The linear fit's and the corrected gradient's sums about the Shepard
/// means (`mean_v`, `mean_x`), with d = (h² − r²)/h², w = d³, ∇w ∝ d² r,
/// dv = v − v̄, dx = r − x̄: `a` = Σ dv ⊗ d²r (with `gradient`), `m` = Σ dx
/// ⊗ d²r, `c` = Σ w dv ⊗ dx, `s` = Σ w dx dxᵀ, `sw` = Σ w, and with
/// `turbulence` `s2` = Σ w² dx dxᵀ and `sw2` = Σ w².
pub(super) struct Moments {
    pub a: Mat3,
    pub m: Mat3,
    pub c: Mat3,
    pub s: Mat3,
    pub s2: Mat3,
    pub sw: f32,
    pub sw2: f32,
}

pub(super) struct About {
    pub h2: f32,
    pub mean_v: Vec3,
    pub mean_x: Vec3,
}

pub(super) fn moments(
    isa: Isa,
    near: &Near,
    about: &About,
    gradient: bool,
    turbulence: bool,
) -> Moments {
    on_path!(
        isa,
        moments_avx2,
        moments_body(near, about, gradient, turbulence)
    )
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn moments_avx2(near: &Near, about: &About, gradient: bool, turbulence: bool) -> Moments {
    moments_body::<Avx>(near, about, gradient, turbulence)
}

/// The chunk's d, dv, dx about `about`.
#[inline(always)]
fn centred<W: Wide>(n: &Chunk<W>, about: &About) -> (W, [W; 3], [W; 3]) {
    let h2 = W::splat(about.h2);
    let (mv, mx) = (about.mean_v.to_array(), about.mean_x.to_array());
    let d = inside(h2, &n.r).div(h2);
    let dv = axes(|k| n.v[k].sub(W::splat(mv[k])));
    let dx = axes(|k| n.r[k].sub(W::splat(mx[k])));
    (d, dv, dx)
}

#[inline(always)]
fn moments_body<W: Wide>(near: &Near, about: &About, gradient: bool, turbulence: bool) -> Moments {
    let zero = W::splat(0.0);
    // The 3×3 sums column-major: entry (i, j) of a ⊗ b, a_i b_j, at 3j + i.
    let (mut a, mut m, mut c) = ([zero; 9], [zero; 9], [zero; 9]);
    let (mut s, mut s2) = ([zero; 6], [zero; 6]);
    let (mut sw, mut sw2) = (zero, zero);
    for ch in 0..near.chunks() {
        let n = near.load::<W>(ch);
        let (d, dv, dx) = centred(&n, about);
        let d2 = d.mul(d);
        let gw = axes(|k| n.r[k].mul(d2));
        let w = d2.mul(d);
        let wx = axes(|k| dx[k].mul(w));
        for j in 0..3 {
            for i in 0..3 {
                if gradient {
                    add_product(&mut a[3 * j + i], dv[i], gw[j]);
                }
                add_product(&mut m[3 * j + i], dx[i], gw[j]);
                add_product(&mut c[3 * j + i], dv[i], wx[j]);
            }
        }
        add_symmetric(&mut s, &dx, &wx);
        sw = sw.add(w);
        if turbulence {
            let w2 = w.mul(w);
            add_symmetric(&mut s2, &dx, &axes(|k| dx[k].mul(w2)));
            sw2 = sw2.add(w2);
        }
    }
    let mat = |e: [W; 9]| Mat3::from_cols_array(&totals(&e));
    Moments {
        a: mat(a),
        m: mat(m),
        c: mat(c),
        s: symmetric(totals(&s)),
        s2: symmetric(totals(&s2)),
        sw: sw.total(),
        sw2: sw2.total(),
    }
}

/// The symmetric matrix of six distinct entries (`add_symmetric`).
fn symmetric(e: [f32; 6]) -> Mat3 {
    Mat3::from_cols(
        Vec3::new(e[0], e[1], e[2]),
        Vec3::new(e[1], e[3], e[4]),
        Vec3::new(e[2], e[4], e[5]),
    )
}

/// Σ w x xᵀ's six distinct entries, `wx` = w x.
#[inline(always)]
fn add_symmetric<W: Wide>(e: &mut [W; 6], x: &[W; 3], wx: &[W; 3]) {
    add_product(&mut e[0], wx[0], x[0]);
    add_product(&mut e[1], wx[0], x[1]);
    add_product(&mut e[2], wx[0], x[2]);
    add_product(&mut e[3], wx[1], x[1]);
    add_product(&mut e[4], wx[1], x[2]);
    add_product(&mut e[5], wx[2], x[2]);
}

/// Σ w |dv − F dx|², the weighted squares of the neighbours' velocities
/// about the linear fit `fit` (notation of [`Moments`]).
pub(super) fn residuals(isa: Isa, near: &Near, about: &About, fit: &Mat3) -> f32 {
    on_path!(isa, residuals_avx2, residuals_body(near, about, fit))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn residuals_avx2(near: &Near, about: &About, fit: &Mat3) -> f32 {
    residuals_body::<Avx>(near, about, fit)
}

#[inline(always)]
fn residuals_body<W: Wide>(near: &Near, about: &About, fit: &Mat3) -> f32 {
    let f = fit.to_cols_array();
    let f: [W; 9] = std::array::from_fn(|k| W::splat(f[k]));
    let mut sq = W::splat(0.0);
    for ch in 0..near.chunks() {
        let n = near.load::<W>(ch);
        let (d, dv, dx) = centred(&n, about);
        let e = axes(|i| {
            dv[i].sub(
                f[i].mul(dx[0])
                    .add(f[3 + i].mul(dx[1]))
                    .add(f[6 + i].mul(dx[2])),
            )
        });
        let e2 = e[0].mul(e[0]).add(e[1].mul(e[1])).add(e[2].mul(e[2]));
        add_product(&mut sq, d.mul(d).mul(d), e2);
    }
    sq.total()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Neighbours spread over the support, some of them exactly at its
    /// edge, in counts on either side of a whole number of lanes.
    fn near(n: usize, h: f32) -> Near {
        let at = Vec3::new(100.0, -50.0, 30.0);
        let (mut pos, mut vel, mut rho) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..n {
            let t = i as f32 * 0.61803;
            let r = Vec3::new(t.sin(), (1.7 * t).cos(), (2.3 * t).sin()).normalize_or_zero()
                * h
                * if i % 7 == 3 { 1.0 } else { (t * 0.37).fract() };
            pos.push(at + r);
            vel.push(Vec3::new(1.0 + t.cos(), t.sin(), 0.3 * t));
            rho.push(1.2 + 0.01 * t);
        }
        let js: Vec<u32> = (0..n as u32).rev().collect();
        let mut near = Near::default();
        // A larger gather first: the arrays keep their room, not its entries.
        near.gather(&[0; 40], (&pos, &vel, &rho), at, 2.0 * h);
        near.gather(&js, (&pos, &vel, &rho), at, 2.0 * h);
        near
    }

    #[test]
    fn every_path_gives_the_sums_of_the_neighbours_alone_to_the_bit() {
        let h = 40.0f32;
        let h2 = h * h;
        for n in [1, 7, 8, 9, 33, 64] {
            let near = near(n, h);
            assert_eq!(near.len, n.div_ceil(LANES) * LANES);
            let about = About {
                h2,
                mean_v: Vec3::new(1.1, 0.2, -0.1),
                mean_x: Vec3::new(0.5, -2.0, 3.0),
            };
            let fit = Mat3::from_cols_array(&[0.1, -0.2, 0.3, 0.01, 0.02, -0.03, 0.5, 0.4, -0.6]);
            let base = (
                shepard(Isa::Baseline, &near, h2),
                moments(Isa::Baseline, &near, &about, true, true),
                residuals(Isa::Baseline, &near, &about, &fit),
            );
            // The padding weighs nothing: the sums are those of the n
            // neighbours, each term summed one by one in f64, to f32's
            // rounding of a sum of n terms (relative 1e-5 of the sum of
            // their magnitudes, n ≤ 64).
            let mut want = Reference::default();
            for i in 0..n {
                let r = Vec3::new(near.r[0][i], near.r[1][i], near.r[2][i]);
                let v = Vec3::new(near.v[0][i], near.v[1][i], near.v[2][i]);
                let d = ((h2 - r.length_squared()) / h2) as f64;
                let (w, g) = (d * d * d, d * d);
                let (dv, dx) = ((v - about.mean_v).as_dvec3(), (r - about.mean_x).as_dvec3());
                let e = dv - fit.as_dmat3() * dx;
                let r = r.as_dvec3();
                want.add("Σw", 0, w);
                want.add("Σw e²", 0, w * e.length_squared());
                want.add("Σw (h²)³", 0, w * (h2 as f64).powi(3));
                want.add(
                    "Σw ρ (h²)³",
                    0,
                    w * near.rho[i] as f64 * (h2 as f64).powi(3),
                );
                want.add("Σw²", 0, w * w);
                for (i, j) in (0..3).flat_map(|j| (0..3).map(move |i| (i, j))) {
                    want.add("a", 3 * j + i, dv[i] * g * r[j]);
                    want.add("m", 3 * j + i, dx[i] * g * r[j]);
                    want.add("c", 3 * j + i, dv[i] * w * dx[j]);
                    want.add("s", 3 * j + i, dx[i] * w * dx[j]);
                    want.add("s2", 3 * j + i, dx[i] * w * w * dx[j]);
                }
            }
            let m = &base.1;
            want.check("Σw", &[m.sw]);
            want.check("Σw²", &[m.sw2]);
            want.check("Σw e²", &[base.2]);
            want.check("Σw (h²)³", &[base.0.w]);
            want.check("Σw ρ (h²)³", &[base.0.rho]);
            for (name, x) in [("a", m.a), ("m", m.m), ("c", m.c), ("s", m.s), ("s2", m.s2)] {
                want.check(name, &x.to_cols_array());
            }
            // Every path this CPU has, and the portable arrays (the baseline
            // of targets other than x86-64).
            let paths = Isa::ALL.into_iter().filter(|i| i.available()).map(|isa| {
                (
                    format!("{isa:?}"),
                    shepard(isa, &near, h2),
                    moments(isa, &near, &about, true, true),
                    residuals(isa, &near, &about, &fit),
                )
            });
            let portable = (
                "portable".to_string(),
                shepard_body::<Lanes>(&near, h2),
                moments_body::<Lanes>(&near, &about, true, true),
                residuals_body::<Lanes>(&near, &about, &fit),
            );
            for (isa, s, m, sq) in paths.chain([portable]) {
                let sums = |s: &Shepard| {
                    [s.w, s.rho, s.v.x, s.v.y, s.v.z, s.r.x, s.r.y, s.r.z].map(f32::to_bits)
                };
                assert_eq!(sums(&s), sums(&base.0), "{isa}, {n}");
                let bits = |m: &Moments| -> Vec<u32> {
                    [m.a, m.m, m.c, m.s, m.s2]
                        .iter()
                        .flat_map(|x| x.to_cols_array())
                        .chain([m.sw, m.sw2])
                        .map(f32::to_bits)
                        .collect()
                };
                assert_eq!(bits(&m), bits(&base.1), "{isa}, {n}");
                assert_eq!(sq.to_bits(), base.2.to_bits(), "{isa}, {n}");
            }
        }
    }

    /// Sums in f64 with the sums of their terms' magnitudes.
    #[derive(Default)]
    struct Reference(std::collections::HashMap<(&'static str, usize), (f64, f64)>);

    impl Reference {
        fn add(&mut self, name: &'static str, k: usize, x: f64) {
            let e = self.0.entry((name, k)).or_default();
            e.0 += x;
            e.1 += x.abs();
        }

        fn check(&self, name: &'static str, got: &[f32]) {
            for (k, &g) in got.iter().enumerate() {
                let (want, size) = self.0[&(name, k)];
                assert!(
                    (g as f64 - want).abs() <= 1e-5 * size + 1e-30,
                    "{name}[{k}]: {g} against {want} (terms' magnitudes {size})"
                );
            }
        }
    }
}
