//! The entry points. Each one: catches panics, checks pointers, converts and
//! validates, calls the Rust API, and writes out-parameters only on success.

use super::error;
use super::types::*;
use crate::background::Background;
use crate::config::{Config, Dim, Flags, GhostLayout, Preset, PressureKernel, Solver, Wall};
use crate::domain::{Domain, Stats};
use crate::error::Error;
use crate::sample::{Fields, Probe, Sample, Source};
use crate::terrain::HeightField;
use glam::{DVec3, Vec3};
use std::ffi::{c_char, c_int};

/// Most probes or sample points one call accepts.
const MAX_BATCH: usize = 1 << 24;

/// "MAJOR.MINOR.PATCH", matching the WSPH_VERSION_* macros.
#[no_mangle]
pub extern "C" fn wsph_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr() as *const c_char
}

/// The name of a status ("WSPH_ERR_IO"); any value, never NULL.
#[no_mangle]
pub extern "C" fn wsph_status_name(status: WsphStatus) -> *const c_char {
    let name: &'static str = match status {
        WSPH_OK => "WSPH_OK\0",
        WSPH_ERR_NULL_POINTER => "WSPH_ERR_NULL_POINTER\0",
        WSPH_ERR_INVALID_ARGUMENT => "WSPH_ERR_INVALID_ARGUMENT\0",
        WSPH_ERR_STRUCT_SIZE => "WSPH_ERR_STRUCT_SIZE\0",
        WSPH_ERR_NO_TERRAIN => "WSPH_ERR_NO_TERRAIN\0",
        WSPH_ERR_IO => "WSPH_ERR_IO\0",
        WSPH_ERR_FORMAT => "WSPH_ERR_FORMAT\0",
        WSPH_ERR_BUDGET => "WSPH_ERR_BUDGET\0",
        WSPH_ERR_UNSTABLE => "WSPH_ERR_UNSTABLE\0",
        WSPH_ERR_OUT_OF_MEMORY => "WSPH_ERR_OUT_OF_MEMORY\0",
        WSPH_ERR_INTERNAL => "WSPH_ERR_INTERNAL\0",
        WSPH_ERR_BUSY => "WSPH_ERR_BUSY\0",
        _ => "WSPH_ERR_UNKNOWN\0",
    };
    name.as_ptr() as *const c_char
}

/// Copies the message of the calling thread's last failed call into `buf`
/// (snprintf semantics): returns the message's full length, and writes at
/// most `len` bytes, NUL-terminated, when `len` > 0.
///
/// # Safety
/// `buf` must be NULL or point to `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn wsph_last_error_message(buf: *mut c_char, len: usize) -> usize {
    std::panic::catch_unwind(|| error::copy_last(buf, len)).unwrap_or(0)
}

fn default_config() -> WsphConfig {
    c_config(&Config::default())
}

fn c_config(c: &Config) -> WsphConfig {
    WsphConfig {
        struct_size: std::mem::size_of::<WsphConfig>() as u32,
        dimensions: c.dim.count(),
        particle_spacing_m: c.particle_spacing_m,
        half_extent_x_m: c.half_extent_x_m,
        half_extent_y_m: c.half_extent_y_m,
        height_m: c.height_m,
        wall: match c.wall {
            Wall::FreeSlip => WSPH_WALL_FREE_SLIP,
            Wall::NoSlip => WSPH_WALL_NO_SLIP,
        },
        flags: c.flags.0,
        threads: c.threads,
        max_substeps: c.max_substeps,
        smoothing_ratio: c.smoothing_ratio,
        max_wind_mps: c.max_wind_mps,
        viscosity_alpha: c.viscosity_alpha,
        rest_density_kgm3: c.rest_density_kgm3,
        cfl: c.cfl,
        near_stiffness: c.near_stiffness,
        wind_relaxation_s: c.wind_relaxation_s,
        ghost_layout: match c.ghost_layout {
            GhostLayout::Normal => WSPH_GHOSTS_NORMAL,
            GhostLayout::Vertical => WSPH_GHOSTS_VERTICAL,
        },
        pressure_kernel: match c.pressure_kernel {
            PressureKernel::Poly6 => WSPH_PRESSURE_POLY6,
            PressureKernel::Spiky => WSPH_PRESSURE_SPIKY,
        },
        solver: match c.solver {
            Solver::Wcsph => WSPH_SOLVER_WCSPH,
            Solver::Dfsph => WSPH_SOLVER_DFSPH,
        },
        max_solver_iterations: c.max_solver_iterations,
        max_density_error: c.max_density_error,
        roughness_length_m: c.roughness_length_m,
        reference_height_m: c.reference_height_m,
        reynolds_number: c.reynolds_number,
    }
}

