# The mapper's flags and run, apart so that tests parse and run them
# in-process.
add_library(deepaat_mapper_flags mapper_flags.cc mapper_run.cc option_flags.cc)
target_link_libraries(deepaat_mapper_flags
  PUBLIC deepaat_pipeline deepaat_io deepaat_network_api colmap_ext CLI11::CLI11
  PRIVATE nlohmann_json::nlohmann_json)

add_executable(deepaat
  main.cc
  database_info_command.cc
  mapper_command.cc
  predict_command.cc
  simulate_command.cc
  label_command.cc
  evaluate_command.cc
  bundle_adjuster_command.cc
  torch_module_commands.cc
)
target_link_libraries(deepaat PRIVATE deepaat_mapper_flags colmap_ext deepaat_scene deepaat_sfm deepaat_pipeline deepaat_sim deepaat_io deepaat_network_api CLI11::CLI11 ${TCMALLOC_LIBRARY})
# `train` and `convert_weights` run from the torch module, loaded at run time.
if(DEEPAAT_WITH_TORCH)
  add_dependencies(deepaat deepaat_torch)
endif()
install(TARGETS deepaat RUNTIME DESTINATION bin)
