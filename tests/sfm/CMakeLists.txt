deepaat_add_test(sfm_test LABEL unit
  SOURCES synthetic_scene.cc triangulation_test.cc bundle_adjustment_test.cc
          similarity_alignment_test.cc reprojection_cost_test.cc
          parallel_test.cc
  LIBS deepaat_sfm deepaat_pipeline nlohmann_json::nlohmann_json)

# Benchmark helper (scripts/bench_ba.sh), not a test.
add_executable(perturb_model perturb_model.cc synthetic_scene.cc)
target_link_libraries(perturb_model PRIVATE deepaat_sfm deepaat_io ${TCMALLOC_LIBRARY})
