add_library(deepaat_scene
  enu_frame.cc
  reconstruction.cc
  scene.cc
  scene_loader.cc
  tracks.cc
)
target_include_directories(deepaat_scene PUBLIC ${GeographicLib_INCLUDE_DIRS})
target_link_libraries(deepaat_scene PUBLIC colmap_ext Eigen3::Eigen ${GeographicLib_LIBRARIES})
