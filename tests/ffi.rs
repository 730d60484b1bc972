//! The C ABI's contract, exercised from Rust: status codes, messages naming
//! the argument and value, NULL and struct_size checks, out-parameters written
//! only on success, snprintf semantics of the last error, and the normal path.

use std::ffi::{c_char, CStr};
use std::ptr::{null, null_mut};
use windsph::ffi::*;

fn last_error() -> String {
    let n = unsafe { wsph_last_error_message(null_mut(), 0) };
    let mut buf = vec![0 as c_char; n + 1];
    let m = unsafe { wsph_last_error_message(buf.as_mut_ptr(), buf.len()) };
    assert_eq!(m, n);
    unsafe { CStr::from_ptr(buf.as_ptr()) }
        .to_str()
        .unwrap()
        .to_string()
}

fn expect(status: WsphStatus, want: WsphStatus, words: &str) {
    let name = unsafe { CStr::from_ptr(wsph_status_name(status)) }
        .to_str()
        .unwrap();
    assert_eq!(status, want, "got {name}: {}", last_error());
    let msg = last_error();
    assert!(
        msg.contains(words),
        "message {msg:?} does not contain {words:?}"
    );
}

fn small_config() -> WsphConfig {
    let mut c = unsafe { std::mem::zeroed::<WsphConfig>() };
    unsafe { wsph_config_default(&mut c) };
    c.half_extent_x_m = 60.0;
    c.half_extent_y_m = 60.0;
    c.height_m = 100.0;
    c
}

fn domain() -> *mut WsphDomain {
    let mut d = null_mut();
    let c = small_config();
    assert_eq!(unsafe { wsph_domain_create(&c, &mut d) }, WSPH_OK);
    d
}

fn flat(d: *mut WsphDomain) {
    let h = [100.0f32; 4];
    assert_eq!(
        unsafe {
            wsph_domain_load_heightmap(d, h.as_ptr(), 2, 2, 2000.0, 2000.0, -1000.0, -1000.0)
        },
        WSPH_OK
    );
}

#[test]
fn names_and_version() {
    let name = |s| {
        unsafe { CStr::from_ptr(wsph_status_name(s)) }
            .to_str()
            .unwrap()
    };
    assert_eq!(name(WSPH_OK), "WSPH_OK");
    assert_eq!(name(WSPH_ERR_IO), "WSPH_ERR_IO");
    assert_eq!(name(WSPH_ERR_INTERNAL), "WSPH_ERR_INTERNAL");
    assert_eq!(name(9999), "WSPH_ERR_UNKNOWN");
    assert_eq!(name(u32::MAX), "WSPH_ERR_UNKNOWN");
    assert!(!unsafe { CStr::from_ptr(wsph_version()) }
        .to_bytes()
        .is_empty());
}

#[test]
fn last_error_has_snprintf_semantics() {
    let mut out = null_mut();
    unsafe { wsph_domain_create(null(), &mut out) };
    let full = "cfg is NULL";
    assert_eq!(
        unsafe { wsph_last_error_message(null_mut(), 0) },
        full.len()
    );
    let mut small = [b'x' as c_char; 4];
    assert_eq!(
        unsafe { wsph_last_error_message(small.as_mut_ptr(), small.len()) },
        full.len()
    );
    assert_eq!(
        unsafe { CStr::from_ptr(small.as_ptr()) }.to_str().unwrap(),
        "cfg"
    );
    let mut untouched = [b'x' as c_char; 2];
    assert_eq!(
        unsafe { wsph_last_error_message(untouched.as_mut_ptr(), 0) },
        full.len()
    );
    assert_eq!(untouched, [b'x' as c_char; 2], "len 0 writes nothing");
    // The message is per thread.
    std::thread::spawn(|| assert_eq!(unsafe { wsph_last_error_message(null_mut(), 0) }, 0))
        .join()
        .unwrap();
}

