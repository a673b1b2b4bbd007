# Torch-free half: what the mapper builds, reads, loads and runs (the
# weights file and the native forward pass).
add_library(deepaat_network_api
  architecture.cc
  blas_threads.cc
  cluster.cc
  native_layers.cc
  native_network.cc
  native_ops.cc
  pose_network.cc
  rotation_representation.cc
  torch_module.cc
  weights_file.cc
)
target_compile_definitions(deepaat_network_api PRIVATE
  DEEPAAT_NETWORK_WEIGHTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/weights")
target_include_directories(deepaat_network_api PRIVATE ${OPENBLAS_INCLUDE_DIR})
target_link_libraries(deepaat_network_api
  PUBLIC deepaat_scene colmap_ext nlohmann_json::nlohmann_json
  PRIVATE OpenSSL::Crypto ${OPENBLAS_LIBRARY} ${CMAKE_DL_LIBS})

if(NOT DEEPAAT_WITH_TORCH)
  return()
endif()
# On the one file that loads the module: the others compile alike with and
# without libtorch (the torch-free build test takes them from the cache).
set_source_files_properties(torch_module.cc PROPERTIES
  COMPILE_DEFINITIONS DEEPAAT_TORCH_MODULE_PATH="$<TARGET_FILE:deepaat_torch>")

# libtorch half: the libtorch model, its training, the version-2 reader;
# tests and tools link it directly.
add_library(deepaat_network
  torch_threads.cc
  training.cc
  training_data.cc
  sparse.cc
  torch_inference.cc
  torch_model.cc
  rotation_tensors.cc
  tensors.cc
  torch_weights.cc
)
target_link_libraries(deepaat_network PUBLIC
  deepaat_network_api deepaat_sfm deepaat_io ${TORCH_LIBRARIES} PkgConfig::FLANN nlohmann_json::nlohmann_json)

# The run-time module `deepaat` loads (torch_module.h). Only its entry point
# is exported; the static libraries inside stay private to it.
add_library(deepaat_torch MODULE torch_module_entry.cc train_command.cc convert_weights_command.cc)
target_link_libraries(deepaat_torch PRIVATE deepaat_network CLI11::CLI11)
set_target_properties(deepaat_torch PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET hidden)
target_link_options(deepaat_torch PRIVATE -Wl,--exclude-libs,ALL)
install(TARGETS deepaat_torch LIBRARY DESTINATION lib/deepaat)

# Benchmark tool for scripts/bench_network.sh (not part of the product CLI).
add_executable(deepaat_bench_network tools/bench_network.cc)
target_link_libraries(deepaat_bench_network PRIVATE deepaat_network CLI11::CLI11 ${TCMALLOC_LIBRARY})
