//! The column's top and the flow above it.
//!
//! The top is the fluid's ground continued upward to the column's depth `H`,
//! as a streamline of potential flow over that ground is displaced there:
//! each horizontal wavelength λ of the ground lifts it by its amplitude
//! times exp(−2πH/λ) (the Poisson integral of the half-space), so terrain
//! much wider than the column lifts the top with it, a hill narrower than
//! the column leaves it nearly flat, and flat ground gives a level top `H`
//! above it. It is a property of the terrain: computed once per heightmap
//! (in 2D, per slice), it does not move when the domain moves.
//!
//! The displacement is that of the exact (nonlinear) potential flow where
//! the ground is a ridge, and close to it over 3D hills: the spectral
//! continuation is applied not to the ground itself but to the ground as
//! seen through the flow's own map of the half-space. In 2D that map is
//! conformal: the boundary's parametrisation f(ξ) with the ground at
//! (ξ − H[f](ξ), f(ξ)), H the Hilbert transform, found by the fixed point
//! f ← g(ξ − H[f]); the streamline through height H upstream is then
//! (ξ − H[f]_H(ξ), H + f_H(ξ)), the subscript the continuation to height
//! H. Over a Gaussian ridge 150 m high and 200 m wide (e-folding) the
//! continuation of the ground itself (linear theory) puts the 300 m
//! streamline 48.3 m up over the crest, the map 66.3 m, a panel-method
//! solution of the exact flow 66.2 m. In 3D the same construction with
//! the Riesz transform in place of Hilbert's is no longer exact: over an
//! axisymmetric Gaussian hill of the same section the exact 300 m
//! streamline rises 27.5 m, linear theory 21.8 m, the map 33.0 m; over a
//! ridge across the wind, as `pine`, it is the 2D map. The relief broader
//! than some 8H (the long slopes and wide valleys, which lift the top with
//! them anyway) is continued linearly: the map's correction is second order
//! in the slope, and over a long steep ramp it is no longer small. Where the
//! fixed point does not settle (slopes far beyond what the fluid's ground
//! allows) linear theory is kept.
//!
//! The flow above the top continues the top's velocity perturbation
//! upward, each wavelength decaying as exp(−2πΔz/λ): the potential flow's
//! velocity at the top, per unit of undisturbed wind, is continued to
//! levels 0, H/4, H/2, H, 2H and 4H above it and interpolated between them;
//! beyond 4H it falls off as the square of the height.
//!
//! Obstacles taller than the column (a tower far narrower than `H`) would
//! bring the linear top below the ground: the column is at least
//! `min_depth` deep (half its depth over flat ground, at least one spacing),
//! joined to the continued top by a smooth maximum one spacing wide.

use super::fft::{fft2, wavenumber, C64};
use super::HeightField;
use glam::Vec3;
use rayon::prelude::*;

/// Largest side of the spectral grid, 3D (cells are coarsened to fit).
pub const MAX_SPECTRAL_SIZE: usize = 1024;
/// Largest length of the spectral grid, 2D.
const MAX_SPECTRAL_LENGTH: usize = 1 << 16;
/// Heights above the top at which the flow's perturbation is tabulated, in
/// column depths, and the coarsening of each level's grid from the
/// spectral grid's H/4: the velocity at Δz above the top holds no
/// wavelength below about H + Δz (e^{−2π}), so cells of (H + Δz)/2 resolve
/// it.
const LEVELS: [(f64, usize); 6] = [(0.0, 2), (0.25, 2), (0.5, 2), (1.0, 4), (2.0, 4), (4.0, 8)];
/// Fixed-point iterations of the map, at most.
const MAP_ITERATIONS: usize = 60;
/// The relief broader than a Gaussian of this many column depths (standard
/// deviation) is continued linearly, the rest through the map: over the
/// Gaussian ridge of the tests the map alone puts the 300 m streamline at
/// 66.3 m, with 4H 65.7 m; over a 45° ramp 1 km long a 60 m column's top at
/// its middle is 70 m too high by the map alone, 1 m with 4H (0.2 m with 2H,
/// which leaves the ridge's at 63.9 m).
const LINEAR_SCALE: f64 = 4.0;

/// A scalar field on a regular grid, bilinear, edge values holding outside.
#[derive(Clone, Debug, Default)]
struct Grid {
    x0: f64,
    y0: f64,
    cell: f64,
    cols: usize,
    rows: usize,
    v: Vec<f32>,
}

impl Grid {
    #[inline]
    fn cell_of(&self, x: f64, y: f64) -> (usize, usize, f64, f64) {
        let u = ((x - self.x0) / self.cell).clamp(0.0, (self.cols - 1) as f64);
        let v = ((y - self.y0) / self.cell).clamp(0.0, (self.rows - 1) as f64);
        let i = (u as usize).min(self.cols.saturating_sub(2));
        let j = (v as usize).min(self.rows.saturating_sub(2));
        (i, j, u - i as f64, v - j as f64)
    }

    #[inline]
    fn at_ij(&self, i: usize, j: usize) -> f64 {
        let i = i.min(self.cols - 1);
        let j = j.min(self.rows - 1);
        self.v[j * self.cols + i] as f64
    }

    #[inline]
    fn at(&self, x: f64, y: f64) -> f64 {
        self.at_cell(self.cell_of(x, y))
    }

