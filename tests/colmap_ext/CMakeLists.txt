deepaat_add_test(colmap_ext_tests LABEL e2e
  SOURCES
    camera_models_test.cc
    database_test.cc
    bad_input_test.cc
    model_io_test.cc
    geometry_test.cc
  LIBS colmap_ext SQLite::SQLite3)
# The tests run `deepaat database_info` and the real `colmap`.
add_dependencies(colmap_ext_tests deepaat)
# The five COLMAP database layouts, on the real colmap's database of the
# bundled sample rewritten by layout_converter.h; runs `deepaat mapper`.
deepaat_add_test(database_layouts_test LABEL e2e
  SOURCES database_layouts_test.cc colmap4_fixture_test.cc
  LIBS deepaat_scene colmap_ext SQLite::SQLite3)
add_dependencies(database_layouts_test deepaat)
