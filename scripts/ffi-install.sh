#!/usr/bin/env bash
# Installs the C ABI of dualctl into PREFIX (after `cargo build --release -p
# dualctl-ffi`): PREFIX/include/dualctl.h and dualctl.hpp, PREFIX/lib/
# libdualctl_ffi.a, the shared library under its SONAME
# libdualctl_ffi.so.N (N = DUALCTL_ABI_VERSION of the header, the name a
# program linked against it looks for at run time) with the link-time name
# libdualctl_ffi.so -> libdualctl_ffi.so.N beside it, PREFIX/lib/pkgconfig/
# dualctl.pc and PREFIX/lib/cmake/dualctl/ (find_package(dualctl)). Each file
# is written to a temporary name and renamed when complete. A program linked
# against the shared library finds it at run time through an rpath
# (-Wl,-rpath,PREFIX/lib), LD_LIBRARY_PATH=PREFIX/lib, or, for a system
# prefix such as /usr/local, `ldconfig` (crates/ffi/README.md).
#   scripts/ffi-install.sh PREFIX [LIBDIR]   (LIBDIR default target/release)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
if [ $# -lt 1 ] || [ $# -gt 2 ]; then
  echo "usage: scripts/ffi-install.sh PREFIX [LIBDIR]" >&2
  exit 2
fi
prefix="$(mkdir -p "$1" && cd "$1" && pwd)"
libdir="${2:-$root/target/release}"
for f in "$libdir/libdualctl_ffi.a" "$libdir/libdualctl_ffi.so"; do
  if [ ! -f "$f" ]; then
    echo "ffi-install: no $f: run cargo build --release -p dualctl-ffi first" >&2
    exit 2
  fi
done
version="$(sed -n 's/^version = "\(.*\)"/\1/p' "$root/Cargo.toml" | head -1)"
abi="$(sed -n 's/^#define DUALCTL_ABI_VERSION \([0-9][0-9]*\)$/\1/p' "$root/include/dualctl.h")"
[ -n "$abi" ] || { echo "ffi-install: no DUALCTL_ABI_VERSION in include/dualctl.h" >&2; exit 2; }
soname="libdualctl_ffi.so.$abi"
put() { # put SRC DEST: copy via a temporary name
  mkdir -p "$(dirname "$2")"
  cp "$1" "$2.tmp.$$" && mv -f "$2.tmp.$$" "$2"
}
put "$root/include/dualctl.h" "$prefix/include/dualctl.h"
put "$root/include/dualctl.hpp" "$prefix/include/dualctl.hpp"
put "$libdir/libdualctl_ffi.a" "$prefix/lib/libdualctl_ffi.a"
put "$libdir/libdualctl_ffi.so" "$prefix/lib/$soname"
ln -sfn "$soname" "$prefix/lib/libdualctl_ffi.so.tmp.$$" && mv -fT "$prefix/lib/libdualctl_ffi.so.tmp.$$" "$prefix/lib/libdualctl_ffi.so"
put "$root/cmake/dualctlConfig.cmake" "$prefix/lib/cmake/dualctl/dualctlConfig.cmake"
put "$root/cmake/dualctlConfigVersion.cmake" "$prefix/lib/cmake/dualctl/dualctlConfigVersion.cmake"
mkdir -p "$prefix/lib/pkgconfig"
sed -e "s|@PREFIX@|$prefix|" -e "s|@VERSION@|$version|" "$root/cmake/dualctl.pc.in" \
  > "$prefix/lib/pkgconfig/dualctl.pc.tmp.$$"
mv -f "$prefix/lib/pkgconfig/dualctl.pc.tmp.$$" "$prefix/lib/pkgconfig/dualctl.pc"
echo "installed dualctl $version (C ABI $abi, $soname) into $prefix"
