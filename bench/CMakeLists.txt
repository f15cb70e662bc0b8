# rodlab-bench: kernel and full-step timings against the plain reference loop.
add_executable(rodlab-bench rodlab_bench.c)
target_link_libraries(rodlab-bench PRIVATE rodlab_core)
