add_subdirectory(util)

add_library(colmap_ext
  camera_models.cc
  database.cc
  database_sensors.cc
  database_writer.cc
  model.cc
  model_io.cc
  model_io_binary.cc
  model_io_text.cc
  rigs_frames_io.cc
)
target_link_libraries(colmap_ext PUBLIC deepaat_util Eigen3::Eigen SQLite::SQLite3)
