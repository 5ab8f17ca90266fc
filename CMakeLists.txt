cmake_minimum_required(VERSION 3.20)
project(hopperdem VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HOPPERDEM_BUILD_TESTS "Build the test suite" ON)
option(HOPPERDEM_BUILD_BENCHMARKS "Build the benchmarks (bench/)" ON)
option(HOPPERDEM_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HOPPERDEM_FUZZ "Build the libFuzzer targets (fuzz/; clang only)" OFF)
option(HOPPERDEM_MPI "Run over MPI ranks (OpenMPI, libopenmpi-dev) when found" ON)
option(HOPPERDEM_PYTHON "Build the Python module (pybind11-dev, python3-dev) when found" ON)

find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(fmt REQUIRED)
find_package(ZLIB REQUIRED)  # CRC-32 of checkpoints
find_package(OpenMP)
find_package(hwy REQUIRED)  # Google Highway: the vector pair pass, dispatched at run time
find_package(assimp REQUIRED)  # STL files of mesh walls
if(HOPPERDEM_MPI)
  find_package(MPI COMPONENTS CXX)  # optional: without it there is one rank
endif()

add_compile_options(-Wall -Wextra -Wpedantic)
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  # & and | on bools in the neighbour search are on purpose: branchless (neighbor_list.hpp).
  add_compile_options(-Wno-bitwise-instead-of-logical)
endif()
# sqrt as one instruction: no errno to set (the results are the same, correctly rounded).
add_compile_options(-fno-math-errno)
# No fused multiply-adds unless the code asks: g++ fuses a*b + c by default wherever the target
# has FMA (the vector pass's AVX2/AVX-512 targets, aarch64, -march=native), and a fused result
# rounds differently. Unfused, the vector pass gives the scalar loop's bits on every machine.
add_compile_options(-ffp-contract=off)
# The vector pass is compiled for AVX-512, AVX2 and the scalar baseline only, not SSSE3 and SSE4
# as well: each target instantiates every combination of the contact's four slots, and the two
# were 2 of the 5 targets' compile time and memory (a CPU without AVX2 runs the scalar target,
# with the same bits). The sanitized build (scripts/sanitize.sh) leaves out AVX-512 too:
# instrumented, the pass took over 20 minutes to compile; AVX2 and the scalar target are still two
# to compare. HOPPERDEM_HWY_TARGETS goes to the files that include Highway (the pass and the test
# that enumerates its targets), which must agree.
if(HOPPERDEM_SANITIZE)
  set(HOPPERDEM_HWY_TARGETS "HWY_DISABLED_TARGETS=(HWY_SSSE3|HWY_SSE4|HWY_AVX3)")
else()
  set(HOPPERDEM_HWY_TARGETS "HWY_DISABLED_TARGETS=(HWY_SSSE3|HWY_SSE4)")
endif()

if(HOPPERDEM_SANITIZE OR HOPPERDEM_FUZZ)
  # Any undefined behaviour is an error that stops the test, not a message that scrolls past.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # But for pointer-overflow in the pair passes: with it, clang 14 took 8 minutes for the double
  # pass and over 40 for the mixed one (the dispatch's every model combination, inlined), and
  # CI's time ran out; without it, 1.5 and 2 minutes. ASan still checks every access there.
  set(HOPPERDEM_KERNEL_OPTIONS -fno-sanitize=pointer-overflow)
