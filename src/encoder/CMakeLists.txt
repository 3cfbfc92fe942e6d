# The encoder: reference policy, R_M on the residual, the range encoder. Server side; it uses
# the decoder's own R_I and models, so the two cannot disagree.
add_library(ibrac_encoder STATIC encoder.cpp frame_stats_writer.cpp rate_control.cpp references_ahead.cpp second_reference.cpp video_stream_encoder.cpp)
target_link_libraries(ibrac_encoder PUBLIC ibrac_decoder ibrac_render ibrac_video)

# Codec tests: they need both directions, and real renderers for the scenes they encode.
add_executable(ibrac_codec_test frame_stats_writer_test.cpp range_coder_test.cpp classification_test.cpp roundtrip_test.cpp damaged_stream_test.cpp reference_policy_test.cpp video_stream_test.cpp rest_cancel_test.cpp prediction_test.cpp references_ahead_test.cpp near_lossless_test.cpp rate_control_test.cpp two_references_test.cpp view_dependent_test.cpp deferred_check_test.cpp residual_neighbours_test.cpp second_reference_test.cpp uncoded_frame_test.cpp)
target_link_libraries(ibrac_codec_test PRIVATE ibrac_encoder ibrac_scene ibrac_imageio GTest::gtest_main)
gtest_discover_tests(ibrac_codec_test DISCOVERY_TIMEOUT 60)
