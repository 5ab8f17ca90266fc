find_package(benchmark REQUIRED)
foreach(name bench_kernels bench_runs)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # the shared scenes
  target_link_libraries(${name} PRIVATE hopperdem_core benchmark::benchmark)
endforeach()
