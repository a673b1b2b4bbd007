# The bottom layer (COLMAP's src/colmap/util): errors, threads, timers,
# order statistics. Knows nothing of formats or the pipeline.
add_library(deepaat_util math.cc)
target_link_libraries(deepaat_util PUBLIC Threads::Threads)
