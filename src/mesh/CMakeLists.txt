# Mesh scenes and their model renderer (Embree BVH, Whitted shading), mesh files via assimp.
# Server side.
add_library(ibrac_mesh STATIC mesh_geometry.cpp mesh_renderer.cpp mesh_loader.cpp
  isolated_reader.cpp builtin_mesh.cpp)
target_link_libraries(ibrac_mesh PUBLIC ibrac_render ibrac_base
  PRIVATE ibrac_fileio embree assimp::assimp TBB::tbb)

add_executable(ibrac_mesh_test mesh_renderer_test.cpp mesh_loader_test.cpp
  isolated_reader_test.cpp)
target_link_libraries(ibrac_mesh_test PRIVATE ibrac_mesh ibrac_fileio GTest::gtest_main)
gtest_discover_tests(ibrac_mesh_test)