    /// The value at a place [`Grid::cell_of`] found, in this grid or in one
    /// of the same cells ([`Grid::same_cells`]).
    #[inline]
    fn at_cell(&self, (i, j, fu, fv): (usize, usize, f64, f64)) -> f64 {
        let a = self.at_ij(i, j) + (self.at_ij(i + 1, j) - self.at_ij(i, j)) * fu;
        let b = self.at_ij(i, j + 1) + (self.at_ij(i + 1, j + 1) - self.at_ij(i, j + 1)) * fu;
        a + (b - a) * fv
    }

    /// Whether `other` has the same cells, so that a place found in one
    /// reads the other.
    fn same_cells(&self, other: &Grid) -> bool {
        (self.x0, self.y0, self.cell, self.cols, self.rows)
            == (other.x0, other.y0, other.cell, other.cols, other.rows)
    }

    /// The value and the gradient at (x, y), the cell found once.
    #[inline]
    fn at_with_gradient(&self, x: f64, y: f64) -> (f64, (f64, f64)) {
        let c = self.cell_of(x, y);
        (self.at_cell(c), self.gradient_in(x, y, c))
    }

    /// Gradient of the bilinear surface at (x, y) in the cell `cell_of`
    /// found there; 0 across the edges.
    #[inline]
    fn gradient_in(&self, x: f64, y: f64, (i, j, fu, fv): (usize, usize, f64, f64)) -> (f64, f64) {
        let (h00, h10) = (self.at_ij(i, j), self.at_ij(i + 1, j));
        let (h01, h11) = (self.at_ij(i, j + 1), self.at_ij(i + 1, j + 1));
        let u_raw = (x - self.x0) / self.cell;
        let v_raw = (y - self.y0) / self.cell;
        let gx = if self.cols < 2 || u_raw <= 0.0 || u_raw >= (self.cols - 1) as f64 {
            0.0
        } else {
            ((h10 - h00) * (1.0 - fv) + (h11 - h01) * fv) / self.cell
        };
        let gy = if self.rows < 2 || v_raw <= 0.0 || v_raw >= (self.rows - 1) as f64 {
            0.0
        } else {
            ((h01 - h00) * (1.0 - fu) + (h11 - h10) * fu) / self.cell
        };
        (gx, gy)
    }

    fn bytes(&self) -> usize {
        4 * self.v.capacity()
    }
}

/// The potential flow's velocity perturbation per unit of undisturbed wind
/// at one height above the top: the response to a wind along x and along y.
/// Every grid of a level has the same cells (asserted where they are made).
#[derive(Clone, Debug, Default)]
struct Level {
    dz: f64,
    /// Components x, y, z of the perturbation for a unit wind along x.
    along_x: [Grid; 3],
    /// The same for a unit wind along y (3D only).
    along_y: [Grid; 3],
}

/// The column top over one terrain: see the module documentation.
#[derive(Clone, Debug, Default)]
pub struct ColumnTop {
    depth: f64,
    min_depth: f64,
    /// Width of the smooth maximum with the floor, m.
    blend: f64,
    /// The continued streamline's height, without the floor.
    surface: Grid,
    levels: Vec<Level>,
    two_d: bool,
    /// The y of the 2D slice (NaN in 3D).
    slice_y: f64,
    /// Whether the map settled (false: linear theory).
    mapped: bool,
}

