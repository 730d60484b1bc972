//! Gives the shared library the SONAME libwindsph.so.<major> on Linux, so that
//! programs link against the ABI version rather than the file.

fn main() {
    let major = std::env::var("CARGO_PKG_VERSION_MAJOR").unwrap_or_else(|_| "0".into());
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libwindsph.so.{major}");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
