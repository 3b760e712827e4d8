# SPDX-License-Identifier: GPL-3.0-or-later
find_package(GTest REQUIRED)
include(GoogleTest)

# dustgrow_add_test(NAME LABEL [THREADED filter] SOURCES...): one GoogleTest
# executable whose tests are registered with CTest individually under the
# given label. The tests the GoogleTest filter THREADED matches run
# DUSTGROW_TEST_THREADS threads and reserve as many processors, so CTest never
# runs another test beside them: OpenMP threads that wait for a partner whose
# core another test holds can lose a time slice per force evaluation, and a
# growth's many thousand evaluations then outlasted CTest's 900 s timeout in CI.
function(dustgrow_add_test name label)
    cmake_parse_arguments(PARSE_ARGV 2 arg "" "THREADED" "")
    add_executable(${name} ${arg_UNPARSED_ARGUMENTS})
    target_link_libraries(${name} PRIVATE dustgrow_archive dustgrow_metrics GTest::gtest
        GTest::gtest_main)
    target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/support")
    # Tests that run the command (support/run_command.hpp) find it here.
    target_compile_definitions(${name} PRIVATE "DUSTGROW_EXECUTABLE=\"$<TARGET_FILE:dustgrow>\"")
    # External reference data (../shared/reference) beside the repository.
    target_compile_definitions(${name} PRIVATE
        "DUSTGROW_SHARED_DIR=\"${PROJECT_SOURCE_DIR}/../shared\"")
    add_dependencies(${name} dustgrow)
    if(arg_THREADED AND DUSTGROW_HAVE_OPENMP)
        target_compile_definitions(${name} PRIVATE DUSTGROW_TEST_THREADS=${DUSTGROW_TEST_THREADS})
        gtest_discover_tests(${name}
            DISCOVERY_MODE PRE_TEST
            TEST_FILTER "-${arg_THREADED}"
            TEST_LIST ${name}_serial_tests
            PROPERTIES LABELS ${label})
        gtest_discover_tests(${name}
            DISCOVERY_MODE PRE_TEST
            TEST_FILTER "${arg_THREADED}"
            TEST_LIST ${name}_threaded_tests
            PROPERTIES LABELS ${label} PROCESSORS ${DUSTGROW_TEST_THREADS})
    else()
        gtest_discover_tests(${name}
            DISCOVERY_MODE PRE_TEST
            PROPERTIES LABELS ${label})
    endif()
endfunction()

# The thread count of the tests that compare thread counts.
set(DUSTGROW_TEST_THREADS 2)

dustgrow_add_test(unit_core unit unit/test_random.cpp unit/test_portable_log.cpp)
dustgrow_add_test(unit_physics unit unit/test_pair_kernel.cpp unit/test_stiffness.cpp)
dustgrow_add_test(unit_dem unit THREADED "ForceLoop.*" unit/test_force_loop.cpp
    unit/test_two_body.cpp unit/test_batch_engine.cpp)
dustgrow_add_test(unit_growth unit unit/test_sampling.cpp unit/test_aggregate_file.cpp)
target_link_libraries(unit_growth PRIVATE HDF5::HDF5) # to write foreign and corrupt files
dustgrow_add_test(unit_metrics unit unit/test_metrics.cpp)
dustgrow_add_test(unit_settling unit THREADED "BatchCollisions.*" unit/test_settling.cpp
    unit/test_failure_watch.cpp unit/test_batch_collisions.cpp)