/// Fills `out` with the defaults (the balanced settings). NULL is ignored.
///
/// # Safety
/// `out` must be NULL or point to a writable `WsphConfig`.
#[no_mangle]
pub unsafe extern "C" fn wsph_config_default(out: *mut WsphConfig) {
    if out.is_null() {
        return;
    }
    if let Ok(c) = std::panic::catch_unwind(default_config) {
        // SAFETY: checked non-NULL; the caller provides a WsphConfig.
        unsafe { out.write(c) };
    }
}

/// Fills `*cfg` with a preset: `WSPH_PRESET_FAST`, `WSPH_PRESET_BALANCED`
/// (what `wsph_config_default` gives) or `WSPH_PRESET_ACCURATE`. Every field
/// is written, `struct_size` included; on error nothing is.
///
/// # Safety
/// `cfg` must point to a writable `WsphConfig`.
#[no_mangle]
pub unsafe extern "C" fn wsph_config_preset(cfg: *mut WsphConfig, p: WsphPreset) -> WsphStatus {
    ffi_guard!({
        check_null!(cfg);
        let preset = match pick(
            "p",
            p,
            &[
                ("WSPH_PRESET_FAST", Preset::Fast),
                ("WSPH_PRESET_BALANCED", Preset::Balanced),
                ("WSPH_PRESET_ACCURATE", Preset::Accurate),
            ],
        ) {
            Ok(v) => v,
            Err((status, message)) => return error::set(status, message.replacen("cfg: ", "", 1)),
        };
        // SAFETY: checked non-NULL; the caller provides a WsphConfig.
        unsafe { cfg.write(c_config(&Config::preset(preset))) };
        WSPH_OK
    })
}

/// An enum-like config field: `value` indexes `choices` (their C names, in
/// the order of their values 0, 1, …); anything else is refused by name.
fn pick<T: Copy>(
    field: &str,
    value: u32,
    choices: &[(&str, T)],
) -> Result<T, (WsphStatus, String)> {
    choices.get(value as usize).map(|c| c.1).ok_or_else(|| {
        let names: Vec<String> = choices
            .iter()
            .enumerate()
            .map(|(i, c)| format!("{} ({i})", c.0))
            .collect();
        (
            WSPH_ERR_INVALID_ARGUMENT,
            format!("cfg: {field} is {value}; it must be {}", names.join(" or ")),
        )
    })
}

