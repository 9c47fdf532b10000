# The install rules of dualctl's C ABI, for `cmake --install`: the same files
# and layout as scripts/ffi-install.sh (crates/ffi/README.md, "Build and
# install"), from the libraries cargo built:
#
#   cargo build --release -p dualctl-ffi
#   cmake -S crates/ffi -B build/ffi                 # -DDUALCTL_LIBRARY_DIR=... for another target dir
#   cmake --install build/ffi --prefix /usr/local    # or -DCMAKE_INSTALL_PREFIX at configure time
#
# installs
#   PREFIX/include/dualctl.h, dualctl.hpp
#   PREFIX/lib/libdualctl_ffi.a
#   PREFIX/lib/libdualctl_ffi.so.N        (N = DUALCTL_ABI_VERSION of dualctl.h, the SONAME)
#   PREFIX/lib/libdualctl_ffi.so -> libdualctl_ffi.so.N
#   PREFIX/lib/pkgconfig/dualctl.pc       (its prefix: the install prefix, --prefix included)
#   PREFIX/lib/cmake/dualctl/             (find_package(dualctl): dualctl::dualctl, dualctl::dualctl_shared)
# DESTDIR is honoured (staged installs). Nothing is compiled here: cargo builds
# the libraries, this project only installs them (LANGUAGES NONE).
cmake_minimum_required(VERSION 3.16)

get_filename_component(_dualctl_root "${CMAKE_CURRENT_LIST_DIR}/../.." ABSOLUTE)
file(STRINGS "${_dualctl_root}/Cargo.toml" _dualctl_version_line REGEX "^version = \"[0-9.]+\"$" LIMIT_COUNT 1)
string(REGEX REPLACE "^version = \"([0-9.]+)\"$" "\\1" _dualctl_version "${_dualctl_version_line}")
project(dualctl VERSION ${_dualctl_version} LANGUAGES NONE)

set(DUALCTL_LIBRARY_DIR "${_dualctl_root}/target/release" CACHE PATH
    "where cargo build --release -p dualctl-ffi wrote libdualctl_ffi.a and libdualctl_ffi.so")
foreach(_f libdualctl_ffi.a libdualctl_ffi.so)
  if(NOT EXISTS "${DUALCTL_LIBRARY_DIR}/${_f}")
    message(FATAL_ERROR "dualctl: no ${DUALCTL_LIBRARY_DIR}/${_f}: run `cargo build --release -p dualctl-ffi` first (or set DUALCTL_LIBRARY_DIR)")
  endif()
endforeach()

set(_dualctl_header "${_dualctl_root}/include/dualctl.h")
file(STRINGS "${_dualctl_header}" _dualctl_abi_line REGEX "^#define DUALCTL_ABI_VERSION [0-9]+$")
string(REGEX REPLACE "^#define DUALCTL_ABI_VERSION ([0-9]+)$" "\\1" DUALCTL_ABI_VERSION "${_dualctl_abi_line}")
if(NOT DUALCTL_ABI_VERSION)
  message(FATAL_ERROR "dualctl: no DUALCTL_ABI_VERSION in ${_dualctl_header}")
endif()
set(_dualctl_soname "libdualctl_ffi.so.${DUALCTL_ABI_VERSION}")
message(STATUS "dualctl ${PROJECT_VERSION}, C ABI ${DUALCTL_ABI_VERSION} (${_dualctl_soname}), libraries from ${DUALCTL_LIBRARY_DIR}")

install(FILES "${_dualctl_header}" "${_dualctl_root}/include/dualctl.hpp" DESTINATION include)
install(FILES "${DUALCTL_LIBRARY_DIR}/libdualctl_ffi.a" DESTINATION lib)
install(FILES "${DUALCTL_LIBRARY_DIR}/libdualctl_ffi.so" DESTINATION lib RENAME "${_dualctl_soname}"
        PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
# The link-time name, a symbolic link to the SONAME (installed as a link).
file(CREATE_LINK "${_dualctl_soname}" "${CMAKE_CURRENT_BINARY_DIR}/libdualctl_ffi.so" SYMBOLIC)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/libdualctl_ffi.so" DESTINATION lib)
install(FILES "${_dualctl_root}/cmake/dualctlConfig.cmake" "${_dualctl_root}/cmake/dualctlConfigVersion.cmake"
        DESTINATION lib/cmake/dualctl)
# dualctl.pc is written at install time, so that its prefix is the one of
# `cmake --install --prefix` (without DESTDIR, which file(INSTALL) adds).
install(CODE "
  set(PREFIX \"\${CMAKE_INSTALL_PREFIX}\")
  set(VERSION \"${PROJECT_VERSION}\")
  configure_file(\"${_dualctl_root}/cmake/dualctl.pc.in\" \"${CMAKE_CURRENT_BINARY_DIR}/pc/dualctl.pc\" @ONLY)
  file(INSTALL \"${CMAKE_CURRENT_BINARY_DIR}/pc/dualctl.pc\" DESTINATION \"\${CMAKE_INSTALL_PREFIX}/lib/pkgconfig\")
")
