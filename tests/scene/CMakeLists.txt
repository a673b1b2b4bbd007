deepaat_add_test(scene_test LABEL unit
  SOURCES enu_frame_test.cc scene_loader_test.cc tracks_test.cc union_find_test.cc
  LIBS deepaat_scene)