fn to_config(c: &WsphConfig) -> Result<Config, (WsphStatus, String)> {
    let invalid = |m: String| (WSPH_ERR_INVALID_ARGUMENT, m);
    let dim = Dim::from_count(c.dimensions).map_err(|e| invalid(format!("cfg: {}", e.message)))?;
    let wall = pick(
        "wall",
        c.wall,
        &[
            ("WSPH_WALL_FREE_SLIP", Wall::FreeSlip),
            ("WSPH_WALL_NO_SLIP", Wall::NoSlip),
        ],
    )?;
    let ghost_layout = pick(
        "ghost_layout",
        c.ghost_layout,
        &[
            ("WSPH_GHOSTS_NORMAL", GhostLayout::Normal),
            ("WSPH_GHOSTS_VERTICAL", GhostLayout::Vertical),
        ],
    )?;
    let pressure_kernel = pick(
        "pressure_kernel",
        c.pressure_kernel,
        &[
            ("WSPH_PRESSURE_POLY6", PressureKernel::Poly6),
            ("WSPH_PRESSURE_SPIKY", PressureKernel::Spiky),
        ],
    )?;
    let solver = pick(
        "solver",
        c.solver,
        &[
            ("WSPH_SOLVER_WCSPH", Solver::Wcsph),
            ("WSPH_SOLVER_DFSPH", Solver::Dfsph),
        ],
    )?;
    Ok(Config {
        dim,
        particle_spacing_m: c.particle_spacing_m,
        half_extent_x_m: c.half_extent_x_m,
        half_extent_y_m: c.half_extent_y_m,
        height_m: c.height_m,
        wall,
        flags: Flags(c.flags),
        threads: c.threads,
        max_substeps: c.max_substeps,
        smoothing_ratio: c.smoothing_ratio,
        max_wind_mps: c.max_wind_mps,
        viscosity_alpha: c.viscosity_alpha,
        rest_density_kgm3: c.rest_density_kgm3,
        cfl: c.cfl,
        near_stiffness: c.near_stiffness,
        wind_relaxation_s: c.wind_relaxation_s,
        ghost_layout,
        pressure_kernel,
        solver,
        max_solver_iterations: c.max_solver_iterations,
        max_density_error: c.max_density_error,
        roughness_length_m: c.roughness_length_m,
        reference_height_m: c.reference_height_m,
        reynolds_number: c.reynolds_number,
    })
}

/// Creates a domain from `cfg` and writes it to `*out`.
///
/// # Safety
/// `cfg` must point to a readable `WsphConfig` whose `struct_size` says how
/// many bytes are readable; `out` must point to a writable pointer.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_create(
    cfg: *const WsphConfig,
    out: *mut *mut WsphDomain,
) -> WsphStatus {
    ffi_guard!({
        check_null!(cfg, out);
        // SAFETY: non-NULL; the first field is readable in every version.
        let size = unsafe { (cfg as *const u32).read_unaligned() };
        if size as usize != std::mem::size_of::<WsphConfig>() {
            return error::set(
                WSPH_ERR_STRUCT_SIZE,
                format!(
                    "cfg->struct_size is {size}; this library knows {} (call wsph_config_default first)",
                    std::mem::size_of::<WsphConfig>()
                ),
            );
        }
        // SAFETY: struct_size says the whole struct is there.
        let c = unsafe { cfg.read_unaligned() };
        let config = match to_config(&c) {
            Ok(c) => c,
            Err((status, message)) => return error::set(status, message),
        };
        let domain = try_ffi!(Domain::new(config).map_err(|e| rename(e, "", "cfg: ")));
        let handle = Box::into_raw(Box::new(WsphDomain {
            inner: Background::new(domain),
        }));
        // SAFETY: checked non-NULL.
        unsafe { out.write(handle) };
        WSPH_OK
    })
}

/// Rewrites an error's message for the C names: prefixes it (`from` empty)
/// or replaces the Rust argument name `from` with the C one.
fn rename(mut e: Error, from: &str, to: &str) -> Error {
    if from.is_empty() {
        e.message = format!("{to}{}", e.message);
    } else {
        e.message = e.message.replace(from, to);
    }
    e
}

/// Frees a domain and everything it holds. NULL is ignored. With work of
/// `wsph_domain_simulate` in flight, waits for it first; the worker thread
/// is joined before this returns.
///
/// # Safety
/// `d` must be NULL or a pointer from `wsph_domain_create` not yet destroyed.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_destroy(d: *mut WsphDomain) {
    if d.is_null() {
        return;
    }
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // SAFETY: the pointer came from Box::into_raw in wsph_domain_create.
        drop(unsafe { Box::from_raw(d) });
    }));
}

