#!/usr/bin/env bash
# CI of the C ABI (issue 17, crates/ffi/README.md):
#  1. the Rust tests of dualctl-ffi: the header is cbindgen's (tests/header.rs),
#     bit-for-bit equality with the Rust API, config through the scenario
#     layer, misuse, no allocation in the step (tests/alloc.rs);
#  2. `cargo build --release -p dualctl-ffi` (libdualctl_ffi.a and .so);
#  3. the C and C++ examples compile with -Wall -Wextra -Werror (gcc, g++)
#     and run, against the static and the shared library;
#  4. the examples and the misuse suite (crates/ffi/tests/c/misuse.c: NULLs,
#     sizes, frees, NaN, threads, 10^6 steps) under AddressSanitizer + UBSan;
#  5. the installed package: scripts/ffi-install.sh, then the examples built
#     with pkg-config and with CMake's find_package(dualctl).
# The benchmark (C ABI against the Rust step) is not run here:
#   cargo bench -p dualctl-bench --bench ffi -- --warm-up-time 1 --measurement-time 3
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
lib="${CARGO_TARGET_DIR:-$root/target}/release"
syslibs="-lm -lpthread -ldl"
warn="-Wall -Wextra -Werror"

# SKIP_CARGO=1: the Rust tests already ran (.ci/run: in the workspace test).
if [ -z "${SKIP_CARGO:-}" ]; then
  echo "== ffi: Rust tests"
  cargo test -p dualctl-ffi
fi

echo "== ffi: release build"
# DUALCTL_FFI_WITH_PYTHON=1 (.ci/run): built together with the Python
# extension, whose dependencies' features are a superset of ours, so both
# share one release build of the dependencies with `pip install
# ./crates/python` (alone, `-p dualctl-ffi` resolves other features and
# rebuilds the tree: about 5 min of CPU).
cargo build --release -p dualctl-ffi ${DUALCTL_FFI_WITH_PYTHON:+-p dualctl-python}
version="$(sed -n 's/^version = "\(.*\)"/\1/p' Cargo.toml | head -1)"
grep -q "set(PACKAGE_VERSION \"$version\")" cmake/dualctlConfigVersion.cmake || {
  echo "cmake/dualctlConfigVersion.cmake does not say version $version" >&2
  exit 1
}

run() { # run NAME CMD...: runs an example, shows its last line
  local name="$1"
  shift
  if ! "$@" > "$tmp/$name.log" 2>&1; then
    cat "$tmp/$name.log" >&2
    echo "ffi: $name failed" >&2
    exit 1
  fi
  echo "$name: $(tail -1 "$tmp/$name.log")"
}

echo "== ffi: examples (gcc, g++, -Wall -Wextra -Werror)"
gcc -std=c99 -pedantic $warn -Iinclude examples/c/ut_dua_plant.c "$lib/libdualctl_ffi.a" $syslibs -o "$tmp/ut_dua_plant"
g++ -std=c++17 -pedantic $warn -Iinclude examples/c/ros2_like_controller.cpp "$lib/libdualctl_ffi.a" $syslibs -o "$tmp/ros2_like_controller"
gcc -std=c99 $warn -Iinclude crates/ffi/tests/c/misuse.c "$lib/libdualctl_ffi.a" $syslibs -o "$tmp/misuse"
run ut_dua_plant "$tmp/ut_dua_plant"
run ros2_like_controller "$tmp/ros2_like_controller"
# The header also compiles as C++ (extern "C") and as C11.
g++ -std=c++17 $warn -Iinclude -x c++ -c include/dualctl.h -o "$tmp/h.o"
gcc -std=c11 $warn -Iinclude -x c -c include/dualctl.h -o "$tmp/h.o"
# The shared library.
gcc -std=c99 $warn -Iinclude examples/c/ut_dua_plant.c -L"$lib" -ldualctl_ffi -lm -o "$tmp/ut_dua_plant_shared"
run ut_dua_plant_shared env LD_LIBRARY_PATH="$lib" "$tmp/ut_dua_plant_shared"

echo "== ffi: AddressSanitizer + UndefinedBehaviorSanitizer"
san="-g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:halt_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
gcc -std=c99 $warn $san -Iinclude examples/c/ut_dua_plant.c "$lib/libdualctl_ffi.a" $syslibs -o "$tmp/ut_dua_plant_san"
g++ -std=c++17 $warn $san -Iinclude examples/c/ros2_like_controller.cpp "$lib/libdualctl_ffi.a" $syslibs -o "$tmp/ros2_san"
gcc -std=c99 $warn $san -Iinclude crates/ffi/tests/c/misuse.c "$lib/libdualctl_ffi.a" $syslibs -o "$tmp/misuse_san"
run ut_dua_plant_asan "$tmp/ut_dua_plant_san"
run ros2_like_controller_asan "$tmp/ros2_san"
run misuse_asan "$tmp/misuse_san"
cat "$tmp/misuse_asan.log"
unset ASAN_OPTIONS UBSAN_OPTIONS

echo "== ffi: installed package (pkg-config, CMake)"
prefix="$tmp/prefix"
bash scripts/ffi-install.sh "$prefix" "$lib"
export PKG_CONFIG_PATH="$prefix/lib/pkgconfig"
[ "$(pkg-config --modversion dualctl)" = "$version" ]
# shellcheck disable=SC2046
gcc -std=c99 $warn $(pkg-config --cflags dualctl) examples/c/ut_dua_plant.c \
  "$prefix/lib/libdualctl_ffi.a" $(pkg-config --libs-only-l --static dualctl | sed 's/-ldualctl_ffi//') -o "$tmp/ut_dua_plant_pc"
run ut_dua_plant_pkg_config "$tmp/ut_dua_plant_pc"
if ! command -v cmake > /dev/null && [ "$(id -u)" = 0 ] && command -v apt-get > /dev/null; then
  echo "ffi: installing cmake (Debian package)"
  apt-get install -y -qq cmake > /dev/null 2>&1 || { apt-get update -qq > /dev/null && apt-get install -y -qq cmake > /dev/null; }
fi
if command -v cmake > /dev/null; then
  for how in installed source; do
    if [ "$how" = installed ]; then
      args=(-Ddualctl_DIR="$prefix/lib/cmake/dualctl")
    else
      args=(-Ddualctl_DIR="$root/cmake" -DDUALCTL_LIBRARY_DIR="$lib")
    fi
    cmake -S examples/c -B "$tmp/cmake-$how" "${args[@]}" > "$tmp/cmake-$how.log"
    cmake --build "$tmp/cmake-$how" >> "$tmp/cmake-$how.log" 2>&1 || { cat "$tmp/cmake-$how.log" >&2; exit 1; }
    run "ut_dua_plant_cmake_$how" "$tmp/cmake-$how/ut_dua_plant"
    run "ros2_like_controller_cmake_$how" "$tmp/cmake-$how/ros2_like_controller"
  done
elif [ "${CI:-}" = true ]; then
  echo "ffi: cmake is not installed and could not be installed" >&2
  exit 1
else
  echo "ffi: cmake not installed: the CMake package was not checked"
fi
echo "ffi: all checks passed"
