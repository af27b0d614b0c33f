//! Handles, status codes, error messages and the panic guard shared by every
//! entry point.

use std::cell::RefCell;
use std::ffi::{CString, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// The outcome of every call (`stewart_status` in `stewart.h`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Ok = 0,
    /// a pointer argument was NULL
    NullPointer = 1,
    /// an array argument has the wrong number of elements
    BadLength = 2,
    /// a value, an option or a name was refused
    InvalidArgument = 3,
    /// a computation failed: FK did not converge, the state diverged, the controller failed
    Failed = 4,
    /// the handle is not one of this kind, or was destroyed
    WrongHandle = 5,
    /// a bug inside the library panicked; the handle is unusable from then on
    Panic = 6,
}

/// A failed call: its status and the message `stewart_last_error` returns.
#[derive(Debug)]
pub struct Failure {
    pub status: Status,
    pub message: String,
}

impl Failure {
    pub fn new(status: Status, message: impl Into<String>) -> Self {
        Self { status, message: message.into() }
    }
    pub fn invalid(message: impl Into<String>) -> Self {
        Self::new(Status::InvalidArgument, message)
    }
    pub fn failed(message: impl Into<String>) -> Self {
        Self::new(Status::Failed, message)
    }
}

pub type Outcome<T> = Result<T, Failure>;

/// The part every handle starts with, so `stewart_last_error` can read the
/// message of any handle through a `const void *`.
#[repr(C)]
pub struct Head {
    tag: u64,
    /// a call panicked: the state behind the handle may be half updated
    poisoned: bool,
    error: CString,
}

/// A kind of handle: its tag (checked on every call, so a controller passed
/// as a plant is an error and not undefined behaviour) and its C name.
pub trait Kind {
    const TAG: u64;
    const NAME: &'static str;
}

/// Destroyed handles get this tag, so a second destroy or a late call is
/// refused while the memory has not been reused.
const DEAD: u64 = 0;

/// A handle as C sees it: an opaque pointer to this.
#[repr(C)]
pub struct Handle<T> {
    head: Head,
    inner: T,
}

thread_local! {
    /// The message of the last failure on this thread that had no handle to
    /// keep it: a failed create, a NULL or a wrong handle.
    static THREAD_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn c_string(message: &str) -> CString {
    // an interior NUL would truncate the C string: show it instead
    CString::new(message.replace('\0', "\\0")).unwrap_or_default()
}

fn set_thread_error(message: &str) {
    THREAD_ERROR.with(|e| *e.borrow_mut() = c_string(message));
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    let what = payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("a panic without a message");
    format!("internal error (a bug in stewart, please report it): {what}")
}

/// Run `f` with panics caught: a panic becomes [`Status::Panic`] with its
/// message.
fn caught<T>(f: impl FnOnce() -> Outcome<T>) -> Outcome<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(outcome) => outcome,
        Err(payload) => Err(Failure::new(Status::Panic, panic_message(payload.as_ref()))),
    }
}

/// Create a handle of kind `T` from `make` into `*out`, errors to the
/// thread's message (there is no handle to keep them).
///
/// # Safety
/// `out` is NULL or writable.
pub unsafe fn create<T: Kind>(out: *mut *mut Handle<T>, make: impl FnOnce() -> Outcome<T>) -> Status {
    let made = caught(|| {
        if out.is_null() {
            return Err(Failure::new(Status::NullPointer, format!("out (the {} * to set) is NULL", T::NAME)));
        }
        // SAFETY: out is non-NULL and the caller passes a writable pointer
        unsafe { *out = std::ptr::null_mut() };
        make()
    });
    match made {
        Ok(inner) => {
            let head = Head { tag: T::TAG, poisoned: false, error: CString::default() };
            // SAFETY: checked non-NULL above (make ran only then)
            unsafe { *out = Box::into_raw(Box::new(Handle { head, inner })) };
            Status::Ok
        }
        Err(failure) => {
            set_thread_error(&failure.message);
            failure.status
        }
    }
}

