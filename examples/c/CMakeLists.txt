# The C and C++ examples, built against dualctl's CMake package:
#   cargo build --release -p dualctl-ffi
#   cmake -S examples/c -B build/examples -Ddualctl_DIR=$PWD/cmake   # or an install prefix
#   cmake --build build/examples && build/examples/ut_dua_plant
cmake_minimum_required(VERSION 3.16)
project(dualctl_examples LANGUAGES C CXX)
find_package(dualctl 0.1 REQUIRED)

add_executable(ut_dua_plant ut_dua_plant.c)
set_target_properties(ut_dua_plant PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
target_link_libraries(ut_dua_plant PRIVATE dualctl::dualctl m)

add_executable(ros2_like_controller ros2_like_controller.cpp)
set_target_properties(ros2_like_controller PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_link_libraries(ros2_like_controller PRIVATE dualctl::dualctl)

set(_examples ut_dua_plant ros2_like_controller)
# Against the shared library (libdualctl_ffi.so.N), when the package has it:
# CMake gives the program an rpath to its directory, so it runs as built.
if(TARGET dualctl::dualctl_shared)
  add_executable(ut_dua_plant_shared ut_dua_plant.c)
  set_target_properties(ut_dua_plant_shared PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
  target_link_libraries(ut_dua_plant_shared PRIVATE dualctl::dualctl_shared m)
  list(APPEND _examples ut_dua_plant_shared)
endif()

foreach(t ${_examples})
  target_compile_options(${t} PRIVATE -Wall -Wextra -Werror)
endforeach()
