add_library(deepaat_pipeline
  image_graph.cc
  clustering.cc
  pose_initializer.cc
  gps_pose_initializer.cc
  camera_calibration.cc
  relative_pose.cc
  rotation_averaging.cc
  rotation_guard.cc
  network_pose_initializer.cc
  initial_reconstruction.cc
  image_checks.cc
  resection.cc
  gps_outliers.cc
  point_colors.cc
  model_output.cc
  mapper.cc
  mapper_report.cc
)
target_link_libraries(deepaat_pipeline PUBLIC
  deepaat_scene deepaat_sfm deepaat_network_api Eigen3::Eigen opencv_core opencv_imgcodecs opencv_calib3d
  PRIVATE nlohmann_json::nlohmann_json)
