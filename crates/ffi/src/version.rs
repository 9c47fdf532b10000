//! The versions of the library and of its C ABI.

use std::ffi::c_char;

/// The version of this C ABI: changes whenever a struct, a function or a
/// value of the header changes incompatibly.
pub const DUALCTL_ABI_VERSION: u32 = 2;

/// The library's version, `"MAJOR.MINOR.PATCH"` (a static string; never
/// free it).
#[no_mangle]
pub extern "C" fn dualctl_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

/// The C ABI version of the library loaded at run time: the header's
/// `DUALCTL_ABI_VERSION` and the N of the shared library's SONAME
/// `libdualctl_ffi.so.N` it was built with. A program can compare it with
/// the `DUALCTL_ABI_VERSION` it was compiled against (equal: every struct
/// and function of its header is this library's).
#[no_mangle]
pub extern "C" fn dualctl_abi_version() -> u32 {
    DUALCTL_ABI_VERSION
}