/// Loads a heightmap: `heights[row * cols + col]`, col along +x from
/// `origin_x_m`, row along +y from `origin_y_m` (row 0 is the southern edge),
/// metres. Centres the region on the heightmap's centre; resets the time.
///
/// # Safety
/// `d` must be a live domain; `heights` must point to `cols * rows` floats.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_load_heightmap(
    d: *mut WsphDomain,
    heights: *const f32,
    cols: u32,
    rows: u32,
    cell_size_x_m: f64,
    cell_size_y_m: f64,
    origin_x_m: f64,
    origin_y_m: f64,
) -> WsphStatus {
    ffi_guard!({
        check_null!(d, heights);
        if cols == 0 || rows == 0 {
            return error::set(
                WSPH_ERR_INVALID_ARGUMENT,
                format!("cols is {cols} and rows is {rows}; both must be at least 1"),
            );
        }
        let Some(count) = (cols as usize).checked_mul(rows as usize) else {
            return error::set(
                WSPH_ERR_INVALID_ARGUMENT,
                format!("cols * rows ({cols} * {rows}) overflows"),
            );
        };
        if count > crate::terrain::MAX_GRID_POINTS {
            return error::set(
                WSPH_ERR_INVALID_ARGUMENT,
                format!(
                    "cols * rows is {count}; at most {} grid points",
                    crate::terrain::MAX_GRID_POINTS
                ),
            );
        }
        // SAFETY: the caller provides cols * rows floats at `heights`.
        let values = unsafe { std::slice::from_raw_parts(heights, count) }.to_vec();
        let terrain = try_ffi!(HeightField::new(
            values,
            cols as usize,
            rows as usize,
            cell_size_x_m,
            cell_size_y_m,
            origin_x_m,
            origin_y_m
        ));
        // SAFETY: checked non-NULL; a live domain.
        let d = unsafe { &*d };
        try_ffi!(d.inner.with_domain(|d| d.load_heightmap(terrain)));
        WSPH_OK
    })
}

/// Loads an elevation file: an SRTM tile (`.hgt`, 1201² or 3601², the
/// south-west corner from the name such as `N36W085.hgt`) or an ESRI ASCII
/// grid (`.asc`, geographic or projected, see the README). Geographic grids
/// are projected about the geodetic origin (`wsph_domain_set_geo_origin`, or
/// else the grid's centre, which then becomes the origin). Errors:
/// `WSPH_ERR_IO` when the file cannot be read, `WSPH_ERR_FORMAT` naming the
/// line, field or byte offset when its content is malformed; the domain is
/// then left as it was.
///
/// # Safety
/// `d` must be a live domain; `path` a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_load_heightmap_file(
    d: *mut WsphDomain,
    path: *const c_char,
) -> WsphStatus {
    ffi_guard!({
        check_null!(d, path);
        // SAFETY: checked non-NULL; the caller provides a C string.
        let bytes = unsafe { std::ffi::CStr::from_ptr(path) }.to_bytes();
        // Unix paths are bytes; elsewhere a path must be UTF-8.
        #[cfg(unix)]
        let path = {
            use std::os::unix::ffi::OsStrExt;
            std::path::Path::new(std::ffi::OsStr::from_bytes(bytes))
        };
        #[cfg(not(unix))]
        let path = match std::str::from_utf8(bytes) {
            Ok(s) => std::path::Path::new(s),
            Err(e) => {
                return error::set(
                    WSPH_ERR_INVALID_ARGUMENT,
                    format!("path is not UTF-8 (byte {})", e.valid_up_to()),
                )
            }
        };
        // SAFETY: checked non-NULL; a live domain.
        let d = unsafe { &*d };
        try_ffi!(d.inner.with_domain(|d| d.load_heightmap_file(path)));
        WSPH_OK
    })
}