/// The handle behind `h`, or the failure of a NULL, foreign or destroyed one.
///
/// # Safety
/// `h` is NULL or points to memory that was a handle of this library.
unsafe fn live<'a, T: Kind>(h: *mut Handle<T>) -> Outcome<&'a mut Handle<T>> {
    if h.is_null() {
        return Err(Failure::new(Status::NullPointer, format!("the {} handle is NULL", T::NAME)));
    }
    // SAFETY: the caller's promise; the tag is read before anything else
    let handle = unsafe { &mut *h };
    if handle.head.tag != T::TAG {
        return Err(Failure::new(
            Status::WrongHandle,
            format!("the handle is not a live {} (another kind of handle, or destroyed)", T::NAME),
        ));
    }
    if handle.head.poisoned {
        return Err(Failure::new(Status::Panic, "an earlier call on this handle panicked; destroy it"));
    }
    Ok(handle)
}

/// Run `f` on the handle's state with panics caught; a failure's message
/// is kept in the handle (or on the thread when the handle itself is bad).
/// Allocates only on failure.
///
/// # Safety
/// `h` is NULL or a handle of this library.
pub unsafe fn with<T: Kind>(h: *mut Handle<T>, f: impl FnOnce(&mut T) -> Outcome<()>) -> Status {
    // SAFETY: passed on from the caller
    let handle = match unsafe { live(h) } {
        Ok(handle) => handle,
        Err(failure) => {
            set_thread_error(&failure.message);
            return failure.status;
        }
    };
    match caught(|| f(&mut handle.inner)) {
        Ok(()) => Status::Ok,
        Err(failure) => {
            if failure.status == Status::Panic {
                handle.head.poisoned = true;
            }
            handle.head.error = c_string(&failure.message);
            failure.status
        }
    }
}

/// Free a handle; NULL is accepted and does nothing.
///
/// # Safety
/// `h` is NULL or a handle of this library not used after this call.
pub unsafe fn destroy<T: Kind>(h: *mut Handle<T>) {
    if h.is_null() {
        return;
    }
    let _ = caught(|| {
        // SAFETY: passed on from the caller
        let handle = unsafe { live(h) };
        if let Err(failure) = handle {
            // a poisoned handle is still freed
            if failure.status != Status::Panic {
                set_thread_error(&failure.message);
                return Ok(());
            }
        }
        // SAFETY: a live handle made by `create`; marked dead before it is freed
        unsafe {
            (*h).head.tag = DEAD;
            drop(Box::from_raw(h));
        }
        Ok(())
    });
}

/// `stewart_last_error`: the message of the last failed call on `handle`
/// (any kind), or with NULL the last failure on this thread that had no
/// handle; "" when there was none. Valid until the next failing call on
/// the same handle (or thread).
///
/// # Safety
/// `handle` is NULL or a live handle of this library.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn stewart_last_error(handle: *const c_void) -> *const c_char {
    if handle.is_null() {
        return THREAD_ERROR.with(|e| e.borrow().as_ptr());
    }
    // SAFETY: every handle is a repr(C) struct that starts with a Head
    let head = unsafe { &*(handle as *const Head) };
    if !crate::TAGS.contains(&head.tag) {
        return c"the handle is not a live stewart handle".as_ptr();
    }
    head.error.as_ptr()
}

/// The `len` doubles at `ptr`, which must be `expected` long.
///
/// # Safety
/// `ptr` is NULL or points to `len` readable doubles.
pub unsafe fn input<'a>(ptr: *const f64, len: usize, expected: usize, name: &str) -> Outcome<&'a [f64]> {
    if ptr.is_null() {
        return Err(Failure::new(Status::NullPointer, format!("{name} is NULL")));
    }
    if len != expected {
        return Err(Failure::new(Status::BadLength, format!("{name} has {len} elements, expected {expected}")));
    }
    // SAFETY: the caller's promise
    Ok(unsafe { std::slice::from_raw_parts(ptr, len) })
}

