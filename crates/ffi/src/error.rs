//! Status codes, the thread-local last error, the panic guard and the
//! check of a struct's `size` field: what every entry point shares.

use dualctl_study::ConfigError;
use std::cell::RefCell;
use std::ffi::c_char;
use std::fmt::{self, Write as _};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The result of every fallible call.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum dualctl_status {
    /// Success.
    DUALCTL_OK = 0,
    /// A required pointer was NULL.
    DUALCTL_ERR_NULL = 1,
    /// A struct's `size` field is neither `sizeof` of this version's struct
    /// nor the size of an older version's (`DUALCTL_CONFIG_SIZE_V1`).
    DUALCTL_ERR_SIZE = 2,
    /// A setting of `dualctl_config` was rejected (the message names the
    /// scenario key, the value and the allowed range).
    DUALCTL_ERR_CONFIG = 3,
    /// An argument of a call was rejected (a wrong length, a non-finite
    /// estimate).
    DUALCTL_ERR_ARGUMENT = 4,
    /// The controller has no MLP estimate (NTNA, PTNA and the baselines
    /// `pi`, `ce-rls`).
    DUALCTL_ERR_NOT_ADAPTIVE = 5,
    /// An internal error (a bug; please report it). The handle it happened
    /// on is unusable from then on: free it.
    DUALCTL_ERR_INTERNAL = 6,
}

use dualctl_status::*;

const ERROR_CAPACITY: usize = 1024;

/// This thread's last error message (fixed capacity: setting it allocates
/// nothing, so `step` may fail on a real-time thread).
struct LastError {
    buf: [u8; ERROR_CAPACITY],
    len: usize,
}

impl fmt::Write for LastError {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = ERROR_CAPACITY - self.len;
        let mut n = s.len().min(room);
        while !s.is_char_boundary(n) {
            n -= 1;
        }
        self.buf[self.len..self.len + n].copy_from_slice(&s.as_bytes()[..n]);
        self.len += n;
        Ok(())
    }
}

thread_local! {
    static LAST_ERROR: RefCell<LastError> = const {
        RefCell::new(LastError { buf: [0; ERROR_CAPACITY], len: 0 })
    };
}

/// Records `args` as this thread's last error and returns `status`.
pub(crate) fn fail(status: dualctl_status, args: fmt::Arguments<'_>) -> dualctl_status {
    let _ = LAST_ERROR.try_with(|e| {
        if let Ok(mut e) = e.try_borrow_mut() {
            e.len = 0;
            let _ = e.write_fmt(args);
        }
    });
    status
}

pub(crate) fn config_failed(e: &ConfigError) -> dualctl_status {
    fail(DUALCTL_ERR_CONFIG, format_args!("{e}"))
}

/// Runs `f`; a panic becomes `DUALCTL_ERR_INTERNAL` with its message.
pub(crate) fn guarded(what: &str, f: impl FnOnce() -> dualctl_status) -> dualctl_status {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(s) => s,
        Err(p) => {
            let msg = p
                .downcast_ref::<&str>()
                .copied()
                .or_else(|| p.downcast_ref::<String>().map(String::as_str))
                .unwrap_or("unknown");
            fail(
                DUALCTL_ERR_INTERNAL,
                format_args!("{what}: internal error in dualctl (please report): {msg}"),
            )
        }
    }
}

/// A struct carrying `size` as its first field (implemented beside each
/// struct, so that this module imports none of them).
pub(crate) trait SizedStruct: Sized {
    const NAME: &'static str;
    /// The `size` values accepted, the oldest first and this version's
    /// `sizeof` last: an older caller's struct is a prefix of this one
    /// (fields are only ever appended), the missing fields take their
    /// defaults. Only this version's size unless a struct says otherwise.
    const SIZES: &'static [usize] = &[std::mem::size_of::<Self>()];
}

/// Checks `p` (non-NULL, `size` field one of `T::SIZES`), reading only its
/// first field; returns that size.
///
/// # Safety
/// `p` is NULL or points to at least a `size_t` that is readable, and, if
/// that field is one of `T::SIZES`, to that many readable bytes.
pub(crate) unsafe fn checked<T: SizedStruct>(
    p: *const T,
    arg: &str,
    call: &str,
) -> Result<usize, dualctl_status> {
    if p.is_null() {
        return Err(fail(
            DUALCTL_ERR_NULL,
            format_args!("{call}: {arg} is NULL"),
        ));
    }
    // SAFETY: every checked struct is #[repr(C)] with `size: usize` first,
    // so the first field is at offset 0; the caller guarantees it is
    // readable. `read_unaligned` does not assume the C side aligned it.
    let size = unsafe { p.cast::<usize>().read_unaligned() };
    let want = std::mem::size_of::<T>();
    if !T::SIZES.contains(&size) {
        let older = &T::SIZES[..T::SIZES.len() - 1];
        return Err(if older.is_empty() {
            fail(
                DUALCTL_ERR_SIZE,
                format_args!(
                    "{call}: {arg}->size = {size}: must be sizeof({}) = {want} (set it to sizeof of the struct of the header you compiled against)",
                    T::NAME
                ),
            )
        } else {
            fail(
                DUALCTL_ERR_SIZE,
                format_args!(
                    "{call}: {arg}->size = {size}: must be sizeof({}) = {want} or an older header's size {older:?} (set it to sizeof of the struct of the header you compiled against)",
                    T::NAME
                ),
            )
        });
    }
    Ok(size)
}

