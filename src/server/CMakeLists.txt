# server layer: see docs/architecture.md. `ibrac serve`'s HTTP + WebSocket server (Boost.Beast).
# web_server.cpp is the only translation unit that sees Beast (it compiles for most of a
# minute); the protocol and the file lookup are plain C++ and unit-tested on their own.
add_library(ibrac_server STATIC web_server.cpp fair_scheduler.cpp protocol.cpp slice_protocol.cpp
  static_files.cpp access.cpp frame_header.cpp session_stream.cpp ibrac_session_stream.cpp
  video_session_stream.cpp background_references.cpp idle_references.cpp
  reference_slots.cpp references_ahead.cpp)
target_link_libraries(ibrac_server
  PUBLIC ibrac_encoder ibrac_volume
  PRIVATE ibrac_scene ibrac_web_assets Boost::headers Threads::Threads TBB::tbb
          nlohmann_json::nlohmann_json)

add_executable(ibrac_server_test server_test.cpp)
target_link_libraries(ibrac_server_test PRIVATE ibrac_server ibrac_scene GTest::gtest_main)
gtest_discover_tests(ibrac_server_test)

add_executable(ibrac_fair_scheduler_test fair_scheduler_test.cpp)
target_link_libraries(ibrac_fair_scheduler_test PRIVATE ibrac_server GTest::gtest_main)
gtest_discover_tests(ibrac_fair_scheduler_test)

add_executable(ibrac_idle_references_test idle_references_test.cpp)
target_link_libraries(ibrac_idle_references_test PRIVATE ibrac_server ibrac_scene GTest::gtest_main)
gtest_discover_tests(ibrac_idle_references_test)