impl ColumnTop {
    /// The top `depth` above flat ground over `ground` (the fluid's ground),
    /// for particles `spacing` apart; in 2D (`slice_y` given) along the
    /// slice y = `slice_y`.
    pub fn new(ground: &HeightField, depth: f64, spacing: f64, slice_y: Option<f64>) -> ColumnTop {
        let two_d = slice_y.is_some();
        let (gx0, gy0) = ground.origin();
        let (cx, cy) = ground.cell_size();
        let (x1, y1) = (
            gx0 + (ground.cols() - 1) as f64 * cx,
            gy0 + (ground.rows() - 1) as f64 * cy,
        );
        // The top holds no wavelength below about H/2 (e^{−4π}): cells of
        // H/4 resolve it, but the map's fixed point reads the ground between
        // the nodes: over the Gaussian ridge of the tests it puts the 300 m
        // streamline 1.7 m low at H/4, 0.4 m at H/8, against the exact
        // flow. 3D takes H/4 (each halving costs four times), 2D H/16. The
        // grid reaches 8H past the terrain, where the Poisson kernel has left
        // 1/8 of its weight and the edge value holds.
        let margin = 8.0 * depth;
        let span = |a: f64, b: f64| b - a + 2.0 * margin;
        let (sx, sy) = (span(gx0, x1), if two_d { 0.0 } else { span(gy0, y1) });
        let max = if two_d {
            MAX_SPECTRAL_LENGTH
        } else {
            MAX_SPECTRAL_SIZE
        };
        let mut cell = if two_d { depth / 16.0 } else { depth / 4.0 };
        let widest = sx.max(sy);
        if widest / cell > (max - 1) as f64 {
            cell = widest / (max - 1) as f64;
        }
        // The grid's nodes over the terrain and its margins, then the rest of
        // the power of two, across which the ground blends linearly from its
        // far edge back to its near one: the periodic transform then sees a
        // continuous ground (a jump there, between edges of different
        // heights, reached the top a kilometre inside).
        let core = |s: f64| ((s / cell).ceil() as usize + 1).min(max);
        let (core_x, core_y) = (core(sx), if two_d { 1 } else { core(sy) });
        let cols = core_x.next_power_of_two().min(max);
        let rows = if two_d {
            1
        } else {
            core_y.next_power_of_two().min(max)
        };
        let x0 = gx0 - margin;
        let y0 = match slice_y {
            Some(y) => y,
            None => gy0 - margin,
        };
        // (node index, weight) pairs of the core nodes node `i` stands for.
        let blend = |i: usize, core: usize, n: usize| -> [(usize, f64); 2] {
            if i < core {
                [(i, 1.0), (i, 0.0)]
            } else {
                let t = (i + 1 - core) as f64 / (n + 1 - core) as f64;
                [(core - 1, 1.0 - t), (0, t)]
            }
        };
        // The ground averaged over each cell (up to 4 × 4 samples), so that
        // features finer than the cell do not alias into long waves.
        let sub = ((cell / cx.min(if two_d { cx } else { cy })).ceil() as usize).clamp(1, 4);
        let cell_mean = |i: usize, j: usize| {
            let (x, y) = (x0 + i as f64 * cell, y0 + j as f64 * cell);
            let mut s = 0.0;
            let sy_n = if two_d { 1 } else { sub };
            for b in 0..sy_n {
                for a in 0..sub {
                    let ox = ((a as f64 + 0.5) / sub as f64 - 0.5) * cell;
                    let oy = if two_d {
                        0.0
                    } else {
                        ((b as f64 + 0.5) / sub as f64 - 0.5) * cell
                    };
                    s += ground.height(x + ox, y + oy);
                }
            }
            s / (sub * sy_n) as f64
        };
        let means: Vec<f64> = (0..core_x * core_y)
            .into_par_iter()
            .map(|k| cell_mean(k % core_x, k / core_x))
            .collect();
        // A plane continues upward as itself (it is harmonic), but a
        // tilted ground blended back across the padding is a sawtooth,
        // whose continuation is not: over a 45° plane the top of a 60 m
        // column came out 9% less steep, 68 m deep at one side of a 120 m
        // region and 57 m at the other. The least-squares plane of the core
        // is taken off and added back to the top.
        let plane = Plane::fit(&means, core_x, core_y, cell, x0, y0);
        let g: Vec<f64> = (0..cols * rows)
            .into_par_iter()
            .map(|k| {
                let (i, j) = (k % cols, k / cols);
                let mut v = 0.0;
                for (ii, wi) in blend(i, core_x, cols) {
                    for (jj, wj) in blend(j, core_y, rows) {
                        if wi * wj != 0.0 {
                            let (x, y) = (x0 + ii as f64 * cell, y0 + jj as f64 * cell);
                            v += wi * wj * (means[jj * core_x + ii] - plane.at(x, y));
                        }
                    }
                }
                v
            })
            .collect();
        let spec = Spectral {
            cols,
            rows,
            cell,
            x0,
            y0,
            core: (core_x, core_y),
        };
        let (broad, fine) = spec.map_boundary(&g, depth);
        let mapped = fine.is_some();
        let min_depth = depth.min((0.5 * depth).max(spacing));
        let mut top = ColumnTop {
            depth,
            min_depth,
            blend: spacing,
            surface: Grid::default(),
            levels: Vec::new(),
            two_d,
            slice_y: slice_y.unwrap_or(f64::NAN),
            mapped,
        };
        spec.continue_to_top(&plane, &broad, fine.as_deref(), depth, &mut top);
        top
    }

    /// Whether the top came from the map (false: linear theory).
    pub fn mapped(&self) -> bool {
        self.mapped
    }

    /// The column's depth over flat ground, m.
    pub fn depth(&self) -> f64 {
        self.depth
    }

    /// The least depth the column has anywhere, m.
    pub fn min_depth(&self) -> f64 {
        self.min_depth
    }

    /// The 2D slice this top was made for.
    pub fn slice_y(&self) -> Option<f64> {
        self.two_d.then_some(self.slice_y)
    }

    /// Height of the top at world (x, y) over ground `ground` there, m, and
    /// its gradient: the continued streamline, or the floor `min_depth`
    /// above the ground where that is higher (a smooth maximum).
    #[inline]
    pub fn height(
        &self,
        x: f64,
        y: f64,
        ground: f64,
        ground_gradient: (f64, f64),
    ) -> (f64, (f64, f64)) {
        let y = if self.two_d { self.slice_y } else { y };
        let (a, ga) = self.surface.at_with_gradient(x, y);
        let b = ground + self.min_depth;
        let gb = ground_gradient;
        let d = a - b;
        let s = self.blend;
        if d >= s {
            (a, ga)
        } else if d <= -s {
            (b, gb)
        } else {
            // max(a, b) + (s − |d|)²/4s, C¹ at |d| = s; its derivative in
            // a is ½ + d/2s, in b ½ − d/2s.
            let wa = 0.5 + 0.5 * d / s;
            let v = 0.5 * (a + b) + (d * d + s * s) / (4.0 * s);
            (
                v,
                (wa * ga.0 + (1.0 - wa) * gb.0, wa * ga.1 + (1.0 - wa) * gb.1),
            )
        }
    }

