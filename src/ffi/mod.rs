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
}