/// Sets the geodetic origin of the local frame, WGS84 degrees (latitude
/// within ±89). A geographic grid already loaded is placed again about it,
/// which re-fills the domain at the grid's centre.
///
/// # Safety
/// `d` must be a live domain.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_set_geo_origin(
    d: *mut WsphDomain,
    lat_deg: f64,
    lon_deg: f64,
) -> WsphStatus {
    ffi_guard!({
        check_null!(d);
        // SAFETY: checked non-NULL; a live domain.
        try_ffi!(unsafe { &*d }
            .inner
            .with_domain(|d| d.set_geo_origin(lat_deg, lon_deg)));
        WSPH_OK
    })
}

/// Local coordinates of a WGS84 latitude/longitude (degrees) and altitude
/// (m): `out_xyz[0]` east and `[1]` north on the tangent plane of the
/// geodetic origin, `[2]` the altitude (comparable with terrain heights).
/// Needs an origin (set, or from a geographic grid).
///
/// # Safety
/// `d` must be a live domain; `out_xyz` must point to 3 writable doubles.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_geo_to_local(
    d: *const WsphDomain,
    lat_deg: f64,
    lon_deg: f64,
    alt_m: f64,
    out_xyz: *mut f64,
) -> WsphStatus {
    ffi_guard!({
        check_null!(d, out_xyz);
        // SAFETY: checked non-NULL; a live domain.
        let p = try_ffi!(unsafe { &*d }
            .inner
            .read()
            .geo_to_local(lat_deg, lon_deg, alt_m));
        // SAFETY: checked non-NULL; the caller provides 3 doubles.
        unsafe { std::ptr::copy_nonoverlapping([p.x, p.y, p.z].as_ptr(), out_xyz, 3) };
        WSPH_OK
    })
}

/// WGS84 latitude and longitude (degrees) of local (x, y): the inverse of
/// `wsph_domain_geo_to_local`. Needs a geodetic origin.
///
/// # Safety
/// `d` must be a live domain; `out_lat_deg` and `out_lon_deg` must point to
/// writable doubles.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_local_to_geo(
    d: *const WsphDomain,
    x: f64,
    y: f64,
    out_lat_deg: *mut f64,
    out_lon_deg: *mut f64,
) -> WsphStatus {
    ffi_guard!({
        check_null!(d, out_lat_deg, out_lon_deg);
        // SAFETY: checked non-NULL; a live domain.
        let (lat, lon) = try_ffi!(unsafe { &*d }.inner.read().local_to_geo(x, y));
        // SAFETY: checked non-NULL.
        unsafe {
            out_lat_deg.write(lat);
            out_lon_deg.write(lon);
        }
        WSPH_OK
    })
}

/// Terrain height at world (x, y), m (bilinear; the edge holds outside).
///
/// # Safety
/// `d` must be a live domain; `out_z` must point to a writable double.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_terrain_height(
    d: *const WsphDomain,
    x: f64,
    y: f64,
    out_z: *mut f64,
) -> WsphStatus {
    ffi_guard!({
        check_null!(d, out_z);
        // SAFETY: checked non-NULL; a live domain.
        let z = try_ffi!(unsafe { &*d }.inner.read().terrain_height(x, y));
        // SAFETY: checked non-NULL.
        unsafe { out_z.write(z) };
        WSPH_OK
    })
}

/// Sets the global wind, m/s ENU, pointing where the air goes.
///
/// # Safety
/// `d` must be a live domain; `wind_mps` must point to 3 floats.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_set_global_wind(
    d: *mut WsphDomain,
    wind_mps: *const f32,
) -> WsphStatus {
    ffi_guard!({
        check_null!(d, wind_mps);
        // SAFETY: the caller provides 3 floats.
        let w = unsafe { std::slice::from_raw_parts(wind_mps, 3) };
        // SAFETY: checked non-NULL; a live domain.
        try_ffi!(unsafe { &*d }
            .inner
            .set_global_wind(Vec3::new(w[0], w[1], w[2]))
            .map_err(|e| rename(e, "wind[", "wind_mps[")));
        WSPH_OK
    })
}

