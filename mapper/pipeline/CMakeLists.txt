# Controllers: the stages of Mapper::Solve that run the estimators of
# mapper/sfm and the network on the scene, and the run report.
add_library(deepaat_pipeline
  evaluation.cc
  global_refinement.cc
  gps_outliers.cc
  gps_pose_initializer.cc
  image_checks.cc
  initial_reconstruction.cc
  mapper.cc
  mapper_report.cc
  model_split.cc
  network_pose_initializer.cc
  pose_initializer.cc
  rotation_guard.cc
)
target_link_libraries(deepaat_pipeline PUBLIC
  deepaat_io
  deepaat_scene deepaat_sfm deepaat_network_api Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json)
