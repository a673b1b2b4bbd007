deepaat_add_test(pipeline_unit_test LABEL unit
  SOURCES clustering_test.cc pipeline_stages_test.cc gps_outliers_test.cc mapper_flags_test.cc
          evaluation_test.cc global_refinement_test.cc sparse_model_conversion_test.cc
          ../sfm/synthetic_scene.cc
  LIBS deepaat_pipeline deepaat_io deepaat_mapper_flags nlohmann_json::nlohmann_json)
# End-to-end tests run the `deepaat` binary (and the real `colmap`).
deepaat_add_test(pipeline_mapper_test LABEL e2e
  SOURCES mapper_integration_test.cc mapper_bad_input_test.cc real_data_test.cc
          camera_calibration_test.cc
  LIBS deepaat_pipeline deepaat_sfm deepaat_sim colmap_ext nlohmann_json::nlohmann_json)
add_dependencies(pipeline_mapper_test deepaat)
deepaat_add_test(pipeline_gps_outlier_test LABEL e2e
  SOURCES gps_outlier_survey_test.cc
  LIBS deepaat_pipeline deepaat_sfm colmap_ext)
add_dependencies(pipeline_gps_outlier_test deepaat)
