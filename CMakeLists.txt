# SPDX-License-Identifier: GPL-3.0-or-later
cmake_minimum_required(VERSION 3.25)
project(dustgrow
    VERSION 0.1.0
    DESCRIPTION "Cosmic dust aggregates grown by soft-sphere DEM collisions"
    LANGUAGES C CXX) # C: FindHDF5 probes the C library

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(DustgrowFeatures)

find_program(DUSTGROW_CCACHE ccache)
if(DUSTGROW_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
    set(CMAKE_CXX_COMPILER_LAUNCHER "${DUSTGROW_CCACHE}")
endif()

find_package(CLI11 CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Eigen3 3.3 CONFIG REQUIRED)
find_package(Qhull CONFIG REQUIRED)
find_package(tomlplusplus CONFIG REQUIRED)
find_path(DUSTGROW_CGAL_INCLUDE CGAL/Min_sphere_of_spheres_d.h REQUIRED)
find_path(DUSTGROW_RANDOM123_INCLUDE Random123/philox.h REQUIRED)

configure_file(include/dustgrow/config.hpp.in
    "${CMAKE_CURRENT_BINARY_DIR}/generated/include/dustgrow/config.hpp" @ONLY)

# Flags every dustgrow target builds with.
add_library(dustgrow_build_flags INTERFACE)
target_compile_options(dustgrow_build_flags INTERFACE
    -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align -Woverloaded-virtual
    # Bit-reproducibility: no fused multiply-add contraction, so the vectorised
    # loop, its scalar remainder and the one-pair kernel round identically.
    -ffp-contract=off
    # sqrt need not set errno and FP exception flags are not inspected: lets
    # the force loop vectorise its selects (IEEE results are unchanged).
    -fno-math-errno -fno-trapping-math
    ${DUSTGROW_ARCH_FLAGS})
if(DUSTGROW_WARNINGS_AS_ERRORS)
    target_compile_options(dustgrow_build_flags INTERFACE -Werror)
endif()

add_subdirectory(src)

include(CTest)
if(BUILD_TESTING)
    add_subdirectory(tests)
endif()
add_subdirectory(tools/bench)
add_subdirectory(tools/gpu)

dustgrow_report_features()
