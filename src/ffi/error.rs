//! The last error message of the calling thread.

use super::*;
use crate::error::{Error, ErrorKind};
use std::cell::RefCell;

thread_local! {
    static LAST: RefCell<String> = const { RefCell::new(String::new()) };
}

/// Records `message` as the calling thread's last error and returns `status`.
pub(crate) fn set(status: WsphStatus, message: String) -> WsphStatus {
    LAST.with(|l| *l.borrow_mut() = message);
    status
}

pub(crate) fn status_of(kind: ErrorKind) -> WsphStatus {
    match kind {
        ErrorKind::InvalidArgument => WSPH_ERR_INVALID_ARGUMENT,
        ErrorKind::NoTerrain => WSPH_ERR_NO_TERRAIN,
        ErrorKind::Io => WSPH_ERR_IO,
        ErrorKind::Format => WSPH_ERR_FORMAT,
        ErrorKind::Budget => WSPH_ERR_BUDGET,
        ErrorKind::Unstable => WSPH_ERR_UNSTABLE,
        ErrorKind::OutOfMemory => WSPH_ERR_OUT_OF_MEMORY,
        ErrorKind::Busy => WSPH_ERR_BUSY,
        ErrorKind::Internal => WSPH_ERR_INTERNAL,
    }
}

pub(crate) fn from_error(e: &Error) -> WsphStatus {
    set(status_of(e.kind), e.message.clone())
}

/// Copies the last message into `buf` with snprintf semantics.
pub(crate) fn copy_last(buf: *mut std::ffi::c_char, len: usize) -> usize {
    LAST.with(|l| {
        let msg = l.borrow();
        let bytes = msg.as_bytes();
        if !buf.is_null() && len > 0 {
            let n = bytes.len().min(len - 1);
            // SAFETY: the caller provides `len` writable bytes at `buf`.
            let out = unsafe { std::slice::from_raw_parts_mut(buf as *mut u8, len) };
            out[..n].copy_from_slice(&bytes[..n]);
            out[n] = 0;
        }
        bytes.len()
    })
}