/// Moves the simulated region so that it is centred on world (x, y), m.
/// A move shorter than half `particle_spacing_m` along both axes (a frame's
/// flight) takes effect with the next substep, so that following an aircraft
/// every frame costs no more than standing still; until then samples come
/// from the region where it was. A longer move takes effect at once.
///
/// # Safety
/// `d` must be a live domain.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_set_center(d: *mut WsphDomain, x: f64, y: f64) -> WsphStatus {
    ffi_guard!({
        check_null!(d);
        // SAFETY: checked non-NULL; a live domain.
        try_ffi!(unsafe { &*d }.inner.set_center(x, y));
        WSPH_OK
    })
}

/// Advances `dt_s` seconds on the caller's thread, substepping as
/// stability needs: `wsph_domain_simulate` and a blocking
/// `wsph_domain_fetch_results` in one call, to the bit. With work of
/// `wsph_domain_simulate` in flight it first waits for it and publishes it,
/// and returns that work's error if it failed (then nothing more is stepped).
///
/// # Safety
/// `d` must be a live domain.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_step(d: *mut WsphDomain, dt_s: f64) -> WsphStatus {
    ffi_guard!({
        check_null!(d);
        // SAFETY: checked non-NULL; a live domain.
        try_ffi!(unsafe { &*d }.inner.step(dt_s));
        WSPH_OK
    })
}

/// Starts advancing `dt_s` seconds on the library's worker thread and
/// returns at once (background stepping, after PhysX's
/// simulate/fetchResults). The substeps, the carried remainder and
/// `max_substeps` are `wsph_domain_step`'s. Until
/// `wsph_domain_fetch_results` publishes the work, every function taking a
/// `const WsphDomain *` reads the state as it was when `simulate` was
/// called, whole and consistent, from any thread, `fetch_results` included
/// on another. The worker's substeps run on the domain's `threads` threads;
/// the worker's own thread only waits for them. It starts with the first
/// `simulate` and is joined by `wsph_domain_destroy`.
///
/// While the work is in flight:
/// - `simulate` fails with `WSPH_ERR_BUSY` (nothing is recorded: add its
///   `dt_s` to the next call);
/// - `set_global_wind` and `set_center` check their arguments, are recorded
///   and take effect at the next `simulate` (the wind first, then the
///   centre); idle, they take effect at once;
/// - `step`, `load_heightmap*`, `set_geo_origin` and `destroy` wait for the
///   work (a load or `set_geo_origin` drops its status, `step` returns it
///   if it failed).
///
/// Errors here: `WSPH_ERR_BUSY`; `dt_s` not finite or outside
/// (0, 3600] s; `WSPH_ERR_NO_TERRAIN`. The work's own errors (`BUDGET`,
/// `UNSTABLE`) come from `fetch_results`.
///
/// A frame's `simulate` copies nothing on the caller's thread: the worker
/// publishes its state after its substeps. Only after a change made while
/// idle that samples see (a load, `step`, `set_global_wind`, a
/// `set_center` of half a spacing or more) does `simulate` copy the
/// particles' state (about 40 bytes per particle) on the caller's thread.
///
/// # Safety
/// `d` must be a live domain.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_simulate(d: *mut WsphDomain, dt_s: f64) -> WsphStatus {
    ffi_guard!({
        check_null!(d);
        // SAFETY: checked non-NULL; a live domain.
        try_ffi!(unsafe { &*d }.inner.simulate(dt_s));
        WSPH_OK
    })
}

