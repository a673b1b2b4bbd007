# Output at the edge: the model writer (staged, renamed into place) and the
# points' colours read from the images.
add_library(deepaat_io model_writer.cc observation_labels.cc point_colors.cc
  sparse_model_conversion.cc)
target_link_libraries(deepaat_io PUBLIC deepaat_scene colmap_ext opencv_core opencv_imgcodecs)
