find_package(GTest REQUIRED)
include(GoogleTest)

# Tests that need the real data sets in ../shared/data skip themselves with a
# message when it is absent (a user's fresh clone).
set(DEEPAAT_SHARED_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Real UAV data sets")
set(DEEPAAT_TEST_DATA_DIR "${CMAKE_SOURCE_DIR}/tests/data")

# Every test's main(): quiet glog unless DEEPAAT_TEST_VERBOSE=1 (test_main.cc).
add_library(deepaat_test_main STATIC test_main.cc)
target_link_libraries(deepaat_test_main PUBLIC deepaat_util GTest::gtest)

# deepaat_add_test(NAME SOURCES... LIBS ...)
function(deepaat_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest deepaat_test_main ${TCMALLOC_LIBRARY})
  target_compile_definitions(${name} PRIVATE
    DEEPAAT_SHARED_DATA_DIR="${DEEPAAT_SHARED_DATA_DIR}"
    DEEPAAT_TEST_DATA_DIR="${DEEPAAT_TEST_DATA_DIR}"
    DEEPAAT_BINARY="$<TARGET_FILE:deepaat>"
    DEEPAAT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()

add_subdirectory(colmap_ext)
add_subdirectory(scene)
add_subdirectory(sfm)
add_subdirectory(pipeline)
add_subdirectory(sim)
add_subdirectory(network)
add_subdirectory(workflow)