    /// The flow's velocity perturbation at world (x, y), `dz` ≥ 0 above the
    /// top, for the undisturbed wind `wind` (its horizontal part): the
    /// potential flow's, continued upward (module documentation).
    pub fn perturbation(&self, x: f64, y: f64, dz: f64, wind: Vec3) -> Vec3 {
        let y = if self.two_d { self.slice_y } else { y };
        // A level's grids share their cells (`Level`): the place is found once.
        let at = |l: &Level| -> Vec3 {
            let c = l.along_x[0].cell_of(x, y);
            let mut v = Vec3::new(
                l.along_x[0].at_cell(c) as f32,
                l.along_x[1].at_cell(c) as f32,
                l.along_x[2].at_cell(c) as f32,
            ) * wind.x;
            if !self.two_d {
                v += Vec3::new(
                    l.along_y[0].at_cell(c) as f32,
                    l.along_y[1].at_cell(c) as f32,
                    l.along_y[2].at_cell(c) as f32,
                ) * wind.y;
            }
            v
        };
        let dz = dz.max(0.0);
        let n = self.levels.len();
        if n == 0 {
            return Vec3::ZERO;
        }
        let last = &self.levels[n - 1];
        if dz >= last.dz {
            let r = (last.dz / dz) as f32;
            return at(last) * (r * r);
        }
        let k = self.levels.iter().rposition(|l| l.dz <= dz).unwrap_or(0);
        let (a, b) = (&self.levels[k], &self.levels[k + 1]);
        let t = ((dz - a.dz) / (b.dz - a.dz)) as f32;
        at(a) * (1.0 - t) + at(b) * t
    }

    /// Heap memory held, bytes.
    pub fn heap_bytes(&self) -> usize {
        self.surface.bytes()
            + self
                .levels
                .iter()
                .map(|l| {
                    l.along_x
                        .iter()
                        .chain(&l.along_y)
                        .map(Grid::bytes)
                        .sum::<usize>()
                })
                .sum::<usize>()
    }
}

/// A plane z = a + b·(x − x0) + c·(y − y0).
#[derive(Clone, Copy, Debug)]
struct Plane {
    a: f64,
    b: f64,
    c: f64,
    x0: f64,
    y0: f64,
}

impl Plane {
    /// The least-squares plane through `v` on a `cols × rows` grid of
    /// `cell` spacing from (x0, y0); in 2D (`rows` 1) c = 0.
    fn fit(v: &[f64], cols: usize, rows: usize, cell: f64, x0: f64, y0: f64) -> Plane {
        // About the grid's centre, where the slopes decouple from the mean.
        let (mx, my) = (0.5 * (cols - 1) as f64, 0.5 * (rows - 1) as f64);
        let (mut s, mut sxx, mut syy, mut sxy, mut sv, mut sxv, mut syv) =
            (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for j in 0..rows {
            for i in 0..cols {
                let (x, y) = ((i as f64 - mx) * cell, (j as f64 - my) * cell);
                let z = v[j * cols + i];
                s += 1.0;
                sxx += x * x;
                syy += y * y;
                sxy += x * y;
                sv += z;
                sxv += x * z;
                syv += y * z;
            }
        }
        let mean = sv / s;
        let (b, c) = if rows == 1 || syy == 0.0 {
            (if sxx > 0.0 { sxv / sxx } else { 0.0 }, 0.0)
        } else {
            let det = sxx * syy - sxy * sxy;
            if det.abs() < 1e-12 * sxx * syy {
                (0.0, 0.0)
            } else {
                ((sxv * syy - syv * sxy) / det, (syv * sxx - sxv * sxy) / det)
            }
        };
        Plane {
            a: mean,
            b,
            c,
            x0: x0 + mx * cell,
            y0: y0 + my * cell,
        }
    }

    #[inline]
    fn at(&self, x: f64, y: f64) -> f64 {
        self.a + self.b * (x - self.x0) + self.c * (y - self.y0)
    }
}

/// One part of the boundary's fields at the top's height (see
/// `Spectral::continue_to_top`).
struct Fields {
    eta: Grid,
    ex: Grid,
    ey: Grid,
    txx: Grid,
    txy: Grid,
    tyy: Grid,
    /// The horizontal displacement of the map at the top's height.
    dx: Grid,
    dy: Grid,
    two_d: bool,
}

impl Fields {
    /// (η, ∂η/∂x, ∂η/∂y, T_xx, T_xy, T_yy) at (x, y).
    fn at(&self, x: f64, y: f64) -> [f64; 6] {
        if self.two_d {
            [
                self.eta.at(x, y),
                self.ex.at(x, y),
                0.0,
                self.txx.at(x, y),
                0.0,
                0.0,
            ]
        } else {
            [
                self.eta.at(x, y),
                self.ex.at(x, y),
                self.ey.at(x, y),
                self.txx.at(x, y),
                self.txy.at(x, y),
                self.tyy.at(x, y),
            ]
        }
    }
}

/// The spectral grid: `cols × rows` points `cell` apart from (x0, y0),
/// periodic.
struct Spectral {
    cols: usize,
    rows: usize,
    cell: f64,
    x0: f64,
    y0: f64,
    /// Nodes over the terrain and its margins, per axis: the fields kept.
    core: (usize, usize),
}

impl Spectral {
    fn len(&self) -> usize {
        self.cols * self.rows
    }