endif()
if(HOPPERDEM_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# The engine: everything but the command line.
add_library(hopperdem_core
  src/hopperdem/contact/contact_batch.cpp
  src/hopperdem/contact/pair_kernel.cpp
  src/hopperdem/contact/pair_kernel_mixed.cpp
  src/hopperdem/io/atomic_file.cpp
  src/hopperdem/io/checkpoint.cpp
  src/hopperdem/io/stl.cpp
  src/hopperdem/io/particle_csv.cpp
  src/hopperdem/io/vtk.cpp
  src/hopperdem/session/settings.cpp
  src/hopperdem/session/scenario.cpp
  src/hopperdem/session/build_settings.cpp
  src/hopperdem/parallel/communicator.cpp
  src/hopperdem/geometry/container_geometry.cpp
  src/hopperdem/geometry/hopper.cpp
  src/hopperdem/geometry/mesh.cpp
  src/hopperdem/geometry/mesh_volume.cpp
  src/hopperdem/geometry/wall_motion.cpp
  src/hopperdem/measure/coarse_grain.cpp
  src/hopperdem/measure/field_map.cpp
  src/hopperdem/measure/repose.cpp
  src/hopperdem/measure/drum.cpp
  src/hopperdem/sim/engine.cpp
  src/hopperdem/sim/engine_state.cpp
  src/hopperdem/sim/engine_walls.cpp
  src/hopperdem/sim/simulation.cpp
  src/hopperdem/sim/placement.cpp
  src/hopperdem/sim/time_step.cpp
  src/hopperdem/session/memory.cpp
  src/hopperdem/session/run_cost.cpp
  src/hopperdem/session/run.cpp
  src/hopperdem/session/run_report.cpp
  src/hopperdem/session/run_files.cpp
  src/hopperdem/session/run_summary.cpp
)
set_source_files_properties(src/hopperdem/contact/pair_kernel.cpp src/hopperdem/contact/pair_kernel_mixed.cpp PROPERTIES
  COMPILE_DEFINITIONS "${HOPPERDEM_HWY_TARGETS}" COMPILE_OPTIONS "${HOPPERDEM_KERNEL_OPTIONS}")
# Precompiled: the libraries' headers that most files include. Parsed anew in each of some 80
# files (JSON and gtest 1-2 s each, fmt, TOML, the standard library), they were a third of a
# test's or a command's compile time. Not in the pair kernels: Highway compiles each once per
# instruction set by including it again.
set(HOPPERDEM_PRECOMPILED_HEADERS <algorithm> <array> <cmath> <cstdint> <filesystem> <fstream> <functional>
    <iostream> <map> <memory> <numbers> <optional> <random> <stdexcept> <string> <string_view> <variant> <vector>
    <fmt/format.h> <nlohmann/json.hpp>)
target_precompile_headers(hopperdem_core PRIVATE ${HOPPERDEM_PRECOMPILED_HEADERS})
set_source_files_properties(src/hopperdem/contact/pair_kernel.cpp src/hopperdem/contact/pair_kernel_mixed.cpp
                            PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
target_include_directories(hopperdem_core PUBLIC src)
# The Python module links it into a shared object.
set_target_properties(hopperdem_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_definitions(hopperdem_core PUBLIC
  HOPPERDEM_VERSION="${PROJECT_VERSION}" HOPPERDEM_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
target_link_libraries(hopperdem_core PUBLIC tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json fmt::fmt ZLIB::ZLIB
                      hwy::hwy assimp::assimp)
if(OpenMP_CXX_FOUND)
  target_link_libraries(hopperdem_core PUBLIC OpenMP::OpenMP_CXX)
endif()
if(MPI_CXX_FOUND)
  target_link_libraries(hopperdem_core PUBLIC MPI::MPI_CXX)
  target_compile_definitions(hopperdem_core PUBLIC HOPPERDEM_HAVE_MPI)
endif()

# The command line: main.cpp, one file per subcommand in app/commands/, and what the commands
# that run several scenarios share.
add_executable(hopperdem
  app/main.cpp
  app/commands/registry.cpp
  app/commands/run.cpp
  app/commands/resume.cpp
  app/commands/run_and_resume.cpp
  app/commands/check.cpp
  app/commands/shape.cpp
  app/commands/settings.cpp
  app/commands/plot.cpp
  app/commands/reproduce.cpp
  app/commands/sweep.cpp
  app/commands/study.cpp
  app/commands/child_run_options.cpp
  app/child_runs.cpp
  app/paper_figures.cpp
  app/reproduce.cpp
  app/sweep.cpp
  app/clogging_study.cpp
)
target_link_libraries(hopperdem PRIVATE hopperdem_core CLI11::CLI11)
target_precompile_headers(hopperdem PRIVATE ${HOPPERDEM_PRECOMPILED_HEADERS} <CLI/CLI.hpp>)
# The command line's own code at -O1: it parses options and runs scenarios; the engine it calls
# is the library's, at -O2. CLI11 (a header-only 2.1) compiles its virtual functions into each
# file that makes a CLI::App, and -O1 takes 35-40 % off each of these 18 files.
target_compile_options(hopperdem PRIVATE -O1)
# In batches of 6 files (a unity build): each file alone compiles CLI11 and the library's
# templates again; 15 of them took 74 s of CPU one by one and 22.5 s in three batches.
set_target_properties(hopperdem PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)
# Where examples/ and scripts/ live when the binary is not inside the source tree.
target_compile_definitions(hopperdem PRIVATE HOPPERDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(HOPPERDEM_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

if(HOPPERDEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(HOPPERDEM_FUZZ)
  add_subdirectory(fuzz)
endif()

# Not under the sanitizers: Python would need their runtime preloaded.
if(HOPPERDEM_PYTHON AND NOT HOPPERDEM_SANITIZE AND NOT HOPPERDEM_FUZZ)
  # Debian's interpreter, with its numpy and pytest, rather than whichever python3 is first on PATH.
  if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python COMPONENTS Interpreter Development.Module)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG)
  if(Python_FOUND AND pybind11_FOUND)
    add_subdirectory(python)
  else()
    message(STATUS "hopperdem: no Python module (needs pybind11-dev and python3-dev)")
  endif()
endif()
