#!/usr/bin/env bash
# Regenerates include/dualctl.h from the ffi crate's modules (crates/ffi/src/*.rs,
# reached from lib.rs) and the core's counters struct (crates/core/src/counters.rs)
# with cbindgen (a dev-dependency of dualctl-ffi, run by its test tests/header.rs).
#   scripts/header.sh          rewrite the header if it changed
#   scripts/header.sh --check  fail if the checked-in header is stale (CI)
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in
  --check) cargo test -q -p dualctl-ffi --test header ;;
  "") DUALCTL_BLESS_HEADER=1 cargo test -q -p dualctl-ffi --test header ;;
  *) echo "usage: scripts/header.sh [--check]" >&2; exit 2 ;;
esac
