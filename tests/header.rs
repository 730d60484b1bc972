//! The committed C header is what cbindgen makes of src/ffi now, and its
//! version macros agree with Cargo.toml and `wsph_version()`.

use std::path::Path;

#[test]
fn committed_header_is_current() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(root.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        // Only the C boundary: the library's other constants stay out.
        .with_src(root.join("src/ffi/mod.rs"))
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header")
        .write(&mut generated);
    let path = root.join("include/windsph.h");
    if std::env::var_os("WSPH_UPDATE_HEADER").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "include/windsph.h is stale; update it with: WSPH_UPDATE_HEADER=1 cargo test --test header"
    );
}

#[test]
fn version_macros_agree_with_the_package() {
    let header =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("include/windsph.h"))
            .unwrap();
    for (name, value) in [
        ("WSPH_VERSION_MAJOR", env!("CARGO_PKG_VERSION_MAJOR")),
        ("WSPH_VERSION_MINOR", env!("CARGO_PKG_VERSION_MINOR")),
        ("WSPH_VERSION_PATCH", env!("CARGO_PKG_VERSION_PATCH")),
    ] {
        assert!(
            header.contains(&format!("#define {name} {value}\n")),
            "{name} is not {value} in the header"
        );
    }
    let v = unsafe { std::ffi::CStr::from_ptr(windsph::ffi::wsph_version()) };
    assert_eq!(v.to_str().unwrap(), env!("CARGO_PKG_VERSION"));
    assert_eq!(
        windsph::ffi::WSPH_VERSION_MAJOR.to_string(),
        env!("CARGO_PKG_VERSION_MAJOR")
    );
    assert_eq!(
        windsph::ffi::WSPH_VERSION_MINOR.to_string(),
        env!("CARGO_PKG_VERSION_MINOR")
    );
    assert_eq!(
        windsph::ffi::WSPH_VERSION_PATCH.to_string(),
        env!("CARGO_PKG_VERSION_PATCH")
    );
}
