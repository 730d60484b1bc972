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
