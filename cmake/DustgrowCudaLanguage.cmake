# SPDX-License-Identifier: GPL-3.0-or-later
# Enables CUDA as the project compiles it: sm_90 unless CMAKE_CUDA_ARCHITECTURES
# says otherwise, C++20. Included by cmake/DustgrowFeatures.cmake and by the
# standalone tools/gpu configuration.
macro(dustgrow_enable_cuda_language)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
        set(CMAKE_CUDA_ARCHITECTURES 90)
    endif()
    enable_language(CUDA)
    # CMake 3.25 predates nvcc 13 and does not know its C++20 flag.
    if(NOT CMAKE_CUDA20_STANDARD_COMPILE_OPTION)
        set(CMAKE_CUDA20_STANDARD_COMPILE_OPTION "-std=c++20")
        set(CMAKE_CUDA20_EXTENSION_COMPILE_OPTION "-std=c++20")
    endif()
    set(CMAKE_CUDA_STANDARD 20)
    set(CMAKE_CUDA_STANDARD_REQUIRED ON)
endmacro()
