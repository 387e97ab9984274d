# A project that consumes the generated WMR library, built by tests/test_consumer.py in
# three ways (WMR_VIA): "subdir" (add_subdirectory of generated_c), "package" (an installed
# wmr, find_package(wmr CONFIG)) and "pkgconfig" (an installed wmr through pkg-config).
# It builds the control-loop example of generated_c/README.md (float build, wmr::wmr_f)
# and a small program of the double build (wmr::wmr).
cmake_minimum_required(VERSION 3.13)
project(wmr_consumer C)

set(WMR_VIA "subdir" CACHE STRING "how to find the library: subdir, package or pkgconfig")
get_filename_component(WMR_GENERATED ${CMAKE_CURRENT_SOURCE_DIR}/../../generated_c ABSOLUTE)

if(WMR_VIA STREQUAL "subdir")
  add_subdirectory(${WMR_GENERATED} wmr)
  set(WMR_LIB wmr::wmr)
  set(WMR_LIB_F wmr::wmr_f)
elseif(WMR_VIA STREQUAL "package")
  find_package(wmr 0.1 CONFIG REQUIRED)
  set(WMR_LIB wmr::wmr)
  set(WMR_LIB_F wmr::wmr_f)
elseif(WMR_VIA STREQUAL "pkgconfig")
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(WMR REQUIRED IMPORTED_TARGET wmr)
  pkg_check_modules(WMR_F REQUIRED IMPORTED_TARGET wmr_f)
  set(WMR_LIB PkgConfig::WMR)
  set(WMR_LIB_F PkgConfig::WMR_F)
else()
  message(FATAL_ERROR "WMR_VIA must be subdir, package or pkgconfig, not '${WMR_VIA}'")
endif()

add_executable(control_loop ${WMR_GENERATED}/examples/control_loop.c)
target_link_libraries(control_loop PRIVATE ${WMR_LIB_F})
add_executable(double_build double_build.c)
target_link_libraries(double_build PRIVATE ${WMR_LIB})
foreach(exe IN ITEMS control_loop double_build)
  set_target_properties(${exe} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${exe} PRIVATE -Wall -Wextra -Werror -pedantic)
  endif()
endforeach()