    /// Wavenumbers (kx, ky) of bin k.
    #[inline]
    fn k(&self, k: usize) -> (f64, f64) {
        let (i, j) = (k % self.cols, k / self.cols);
        (
            wavenumber(i, self.cols, self.cell),
            if self.rows == 1 {
                0.0
            } else {
                wavenumber(j, self.rows, self.cell)
            },
        )
    }

    fn forward(&self, v: &[f64]) -> Vec<C64> {
        let mut c: Vec<C64> = v.iter().map(|&x| C64::new(x, 0.0)).collect();
        fft2(&mut c, self.cols, self.rows, false);
        c
    }

    /// The real field of the spectrum `s` times `filter(kx, ky)`.
    fn inverse(&self, s: &[C64], filter: impl Fn(f64, f64) -> C64 + Sync) -> Vec<f64> {
        let mut c: Vec<C64> = s
            .par_iter()
            .enumerate()
            .map(|(k, &v)| {
                let (kx, ky) = self.k(k);
                let w = filter(kx, ky);
                C64::new(v.re * w.re - v.im * w.im, v.re * w.im + v.im * w.re)
            })
            .collect();
        fft2(&mut c, self.cols, self.rows, true);
        c.into_iter().map(|v| v.re).collect()
    }

    /// Every `n`th node (n a power of two) of the real field of the spectrum
    /// `s` times `filter`, by an inverse transform of its low wavenumbers
    /// alone: exact for a field the filter has left without wavelengths
    /// below 2n cells.
    fn inverse_coarse(&self, s: &[C64], n: usize, filter: impl Fn(f64, f64) -> C64 + Sync) -> Grid {
        let (nx, ny) = (
            n.min(self.cols),
            if self.rows == 1 { 1 } else { n.min(self.rows) },
        );
        if nx == 1 && ny == 1 {
            return self.grid(self.inverse(s, filter));
        }
        let (cols, rows) = (self.cols / nx, self.rows / ny);
        // Bin index in the small grid of a wavenumber index of the large one,
        // for the wavenumbers both hold (the small grid's Nyquist left out).
        let fold = |i: usize, big: usize, small: usize| -> Option<usize> {
            let f = if i <= big / 2 {
                i as i64
            } else {
                i as i64 - big as i64
            };
            if small == 1 {
                return (f == 0).then_some(0);
            }
            let half = (small / 2) as i64;
            (f > -half && f < half).then(|| f.rem_euclid(small as i64) as usize)
        };
        let mut c = vec![C64::ZERO; cols * rows];
        let scale = 1.0 / (nx * ny) as f64;
        for j in 0..self.rows {
            let Some(jj) = fold(j, self.rows, rows) else {
                continue;
            };
            for i in 0..self.cols {
                let Some(ii) = fold(i, self.cols, cols) else {
                    continue;
                };
                let k = j * self.cols + i;
                let (kx, ky) = self.k(k);
                let (v, w) = (s[k], filter(kx, ky));
                c[jj * cols + ii] =
                    C64::new(v.re * w.re - v.im * w.im, v.re * w.im + v.im * w.re).scale(scale);
            }
        }
        fft2(&mut c, cols, rows, true);
        let small = Spectral {
            cols,
            rows,
            cell: self.cell * nx as f64,
            x0: self.x0,
            y0: self.y0,
            core: (self.core.0.div_ceil(nx), self.core.1.div_ceil(ny)),
        };
        small.grid(c.into_iter().map(|v| v.re).collect())
    }

    /// The horizontal displacement of the boundary (the Riesz transform of
    /// its heights, i k/|k|) from a spectrum, continued to height `z`.
    fn displacement(&self, s: &[C64], z: f64) -> (Vec<f64>, Vec<f64>) {
        let riesz = |ka: f64, kx: f64, ky: f64| {
            let k = kx.hypot(ky);
            if k == 0.0 {
                C64::ZERO
            } else {
                C64::new(0.0, ka / k * (-k * z).exp())
            }
        };
        let dx = self.inverse(s, |kx, ky| riesz(kx, kx, ky));
        let dy = if self.rows == 1 {
            vec![0.0; self.len()]
        } else {
            self.inverse(s, |kx, ky| riesz(ky, kx, ky))
        };
        (dx, dy)
    }

    fn grid(&self, v: Vec<f64>) -> Grid {
        self.coarse(v, 1)
    }

    /// Every `n`th node of a smooth field (n a power of two, at most the
    /// grid's sides).
    fn coarse(&self, v: Vec<f64>, n: usize) -> Grid {
        let (nx, ny) = (
            n.min(self.cols),
            if self.rows == 1 { 1 } else { n.min(self.rows) },
        );
        let (cols, rows) = (
            self.core.0.div_ceil(nx).min(self.cols / nx),
            self.core.1.div_ceil(ny).min(self.rows / ny),
        );
        let mut out = Vec::with_capacity(cols * rows);
        for j in 0..rows {
            for i in 0..cols {
                out.push(v[j * ny * self.cols + i * nx] as f32);
            }
        }
        Grid {
            x0: self.x0,
            y0: self.y0,
            cell: self.cell * nx as f64,
            cols,
            rows,
            v: out,
        }
    }

