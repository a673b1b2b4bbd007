# The bottom layer (COLMAP's src/colmap/util): errors, logging, threads,
# timers, order statistics. Knows nothing of formats or the pipeline.
add_library(deepaat_util logging.cc math.cc)
target_link_libraries(deepaat_util PUBLIC Threads::Threads glog::glog)
