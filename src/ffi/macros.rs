//! Small guards shared by every entry point.

/// Runs the body, turning a panic into `WSPH_ERR_INTERNAL` with its message.
macro_rules! ffi_guard {
    ($body:block) => {{
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(
            || -> $crate::ffi::WsphStatus { $body },
        )) {
            Ok(status) => status,
            Err(panic) => {
                let what = $crate::error::panic_message(&*panic);
                $crate::ffi::error::set(
                    $crate::ffi::WSPH_ERR_INTERNAL,
                    format!("internal error (a bug in windsph): {what}"),
                )
            }
        }
    }};
}

/// Returns `WSPH_ERR_NULL_POINTER` naming the argument when it is NULL.
macro_rules! check_null {
    ($($ptr:ident),+) => {
        $(
            if $ptr.is_null() {
                return $crate::ffi::error::set(
                    $crate::ffi::WSPH_ERR_NULL_POINTER,
                    concat!(stringify!($ptr), " is NULL").to_string(),
                );
            }
        )+
    };
}

/// Unwraps a `windsph::Result`, or records its error and returns its status.
macro_rules! try_ffi {
    ($e:expr) => {
        match $e {
            Ok(v) => v,
            Err(err) => return $crate::ffi::error::from_error(&err),
        }
    };
}
