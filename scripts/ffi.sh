#!/usr/bin/env bash
# CI of the C ABI (issue 17, crates/ffi/README.md):
#  1. the Rust tests of dualctl-ffi: the header is cbindgen's (tests/header.rs),
#     bit-for-bit equality with the Rust API, config through the scenario
#     layer, misuse, no allocation in the step (tests/alloc.rs);
#  2. `cargo build --release -p dualctl-ffi` (libdualctl_ffi.a and .so);
#     the .so's SONAME is libdualctl_ffi.so.N, N the header's ABI version;
#  3. the C and C++ quick-start of the README (section "C and C++") and of
#     crates/ffi/README.md run as pasted (from a copy of the tree's layout);
#     the C and C++ examples compile with -Wall -Wextra -Werror (gcc, g++)
#     and run, against the static and the shared library;
#  4. the examples, the misuse suite (crates/ffi/tests/c/misuse.c: NULLs,
#     sizes, frees, NaN, threads, 10^6 steps, the estimate's round trip, the
#     trajectory sampler, a config of ABI 1's size) and the wheel-order test
#     (crates/ffi/tests/c/wheel_order.cpp: the ros2-shaped controller tracks
#     its circle with the joints mapped by name and detects them swapped)
#     under AddressSanitizer + UBSan;
#  5. the installed package: scripts/ffi-install.sh, then the examples built
#     with pkg-config (static; shared with an rpath and run without
#     LD_LIBRARY_PATH; shared without one and run with it) and with CMake's
#     find_package(dualctl) (static and shared); and `cmake --install` of
#     crates/ffi/CMakeLists.txt into another prefix (the same files as the
#     script's, a staged DESTDIR install, pkg-config and find_package(dualctl)
#     from it). CMake must be installed:
#     this script installs nothing (without it the CMake checks are skipped
#     with a warning, and fail under CI=true).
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
abi="$(sed -n 's/^#define DUALCTL_ABI_VERSION \([0-9][0-9]*\)$/\1/p' include/dualctl.h)"
soname="libdualctl_ffi.so.$abi"
echo "== ffi: SONAME $soname (crates/ffi/build.rs)"
readelf -d "$lib/libdualctl_ffi.so" | grep -qF "Library soname: [$soname]" || {
  readelf -d "$lib/libdualctl_ffi.so" >&2
  echo "ffi: $lib/libdualctl_ffi.so has no SONAME $soname" >&2
  exit 1
}
needs() { # needs PROGRAM: the program records the SONAME (DT_NEEDED)
  readelf -d "$1" | grep -qF "Shared library: [$soname]" || {
    echo "ffi: $1 does not need $soname" >&2
    exit 1
  }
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

echo "== ffi: the quick-starts as pasted (README.md, crates/ffi/README.md)"
# Their gcc/g++ lines run in a directory laid out as the clone (include/,
# examples/, target/release), so that they run exactly as written.
qs="$tmp/quickstart"
mkdir -p "$qs/target"
ln -s "$root/include" "$qs/include"
ln -s "$root/examples" "$qs/examples"
ln -s "$lib" "$qs/target/release"
quickstart() { # quickstart FILE HEADING: the gcc/g++ lines of the first sh block under HEADING
  awk -v h="$2" '$0 == h { c = 1; next } /^## / { c = 0 }
    c && !d && /^```sh/ { b = 1; next } b && /^```/ { b = 0; d = 1 } b' "$1" | grep -E '^(gcc|g\+\+) ' || true
}
quickstart README.md "## C and C++" > "$tmp/quickstart-readme.sh"
quickstart crates/ffi/README.md "## Build and install" > "$tmp/quickstart-ffi.sh"
for f in readme ffi; do
  if [ "$(grep -c . "$tmp/quickstart-$f.sh")" -lt 2 ]; then
    echo "ffi: the $f quick-start has fewer than two gcc/g++ lines (its section was renamed?)" >&2
    exit 1
  fi
  run "quickstart_$f" bash -euc "cd '$qs' && . '$tmp/quickstart-$f.sh'"
done

echo "== ffi: examples (gcc, g++, -Wall -Wextra -Werror)"
gcc -std=c99 -pedantic $warn -Iinclude examples/c/ut_dua_plant.c "$lib/libdualctl_ffi.a" $syslibs -o "$tmp/ut_dua_plant"
g++ -std=c++17 -pedantic $warn -Iinclude examples/c/ros2_like_controller.cpp "$lib/libdualctl_ffi.a" $syslibs -o "$tmp/ros2_like_controller"
gcc -std=c99 $warn -Iinclude crates/ffi/tests/c/misuse.c "$lib/libdualctl_ffi.a" $syslibs -o "$tmp/misuse"
g++ -std=c++17 -pedantic $warn -Iinclude -Iexamples/c crates/ffi/tests/c/wheel_order.cpp "$lib/libdualctl_ffi.a" $syslibs -o "$tmp/wheel_order"
run ut_dua_plant "$tmp/ut_dua_plant"
run ros2_like_controller "$tmp/ros2_like_controller"
run wheel_order "$tmp/wheel_order"
# The header also compiles as C++ (extern "C") and as C11.
g++ -std=c++17 $warn -Iinclude -x c++ -c include/dualctl.h -o "$tmp/h.o"
gcc -std=c11 $warn -Iinclude -x c -c include/dualctl.h -o "$tmp/h.o"
# The shared library, from the build tree: the program needs $soname, which
# cargo does not write (it writes libdualctl_ffi.so), hence the link here.
gcc -std=c99 $warn -Iinclude examples/c/ut_dua_plant.c -L"$lib" -ldualctl_ffi -lm -o "$tmp/ut_dua_plant_shared"
needs "$tmp/ut_dua_plant_shared"
mkdir "$tmp/solib"
ln -s "$lib/libdualctl_ffi.so" "$tmp/solib/$soname"
run ut_dua_plant_shared env LD_LIBRARY_PATH="$tmp/solib" "$tmp/ut_dua_plant_shared"

echo "== ffi: AddressSanitizer + UndefinedBehaviorSanitizer"
san="-g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:halt_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
gcc -std=c99 $warn $san -Iinclude examples/c/ut_dua_plant.c "$lib/libdualctl_ffi.a" $syslibs -o "$tmp/ut_dua_plant_san"
g++ -std=c++17 $warn $san -Iinclude examples/c/ros2_like_controller.cpp "$lib/libdualctl_ffi.a" $syslibs -o "$tmp/ros2_san"
gcc -std=c99 $warn $san -Iinclude crates/ffi/tests/c/misuse.c "$lib/libdualctl_ffi.a" $syslibs -o "$tmp/misuse_san"
g++ -std=c++17 $warn $san -Iinclude -Iexamples/c crates/ffi/tests/c/wheel_order.cpp "$lib/libdualctl_ffi.a" $syslibs -o "$tmp/wheel_order_san"
run ut_dua_plant_asan "$tmp/ut_dua_plant_san"
run ros2_like_controller_asan "$tmp/ros2_san"
run misuse_asan "$tmp/misuse_san"
cat "$tmp/misuse_asan.log"
run wheel_order_asan "$tmp/wheel_order_san"
cat "$tmp/wheel_order_asan.log"
unset ASAN_OPTIONS UBSAN_OPTIONS

echo "== ffi: installed package (pkg-config, CMake)"
prefix="$tmp/prefix"
bash scripts/ffi-install.sh "$prefix" "$lib"
export PKG_CONFIG_PATH="$prefix/lib/pkgconfig"
[ "$(pkg-config --modversion dualctl)" = "$version" ]
[ -f "$prefix/lib/$soname" ] && [ "$(readlink "$prefix/lib/libdualctl_ffi.so")" = "$soname" ] || {
  ls -l "$prefix/lib" >&2
  echo "ffi: the install has no $soname with libdualctl_ffi.so -> $soname" >&2
  exit 1
}
# shellcheck disable=SC2046
gcc -std=c99 $warn $(pkg-config --cflags dualctl) examples/c/ut_dua_plant.c \
  "$prefix/lib/libdualctl_ffi.a" $(pkg-config --libs-only-l --static dualctl | sed 's/-ldualctl_ffi//') -o "$tmp/ut_dua_plant_pc"
run ut_dua_plant_pkg_config "$tmp/ut_dua_plant_pc"
# The shared library through pkg-config: with an rpath to the install's lib
# directory the program runs as is (no LD_LIBRARY_PATH); without one it needs
# LD_LIBRARY_PATH (or ldconfig for a system prefix), as crates/ffi/README.md says.
# shellcheck disable=SC2046
gcc -std=c99 $warn examples/c/ut_dua_plant.c $(pkg-config --cflags --libs dualctl) -lm \
  -Wl,-rpath,"$(pkg-config --variable=libdir dualctl)" -o "$tmp/ut_dua_plant_pc_shared"
needs "$tmp/ut_dua_plant_pc_shared"
run ut_dua_plant_pkg_config_shared_rpath env -u LD_LIBRARY_PATH "$tmp/ut_dua_plant_pc_shared"
# shellcheck disable=SC2046
gcc -std=c99 $warn examples/c/ut_dua_plant.c $(pkg-config --cflags --libs dualctl) -lm -o "$tmp/ut_dua_plant_pc_norpath"
run ut_dua_plant_pkg_config_shared_ld_library_path env LD_LIBRARY_PATH="$prefix/lib" "$tmp/ut_dua_plant_pc_norpath"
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
  # The installed package has the shared library too (CMake's rpath: no
  # LD_LIBRARY_PATH); the source tree has no $soname, so no shared target.
  needs "$tmp/cmake-installed/ut_dua_plant_shared"
  run ut_dua_plant_cmake_installed_shared env -u LD_LIBRARY_PATH "$tmp/cmake-installed/ut_dua_plant_shared"
  [ ! -e "$tmp/cmake-source/ut_dua_plant_shared" ]

  echo "== ffi: cmake --install (crates/ffi/CMakeLists.txt)"
  cprefix="$tmp/cmake-prefix"
  cmake -S crates/ffi -B "$tmp/cmake-install" -DDUALCTL_LIBRARY_DIR="$lib" > "$tmp/cmake-install.log"
  cmake --install "$tmp/cmake-install" --prefix "$cprefix" >> "$tmp/cmake-install.log"
  # The same files, links and contents as scripts/ffi-install.sh's (but the
  # pkg-config file's prefix).
  listing() { (cd "$1" && find . -printf '%y %p %l\n' | sort); }
  diff <(listing "$prefix") <(listing "$cprefix") || {
    echo "ffi: cmake --install and scripts/ffi-install.sh install different files" >&2
    exit 1
  }
  for f in include/dualctl.h include/dualctl.hpp lib/libdualctl_ffi.a "lib/$soname" \
    lib/cmake/dualctl/dualctlConfig.cmake lib/cmake/dualctl/dualctlConfigVersion.cmake; do
    cmp "$prefix/$f" "$cprefix/$f"
  done
  [ -x "$cprefix/lib/$soname" ]
  diff <(sed "s|$prefix|PREFIX|" "$prefix/lib/pkgconfig/dualctl.pc") \
    <(sed "s|$cprefix|PREFIX|" "$cprefix/lib/pkgconfig/dualctl.pc")
  # A staged install (DESTDIR): the files under DESTDIR, the prefix without it.
  DESTDIR="$tmp/stage" cmake --install "$tmp/cmake-install" --prefix /opt/dualctl >> "$tmp/cmake-install.log"
  grep -qx "prefix=/opt/dualctl" "$tmp/stage/opt/dualctl/lib/pkgconfig/dualctl.pc"
  [ "$(readlink "$tmp/stage/opt/dualctl/lib/libdualctl_ffi.so")" = "$soname" ]
  # pkg-config and find_package(dualctl) from the cmake-installed prefix.
  # shellcheck disable=SC2046
  gcc -std=c99 $warn examples/c/ut_dua_plant.c $(PKG_CONFIG_PATH="$cprefix/lib/pkgconfig" pkg-config --cflags --libs dualctl) -lm \
    -Wl,-rpath,"$cprefix/lib" -o "$tmp/ut_dua_plant_cmake_install_pc"
  needs "$tmp/ut_dua_plant_cmake_install_pc"
  run ut_dua_plant_cmake_install_pkg_config env -u LD_LIBRARY_PATH "$tmp/ut_dua_plant_cmake_install_pc"
  cmake -S examples/c -B "$tmp/cmake-from-install" -DCMAKE_PREFIX_PATH="$cprefix" > "$tmp/cmake-from-install.log"
  cmake --build "$tmp/cmake-from-install" >> "$tmp/cmake-from-install.log" 2>&1 || { cat "$tmp/cmake-from-install.log" >&2; exit 1; }
  run ut_dua_plant_cmake_install "$tmp/cmake-from-install/ut_dua_plant"
  run ros2_like_controller_cmake_install "$tmp/cmake-from-install/ros2_like_controller"
  needs "$tmp/cmake-from-install/ut_dua_plant_shared"
  run ut_dua_plant_cmake_install_shared env -u LD_LIBRARY_PATH "$tmp/cmake-from-install/ut_dua_plant_shared"
elif [ "${CI:-}" = true ]; then
  echo "ffi: cmake is not installed (CI=true): install it (Debian: apt-get install cmake)" >&2
  exit 1
else
  echo "ffi: WARNING: cmake is not installed: the CMake package was NOT checked" >&2
  echo "ffi: (this script installs nothing; Debian: apt-get install cmake)" >&2
fi
echo "ffi: all checks passed"
