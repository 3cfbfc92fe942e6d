# The video codec adapter of the video transports (docs/video-stream.md): libavcodec encoders
# and decoders in low-delay mode, the BT.709 conversion, containers for --video-out. Server side
# only; the standard-library decoder side (src/decoder/) never depends on it.
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil)
add_library(ibrac_video STATIC video_codec.cpp i420.cpp video_encoder.cpp video_decoder.cpp
  video_file_writer.cpp)
target_link_libraries(ibrac_video PUBLIC ibrac_base PRIVATE PkgConfig::LIBAV)

add_executable(ibrac_video_test video_test.cpp)
target_link_libraries(ibrac_video_test PRIVATE ibrac_video ibrac_imageio GTest::gtest_main)
gtest_discover_tests(ibrac_video_test DISCOVERY_TIMEOUT 60)