/// Publishes the work of `wsph_domain_simulate` once it has finished: with
/// `block` nonzero waits for it; with `block` 0 returns at once. `*done`
/// gets 1 when finished work was published (samples now read it), 0 when
/// there was none (nothing in flight, or still running with `block` 0).
/// Returns the work's status: `WSPH_ERR_BUDGET` or `WSPH_ERR_UNSTABLE` as
/// `wsph_domain_step` reports them, with their message (the state is
/// published all the same, and `*done` is 1).
///
/// # Safety
/// `d` must be a live domain; `done` must point to a writable int.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_fetch_results(
    d: *mut WsphDomain,
    block: c_int,
    done: *mut c_int,
) -> WsphStatus {
    ffi_guard!({
        check_null!(d, done);
        // SAFETY: checked non-NULL; a live domain.
        let (published, result) = match unsafe { &*d }.inner.fetch_results(block != 0) {
            Ok(p) => (p, Ok(())),
            Err(e) => (true, Err(e)),
        };
        // SAFETY: checked non-NULL.
        unsafe { done.write(c_int::from(published)) };
        try_ffi!(result);
        WSPH_OK
    })
}

fn to_c(s: &Sample) -> WsphSample {
    WsphSample {
        wind_mps: s.wind.to_array(),
        density_kgm3: s.density,
        turbulence_mps: s.turbulence,
        gradient: s.gradient,
        source: match s.source {
            Source::Sph => WSPH_SOURCE_SPH,
            Source::Inflow => WSPH_SOURCE_INFLOW,
            Source::Global => WSPH_SOURCE_GLOBAL,
            Source::BelowGround => WSPH_SOURCE_BELOW_GROUND,
        },
    }
}

/// The air at world `position` (x, y, z), m.
///
/// # Safety
/// `d` must be a live domain; `position` must point to 3 doubles; `out` to a
/// writable `WsphSample`.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_sample_wind(
    d: *const WsphDomain,
    position: *const f64,
    out: *mut WsphSample,
) -> WsphStatus {
    ffi_guard!({
        check_null!(d, position, out);
        // SAFETY: the caller provides 3 doubles.
        let p = unsafe { std::slice::from_raw_parts(position, 3) };
        // SAFETY: checked non-NULL; a live domain.
        let s = try_ffi!(unsafe { &*d }
            .inner
            .read()
            .sample(DVec3::new(p[0], p[1], p[2])));
        // SAFETY: checked non-NULL.
        unsafe { out.write(to_c(&s)) };
        WSPH_OK
    })
}

/// The air at `count` points (`positions`: x, y, z per point); `out` gets
/// `count` samples. Nothing is written unless every point is valid.
///
/// # Safety
/// `positions` must point to 3·count doubles and `out` to `count` writable
/// samples; `d` must be a live domain.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_sample_wind_batch(
    d: *const WsphDomain,
    positions: *const f64,
    count: usize,
    out: *mut WsphSample,
) -> WsphStatus {
    // SAFETY: the caller's guarantees, passed on.
    unsafe { wsph_domain_sample_wind_batch_fields(d, positions, count, WSPH_FIELDS_ALL, out) }
}

// The C masks are the Rust ones (the library checks the bits there).
const _: () = assert!(
    WSPH_FIELD_GRADIENT == Fields::GRADIENT.0
        && WSPH_FIELD_TURBULENCE == Fields::TURBULENCE.0
        && WSPH_FIELDS_ALL == Fields::ALL.0
);

/// `wsph_domain_sample_wind_batch` computing only `fields` (WSPH_FIELD_*,
/// or-ed) besides the wind, density and source, which every sample has; the
/// fields not asked for are written as 0. A caller that reads the wind
/// alone passes 0 and pays only for it. What is computed equals, to the bit,
/// what `wsph_domain_sample_wind_batch` gives. A bit this library does not
/// know is `WSPH_ERR_INVALID_ARGUMENT`.
///
/// # Safety
/// As `wsph_domain_sample_wind_batch`.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_sample_wind_batch_fields(
    d: *const WsphDomain,
    positions: *const f64,
    count: usize,
    fields: u32,
    out: *mut WsphSample,
) -> WsphStatus {
    ffi_guard!({
        check_null!(d, positions, out);
        if count > MAX_BATCH {
            return error::set(
                WSPH_ERR_INVALID_ARGUMENT,
                format!("count is {count}; at most {MAX_BATCH}"),
            );
        }
        // SAFETY: the caller provides 3·count doubles (count ≤ MAX_BATCH, no overflow).
        let p = unsafe { std::slice::from_raw_parts(positions, 3 * count) };
        // SAFETY: checked non-NULL; a live domain.
        let d = unsafe { &*d };
        let points: Vec<DVec3> = p
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect();
        let samples = try_ffi!(d.inner.read().sample_batch_fields(&points, Fields(fields)));
        // SAFETY: the caller provides `count` writable samples.
        let o = unsafe { std::slice::from_raw_parts_mut(out, count) };
        for (o, s) in o.iter_mut().zip(&samples) {
            *o = to_c(s);
        }
        WSPH_OK
    })
}

