# The Python module: build/python/hopperdem/ is the package (`import hopperdem` with that folder
# on the path; scripts/setup.sh puts it there for Debian's /usr/bin/python3).
# NO_EXTRAS: no link-time optimisation (the engine it links is not built for it; LTO only
# lengthens the build) and no stripping; hidden symbols as pybind11 advises.
pybind11_add_module(hopperdem_python NO_EXTRAS module.cpp engine.cpp)
set_target_properties(hopperdem_python PROPERTIES OUTPUT_NAME _core CXX_VISIBILITY_PRESET hidden
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/hopperdem)
target_link_libraries(hopperdem_python PRIVATE hopperdem_core)
target_compile_definitions(hopperdem_python PRIVATE HOPPERDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The bindings at -O1, as the command line: they convert arguments and call the library (-O2).
target_compile_options(hopperdem_python PRIVATE -O1)
foreach(part __init__.py runs.py)
  configure_file(hopperdem/${part} ${CMAKE_BINARY_DIR}/python/hopperdem/${part} COPYONLY)
endforeach()

if(HOPPERDEM_BUILD_TESTS)
  # One ctest entry per pytest file, on one thread as the command-line tests (tests/CMakeLists.txt);
  # the longest of the suite, so they start first.
  file(GLOB python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(test_file ${python_tests})
    get_filename_component(name ${test_file} NAME_WE)
    add_test(NAME Python.${name}
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test_file})
    set_tests_properties(Python.${name} PROPERTIES COST 10 ENVIRONMENT
      "OMP_NUM_THREADS=1;PYTHONPATH=${CMAKE_BINARY_DIR}/python;HOPPERDEM_BINARY=$<TARGET_FILE:hopperdem>;HOPPERDEM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endforeach()
endif()
