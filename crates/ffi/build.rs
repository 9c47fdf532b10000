//! Gives the shared library its SONAME, `libdualctl_ffi.so.N` with N the C
//! ABI version (`DUALCTL_ABI_VERSION`, src/version.rs), on ELF targets: a
//! program linked against it records that name, so an incompatible ABI is a
//! different file (crates/ffi/README.md, "Shared library").

fn main() {
    println!("cargo:rerun-if-changed=src/version.rs");
    let version = std::fs::read_to_string("src/version.rs").expect("src/version.rs");
    let abi = version
        .lines()
        .find_map(|l| {
            l.trim()
                .strip_prefix("pub const DUALCTL_ABI_VERSION: u32 = ")
        })
        .and_then(|v| v.strip_suffix(';'))
        .and_then(|v| v.parse::<u32>().ok())
        .expect("src/version.rs: pub const DUALCTL_ABI_VERSION: u32 = N;");
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let elf = matches!(
        os.as_str(),
        "linux"
            | "android"
            | "freebsd"
            | "netbsd"
            | "openbsd"
            | "dragonfly"
            | "illumos"
            | "solaris"
    );
    if elf {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libdualctl_ffi.so.{abi}");
    }
}