    /// The boundary in two parts: the relief broader than [`LINEAR_SCALE`]
    /// column depths as it is (continued linearly), and the narrower
    /// relief's heights f(ξ) in the map's coordinates, the fixed point of
    /// f ← g(ξ + d[f](ξ)), until no height moves by more than 1 mm per
    /// 100 m of depth. `g` itself, and no mapped part, if it does not settle. The plain iteration contracts by 0.4–0.5 per step on
    /// `pine`; a step that does not shrink the change halves the relaxation.
    fn map_boundary(&self, g: &[f64], depth: f64) -> (Vec<f64>, Option<Vec<f64>>) {
        // The relief wider than some 8H is taken linearly (the map's
        // correction is second order in its slope, which over a kilometre-wide
        // ramp 45° steep put a 60 m column's top 70 m too high), the rest
        // through the map.
        let sigma = LINEAR_SCALE * depth;
        let spectrum = self.forward(g);
        let broad = self.inverse(&spectrum, |kx, ky| {
            C64::new((-0.5 * (kx * kx + ky * ky) * sigma * sigma).exp(), 0.0)
        });
        let fine: Vec<f64> = g.iter().zip(&broad).map(|(a, b)| a - b).collect();
        let ground = self.grid(fine.clone());
        let tolerance = 1.0e-5 * depth;
        let mut f = fine.clone();
        let (mut last, mut relax) = (f64::INFINITY, 1.0);
        let linear = || (g.to_vec(), None);
        for _ in 0..MAP_ITERATIONS {
            let s = self.forward(&f);
            let (dx, dy) = self.displacement(&s, 0.0);
            let target: Vec<f64> = (0..self.len())
                .into_par_iter()
                .map(|k| {
                    let (i, j) = (k % self.cols, k / self.cols);
                    let x = self.x0 + i as f64 * self.cell + dx[k];
                    let y = self.y0 + j as f64 * self.cell + dy[k];
                    ground.at(x, y)
                })
                .collect();
            let change = f
                .iter()
                .zip(&target)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f64, f64::max);
            if !change.is_finite() {
                return linear();
            }
            if change < tolerance {
                return (broad, Some(f));
            }
            if change >= last {
                relax *= 0.5;
                if relax < 0.1 {
                    return linear();
                }
            }
            last = change;
            for (a, b) in f.iter_mut().zip(&target) {
                *a += relax * (b - *a);
            }
        }
        linear()
    }