/// Force and moment of the air on `count` probes of an aircraft moving at
/// `aircraft_velocity_mps`, about `reference_point`.
///
/// # Safety
/// `probes` must point to `count` probes; `aircraft_velocity_mps` to 3
/// floats; `reference_point` to 3 doubles; `out` to a writable `WsphForce`.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_sample_force(
    d: *const WsphDomain,
    probes: *const WsphProbe,
    count: usize,
    aircraft_velocity_mps: *const f32,
    reference_point: *const f64,
    out: *mut WsphForce,
) -> WsphStatus {
    ffi_guard!({
        check_null!(d, probes, aircraft_velocity_mps, reference_point, out);
        if count > MAX_BATCH {
            return error::set(
                WSPH_ERR_INVALID_ARGUMENT,
                format!("count is {count}; at most {MAX_BATCH}"),
            );
        }
        // SAFETY: the caller provides `count` probes, 3 floats and 3 doubles.
        let (probes, v, r) = unsafe {
            (
                std::slice::from_raw_parts(probes, count),
                std::slice::from_raw_parts(aircraft_velocity_mps, 3),
                std::slice::from_raw_parts(reference_point, 3),
            )
        };
        let probes: Vec<Probe> = probes
            .iter()
            .map(|p| Probe {
                position: DVec3::from_array(p.position),
                area_m2: p.area_m2,
                drag_coefficient: p.drag_coefficient,
            })
            .collect();
        // SAFETY: checked non-NULL; a live domain.
        let f = try_ffi!(unsafe { &*d }
            .inner
            .read()
            .force(
                &probes,
                Vec3::new(v[0], v[1], v[2]),
                DVec3::new(r[0], r[1], r[2])
            )
            .map_err(|e| rename(
                rename(e, "velocity[", "aircraft_velocity_mps["),
                "reference[",
                "reference_point["
            )));
        // SAFETY: checked non-NULL.
        unsafe {
            out.write(WsphForce {
                force_n: f.force.to_array(),
                moment_nm: f.moment.to_array(),
                mean_wind_mps: f.mean_wind.to_array(),
            })
        };
        WSPH_OK
    })
}

/// Counters and extremes of the domain.
///
/// # Safety
/// `d` must be a live domain; `out` must point to a writable `WsphStats`.
#[no_mangle]
pub unsafe extern "C" fn wsph_domain_stats(
    d: *const WsphDomain,
    out: *mut WsphStats,
) -> WsphStatus {
    ffi_guard!({
        check_null!(d, out);
        // SAFETY: checked non-NULL; a live domain.
        let s: Stats = unsafe { &*d }.inner.read().stats();
        // SAFETY: checked non-NULL.
        unsafe {
            out.write(WsphStats {
                sph_particles: s.sph_particles,
                inflow_particles: s.inflow_particles + s.lid_particles,
                ghost_particles: s.ghost_particles,
                total_mass_kg: s.total_mass_kg,
                sim_time_s: s.sim_time_s,
                substeps_last: s.substeps_last,
                substeps_total: s.substeps_total,
                density_min: s.density_min,
                density_mean: s.density_mean,
                density_max: s.density_max,
                max_speed_mps: s.max_speed_mps,
            })
        };
        WSPH_OK
    })
}
