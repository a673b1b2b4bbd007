find_package(GTest REQUIRED)
include(GoogleTest)

# Tests that need the real data sets in ../shared/data skip themselves with a
# message when it is absent (a user's fresh clone).
set(DEEPAAT_SHARED_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Real UAV data sets")
set(DEEPAAT_TEST_DATA_DIR "${CMAKE_SOURCE_DIR}/tests/data")

# Every test's main(): quiet glog unless DEEPAAT_TEST_VERBOSE=1 (test_main.cc).
add_library(deepaat_test_main STATIC test_main.cc)
target_link_libraries(deepaat_test_main PUBLIC deepaat_util GTest::gtest)

# deepaat_add_test(NAME LABEL unit|e2e SOURCES... LIBS ...): `unit` for
# in-process tests of the libraries (`ctest -L unit`, under a minute), `e2e`
# for those that run the `deepaat` or `colmap` binaries or the real data.
function(deepaat_add_test name)
  cmake_parse_arguments(ARG "" "LABEL" "SOURCES;LIBS" ${ARGN})
  if(NOT ARG_LABEL MATCHES "^(unit|e2e)$")
    message(FATAL_ERROR "deepaat_add_test(${name}): LABEL unit or e2e")
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest deepaat_test_main ${TCMALLOC_LIBRARY})
  target_compile_definitions(${name} PRIVATE
    DEEPAAT_SHARED_DATA_DIR="${DEEPAAT_SHARED_DATA_DIR}"
    DEEPAAT_TEST_DATA_DIR="${DEEPAAT_TEST_DATA_DIR}"
    DEEPAAT_BINARY="$<TARGET_FILE:deepaat>"
    DEEPAAT_TEST_CACHE_DIR="${CMAKE_BINARY_DIR}/test_cache"
    DEEPAAT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS ${ARG_LABEL})
endfunction()

add_subdirectory(colmap_ext)
add_subdirectory(scene)
add_subdirectory(sfm)
add_subdirectory(pipeline)
add_subdirectory(sim)
add_subdirectory(network)
add_subdirectory(workflow)