/// [`input`] whose elements must all be finite.
///
/// # Safety
/// As [`input`].
pub unsafe fn finite<'a>(ptr: *const f64, len: usize, expected: usize, name: &str) -> Outcome<&'a [f64]> {
    // SAFETY: passed on
    let values = unsafe { input(ptr, len, expected, name) }?;
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(values),
        Some(i) => Err(Failure::invalid(format!("{name}[{i}] = {} must be finite", values[i]))),
    }
}

/// The `len` doubles at `ptr` to write, which must be `expected` long.
///
/// # Safety
/// `ptr` is NULL or points to `len` writable doubles.
pub unsafe fn output<'a>(ptr: *mut f64, len: usize, expected: usize, name: &str) -> Outcome<&'a mut [f64]> {
    if ptr.is_null() {
        return Err(Failure::new(Status::NullPointer, format!("{name} is NULL")));
    }
    if len != expected {
        return Err(Failure::new(Status::BadLength, format!("{name} has {len} elements, expected {expected}")));
    }
    // SAFETY: the caller's promise
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, len) })
}

/// A NUL-terminated UTF-8 string argument.
///
/// # Safety
/// `ptr` is NULL or a NUL-terminated string.
pub unsafe fn text<'a>(ptr: *const c_char, name: &str) -> Outcome<&'a str> {
    if ptr.is_null() {
        return Err(Failure::new(Status::NullPointer, format!("{name} is NULL")));
    }
    // SAFETY: the caller's promise
    let c = unsafe { std::ffi::CStr::from_ptr(ptr) };
    c.to_str().map_err(|e| Failure::invalid(format!("{name} is not UTF-8: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Probe;
    impl Kind for Probe {
        const TAG: u64 = 0x7e57;
        const NAME: &'static str = "probe";
    }

    fn last(h: *const c_void) -> String {
        // SAFETY: NULL or a live handle
        unsafe { std::ffi::CStr::from_ptr(stewart_last_error(h)) }.to_str().unwrap().to_owned()
    }

    #[test]
    fn a_panic_is_a_status_with_its_message_and_poisons_the_handle() {
        let mut h: *mut Handle<Probe> = std::ptr::null_mut();
        assert_eq!(unsafe { create(&mut h, || Ok(Probe)) }, Status::Ok);
        // SAFETY: h is live
        let status = unsafe { with(h, |_| panic!("boom")) };
        assert_eq!(status, Status::Panic);
        // the probe's tag is not in the library's list, so read the head directly
        // SAFETY: h is live
        let message = unsafe { (*h).head.error.to_str().unwrap().to_owned() };
        assert!(message.contains("boom"), "{message}");
        // SAFETY: h is live
        assert_eq!(unsafe { with(h, |_| Ok(())) }, Status::Panic);
        assert!(last(std::ptr::null()).contains("panicked"));
        // SAFETY: h is live (poisoned handles are still freed)
        unsafe { destroy(h) };
    }

    #[test]
    fn a_panic_while_creating_is_a_status_with_the_message_on_the_thread() {
        let mut h: *mut Handle<Probe> = std::ptr::null_mut();
        assert_eq!(unsafe { create::<Probe>(&mut h, || panic!("at creation")) }, Status::Panic);
        assert!(h.is_null());
        assert!(last(std::ptr::null()).contains("at creation"));
    }

    #[test]
    fn a_failure_keeps_its_message_in_the_handle() {
        let mut h: *mut Handle<Probe> = std::ptr::null_mut();
        assert_eq!(unsafe { create(&mut h, || Ok(Probe)) }, Status::Ok);
        // SAFETY: h is live
        let status = unsafe { with(h, |_| Err(Failure::invalid("dt = -1 must be > 0"))) };
        assert_eq!(status, Status::InvalidArgument);
        // SAFETY: h is live
        assert_eq!(unsafe { (*h).head.error.to_str().unwrap() }, "dt = -1 must be > 0");
        // SAFETY: h is live
        unsafe { destroy(h) };
    }
}
