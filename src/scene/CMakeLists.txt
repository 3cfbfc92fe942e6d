# Scenes: turns a --scene spec into a model renderer (volume or mesh), the quality presets,
# and the camera paths every command flies (docs/camera-paths.md). Server side.
add_library(ibrac_scene STATIC render_settings.cpp scene.cpp camera_path.cpp)
target_link_libraries(ibrac_scene
  PUBLIC ibrac_render ibrac_volume ibrac_mesh
  PRIVATE ibrac_fileio nlohmann_json::nlohmann_json)

add_executable(ibrac_scene_test scene_test.cpp)
target_link_libraries(ibrac_scene_test PRIVATE ibrac_scene ibrac_fileio GTest::gtest_main)
# The real data sets, when scripts/get-data has fetched them; tests that need one skip otherwise.
target_compile_definitions(ibrac_scene_test PRIVATE IBRAC_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
gtest_discover_tests(ibrac_scene_test)
