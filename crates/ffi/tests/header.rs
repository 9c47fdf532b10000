//! `include/dualctl.h` is what cbindgen generates from the crate's modules
//! (`src/*.rs`, reached from `src/lib.rs`) and the core's counters struct
//! (`crates/core/src/counters.rs`) with `cbindgen.toml`: the header is
//! stable and generated. With `DUALCTL_BLESS_HEADER=1` (what
//! `scripts/header.sh` sets) the test rewrites the header instead of
//! failing.

use std::path::Path;

#[test]
fn the_checked_in_header_is_the_generated_one() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/lib.rs"))
        .with_src(dir.join("../core/src/counters.rs"))
        .generate()
        .expect("cbindgen generates the header");
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let header = dir.join("../../include/dualctl.h");
    let current = std::fs::read(&header).unwrap_or_default();
    if std::env::var_os("DUALCTL_BLESS_HEADER").is_some_and(|v| v == "1") {
        if current != generated {
            let tmp = header.with_extension("h.tmp");
            std::fs::write(&tmp, &generated).expect("write the header");
            std::fs::rename(&tmp, &header).expect("rename the header");
            eprintln!("include/dualctl.h regenerated");
        }
        return;
    }
    assert!(
        current == generated,
        "include/dualctl.h differs from what cbindgen generates from crates/ffi/src and crates/core/src/counters.rs: run scripts/header.sh"
    );
}