    /// Fills the top's surface and flow levels from the ground's plane (a
    /// plane continues as itself), the boundary's broad part (continued
    /// linearly, read over x) and its mapped part `fine`
    /// (none in linear theory; read at the map's point ξ(x)): the streamline
    /// at map height `depth`, and the potential flow's velocity there, per
    /// unit wind, J⁻ᵀ e_a − e_a with J the map's Jacobian, continued upward.
    fn continue_to_top(
        &self,
        plane: &Plane,
        broad: &[f64],
        fine: Option<&[f64]>,
        depth: f64,
        top: &mut ColumnTop,
    ) {
        let two_d = self.rows == 1;
        let decay = |kx: f64, ky: f64| (-(kx.hypot(ky)) * depth).exp();
        // A part's fields at the top: η, ∂η/∂x_a = IFFT(i k_a η̂) and
        // T_ab = IFFT(k_a k_b/|k| η̂), with η̂ its spectrum times e^{−|k|H}.
        let fields = |part: &[f64]| -> Fields {
            let s = self.forward(part);
            let grad = |a: usize| {
                self.grid(self.inverse(&s, move |kx, ky| {
                    let ka = if a == 0 { kx } else { ky };
                    C64::new(0.0, ka * decay(kx, ky))
                }))
            };
            let tensor = |a: usize, b: usize| {
                self.grid(self.inverse(&s, move |kx, ky| {
                    let k = kx.hypot(ky);
                    if k == 0.0 {
                        return C64::ZERO;
                    }
                    let ka = if a == 0 { kx } else { ky };
                    let kb = if b == 0 { kx } else { ky };
                    C64::new(ka * kb / k * decay(kx, ky), 0.0)
                }))
            };
            let eta = self.grid(self.inverse(&s, |kx, ky| C64::new(decay(kx, ky), 0.0)));
            let (dx, dy) = self.displacement(&s, depth);
            Fields {
                eta,
                ex: grad(0),
                ey: if two_d { Grid::default() } else { grad(1) },
                txx: tensor(0, 0),
                txy: if two_d { Grid::default() } else { tensor(0, 1) },
                tyy: if two_d { Grid::default() } else { tensor(1, 1) },
                dx: self.grid(dx),
                dy: if two_d {
                    Grid::default()
                } else {
                    self.grid(dy)
                },
                two_d,
            }
        };
        let broad = fields(broad);
        let fine = fine.map(fields);
        // The map point ξ under physical x, for the mapped part: ξ = x − d(ξ),
        // by fixed point (d varies slowly at the top's height).
        let invert = |x: f64, y: f64| match &fine {
            None => (x, y),
            Some(fine) => {
                let (mut u, mut v) = (x, y);
                for _ in 0..8 {
                    u = x - fine.dx.at(u, v);
                    if !two_d {
                        v = y - fine.dy.at(u, v);
                    }
                }
                (u, v)
            }
        };
        // η, ∇η and T at the top over physical x: the broad part's there,
        // the mapped part's at ξ.
        let at = |x: f64, y: f64| -> [f64; 6] {
            let mut v = broad.at(x, y);
            v[0] += plane.at(x, y);
            v[1] += plane.b;
            v[2] += plane.c;
            if let Some(fine) = &fine {
                let (u, w) = invert(x, y);
                let f = fine.at(u, w);
                for (a, b) in v.iter_mut().zip(f) {
                    *a += b;
                }
            }
            v
        };
        let node = |k: usize| {
            (
                self.x0 + (k % self.cols) as f64 * self.cell,
                self.y0 + (k / self.cols) as f64 * self.cell,
            )
        };
        let surface: Vec<f64> = (0..self.len())
            .into_par_iter()
            .map(|k| {
                let (x, y) = node(k);
                depth + at(x, y)[0]
            })
            .collect();
        // The velocity at the top, per unit wind along x and along y, on
        // the first level's coarser grid (every second node).
        let coarse = Spectral {
            cols: self.cols / 2,
            rows: if two_d { 1 } else { self.rows / 2 },
            cell: 2.0 * self.cell,
            x0: self.x0,
            y0: self.y0,
            core: (
                self.core.0.div_ceil(2),
                if two_d { 1 } else { self.core.1.div_ceil(2) },
            ),
        };
        let response: Vec<[f64; 6]> = (0..coarse.len())
            .into_par_iter()
            .map(|k| {
                let (x, y) = (
                    coarse.x0 + (k % coarse.cols) as f64 * coarse.cell,
                    coarse.y0 + (k / coarse.cols) as f64 * coarse.cell,
                );
                let [_, gx, gy, a11, a12, a22] = at(x, y);
                // J = I + [[−T, −∇η], [∇ηᵀ, −tr T]] (module documentation);
                // the velocity is J⁻ᵀ (U, 0).
                let j = glam::DMat3::from_cols(
                    glam::DVec3::new(1.0 - a11, -a12, gx),
                    glam::DVec3::new(-a12, 1.0 - a22, gy),
                    glam::DVec3::new(-gx, -gy, 1.0 - a11 - a22),
                );
                let det = j.determinant();
                if !det.is_finite() || det.abs() < 1.0e-3 {
                    return [0.0; 6];
                }
                let jt_inv = j.transpose().inverse();
                let rx = jt_inv * glam::DVec3::X - glam::DVec3::X;
                let ry = jt_inv * glam::DVec3::Y - glam::DVec3::Y;
                let clip = |v: f64| v.clamp(-10.0, 10.0);
                [
                    clip(rx.x),
                    clip(rx.y),
                    clip(rx.z),
                    clip(ry.x),
                    clip(ry.y),
                    clip(ry.z),
                ]
            })
            .collect();
        top.surface = self.grid(surface);
        // Each component continued upward in the top's horizontal
        // coordinates, every wavelength decaying as e^{−|k|Δz}.
        let components: Vec<Vec<C64>> = (0..if two_d { 3 } else { 6 })
            .map(|c| {
                let v: Vec<f64> = response.iter().map(|r| r[c]).collect();
                coarse.forward(&v)
            })
            .collect();
        top.levels = LEVELS
            .iter()
            .map(|&(l, n)| {
                let dz = l * depth;
                let up = |c: usize| {
                    coarse.inverse_coarse(&components[c], n / 2, |kx, ky| {
                        C64::new((-(kx.hypot(ky)) * dz).exp(), 0.0)
                    })
                };
                let level = Level {
                    dz,
                    along_x: [up(0), up(1), up(2)],
                    along_y: if two_d {
                        Default::default()
                    } else {
                        [up(3), up(4), up(5)]
                    },
                };
                let grids = if two_d { 3 } else { 6 };
                assert!(
                    level
                        .along_x
                        .iter()
                        .chain(&level.along_y)
                        .take(grids)
                        .all(|g| g.same_cells(&level.along_x[0])),
                    "a level's grids share their cells"
                );
                level
            })
            .collect();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile(f: impl Fn(f64) -> f64, cell: f64, half: f64) -> HeightField {
        let n = (2.0 * half / cell) as usize + 1;
        HeightField::from_fn(n, 1, cell, -half, 0.0, |x, _| f(x)).unwrap()
    }

    /// Over flat ground the top is level, `H` above it, and the flow above
    /// it undisturbed.
    #[test]
    fn flat_ground_gives_a_level_top_and_no_perturbation() {
        let g = HeightField::from_fn(50, 40, 20.0, -500.0, -400.0, |_, _| 123.0).unwrap();
        let top = ColumnTop::new(&g, 300.0, 20.0, None);
        for (x, y) in [(0.0, 0.0), (-500.0, 380.0), (3000.0, -9000.0)] {
            let (z, grad) = top.height(x, y, 123.0, (0.0, 0.0));
            assert!((z - 423.0).abs() < 1e-3, "{z}");
            assert!(grad.0.abs() < 1e-9 && grad.1.abs() < 1e-9);
            let v = top.perturbation(x, y, 10.0, Vec3::new(12.0, -5.0, 0.0));
            assert!(v.length() < 1e-5, "{v}");
        }
    }

    /// A tilted plane continues upward as itself: the column is `H` deep
    /// over it and its top as steep as the plane, in 2D on a plane rising
    /// 0.15 and in 3D on one rising 0.3 along x and 0.1 along y. Beyond the
    /// height field's edges the edge value holds, so the ground turns level
    /// there and its kinks lift and lower the top near them; the grids reach
    /// far enough (50 km in 2D, 20 km in 3D; heights stay within the ±10 km
    /// a height field may hold) that within 500 m of the centre their slope
    /// is the plane's to 1e-3 and in 2D the depth H to 5 cm. In 3D the map
    /// reads the relief the kinks leave (720 m within the grid's margins)
    /// to second order, which moves the whole top: 1.3 m at the centre, so
    /// the depth there is asked within 0.5% of H. Before the plane was taken
    /// off, the spectral grid's padding made a plane a sawtooth: over a 45°
    /// plane a 60 m column's top came out 9% less steep than the ground,
    /// 68 m deep at one side of a 120 m region and 57 m at the other.
    #[test]
    fn a_plane_keeps_the_column_depth() {
        let g = profile(|x| 0.15 * x, 25.0, 50_000.0);
        let top = ColumnTop::new(&g, 60.0, 10.0, Some(0.0));
        for x in [-500.0, -60.0, 0.0, 60.0, 500.0] {
            let (z, grad) = top.height(x, 0.0, 0.15 * x, (0.15, 0.0));
            assert!(
                (z - 0.15 * x - 60.0).abs() < 0.05,
                "x {x}: column {} m deep",
                z - 0.15 * x
            );
            assert!(
                (grad.0 - 0.15).abs() < 1e-3,
                "x {x}: top's slope {}",
                grad.0
            );
        }
        let plane = |x: f64, y: f64| 0.3 * x + 0.1 * y + 500.0;
        let g = HeightField::from_fn(201, 201, 200.0, -20_000.0, -20_000.0, plane).unwrap();
        let top = ColumnTop::new(&g, 300.0, 20.0, None);
        for (x, y) in [(0.0, 0.0), (-400.0, 100.0), (300.0, -200.0)] {
            let ground = plane(x, y);
            let (z, grad) = top.height(x, y, ground, (0.3, 0.1));
            assert!(
                (z - ground - 300.0).abs() < 1.5,
                "({x}, {y}): column {} m deep",
                z - ground
            );
            assert!(
                (grad.0 - 0.3).abs() < 1e-3 && (grad.1 - 0.1).abs() < 1e-3,
                "{grad:?}"
            );
        }
    }

    /// A small sinusoid (amplitude 0.5 m, so that the map's second-order
    /// part, a mean rise of k·A²/2, at most 2.6 mm here, stays below the
    /// tolerance) lifts the top by its amplitude times e^{−2πH/λ}, for
    /// wavelengths from one to ten column depths; the tolerance is 2% of the
    /// amplitude, for the bilinear reading of a sampled field.
    #[test]
    fn each_wavelength_lifts_the_top_by_its_decay() {
        let h = 300.0;
        for lambda in [300.0, 600.0, 1500.0, 3000.0] {
            let k = 2.0 * std::f64::consts::PI / lambda;
            // Ends at nodes of the cosine, where the edge value (0) holds beyond.
            let g = profile(|x| 0.5 * (k * x).cos(), 10.0, 20.25 * lambda);
            let top = ColumnTop::new(&g, h, 10.0, Some(0.0));
            let want = 0.5 * (-k * h).exp();
            for x in [0.0, 0.5 * lambda, 0.25 * lambda] {
                let (z, _) = top.height(x, 0.0, g.height(x, 0.0), (0.0, 0.0));
                let lift = z - h;
                let expect = want * (k * x).cos();
                assert!(
                    (lift - expect).abs() < 0.02 * 0.5,
                    "λ {lambda}, x {x}: lift {lift}, e^(-kH) predicts {expect}"
                );
            }
        }
    }

    /// Over the Gaussian ridge h = 150·exp(−(x/200)²) the streamline 300 m up
    /// passes 66.2 m higher over the crest (an exact panel-method solution,
    /// 600 source panels), where linear theory says 48.3 m, and its speed
    /// there is 1.168 U (the conformal map's). Tolerances: 1 m and 0.01 U,
    /// the H/4 grid's bilinear reading of the crest's curvature.
    #[test]
    fn the_top_over_a_ridge_is_the_exact_potential_flows_streamline() {
        let g = profile(|x| 150.0 * (-(x / 200.0).powi(2)).exp(), 10.0, 20000.0);
        let top = ColumnTop::new(&g, 300.0, 10.0, Some(0.0));
        assert!(top.mapped());
        let (z, _) = top.height(0.0, 0.0, 150.0, (0.0, 0.0));
        assert!((z - 366.2).abs() < 1.0, "top over the crest at {z}");
        let v = top.perturbation(0.0, 0.0, 0.0, Vec3::X);
        assert!((1.0 + v.x - 1.168).abs() < 0.01, "speed {}", 1.0 + v.x);
        assert!(v.z.abs() < 1e-3);
        // Upstream on the windward side the air rises, over the lee it sinks.
        assert!(top.perturbation(-300.0, 0.0, 0.0, Vec3::X).z > 0.02);
        assert!(top.perturbation(300.0, 0.0, 0.0, Vec3::X).z < -0.02);
        // Higher up the perturbation decays.
        let up = top.perturbation(0.0, 0.0, 300.0, Vec3::X);
        assert!(up.x > 0.0 && up.x < 0.5 * v.x, "{} against {}", up.x, v.x);
    }
}
