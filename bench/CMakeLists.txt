# Built only when asked (`cmake --build build --target benchmarks`): not part of the build that
# the tests and a run need.
add_custom_target(benchmarks)
find_package(benchmark REQUIRED)
foreach(name bench_kernels bench_runs)
  add_executable(${name} EXCLUDE_FROM_ALL ${name}.cpp)
  add_dependencies(benchmarks ${name})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # the shared scenes
  target_link_libraries(${name} PRIVATE hopperdem_core benchmark::benchmark)
endforeach()
