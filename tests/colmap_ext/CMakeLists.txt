deepaat_add_test(colmap_ext_tests
  SOURCES
    camera_models_test.cc
    database_test.cc
    bad_input_test.cc
    model_io_test.cc
  LIBS colmap_ext SQLite::SQLite3)
# The tests run `deepaat database_info` and the real `colmap`.
add_dependencies(colmap_ext_tests deepaat)
