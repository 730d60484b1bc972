//! Errors of the Rust API. Each carries a kind (mapped one to one onto the C
//! status codes by the FFI layer) and a message that names the argument and the
//! offending value.

use std::fmt;

/// What went wrong, in the categories of the C API's `WsphStatus`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// NaN/inf, out of range, bad or overflowing sizes.
    InvalidArgument,
    /// `step` or `sample` before any heightmap was loaded.
    NoTerrain,
    /// A file could not be opened or read.
    Io,
    /// A file's content is malformed.
    Format,
    /// `step` hit `max_substeps`: it advanced partially and the state is valid.
    Budget,
    /// A non-finite state was detected; the domain was re-initialised from
    /// the global wind, as at creation.
    Unstable,
    /// An allocation the request needs is larger than the library accepts.
    OutOfMemory,
    /// Background work is in flight: fetch its results first.
    Busy,
    /// A bug: the background work panicked.
    Internal,
}

/// An error with its kind and a message naming the argument and value.
#[derive(Clone, Debug, PartialEq)]
pub struct Error {
    pub kind: ErrorKind,
    pub message: String,
}

impl Error {
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        Error {
            kind,
            message: message.into(),
        }
    }

    pub fn invalid(message: impl Into<String>) -> Self {
        Error::new(ErrorKind::InvalidArgument, message)
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}

pub type Result<T> = std::result::Result<T, Error>;

/// Checks that `value` is finite, naming `name` in the error.
pub(crate) fn finite(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::invalid(format!(
            "{name} is {value}; it must be finite"
        )))
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(name: &str, value: f64) -> Result<f64> {
    finite(name, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(format!("{name} is {value}; it must be > 0")))
    }
}

/// The message a caught panic carries ("unknown panic" when it is not text).
pub(crate) fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string())
}
