# IBRAC against MPEG-2, H.264, H.265 and AV1 (Debian's ffmpeg, run as a program) on a camera
# path; bench/video/run.sh writes bench/results/video_*.csv. Not part of CTest: it runs for
# minutes and needs the ffmpeg and ffprobe programs.
add_executable(ibrac_video_bench video_bench.cpp ibrac_codec.cpp ffmpeg_codec.cpp
  ibrac_program_codec.cpp truth_cache.cpp)
target_link_libraries(ibrac_video_bench PRIVATE ibrac_scene ibrac_encoder ibrac_decoder ibrac_imageio
  CLI11::CLI11 nlohmann_json::nlohmann_json)
set_target_properties(ibrac_video_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_include_directories(ibrac_video_bench PRIVATE ${PROJECT_SOURCE_DIR})
# The video transports' colour conversion for the rd set's ffmpeg codecs (src/video/i420.h).
if(TARGET ibrac_video)
  target_link_libraries(ibrac_video_bench PRIVATE ibrac_video)
  target_compile_definitions(ibrac_video_bench PRIVATE IBRAC_BENCH_VIDEO_COLOUR)
endif()
