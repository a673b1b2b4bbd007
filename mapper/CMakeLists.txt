# mapper/ holds several libraries so that network/ can link the scene types
# below it without a cycle: scene <- sfm <- sim;  scene <- network_api <- pipeline
# (the network's libtorch half is a run-time module, network/torch_module.h).
add_subdirectory(scene)
add_subdirectory(sfm)
add_subdirectory(sim)
add_subdirectory(pipeline)
add_subdirectory(io)
