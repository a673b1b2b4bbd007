# Estimators: two-view geometry, resection, rotation averaging, the
# camera calibration, the image graph and its clusters, triangulation and
# the bundle-adjustment problem. They work on in-memory data and run no
# stage of their own.
add_library(deepaat_sfm
  bundle_adjustment.cc
  bundle_adjustment_subset.cc
  camera_calibration.cc
  clustering.cc
  image_graph.cc
  loss_function.cc
  observation_filters.cc
  relative_pose.cc
  resection.cc
  rotation_averaging.cc
  similarity_alignment.cc
  triangulation.cc
)
target_link_libraries(deepaat_sfm
  PUBLIC deepaat_scene Ceres::ceres Eigen3::Eigen opencv_core opencv_calib3d
  PRIVATE nlohmann_json::nlohmann_json)
# GCC 12 reports false 'maybe-uninitialized' inside Eigen's small solvers.
target_compile_options(deepaat_sfm PRIVATE -Wno-maybe-uninitialized)
