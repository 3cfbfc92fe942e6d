# Bounded reads of untrusted files, plain and gzipped (file_reader.h): the one reader every
# loader uses. Server side (zlib).
add_library(ibrac_fileio STATIC file_reader.cpp file_format.cpp)
target_link_libraries(ibrac_fileio PUBLIC ibrac_base PRIVATE ZLIB::ZLIB)

add_executable(ibrac_fileio_test file_reader_test.cpp file_format_test.cpp)
target_link_libraries(ibrac_fileio_test PRIVATE ibrac_fileio GTest::gtest_main)
gtest_discover_tests(ibrac_fileio_test)
