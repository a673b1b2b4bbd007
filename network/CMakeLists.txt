add_library(deepaat_network
  cluster.cc
  cpu_threads.cc
  training.cc
  training_data.cc
  sparse.cc
  inference.cc
  model.cc
  tensors.cc
  weights.cc
)
target_compile_definitions(deepaat_network PRIVATE
  DEEPAAT_NETWORK_WEIGHTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/weights")
target_link_libraries(deepaat_network PUBLIC
  deepaat_scene colmap_ext ${TORCH_LIBRARIES} PkgConfig::FLANN nlohmann_json::nlohmann_json
  PRIVATE ${CMAKE_DL_LIBS})

# Benchmark tool for scripts/bench_network.sh (not part of the product CLI).
add_executable(deepaat_bench_network tools/bench_network.cc)
target_link_libraries(deepaat_bench_network PRIVATE deepaat_network CLI11::CLI11 ${TCMALLOC_LIBRARY})