#[test]
fn create_checks_pointers_struct_size_and_fields() {
    let sentinel = 0x1234 as *mut WsphDomain;
    let mut out = sentinel;
    let c = small_config();
    expect(
        unsafe { wsph_domain_create(null(), &mut out) },
        WSPH_ERR_NULL_POINTER,
        "cfg is NULL",
    );
    expect(
        unsafe { wsph_domain_create(&c, null_mut()) },
        WSPH_ERR_NULL_POINTER,
        "out is NULL",
    );
    let mut bad = c;
    bad.struct_size = 12;
    expect(
        unsafe { wsph_domain_create(&bad, &mut out) },
        WSPH_ERR_STRUCT_SIZE,
        "struct_size is 12",
    );
    let mut bad = c;
    bad.wall = 77;
    expect(
        unsafe { wsph_domain_create(&bad, &mut out) },
        WSPH_ERR_INVALID_ARGUMENT,
        "wall is 77",
    );
    let mut bad = c;
    bad.solver = 9;
    expect(
        unsafe { wsph_domain_create(&bad, &mut out) },
        WSPH_ERR_INVALID_ARGUMENT,
        "solver is 9",
    );
    let mut bad = c;
    bad.max_solver_iterations = 0;
    expect(
        unsafe { wsph_domain_create(&bad, &mut out) },
        WSPH_ERR_INVALID_ARGUMENT,
        "max_solver_iterations is 0",
    );
    let mut bad = c;
    bad.max_density_error = 0.5;
    expect(
        unsafe { wsph_domain_create(&bad, &mut out) },
        WSPH_ERR_INVALID_ARGUMENT,
        "max_density_error is 0.5",
    );
    for (re, text) in [
        (0.5, "reynolds_number is 0.5"),
        (f64::NAN, "reynolds_number is NaN"),
        (2000.0, "reynolds_number is 2000"),
    ] {
        let mut bad = c;
        bad.reynolds_number = re;
        expect(
            unsafe { wsph_domain_create(&bad, &mut out) },
            WSPH_ERR_INVALID_ARGUMENT,
            text,
        );
    }
    let mut bad = c;
    bad.dimensions = 4;
    expect(
        unsafe { wsph_domain_create(&bad, &mut out) },
        WSPH_ERR_INVALID_ARGUMENT,
        "dimensions is 4",
    );
    let mut bad = c;
    bad.particle_spacing_m = f64::NAN;
    expect(
        unsafe { wsph_domain_create(&bad, &mut out) },
        WSPH_ERR_INVALID_ARGUMENT,
        "particle_spacing_m is NaN",
    );
    let mut bad = c;
    bad.height_m = f64::NEG_INFINITY;
    expect(
        unsafe { wsph_domain_create(&bad, &mut out) },
        WSPH_ERR_INVALID_ARGUMENT,
        "height_m is -inf",
    );
    let mut bad = c;
    bad.flags = 1 << 30;
    expect(
        unsafe { wsph_domain_create(&bad, &mut out) },
        WSPH_ERR_INVALID_ARGUMENT,
        "unknown bits",
    );
    let mut bad = c;
    bad.flags |= WSPH_FLAG_BOUNDARY_LAYER;
    bad.roughness_length_m = f64::NAN;
    expect(
        unsafe { wsph_domain_create(&bad, &mut out) },
        WSPH_ERR_INVALID_ARGUMENT,
        "roughness_length_m is NaN",
    );
    let mut bad = c;
    bad.flags |= WSPH_FLAG_BOUNDARY_LAYER;
    bad.wall = WSPH_WALL_NO_SLIP;
    expect(
        unsafe { wsph_domain_create(&bad, &mut out) },
        WSPH_ERR_INVALID_ARGUMENT,
        "no-slip with BOUNDARY_LAYER",
    );
    assert_eq!(out, sentinel, "out is written only on success");
    unsafe { wsph_domain_destroy(null_mut()) };
}

