add_library(deepaat_sfm
  bundle_adjustment.cc
  bundle_adjustment_subset.cc
  global_refinement.cc
  loss_function.cc
  observation_filters.cc
  evaluation.cc
  similarity_alignment.cc
  triangulation.cc
)
target_link_libraries(deepaat_sfm
  PUBLIC deepaat_scene Ceres::ceres
  PRIVATE nlohmann_json::nlohmann_json)
# GCC 12 reports false 'maybe-uninitialized' inside Eigen's small solvers.
target_compile_options(deepaat_sfm PRIVATE -Wno-maybe-uninitialized)
