# Benchmarks (Google Benchmark). Results that matter are written as CSV under bench/results/
# by the scripts beside them, so that a regression shows in a diff.

# f(M): the model renderer's cost per pixel (paper Table 2), on built-in and real scenes.
add_executable(ibrac_fm_bench fm_bench.cpp)
target_link_libraries(ibrac_fm_bench PRIVATE ibrac_scene benchmark::benchmark TBB::tbb)
target_compile_definitions(ibrac_fm_bench PRIVATE IBRAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
