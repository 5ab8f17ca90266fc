# libFuzzer targets (clang only: configure with -DCMAKE_CXX_COMPILER=clang++ -DHOPPERDEM_FUZZ=ON;
# scripts/sanitize.sh does, and runs them on the corpus kept in fuzz/corpus/).
foreach(target fuzz_scenario fuzz_particle_csv fuzz_checkpoint)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE hopperdem_core)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