#[test]
fn heightmap_arguments() {
    let d = domain();
    let h = [0.0f32, 1.0, 2.0, 3.0, 4.0, f32::NAN];
    expect(
        unsafe { wsph_domain_load_heightmap(null_mut(), h.as_ptr(), 2, 2, 1.0, 1.0, 0.0, 0.0) },
        WSPH_ERR_NULL_POINTER,
        "d is NULL",
    );
    expect(
        unsafe { wsph_domain_load_heightmap(d, null(), 2, 2, 1.0, 1.0, 0.0, 0.0) },
        WSPH_ERR_NULL_POINTER,
        "heights is NULL",
    );
    expect(
        unsafe { wsph_domain_load_heightmap(d, h.as_ptr(), 0, 2, 1.0, 1.0, 0.0, 0.0) },
        WSPH_ERR_INVALID_ARGUMENT,
        "cols is 0",
    );
    // (2³²−1)² grid points: refused before any read of the caller's buffer.
    expect(
        unsafe {
            wsph_domain_load_heightmap(d, h.as_ptr(), u32::MAX, u32::MAX, 1.0, 1.0, 0.0, 0.0)
        },
        WSPH_ERR_INVALID_ARGUMENT,
        "cols * rows",
    );
    expect(
        unsafe { wsph_domain_load_heightmap(d, h.as_ptr(), 3, 2, 1.0, 1.0, 0.0, 0.0) },
        WSPH_ERR_INVALID_ARGUMENT,
        "heights[5] is NaN",
    );
    expect(
        unsafe { wsph_domain_load_heightmap(d, h.as_ptr(), 2, 2, f64::INFINITY, 1.0, 0.0, 0.0) },
        WSPH_ERR_INVALID_ARGUMENT,
        "cell_size_x_m is inf",
    );
    // Nothing was loaded by the failed calls.
    let mut z = -1.0;
    expect(
        unsafe { wsph_domain_terrain_height(d, 0.0, 0.0, &mut z) },
        WSPH_ERR_NO_TERRAIN,
        "heightmap",
    );
    assert_eq!(z, -1.0);
    unsafe { wsph_domain_destroy(d) };
}

#[test]
fn before_terrain_and_bad_values() {
    let d = domain();
    let p = [0.0f64, 0.0, 150.0];
    let mut s = WsphSample::default();
    s.source = 77;
    expect(
        unsafe { wsph_domain_step(d, 0.1) },
        WSPH_ERR_NO_TERRAIN,
        "heightmap",
    );
    expect(
        unsafe { wsph_domain_sample_wind(d, p.as_ptr(), &mut s) },
        WSPH_ERR_NO_TERRAIN,
        "heightmap",
    );
    assert_eq!(s.source, 77, "out untouched");
    flat(d);
    expect(
        unsafe { wsph_domain_step(d, f64::NAN) },
        WSPH_ERR_INVALID_ARGUMENT,
        "dt_s is NaN",
    );
    expect(
        unsafe { wsph_domain_step(d, -1.0) },
        WSPH_ERR_INVALID_ARGUMENT,
        "dt_s is -1",
    );
    let w = [1.0f32, f32::INFINITY, 0.0];
    expect(
        unsafe { wsph_domain_set_global_wind(d, w.as_ptr()) },
        WSPH_ERR_INVALID_ARGUMENT,
        "wind_mps[1] is inf",
    );
    expect(
        unsafe { wsph_domain_set_center(d, f64::NAN, 0.0) },
        WSPH_ERR_INVALID_ARGUMENT,
        "x is NaN",
    );
    let bad = [0.0f64, f64::NAN, 1.0];
    expect(
        unsafe { wsph_domain_sample_wind(d, bad.as_ptr(), &mut s) },
        WSPH_ERR_INVALID_ARGUMENT,
        "position[1] is NaN",
    );
    expect(
        unsafe { wsph_domain_sample_wind(d, p.as_ptr(), null_mut()) },
        WSPH_ERR_NULL_POINTER,
        "out is NULL",
    );
    let pts = [0.0f64, 0.0, 150.0, 0.0, f64::INFINITY, 150.0];
    let mut out = [WsphSample {
        source: 77,
        ..Default::default()
    }; 2];
    expect(
        unsafe { wsph_domain_sample_wind_batch(d, pts.as_ptr(), 2, out.as_mut_ptr()) },
        WSPH_ERR_INVALID_ARGUMENT,
        "positions[1][1] is inf",
    );
    assert!(
        out.iter().all(|s| s.source == 77),
        "nothing written on failure"
    );
    unsafe { wsph_domain_destroy(d) };
}

