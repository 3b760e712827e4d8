# SPDX-License-Identifier: GPL-3.0-or-later
# Layers (ARCHITECTURE.md): core -> physics -> dem -> growth -> archive -> app;
# metrics -> core only.
# Only archive links HDF5, only app links CLI11 and spdlog.

add_library(dustgrow_core STATIC
    core/error.cpp
    core/random.cpp
    core/json.cpp
    core/text.cpp
    core/time.cpp)
target_include_directories(dustgrow_core PUBLIC
    "${PROJECT_SOURCE_DIR}/include"
    "${PROJECT_BINARY_DIR}/generated/include")
target_include_directories(dustgrow_core SYSTEM PRIVATE "${DUSTGROW_RANDOM123_INCLUDE}")
target_link_libraries(dustgrow_core PUBLIC dustgrow_build_flags)

add_library(dustgrow_physics STATIC
    physics/parameters.cpp
    physics/stiffness.cpp)
target_link_libraries(dustgrow_physics PUBLIC dustgrow_core)

add_library(dustgrow_dem STATIC
    dem/particles.cpp
    dem/force_loop.cpp
    dem/system.cpp
    dem/two_body.cpp
    dem/batch_engine.cpp)
target_link_libraries(dustgrow_dem PUBLIC dustgrow_physics)
if(DUSTGROW_HAVE_OPENMP)
    target_link_libraries(dustgrow_dem PRIVATE OpenMP::OpenMP_CXX)
endif()
# The hot loop: full optimisation whatever the build type's default.
set_source_files_properties(dem/force_loop.cpp PROPERTIES COMPILE_OPTIONS "-O3")

add_library(dustgrow_growth STATIC
    growth/parameters.cpp
    growth/sampling.cpp
    growth/settling.cpp
    growth/approach.cpp
    growth/rigid_approach.cpp
    growth/failure_watch.cpp
    growth/batch_collisions.cpp
    growth/growth.cpp)
target_link_libraries(dustgrow_growth PUBLIC dustgrow_dem PRIVATE Eigen3::Eigen)
if(DUSTGROW_HAVE_OPENMP)
    # The batched engine's energy checks, one system per thread.
    target_link_libraries(dustgrow_growth PRIVATE OpenMP::OpenMP_CXX)
endif()

# Metrics depend on core only (plus Eigen, Qhull and CGAL's header-only
# Min_sphere_of_spheres_d, each confined to its translation unit).
add_library(dustgrow_metrics STATIC
    metrics/metrics.cpp
    metrics/anc.cpp
    metrics/fractal_dimension.cpp
    metrics/equivalent_ellipsoid.cpp
    metrics/gyration.cpp
    metrics/enclosing_sphere.cpp
    metrics/enclosing_ellipsoid.cpp
    metrics/convex_hull.cpp
    metrics/cross_section.cpp)
target_link_libraries(dustgrow_metrics PUBLIC dustgrow_core PRIVATE Eigen3::Eigen Qhull::qhull_r)
if(NOT DUSTGROW_CGAL_INCLUDE STREQUAL "/usr/include")
    set_source_files_properties(metrics/enclosing_sphere.cpp PROPERTIES
        INCLUDE_DIRECTORIES "${DUSTGROW_CGAL_INCLUDE}")
endif()

# The only layer that includes HDF5.
add_library(dustgrow_archive STATIC
    archive/hdf5_support.cpp
    archive/aggregate_file.cpp
    archive/campaign_archive.cpp
    archive/aggregate_source.cpp)
target_link_libraries(dustgrow_archive PUBLIC dustgrow_growth dustgrow_campaign_model
    PRIVATE HDF5::HDF5)

# Campaign model (campaign.md §1, §2, §6): tasks and their identity, the
# manifest (toml++, this one translation unit) and the reducer. No MPI, no HDF5.
# The embedded default manifest is campaigns/demo.toml, compiled in.
file(READ "${PROJECT_SOURCE_DIR}/campaigns/demo.toml" DUSTGROW_DEMO_MANIFEST)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
    "${PROJECT_SOURCE_DIR}/campaigns/demo.toml")
configure_file(campaign/default_manifest.cpp.in
    "${PROJECT_BINARY_DIR}/generated/default_manifest.cpp" @ONLY)
add_library(dustgrow_campaign_model STATIC
    campaign/task.cpp
    campaign/manifest.cpp
    campaign/reducer.cpp
    "${PROJECT_BINARY_DIR}/generated/default_manifest.cpp")
target_link_libraries(dustgrow_campaign_model PUBLIC dustgrow_growth dustgrow_metrics
    PRIVATE tomlplusplus::tomlplusplus)

