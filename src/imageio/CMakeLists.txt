# Image files: PNG read/write (libpng) and the PSNR that every quality figure uses. Server side.
add_library(ibrac_imageio STATIC png.cpp psnr.cpp)
target_link_libraries(ibrac_imageio PUBLIC ibrac_base PRIVATE PNG::PNG)

add_executable(ibrac_imageio_test imageio_test.cpp)
target_link_libraries(ibrac_imageio_test PRIVATE ibrac_imageio GTest::gtest_main)
gtest_discover_tests(ibrac_imageio_test)