#[test]
fn normal_path() {
    let d = domain();
    flat(d);
    let wind = [6.0f32, -8.0, 0.0];
    assert_eq!(
        unsafe { wsph_domain_set_global_wind(d, wind.as_ptr()) },
        WSPH_OK
    );
    assert_eq!(unsafe { wsph_domain_set_center(d, 30.0, -20.0) }, WSPH_OK);
    assert_eq!(unsafe { wsph_domain_step(d, 1.0 / 30.0) }, WSPH_OK);
    let mut z = 0.0;
    assert_eq!(
        unsafe { wsph_domain_terrain_height(d, 5.0, 5.0, &mut z) },
        WSPH_OK
    );
    assert_eq!(z, 100.0);
    let mut s = WsphSample::default();
    let p = [30.0f64, -20.0, 150.0];
    assert_eq!(
        unsafe { wsph_domain_sample_wind(d, p.as_ptr(), &mut s) },
        WSPH_OK
    );
    assert_eq!(s.source, WSPH_SOURCE_SPH);
    assert!(
        (s.wind_mps[0] - 6.0).abs() < 0.2 && (s.wind_mps[1] + 8.0).abs() < 0.2,
        "{:?}",
        s.wind_mps
    );
    let pts = [
        30.0f64, -20.0, 150.0, 30.0, -20.0, 50.0, 30.0, -20.0, 1000.0,
    ];
    let mut out = [WsphSample::default(); 3];
    assert_eq!(
        unsafe { wsph_domain_sample_wind_batch(d, pts.as_ptr(), 3, out.as_mut_ptr()) },
        WSPH_OK
    );
    assert_eq!(
        [out[0].source, out[1].source, out[2].source],
        [
            WSPH_SOURCE_SPH,
            WSPH_SOURCE_BELOW_GROUND,
            WSPH_SOURCE_GLOBAL
        ]
    );
    // Quadratic drag of the air on one probe held still: ½ρ·Cd·A·|w|·w.
    let probe = WsphProbe {
        position: [30.0, -20.0, 150.0],
        area_m2: 2.0,
        drag_coefficient: 1.0,
    };
    let (v, r) = ([0.0f32; 3], [30.0f64, -20.0, 140.0]);
    let mut f = WsphForce::default();
    assert_eq!(
        unsafe { wsph_domain_sample_force(d, &probe, 1, v.as_ptr(), r.as_ptr(), &mut f) },
        WSPH_OK
    );
    let w = glam::Vec3::from_array(s.wind_mps);
    let expect_f = w * (0.5 * s.density_kgm3 * 2.0 * w.length());
    assert!(
        (glam::Vec3::from_array(f.force_n) - expect_f).length() < 1e-3 * expect_f.length(),
        "{:?} vs {expect_f}",
        f.force_n
    );
    // Lever arm 10 m up: moment = (0, 0, 10) × F.
    let expect_m = glam::Vec3::new(0.0, 0.0, 10.0).cross(expect_f);
    assert!((glam::Vec3::from_array(f.moment_nm) - expect_m).length() < 1e-3 * expect_m.length());
    let bad = WsphProbe {
        area_m2: -1.0,
        ..probe
    };
    expect(
        unsafe { wsph_domain_sample_force(d, &bad, 1, v.as_ptr(), r.as_ptr(), &mut f) },
        WSPH_ERR_INVALID_ARGUMENT,
        "probes[0].area_m2 is -1",
    );
    let mut st = WsphStats::default();
    assert_eq!(unsafe { wsph_domain_stats(d, &mut st) }, WSPH_OK);
    assert!(st.sph_particles > 0 && st.inflow_particles > 0 && st.ghost_particles > 0);
    // The fluid keeps pace within one substep (at most 1/30 s here).
    assert!(st.sim_time_s > 0.0 && st.sim_time_s <= 1.0 / 30.0 + 1e-12);
    assert!(st.substeps_total >= 1);
    unsafe { wsph_domain_destroy(d) };
}
