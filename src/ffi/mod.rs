//! The C ABI, and nothing else: handles, status codes, the thread-local last
//! error, a panic boundary on every entry point, and the conversion and
//! validation of every argument. No physics lives here.
//!
//! The header `include/windsph.h` is generated from this module by cbindgen
//! (`cbindgen.toml`); `tests/header.rs` fails when it is stale.

#[macro_use]
mod macros;
mod api;
mod error;
mod types;

pub use api::*;
pub use types::*;

#[cfg(test)]
mod tests {
    use super::*;

    /// An entry point shaped like every other one, whose body panics.
    fn panicking_entry(what: &str) -> WsphStatus {
        ffi_guard!({
            if !what.is_empty() {
                panic!("{what}");
            }
            WSPH_OK
        })
    }

    #[test]
    fn a_panic_becomes_internal_with_its_message() {
        let hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let status = panicking_entry("index 7 out of range");
        std::panic::set_hook(hook);
        assert_eq!(status, WSPH_ERR_INTERNAL);
        let mut buf = [0 as std::ffi::c_char; 128];
        // SAFETY: a writable buffer of its length.
        let n = unsafe { wsph_last_error_message(buf.as_mut_ptr(), buf.len()) };
        // SAFETY: NUL-terminated by the call.
        let msg = unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) }.to_string_lossy();
        assert_eq!(n, msg.len());
        assert_eq!(
            msg,
            "internal error (a bug in windsph): index 7 out of range"
        );
        assert_eq!(panicking_entry(""), WSPH_OK);
    }

    fn last_message() -> String {
        let mut buf = [0 as std::ffi::c_char; 512];
        // SAFETY: a writable buffer of its length.
        unsafe { wsph_last_error_message(buf.as_mut_ptr(), buf.len()) };
        // SAFETY: NUL-terminated by the call.
        unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) }
            .to_string_lossy()
            .into_owned()
    }

    /// A non-finite value in the state: `step` returns WSPH_ERR_UNSTABLE
    /// with a message that says so, the domain starts again from the global
    /// wind (every sample finite, the SPH region at that wind, the mass
    /// and the particle counts unchanged), and the next step runs.
    #[test]
    fn a_non_finite_state_is_reported_and_the_domain_starts_again_from_the_wind() {
        let mut cfg = std::mem::MaybeUninit::<WsphConfig>::uninit();
        // SAFETY: the call writes the whole config.
        let mut cfg = unsafe {
            wsph_config_default(cfg.as_mut_ptr());
            cfg.assume_init()
        };
        cfg.particle_spacing_m = 20.0;
        cfg.half_extent_x_m = 200.0;
        cfg.half_extent_y_m = 200.0;
        cfg.height_m = 200.0;
        let mut d: *mut WsphDomain = std::ptr::null_mut();
        // SAFETY: valid pointers throughout; `d` is live until destroyed.
        unsafe {
            assert_eq!(wsph_domain_create(&cfg, &mut d), WSPH_OK);
            let flat = [0.0f32; 4];
            assert_eq!(
                wsph_domain_load_heightmap(d, flat.as_ptr(), 2, 2, 1e4, 1e4, -5e3, -5e3),
                WSPH_OK
            );
            assert_eq!(wsph_domain_set_center(d, 0.0, 0.0), WSPH_OK);
            let wind = [12.0f32, -5.0, 0.0];
            assert_eq!(wsph_domain_set_global_wind(d, wind.as_ptr()), WSPH_OK);
            assert_eq!(wsph_domain_step(d, 0.5), WSPH_OK);
            let mut before = WsphStats::default();
            assert_eq!(wsph_domain_stats(d, &mut before), WSPH_OK);

            assert!(
                (*d).inner.with_domain(|d| d.poison()),
                "no SPH particle to poison"
            );
            assert_eq!(wsph_domain_step(d, 0.5), WSPH_ERR_UNSTABLE);
            let msg = last_message();
            assert!(
                msg.contains("non-finite") && msg.contains("re-initialised from the global wind"),
                "{msg}"
            );
            let mut after = WsphStats::default();
            assert_eq!(wsph_domain_stats(d, &mut after), WSPH_OK);
            assert_eq!(after.sph_particles, before.sph_particles);
            assert_eq!(after.inflow_particles, before.inflow_particles);
            assert_eq!(after.total_mass_kg, before.total_mass_kg);
            assert!(after.max_speed_mps.is_finite() && after.density_mean.is_finite());
            let mut points = Vec::new();
            for i in 0..=20 {
                for k in 0..=12 {
                    points.extend([-250.0 + 25.0 * i as f64, 30.0, -20.0 + 20.0 * k as f64]);
                }
            }
            let mut samples = vec![WsphSample::default(); points.len() / 3];
            assert_eq!(
                wsph_domain_sample_wind_batch(
                    d,
                    points.as_ptr(),
                    samples.len(),
                    samples.as_mut_ptr()
                ),
                WSPH_OK
            );
            let mut in_region = 0;
            for (s, p) in samples.iter().zip(points.chunks(3)) {
                let mut values = s.wind_mps.iter().chain([&s.density_kgm3]);
                assert!(values.all(|v| v.is_finite()), "sample at {p:?}: {s:?}");
                if s.source == WSPH_SOURCE_SPH {
                    in_region += 1;
                    for (got, want) in s.wind_mps.iter().zip(wind) {
                        assert!((got - want).abs() < 1e-4, "sample at {p:?}: {s:?}");
                    }
                }
            }
            assert!(in_region > 50, "{in_region} samples in the SPH region");
            assert_eq!(wsph_domain_step(d, 0.5), WSPH_OK);

            // The same in the background: simulate accepts, fetch_results
            // reports it with its message and publishes the state laid anew.
            assert!(
                (*d).inner.with_domain(|d| d.poison()),
                "no SPH particle to poison"
            );
            assert_eq!(wsph_domain_simulate(d, 0.5), WSPH_OK);
            let mut done = 7;
            assert_eq!(
                wsph_domain_fetch_results(d, 1, &mut done),
                WSPH_ERR_UNSTABLE
            );
            assert_eq!(done, 1);
            let msg = last_message();
            assert!(msg.contains("re-initialised from the global wind"), "{msg}");
            let mut laid = WsphStats::default();
            assert_eq!(wsph_domain_stats(d, &mut laid), WSPH_OK);
            assert_eq!(laid.sph_particles, before.sph_particles);
            assert!(laid.max_speed_mps.is_finite() && laid.density_mean.is_finite());
            assert_eq!(wsph_domain_fetch_results(d, 1, &mut done), WSPH_OK);
            assert_eq!(done, 0);
            assert_eq!(wsph_domain_simulate(d, 0.5), WSPH_OK);
            assert_eq!(wsph_domain_fetch_results(d, 1, &mut done), WSPH_OK);
            assert_eq!(done, 1);
            wsph_domain_destroy(d);
        }
    }
}
