# Benchmarks (Google Benchmark). Results that matter are written as CSV under bench/results/
# by the scripts beside them, so that a regression shows in a diff.

# f(M): the model renderer's cost per pixel (paper Table 2), on built-in and real scenes.
add_executable(ibrac_fm_bench fm_bench.cpp)
target_link_libraries(ibrac_fm_bench PRIVATE ibrac_scene benchmark::benchmark TBB::tbb)
target_compile_definitions(ibrac_fm_bench PRIVATE IBRAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The codec on a camera path: bits, PSNR, speed, and ours against gzip -9 and zstd -19.
add_executable(ibrac_codec_bench codec_bench.cpp)
target_link_libraries(ibrac_codec_bench PRIVATE ibrac_scene ibrac_encoder ibrac_decoder ibrac_imageio
  CLI11::CLI11 ZLIB::ZLIB zstd::libzstd_shared)
set_target_properties(ibrac_codec_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# R_I: the plain walk against the hierarchical one, by the same harness.
add_executable(ibrac_ri_bench ri_bench.cpp)
target_link_libraries(ibrac_ri_bench PRIVATE ibrac_scene ibrac_encoder benchmark::benchmark)
set_target_properties(ibrac_ri_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# IBRAC against video codecs through ffmpeg (bench/video/run.sh), and the rate-distortion
# curves of the video transports (bench/rd/run.sh) on the same harness.
add_subdirectory(video)

# The Bjontegaard-delta code of bench/rd/report.py, on synthetic curves with known answers.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME bdrate COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/rd/bdrate_test.py)
endif()

# bench/bench_scene.h, shared by the codec benchmarks, is included from the source root.
target_include_directories(ibrac_codec_bench PRIVATE ${PROJECT_SOURCE_DIR})

# The preview depth's scale: bytes per record against the preview's PSNR (docs/results.md,
# "Preview depth").
add_executable(ibrac_preview_bench preview_bench.cpp)
target_link_libraries(ibrac_preview_bench PRIVATE ibrac_scene ibrac_encoder ibrac_decoder ibrac_imageio
  CLI11::CLI11)
set_target_properties(ibrac_preview_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_include_directories(ibrac_preview_bench PRIVATE ${PROJECT_SOURCE_DIR})

# What a transfer-function change costs the volume renderer, and its first frame after it.
add_executable(ibrac_volume_tf_bench volume_tf_bench.cpp)
target_link_libraries(ibrac_volume_tf_bench PRIVATE ibrac_scene benchmark::benchmark TBB::tbb)
target_compile_definitions(ibrac_volume_tf_bench PRIVATE IBRAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The decoder alone on a stream (issue 10): median decode ms per frame type; a binary for perf.
add_executable(ibrac_decode_bench decode_bench.cpp)
target_link_libraries(ibrac_decode_bench PRIVATE ibrac_decoder CLI11::CLI11)
set_target_properties(ibrac_decode_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# What a version-3 depth coder would buy: bytes of real references' depth under other predictors
# (docs/results.md, "Whole-stream bits (issue 9, session 9)").
add_executable(ibrac_depth_coder_bench depth_coder_bench.cpp)
target_link_libraries(ibrac_depth_coder_bench PRIVATE ibrac_scene ibrac_encoder CLI11::CLI11)
target_include_directories(ibrac_depth_coder_bench PRIVATE ${PROJECT_SOURCE_DIR})
set_target_properties(ibrac_depth_coder_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# Where a derived frame of builtin:mesh is wrong, by region (docs/results.md, "builtin:mesh's
# zoom at 36 dB").
add_executable(ibrac_zoom_error zoom/zoom_error.cpp)
target_link_libraries(ibrac_zoom_error PRIVATE ibrac_scene ibrac_imageio)
set_target_properties(ibrac_zoom_error PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
