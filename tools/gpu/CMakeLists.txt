# SPDX-License-Identifier: GPL-3.0-or-later
# The batched engine's parity check and benchmark (tools/gpu-check).
#
# Inside the main build (add_subdirectory): dustgrow_gpu_check from the
# project's libraries. Standalone (cmake -S tools/gpu), for a GPU machine with
# none of the Debian -dev packages: the core, physics and dem sources it needs
# built here from the C++ standard library, CUDA and the Random123 headers
# carried in third_party/Random123 (tools/gpu-check --prepare copies them).
cmake_minimum_required(VERSION 3.22)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
    project(dustgrow_gpu_check LANGUAGES CXX)
    set(DUSTGROW_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../..")
    set(CMAKE_CXX_STANDARD 20)
    set(CMAKE_CXX_STANDARD_REQUIRED ON)
    if(NOT CMAKE_BUILD_TYPE)
        set(CMAKE_BUILD_TYPE Release)
    endif()
    include(CheckLanguage)
    check_language(CUDA)
    set(DUSTGROW_HAVE_CUDA 0)
    if(CMAKE_CUDA_COMPILER)
        include("${DUSTGROW_ROOT}/cmake/DustgrowCudaLanguage.cmake")
        dustgrow_enable_cuda_language()
        find_package(CUDAToolkit QUIET)
        if(CUDAToolkit_FOUND)
            set(DUSTGROW_HAVE_CUDA 1)
        else()
            message(STATUS "CUDA runtime library not found: dustgrow_gpu_check is host-only")
        endif()
    endif()
    set(DUSTGROW_HAVE_OPENMP 0)
    set(DUSTGROW_HAVE_MPI 0)
    set(PROJECT_VERSION "gpu-check")
    set(DUSTGROW_BUILD_FEATURES "gpu-check")
    configure_file("${DUSTGROW_ROOT}/include/dustgrow/config.hpp.in"
        "${CMAKE_CURRENT_BINARY_DIR}/generated/include/dustgrow/config.hpp" @ONLY)
    set(random123 "${DUSTGROW_ROOT}/third_party")
    if(NOT EXISTS "${random123}/Random123/philox.h")
        message(FATAL_ERROR "third_party/Random123 is missing: run tools/gpu-check --prepare "
            "where the Random123 headers are installed (Debian: librandom123-dev) and carry "
            "the folder along")
    endif()
    if(NOT EXISTS "${random123}/eigen3/Eigen/Dense")
        message(FATAL_ERROR "third_party/eigen3 is missing: run tools/gpu-check --prepare "
            "where Eigen is installed (Debian: libeigen3-dev) and carry the folder along")
    endif()
    set(src "${DUSTGROW_ROOT}/src")
    # The engine and the growth layer over it (the collisions' events, the
    # growths in flight): what the parity checks run.
    add_library(dustgrow_gpu_engine STATIC
        ${src}/core/error.cpp ${src}/core/random.cpp ${src}/core/text.cpp
        ${src}/physics/parameters.cpp ${src}/physics/stiffness.cpp
        ${src}/dem/particles.cpp ${src}/dem/force_loop.cpp ${src}/dem/system.cpp
        ${src}/dem/batch_engine.cpp
        ${src}/growth/parameters.cpp ${src}/growth/sampling.cpp ${src}/growth/settling.cpp
        ${src}/growth/approach.cpp ${src}/growth/rigid_approach.cpp
        ${src}/growth/failure_watch.cpp ${src}/growth/batch_collisions.cpp
        ${src}/growth/growth.cpp)
    target_include_directories(dustgrow_gpu_engine PUBLIC "${DUSTGROW_ROOT}/include"
        "${CMAKE_CURRENT_BINARY_DIR}/generated/include")
    target_include_directories(dustgrow_gpu_engine SYSTEM PRIVATE "${random123}"
        "${random123}/eigen3")
    target_compile_options(dustgrow_gpu_engine PUBLIC
        $<$<COMPILE_LANGUAGE:CXX>:-O3 -ffp-contract=off -fno-math-errno -fno-trapping-math>)
    set(engine dustgrow_gpu_engine)
    set(support "${DUSTGROW_ROOT}/tests/support")
else()
    set(DUSTGROW_ROOT "${PROJECT_SOURCE_DIR}")
    set(engine dustgrow_growth)
    set(support "${PROJECT_SOURCE_DIR}/tests/support")
    if(DUSTGROW_HAVE_CUDA)
        # nvcc alone is not enough to link the CUDA back end: without the
        # toolkit's runtime library the check is built host-only.
        find_package(CUDAToolkit QUIET)
        if(NOT CUDAToolkit_FOUND)
            message(STATUS "CUDA runtime library not found: dustgrow_gpu_check is host-only")
            set(DUSTGROW_HAVE_CUDA 0)
        endif()
    endif()
endif()

add_executable(dustgrow_gpu_check gpu_check.cpp)
target_link_libraries(dustgrow_gpu_check PRIVATE ${engine})
target_include_directories(dustgrow_gpu_check PRIVATE "${support}")
if(DUSTGROW_HAVE_CUDA)
    if(NOT TARGET dustgrow_cuda_engine) # standalone: the main build defines it in src/
        add_library(dustgrow_cuda_engine OBJECT "${DUSTGROW_ROOT}/src/cuda/batch_engine.cu")
        target_include_directories(dustgrow_cuda_engine PRIVATE "${DUSTGROW_ROOT}/include"
            "${CMAKE_CURRENT_BINARY_DIR}/generated/include")
        target_compile_options(dustgrow_cuda_engine PRIVATE -fmad=false)
        # The growth layer's collisions on the CUDA back end (in the main
        # build dustgrow_growth holds these objects already).
        target_sources(dustgrow_gpu_engine PRIVATE $<TARGET_OBJECTS:dustgrow_cuda_engine>)
        target_link_libraries(dustgrow_gpu_engine PUBLIC CUDA::cudart)
        set_source_files_properties("${DUSTGROW_ROOT}/src/growth/batch_collisions.cpp"
            PROPERTIES COMPILE_DEFINITIONS DUSTGROW_BATCH_CUDA=1)
    endif()
    target_link_libraries(dustgrow_gpu_check PRIVATE CUDA::cudart)
    target_compile_definitions(dustgrow_gpu_check PRIVATE DUSTGROW_GPU_CHECK_CUDA=1)
endif()
