# dualctl's CMake package: `find_package(dualctl)` gives the imported targets
#   dualctl::dualctl         the static library (libdualctl_ffi.a, the default)
#   dualctl::dualctl_shared  the shared library, under its SONAME libdualctl_ffi.so.N
#                            (N = DUALCTL_ABI_VERSION of dualctl.h); defined when that
#                            file exists: in an install (scripts/ffi-install.sh), or in
#                            the source tree once `ln -s libdualctl_ffi.so
#                            target/release/libdualctl_ffi.so.N` (cargo writes only
#                            libdualctl_ffi.so). CMake gives the programs it builds an
#                            rpath to it; see crates/ffi/README.md for installed ones.
# with include/dualctl.h (C) and include/dualctl.hpp (C++17) on their include path.
#
# Two layouts are found:
#   installed  (scripts/ffi-install.sh PREFIX): PREFIX/lib/cmake/dualctl/ holds this
#              file, PREFIX/include the headers, PREFIX/lib the libraries;
#   the source tree: -Ddualctl_DIR=<repo>/cmake, the headers in <repo>/include and
#              the libraries of `cargo build --release -p dualctl-ffi` in
#              <repo>/target/release (DUALCTL_LIBRARY_DIR overrides it, e.g. for a
#              CARGO_TARGET_DIR elsewhere).
include(CMakeFindDependencyMacro)
find_dependency(Threads)

get_filename_component(_dualctl_here "${CMAKE_CURRENT_LIST_DIR}" ABSOLUTE)
if(EXISTS "${_dualctl_here}/../../../include/dualctl.h")
  get_filename_component(_dualctl_prefix "${_dualctl_here}/../../.." ABSOLUTE)
  set(_dualctl_include "${_dualctl_prefix}/include")
  set(_dualctl_libdir "${_dualctl_prefix}/lib")
else()
  get_filename_component(_dualctl_prefix "${_dualctl_here}/.." ABSOLUTE)
  set(_dualctl_include "${_dualctl_prefix}/include")
  set(_dualctl_libdir "${_dualctl_prefix}/target/release")
endif()
if(DUALCTL_LIBRARY_DIR)
  set(_dualctl_libdir "${DUALCTL_LIBRARY_DIR}")
endif()

if(NOT EXISTS "${_dualctl_include}/dualctl.h" OR NOT EXISTS "${_dualctl_libdir}/libdualctl_ffi.a")
  set(dualctl_FOUND FALSE)
  set(dualctl_NOT_FOUND_MESSAGE
      "dualctl: no ${_dualctl_include}/dualctl.h or ${_dualctl_libdir}/libdualctl_ffi.a; run `cargo build --release -p dualctl-ffi` (or set DUALCTL_LIBRARY_DIR)")
  return()
endif()

if(NOT TARGET dualctl::dualctl)
  add_library(dualctl::dualctl STATIC IMPORTED)
  # The system libraries Rust's standard library needs in a static link
  # (`--print native-static-libs`: -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc).
  set_target_properties(dualctl::dualctl PROPERTIES
    IMPORTED_LOCATION "${_dualctl_libdir}/libdualctl_ffi.a"
    INTERFACE_INCLUDE_DIRECTORIES "${_dualctl_include}"
    INTERFACE_LINK_LIBRARIES "Threads::Threads;${CMAKE_DL_LIBS};m;rt;util;gcc_s")
endif()
# The shared library's SONAME: libdualctl_ffi.so.<the header's DUALCTL_ABI_VERSION>
# (crates/ffi/build.rs sets it from the same constant).
file(STRINGS "${_dualctl_include}/dualctl.h" _dualctl_abi_line REGEX "^#define DUALCTL_ABI_VERSION [0-9]+$")
string(REGEX REPLACE "^#define DUALCTL_ABI_VERSION ([0-9]+)$" "\\1" dualctl_ABI_VERSION "${_dualctl_abi_line}")
set(_dualctl_soname "libdualctl_ffi.so.${dualctl_ABI_VERSION}")
if(NOT TARGET dualctl::dualctl_shared AND EXISTS "${_dualctl_libdir}/${_dualctl_soname}")
  add_library(dualctl::dualctl_shared SHARED IMPORTED)
  set_target_properties(dualctl::dualctl_shared PROPERTIES
    IMPORTED_LOCATION "${_dualctl_libdir}/${_dualctl_soname}"
    IMPORTED_SONAME "${_dualctl_soname}"
    INTERFACE_INCLUDE_DIRECTORIES "${_dualctl_include}")
endif()
set(dualctl_INCLUDE_DIR "${_dualctl_include}")
set(dualctl_FOUND TRUE)
