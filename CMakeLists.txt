cmake_minimum_required(VERSION 3.18)
project(DeepAAT LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(glog REQUIRED)  # as COLMAP and GLOMAP log (colmap_ext/util/logging.h)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
find_package(GeographicLib REQUIRED)
find_package(SQLite3 REQUIRED)
# OFF: everything but `deepaat train` / `convert_weights` and the tests that
# compare with libtorch, built without libtorch installed.
option(DEEPAAT_WITH_TORCH "Build the libtorch half (training, reference tests)" ON)
if(DEEPAAT_WITH_TORCH)
  find_package(Torch REQUIRED)
endif()
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
# OpenBLAS's own cblas.h and library (sgemm of the native forward pass).
find_path(OPENBLAS_INCLUDE_DIR cblas.h
  PATHS /usr/include/x86_64-linux-gnu/openblas-pthread /usr/include/openblas REQUIRED NO_DEFAULT_PATH)
find_library(OPENBLAS_LIBRARY NAMES openblas
  PATHS /usr/lib/x86_64-linux-gnu/openblas-pthread REQUIRED)
find_package(Threads REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FLANN REQUIRED IMPORTED_TARGET flann)
find_library(TCMALLOC_LIBRARY NAMES tcmalloc_minimal libtcmalloc_minimal.so.4 REQUIRED)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

include_directories(${CMAKE_SOURCE_DIR})

add_subdirectory(colmap_ext)
add_subdirectory(mapper)
add_subdirectory(network)
add_subdirectory(mapper/cli)

enable_testing()
add_subdirectory(tests)
