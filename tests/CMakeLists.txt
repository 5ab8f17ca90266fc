find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(hopperdem_tests
  test_io.cpp
  test_contact_laws.cpp
  test_friction.cpp
  test_dynamics.cpp
  test_neighbors_geometry.cpp
  test_theory.cpp
  test_measure.cpp
)
target_link_libraries(hopperdem_tests PRIVATE hopperdem_core GTest::gtest_main)
gtest_discover_tests(hopperdem_tests DISCOVERY_TIMEOUT 60)

add_executable(hopperdem_cli_tests test_cli.cpp)
target_link_libraries(hopperdem_cli_tests PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(hopperdem_cli_tests PRIVATE HOPPERDEM_BINARY="$<TARGET_FILE:hopperdem>")
add_dependencies(hopperdem_cli_tests hopperdem)
gtest_discover_tests(hopperdem_cli_tests DISCOVERY_TIMEOUT 60)

# The plotting script (Debian's /usr/bin/python3 with python3-matplotlib).
add_test(NAME PlotScript.AllFiguresFromSyntheticRuns COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_plot.sh)