/// `*p` read as a struct of `size` bytes (a size [`checked`] accepted):
/// its first `size` bytes over `defaults`, so that the fields an older
/// caller's struct lacks keep their defaults. `size` is set to this
/// version's.
///
/// # Safety
/// `p` is non-NULL and points to `size` readable bytes, `size <=
/// sizeof(T)`, and `T` is plain data (any bytes are a valid `T`).
pub(crate) unsafe fn read_prefix<T: SizedStruct + Copy>(
    p: *const T,
    size: usize,
    defaults: T,
) -> T {
    debug_assert!(size <= std::mem::size_of::<T>());
    let mut v = defaults;
    // SAFETY: `size` readable bytes at `p` (the caller's contract), `size`
    // writable bytes in `v` (size <= sizeof(T)); distinct objects.
    unsafe {
        std::ptr::copy_nonoverlapping(p.cast::<u8>(), (&raw mut v).cast::<u8>(), size);
    }
    // The first field is `size: usize` (see `checked`).
    // SAFETY: `v` is a whole T, its first field a usize at offset 0.
    unsafe { (&raw mut v).cast::<usize>().write(std::mem::size_of::<T>()) };
    v
}

/// Writes the first `size` bytes of `v` to `out` (a size [`checked`]
/// accepted), its `size` field `size`: an older caller's struct gets the
/// fields it has, and keeps its size.
///
/// # Safety
/// `out` is non-NULL and points to `size` writable bytes, `size <=
/// sizeof(T)`.
pub(crate) unsafe fn write_prefix<T: SizedStruct>(out: *mut T, size: usize, v: &T) {
    debug_assert!(size <= std::mem::size_of::<T>());
    // SAFETY: `size` readable bytes in `v`, `size` writable at `out` (the
    // caller's contract); the caller's struct is not `v`.
    unsafe {
        std::ptr::copy_nonoverlapping((v as *const T).cast::<u8>(), out.cast::<u8>(), size);
        out.cast::<usize>().write_unaligned(size);
    }
}

/// Copies this thread's last error message into `buf` (at most `len - 1`
/// bytes and a NUL, cut at a UTF-8 character boundary) and returns the
/// full message's length in bytes (as `snprintf`: a result `>= len` means
/// it was cut). Returns 0 and writes `""` when no call on this thread has
/// failed. `buf` may be NULL (or `len` 0) to ask for the length only.
///
/// # Safety
/// `buf` is NULL or points to `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn dualctl_last_error(buf: *mut c_char, len: usize) -> usize {
    let copy = |msg: &[u8]| {
        if buf.is_null() || len == 0 {
            return;
        }
        let mut n = msg.len().min(len - 1);
        while n > 0 && n < msg.len() && (msg[n] & 0xC0) == 0x80 {
            n -= 1;
        }
        // SAFETY: `buf` has `len` writable bytes and `n + 1 <= len`; the
        // source is our own buffer, which does not overlap the caller's.
        unsafe {
            std::ptr::copy_nonoverlapping(msg.as_ptr(), buf.cast::<u8>(), n);
            buf.add(n).write(0);
        }
    };
    LAST_ERROR
        .try_with(|e| match e.try_borrow() {
            Ok(e) => {
                copy(&e.buf[..e.len]);
                e.len
            }
            Err(_) => {
                copy(b"");
                0
            }
        })
        .unwrap_or_else(|_| {
            copy(b"");
            0
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_longer_than_the_buffer_is_cut_at_a_character() {
        let long = "ẑ".repeat(ERROR_CAPACITY);
        fail(DUALCTL_ERR_ARGUMENT, format_args!("{long}"));
        let mut buf = [0 as c_char; 8];
        // SAFETY: 8 writable bytes.
        let n = unsafe { dualctl_last_error(buf.as_mut_ptr(), buf.len()) };
        assert_eq!(n, ERROR_CAPACITY - ERROR_CAPACITY % 3);
        // SAFETY: NUL-terminated by dualctl_last_error.
        let s = unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) };
        assert_eq!(s.to_str().unwrap(), "ẑẑ");
    }
}
