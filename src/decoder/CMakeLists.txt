# The decoder side: stream parsing, the image-based renderer R_I, residual decoding.
# Standard library only (it links nothing but ibrac_base); web/wasm compiles the same sources
# with emscripten.
add_library(ibrac_decoder STATIC bitstream.cpp record_framing.cpp video_stream.cpp decoder.cpp
  epipolar_walk.cpp walk_lanes.cpp segment_lanes.cpp multi_reference.cpp view_dependent.cpp
  magnification.cpp quick_preview.cpp row_pool.cpp reference_choice.cpp)
target_link_libraries(ibrac_decoder PUBLIC ibrac_base)
if(NOT EMSCRIPTEN)
  find_package(Threads REQUIRED)
  target_link_libraries(ibrac_decoder PRIVATE Threads::Threads)
endif()

# The decoder's own tests: known answers (crc32, range-coder bytes, R_I on synthetic references)
# that need nothing but the decoder, so they link nothing but ibrac_decoder and GTest.
if(NOT EMSCRIPTEN)
  add_executable(ibrac_decoder_test crc32_test.cpp range_decoder_test.cpp epipolar_walk_test.cpp
                                   preview_fill_test.cpp multi_reference_test.cpp
                                   magnification_test.cpp reference_test.cpp
                                   quick_preview_test.cpp orbit_view_test.cpp
                                   predicted_frame_test.cpp)
  target_link_libraries(ibrac_decoder_test PRIVATE ibrac_decoder GTest::gtest_main)
  gtest_discover_tests(ibrac_decoder_test DISCOVERY_TIMEOUT 60)
endif()
