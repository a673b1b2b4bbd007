find_package(OpenCV REQUIRED COMPONENTS core)
deepaat_add_test(sim_test LABEL e2e
  SOURCES survey_statistics_test.cc survey_writer_test.cc
  LIBS deepaat_sim colmap_ext deepaat_scene)
deepaat_add_test(sim_randomization_test LABEL unit
  SOURCES domain_randomization_test.cc
  LIBS deepaat_sim colmap_ext)
deepaat_add_test(sim_colmap_mapper_test LABEL e2e
  SOURCES colmap_mapper_test.cc
  LIBS deepaat_sim deepaat_sfm deepaat_io colmap_ext)
deepaat_add_test(sim_render_test LABEL e2e
  SOURCES render_test.cc
  LIBS deepaat_sim colmap_ext deepaat_scene opencv_core)
