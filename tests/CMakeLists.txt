find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(hopperdem_tests
  test_io.cpp
)
target_link_libraries(hopperdem_tests PRIVATE hopperdem_core GTest::gtest_main)
gtest_discover_tests(hopperdem_tests DISCOVERY_TIMEOUT 60)
