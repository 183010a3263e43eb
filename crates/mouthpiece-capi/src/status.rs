//! Status codes, the per-thread last error, and the guard that keeps panics and errors from
//! crossing the C boundary.

use std::cell::RefCell;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The outcome of a call.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MpStatus {
    /// Success.
    Ok = 0,
    /// A NULL pointer, a string that is not UTF-8, or a value out of range.
    InvalidArgument = 1,
    /// The model file cannot be read or is not a model.
    Model = 2,
    /// The audio cannot be decoded or is unusable (the message names the file).
    Audio = 3,
    /// The engine cannot run with these settings (an unsupported frame rate or sample rate).
    Engine = 4,
    /// A cue file could not be written.
    Cues = 5,
    /// A bug inside the library; the message says where. The object involved should be
    /// destroyed.
    Panic = 6,
    /// Transcript mode's script cannot be used: it is not UTF-8 text.
    Script = 7,
}

/// A failed call: its status and message.
pub(crate) struct Failure {
    pub status: MpStatus,
    pub message: String,
}

impl Failure {
    pub fn new(status: MpStatus, message: impl std::fmt::Display) -> Failure {
        Failure {
            status,
            message: message.to_string(),
        }
    }
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

/// Why the last failed call on this thread failed ("" if none has), in English naming the file
/// or argument. The string stays valid until the next failing call on this thread.
#[no_mangle]
pub extern "C" fn mp_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

fn set_last_error(message: &str) {
    let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = text);
}

/// Runs `body`, turning an error or a panic into a status and the last error.
pub(crate) fn guard(body: impl FnOnce() -> Result<(), Failure>) -> MpStatus {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => MpStatus::Ok,
        Ok(Err(failure)) => {
            set_last_error(&failure.message);
            failure.status
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            set_last_error(&format!("internal error in libmouthpiece: {what}"));
            MpStatus::Panic
        }
    }
}

/// Runs `body` for a call that cannot fail but must not unwind into C; returns `fallback` if
/// it panics.
pub(crate) fn infallible<T>(fallback: T, body: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(body)).unwrap_or(fallback)
}

/// A required pointer argument, or an invalid-argument failure naming it.
pub(crate) fn non_null<'a, T>(pointer: *const T, name: &str) -> Result<&'a T, Failure> {
    // SAFETY: the caller passes NULL or a pointer this library handed out and not yet freed.
    unsafe { pointer.as_ref() }
        .ok_or_else(|| Failure::new(MpStatus::InvalidArgument, format!("{name} is NULL")))
}

/// A required mutable pointer argument.
pub(crate) fn non_null_mut<'a, T>(pointer: *mut T, name: &str) -> Result<&'a mut T, Failure> {
    // SAFETY: as for `non_null`; the caller does not use the object from another thread meanwhile.
    unsafe { pointer.as_mut() }
        .ok_or_else(|| Failure::new(MpStatus::InvalidArgument, format!("{name} is NULL")))
}

/// A NUL-terminated UTF-8 string argument.
pub(crate) fn utf8<'a>(text: *const c_char, name: &str) -> Result<&'a str, Failure> {
    if text.is_null() {
        return Err(Failure::new(
            MpStatus::InvalidArgument,
            format!("{name} is NULL"),
        ));
    }
    // SAFETY: the caller passes a NUL-terminated string.
    unsafe { CStr::from_ptr(text) }.to_str().map_err(|_| {
        Failure::new(
            MpStatus::InvalidArgument,
            format!("{name} is not UTF-8 text"),
        )
    })
}

/// Stores `value` behind the output pointer `out`.
pub(crate) fn write_out<T>(out: *mut T, name: &str, value: T) -> Result<(), Failure> {
    if out.is_null() {
        return Err(Failure::new(
            MpStatus::InvalidArgument,
            format!("{name} is NULL"),
        ));
    }
    // SAFETY: `out` points to writable memory for a `T`; it may be uninitialised, so nothing
    // is dropped.
    unsafe { out.write(value) };
    Ok(())
}
