find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(Threads REQUIRED)

add_library(deepaat_sim
  descriptors.cc
  flight_plan.cc
  flight_plan_plot.cc
  gps_model.cc
  ground_truth.cc
  matching.cc
  observations.cc
  simulation_options.cc
  survey.cc
  survey_writer.cc
  terrain.cc
)
target_include_directories(deepaat_sim PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(deepaat_sim PUBLIC colmap_ext deepaat_scene Eigen3::Eigen
                      PRIVATE ${OpenCV_LIBS} Threads::Threads)