# The campaign runner: ledger, worker, the master/reducer/worker roles (one
# file each, what they share in roles.hpp), the lease, the live status; the
# only layer that includes MPI (comm.cpp).
add_library(dustgrow_campaign STATIC
    campaign/serialize.cpp
    campaign/ledger.cpp
    campaign/task_runner.cpp
    campaign/comm.cpp
    campaign/worker_plan.cpp
    campaign/roles.cpp
    campaign/lease.cpp
    campaign/live_status.cpp
    campaign/master.cpp
    campaign/reducer_rank.cpp
    campaign/worker_rank.cpp
    campaign/runner.cpp)
target_link_libraries(dustgrow_campaign PUBLIC dustgrow_archive dustgrow_campaign_model)
if(DUSTGROW_HAVE_MPI)
    target_link_libraries(dustgrow_campaign PRIVATE MPI::MPI_CXX)
endif()

if(DUSTGROW_HAVE_CUDA)
    # Compile check: the pair kernel builds as device code (the future GPU
    # force loop calls the same functions).
    # And the batched engine's CUDA back end (cuda/batch_engine.cu), the
    # per-monomer kernels of dem/batch_kernel.hpp: no FMA contraction
    # (-fmad=false, as -ffp-contract=off for C++), never fast math.
    add_library(dustgrow_cuda_kernel_check OBJECT cuda/pair_kernel_check.cu)
    target_include_directories(dustgrow_cuda_kernel_check PRIVATE
        "${PROJECT_SOURCE_DIR}/include")
    add_library(dustgrow_cuda_engine OBJECT cuda/batch_engine.cu)
    target_include_directories(dustgrow_cuda_engine PRIVATE
        "${PROJECT_SOURCE_DIR}/include" "${PROJECT_BINARY_DIR}/generated/include")
    foreach(target dustgrow_cuda_kernel_check dustgrow_cuda_engine)
        target_compile_options(${target} PRIVATE -fmad=false)
    endforeach()
    # The growth layer runs collisions on it (`--engine cuda`) where the CUDA
    # runtime library is there to link; otherwise that engine says it was
    # built without CUDA.
    find_package(CUDAToolkit QUIET)
    if(CUDAToolkit_FOUND)
        target_sources(dustgrow_growth PRIVATE $<TARGET_OBJECTS:dustgrow_cuda_engine>)
        # Statically: the binary then needs no CUDA runtime library where it
        # runs (only the driver, loaded when a GPU is asked for), so a build
        # made where nvcc exists still runs on CPU-only nodes.
        target_link_libraries(dustgrow_growth PRIVATE CUDA::cudart_static)
        set_source_files_properties(growth/batch_collisions.cpp PROPERTIES
            COMPILE_DEFINITIONS DUSTGROW_BATCH_CUDA=1)
    else()
        message(STATUS "CUDA runtime library not found: `--engine cuda` is not built")
    endif()
endif()

# The sbatch template, compiled in (slurm/campaign.sbatch.in).
file(READ "${PROJECT_SOURCE_DIR}/slurm/campaign.sbatch.in" DUSTGROW_SBATCH_TEMPLATE)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
    "${PROJECT_SOURCE_DIR}/slurm/campaign.sbatch.in")
configure_file(app/sbatch_template.cpp.in "${PROJECT_BINARY_DIR}/generated/sbatch_template.cpp"
    @ONLY)

add_executable(dustgrow
    app/main.cpp
    app/command_support.cpp
    app/collide_command.cpp
    app/grow_command.cpp
    app/measure_command.cpp
    app/export_command.cpp
    app/report_command.cpp
    app/campaign_command.cpp
    app/slurm_support.cpp
    "${PROJECT_BINARY_DIR}/generated/sbatch_template.cpp")
target_include_directories(dustgrow PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/app")
# `campaign report` finds its Python program in the source tree when not installed.
set_source_files_properties(app/report_command.cpp PROPERTIES COMPILE_DEFINITIONS
    "DUSTGROW_REPORT_SOURCE_SCRIPT=\"${PROJECT_SOURCE_DIR}/share/dustgrow/campaign_report.py\"")
install(TARGETS dustgrow RUNTIME DESTINATION bin)
install(PROGRAMS "${PROJECT_SOURCE_DIR}/share/dustgrow/campaign_report.py"
    DESTINATION share/dustgrow)
target_link_libraries(dustgrow PRIVATE dustgrow_campaign dustgrow_archive dustgrow_metrics CLI11::CLI11
    spdlog::spdlog)
