find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(Threads REQUIRED)
pkg_check_modules(EXIV2 REQUIRED IMPORTED_TARGET exiv2)

add_library(deepaat_sim
  descriptors.cc
  domain_randomization.cc
  drone_exif.cc
  flight_plan.cc
  flight_plan_plot.cc
  gps_model.cc
  ground_truth.cc
  matching.cc
  observations.cc
  photo_labels.cc
  procedural_texture.cc
  rendered_survey_writer.cc
  renderer.cc
  simulation_options.cc
  simulation_options_io.cc
  survey.cc
  survey_writer.cc
  terrain.cc
)
target_include_directories(deepaat_sim PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(deepaat_sim PUBLIC colmap_ext deepaat_scene Eigen3::Eigen
                      PRIVATE ${OpenCV_LIBS} Threads::Threads PkgConfig::EXIV2
                      nlohmann_json::nlohmann_json)
# exiv2 0.27's headers use std::auto_ptr.
set_source_files_properties(drone_exif.cc PROPERTIES COMPILE_OPTIONS -Wno-deprecated-declarations)
