find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(hopperdem_tests
  test_io.cpp
  test_contact_laws.cpp
  test_friction.cpp
  test_linear_tangential.cpp
  test_memory.cpp
  test_vector_pass.cpp
  test_mixed_precision.cpp
  test_dynamics.cpp
  test_rolling.cpp
  test_cohesion.cpp
  test_periodic.cpp
  test_chute.cpp
  test_run_cost.cpp
  test_mesh.cpp
  test_mesh_volume.cpp
  test_neighbors_geometry.cpp
  test_theory.cpp
  test_measure.cpp
  test_coarse_grain.cpp
  test_sizes.cpp
  test_clogging.cpp
  test_arch.cpp
  test_repose.cpp
  test_drum.cpp
  test_moving_walls.cpp
  test_checkpoint.cpp
  test_reproducibility.cpp
)
target_link_libraries(hopperdem_tests PRIVATE hopperdem_core GTest::gtest_main)
# The tests' own code at -O1: it builds scenes and compares; what it tests is the library,
# optimised as users get it. A quarter off each test file's compile (the same bits: no fused or
# reassociated arithmetic at any level).
target_compile_options(hopperdem_tests PRIVATE -O1)
set_target_properties(hopperdem_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)  # as the command line's
target_precompile_headers(hopperdem_tests PRIVATE ${HOPPERDEM_PRECOMPILED_HEADERS} <gtest/gtest.h>)
set_source_files_properties(test_vector_pass.cpp test_mixed_precision.cpp PROPERTIES COMPILE_DEFINITIONS "${HOPPERDEM_HWY_TARGETS}")  # the pass's targets
target_compile_definitions(hopperdem_tests PRIVATE HOPPERDEM_EXAMPLES="${PROJECT_SOURCE_DIR}/examples")
# ctest runs tests side by side. Threads that wait at a barrier for a thread of another test
# wait for a whole time slice, so the tests that run several threads take the lock "cores" and
# run one at a time; every other test runs one thread (OMP_NUM_THREADS=1, which a scenario's
# simulation.threads = 0 reads: the command line's and Python's tests too). COST: the longest
# start first, so that none is left to run alone at the end.
# Validation/*: the slow runs of the validation label (ctest -L validation), which .ci/run adds
# to the fast suite.
set(HOPPERDEM_THREADED_TESTS "Threads.*:*TwoThreads*:Fast/Reproducible.*")
# The rest run side by side, one thread each (a scenario's simulation.threads = 0 reads
# OMP_NUM_THREADS): two tests of two threads each on two cores waited on each other's barriers.
gtest_discover_tests(hopperdem_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-${HOPPERDEM_THREADED_TESTS}:Validation/*"
                     TEST_LIST hopperdem_serial_tests PROPERTIES ENVIRONMENT OMP_NUM_THREADS=1)
gtest_discover_tests(hopperdem_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "${HOPPERDEM_THREADED_TESTS}"
                     TEST_LIST hopperdem_threaded_tests PROPERTIES RESOURCE_LOCK cores)
gtest_discover_tests(hopperdem_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "Validation/*"
                     TEST_LIST hopperdem_validation_tests PROPERTIES RESOURCE_LOCK cores LABELS validation)

add_executable(hopperdem_cli_tests test_cli.cpp)
target_link_libraries(hopperdem_cli_tests PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_options(hopperdem_cli_tests PRIVATE -O1)
target_compile_definitions(hopperdem_cli_tests PRIVATE HOPPERDEM_BINARY="$<TARGET_FILE:hopperdem>"
                           HOPPERDEM_EXAMPLES="${PROJECT_SOURCE_DIR}/examples")
add_dependencies(hopperdem_cli_tests hopperdem)
gtest_discover_tests(hopperdem_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT OMP_NUM_THREADS=1 COST 3)

# The contact force built with fused multiply-adds, as -march=native and aarch64 builds are:
# its own executable, so that no plain instantiation of the templates replaces the fused one.
# Only where this machine runs -mfma code.
include(CheckCXXSourceRuns)
set(CMAKE_REQUIRED_FLAGS "-mfma -ffp-contract=fast")
check_cxx_source_runs("#include <cmath>
int main(int argc, char**) { volatile double a = argc; return std::fma(a, a, -1.0) == 0.0 ? 0 : 1; }" HOPPERDEM_RUNS_FMA)
unset(CMAKE_REQUIRED_FLAGS)
if(HOPPERDEM_RUNS_FMA)
  add_executable(hopperdem_fma_tests test_fused_multiply_add.cpp)
  target_compile_options(hopperdem_fma_tests PRIVATE -mfma -ffp-contract=fast)
  target_include_directories(hopperdem_fma_tests PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(hopperdem_fma_tests PRIVATE GTest::gtest_main fmt::fmt)
  gtest_discover_tests(hopperdem_fma_tests DISCOVERY_TIMEOUT 60)
endif()

# The folders' dependency order (docs/ARCHITECTURE.md): no include runs up it.
add_test(NAME Architecture.LowerFolderNeverIncludesAHigherOne
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scripts/check_layers.py ${CMAKE_SOURCE_DIR})

# docs/settings.md is `hopperdem settings`' output: regenerated with each registry change.
add_test(NAME Docs.SettingsReferenceIsCurrent
         COMMAND bash -c "$<TARGET_FILE:hopperdem> settings | diff -u ${CMAKE_SOURCE_DIR}/docs/settings.md -")

# The plotting script (Debian's /usr/bin/python3 with python3-matplotlib): each synthetic run
# folder's figures a test of its own, so that they run side by side (40 s in one).
foreach(case "2" "3" "2 --flat" "3 --flat" "3 --mesh" "2 --flat --arch cohesive" "3 --arch clog")
  string(REPLACE " --" "_" name "${case}")
  string(REPLACE " " "_" name "${name}")
  add_test(NAME PlotScript.AllFiguresFromSyntheticRun_${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_plot.sh figures "${case}")
  set_tests_properties(PlotScript.AllFiguresFromSyntheticRun_${name} PROPERTIES COST 5)
endforeach()
add_test(NAME PlotScript.SparseFolderArchesSweepsAndFifoIndex COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_plot.sh others)
set_tests_properties(PlotScript.SparseFolderArchesSweepsAndFifoIndex PROPERTIES COST 5)

# The ranks' tests: their own main (MPI), run under mpirun on 1 to 4 ranks (oversubscribed on
# this 2-core machine), one at a time.
if(MPI_CXX_FOUND)
  add_executable(hopperdem_mpi_tests test_mpi.cpp)
  target_link_libraries(hopperdem_mpi_tests PRIVATE hopperdem_core GTest::gtest)
  target_compile_options(hopperdem_mpi_tests PRIVATE -O1)
  foreach(ranks 1 2 3 4)
    add_test(NAME Ranks.OnRanks${ranks}
             COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks} --oversubscribe --allow-run-as-root
                     $<TARGET_FILE:hopperdem_mpi_tests>)
    # One thread per rank: the ranks already oversubscribe the cores.
    set_tests_properties(Ranks.OnRanks${ranks} PROPERTIES RESOURCE_LOCK cores ENVIRONMENT "OMP_NUM_THREADS=1")
  endforeach()
  # Three and four ranks on two cores: a minute together, in the validation label.
  set_tests_properties(Ranks.OnRanks3 Ranks.OnRanks4 PROPERTIES LABELS validation)
  add_test(NAME Ranks.CommandLineUnderMpirun
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_mpirun.sh $<TARGET_FILE:hopperdem> ${MPIEXEC_EXECUTABLE}
                   ${PROJECT_SOURCE_DIR}/examples/paper-2d-ff.toml)
  set_tests_properties(Ranks.CommandLineUnderMpirun PROPERTIES RESOURCE_LOCK cores LABELS validation)
  add_test(NAME Ranks.PaperDischargeOn2And4Ranks
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_mpi_discharge.sh $<TARGET_FILE:hopperdem> ${MPIEXEC_EXECUTABLE}
                   ${PROJECT_SOURCE_DIR}/examples)
  # Alone: ranks that oversubscribe the cores slow down tenfold beside other work.
  set_tests_properties(Ranks.PaperDischargeOn2And4Ranks PROPERTIES RUN_SERIAL TRUE TIMEOUT 1800 LABELS validation)
endif()