# tests/data/friction-share/ (a stored aggregate)
target_compile_definitions(unit_settling PRIVATE "DUSTGROW_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
dustgrow_add_test(unit_fast_paths unit THREADED "VdwCutoff.*" unit/test_fast_paths.cpp
    unit/test_rigid_approach.cpp)
dustgrow_add_test(unit_cli unit unit/test_cli.cpp unit/test_grow_cli.cpp unit/test_measure_cli.cpp
    unit/test_export_cli.cpp)
target_compile_definitions(unit_cli PRIVATE "DUSTGROW_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
dustgrow_add_test(unit_manifest unit unit/test_manifest.cpp)
target_link_libraries(unit_manifest PRIVATE dustgrow_campaign_model)
target_compile_definitions(unit_manifest PRIVATE "DUSTGROW_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
dustgrow_add_test(unit_reducer unit unit/test_reducer.cpp)
target_link_libraries(unit_reducer PRIVATE dustgrow_campaign_model)

dustgrow_add_test(unit_campaign_cli unit unit/test_campaign_cli.cpp)
target_compile_definitions(unit_campaign_cli PRIVATE "DUSTGROW_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
dustgrow_add_test(unit_ledger unit unit/test_ledger.cpp unit/test_worker_plan.cpp)
target_link_libraries(unit_ledger PRIVATE dustgrow_campaign)
target_compile_definitions(unit_ledger PRIVATE "DUSTGROW_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")

dustgrow_add_test(integration_growth integration THREADED "*NotOnThreads*"
    integration/test_growth.cpp)
target_compile_definitions(integration_growth PRIVATE "DUSTGROW_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")

# `campaign report`, `export` and `measure` on archives made here (label
# integration; runs Python with matplotlib, meshio and ASE: tools/install-deps).
# The archive they read is grown once per run, by the fixture test below.
set(DUSTGROW_REPORT_FIXTURE "${CMAKE_CURRENT_BINARY_DIR}/report-fixture")
add_executable(integration_report integration/test_report.cpp)
target_link_libraries(integration_report PRIVATE dustgrow_campaign dustgrow_archive GTest::gtest
    GTest::gtest_main)
target_include_directories(integration_report PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/support")
target_compile_definitions(integration_report PRIVATE
    "DUSTGROW_EXECUTABLE=\"$<TARGET_FILE:dustgrow>\""
    "DUSTGROW_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\""
    "DUSTGROW_REPORT_ARCHIVE=\"${DUSTGROW_REPORT_FIXTURE}/tiny.h5\""
    "DUSTGROW_SHARED_DIR=\"${PROJECT_SOURCE_DIR}/../shared\"")
add_dependencies(integration_report dustgrow)
add_test(NAME CampaignReport.MakeArchive
    COMMAND sh -c "rm -rf '${DUSTGROW_REPORT_FIXTURE}' && mkdir -p '${DUSTGROW_REPORT_FIXTURE}' && timeout -k 10 600 '$<TARGET_FILE:dustgrow>' campaign run '${PROJECT_SOURCE_DIR}/tests/data/report-tiny.toml' --archive '${DUSTGROW_REPORT_FIXTURE}/tiny.h5' > '${DUSTGROW_REPORT_FIXTURE}/run.log' 2>&1 || { cat '${DUSTGROW_REPORT_FIXTURE}/run.log'; exit 1; }")
set_tests_properties(CampaignReport.MakeArchive PROPERTIES LABELS integration
    FIXTURES_SETUP report_archive)
gtest_discover_tests(integration_report
    DISCOVERY_MODE PRE_TEST
    PROPERTIES LABELS integration FIXTURES_REQUIRED report_archive)

# tools/paired-collisions (the per-collision knob test of accuracy.md) on a
# cheap scene: pairing, power against a biased knob, resume (label
# integration; Python with NumPy, SciPy and h5py: tools/install-deps).
add_test(NAME PairedCollisions.PairsFlagsABiasedKnobAndResumes
    COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/tools/test_paired_collisions.py"
        "${PROJECT_BINARY_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/paired-collisions")
set_tests_properties(PairedCollisions.PairsFlagsABiasedKnobAndResumes PROPERTIES
    LABELS integration TIMEOUT 1200)

# tools/accuracy-report --sections collisions on made-up statistics: the
# per-collision section, its verdicts and the model-revision note (label
# integration; seconds, runs nothing).
add_test(NAME AccuracyReport.CollisionsSectionFollowsTheStatistics
    COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/tools/test_accuracy_sections.py"
        "${PROJECT_BINARY_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/accuracy-sections")
set_tests_properties(AccuracyReport.CollisionsSectionFollowsTheStatistics PROPERTIES
    LABELS integration TIMEOUT 300)

# tools/accuracy-report --sections ensembles on made-up archives: fast paired
# with a paper campaign's tasks, the bounds and χ² line, refused pairings
# (label integration; seconds, runs nothing).
add_test(NAME AccuracyReport.EnsembleSectionPairsTheCampaignTasks
    COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/tools/test_accuracy_ensembles.py"
        "${PROJECT_BINARY_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/accuracy-ensembles")
set_tests_properties(AccuracyReport.EnsembleSectionPairsTheCampaignTasks PROPERTIES
    LABELS integration TIMEOUT 300)

# tools/bench-profiles --work: a benchmark growth continued over sittings is
# the growth grown in one go; a different binary is refused (label integration).
add_test(NAME BenchProfiles.WorkFolderResumesBitIdentically
    COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/tools/test_bench_profiles.py"
        "${PROJECT_BINARY_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/bench-profiles")
set_tests_properties(BenchProfiles.WorkFolderResumesBitIdentically PROPERTIES
    LABELS integration TIMEOUT 900)

# The campaign runner end to end, under mpirun (label mpi).
if(DUSTGROW_HAVE_MPI)
    dustgrow_add_test(integration_campaign mpi integration/test_campaign.cpp)
    target_link_libraries(integration_campaign PRIVATE dustgrow_campaign HDF5::HDF5)
    target_compile_definitions(integration_campaign PRIVATE
        "DUSTGROW_MPIEXEC=\"${MPIEXEC_EXECUTABLE}\"")
endif()

# SLURM on a real local cluster (label slurm): skipped, with the reason on its
# last line (also written to slurm-test-result.txt, which tools/test prints),
# where the daemons cannot start.
add_test(NAME Slurm.SubmitPreemptRequeueResume
    COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/slurm/test_slurm.sh" "$<TARGET_FILE:dustgrow>"
        "${CMAKE_CURRENT_BINARY_DIR}/slurm-test-result.txt")
set_tests_properties(Slurm.SubmitPreemptRequeueResume PROPERTIES
    LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)

# tools/gpu-check's host half (no GPU here): the batched engine's batches of 1,
# 7 and 64 systems against each system alone, and the benchmark table, through
# the script itself (label integration).
add_test(NAME GpuCheck.HostHalfRunsThroughTheScript
    COMMAND sh -c "rm -rf '${CMAKE_CURRENT_BINARY_DIR}/gpu-check' && timeout -k 10 300 '${PROJECT_SOURCE_DIR}/tools/gpu-check' --build '${PROJECT_BINARY_DIR}' --host-only --quick '${CMAKE_CURRENT_BINARY_DIR}/gpu-check' > '${CMAKE_CURRENT_BINARY_DIR}/gpu-check.out' 2>&1; status=$?; cat '${CMAKE_CURRENT_BINARY_DIR}/gpu-check.out'; [ $status -eq 0 ] && grep -q 'Parity: every batch the same bits' '${CMAKE_CURRENT_BINARY_DIR}/gpu-check.out' && grep -q '^| 30 | 4 |' '${CMAKE_CURRENT_BINARY_DIR}/gpu-check/table.md' && [ $(grep -c 'same bits' '${CMAKE_CURRENT_BINARY_DIR}/gpu-check/parity.log') -eq 8 ]")
set_tests_properties(GpuCheck.HostHalfRunsThroughTheScript PROPERTIES LABELS integration
    TIMEOUT 400)
