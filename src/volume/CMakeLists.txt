# volume layer (server side): loaders, transfer functions and the volume ray caster.
# See docs/architecture.md. Data-format libraries stay PRIVATE: nothing above this folder
# sees libnifti or teem.
# Debian 12's NIFTIConfig.cmake names /usr/lib/libznz.so.3.0.0, which the package does not
# ship (the libraries are in the multiarch folder), so the libraries are found directly.
find_path(NIFTI_INCLUDE_DIR nifti1_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(NIFTI_IO_LIBRARY niftiio REQUIRED)
find_library(NIFTI_ZNZ_LIBRARY znz REQUIRED)
find_path(TEEM_INCLUDE_DIR teem/nrrd.h REQUIRED)
find_library(TEEM_LIBRARY teem PATHS /usr/lib REQUIRED)

add_library(ibrac_volume STATIC
  builtin_volume.cpp
  transfer_function.cpp
  volume_io.cpp
  volume_io_nifti.cpp
  volume_io_nrrd.cpp
  segment_table.cpp
  volume_io_util.cpp
  volume_renderer.cpp
  volume_scene.cpp
  volume_slice.cpp)
target_link_libraries(ibrac_volume
  PUBLIC ibrac_render ibrac_base
  PRIVATE ibrac_fileio TBB::tbb ${NIFTI_IO_LIBRARY} ${NIFTI_ZNZ_LIBRARY} ZLIB::ZLIB ${TEEM_LIBRARY} m)
target_include_directories(ibrac_volume PRIVATE ${NIFTI_INCLUDE_DIR} ${TEEM_INCLUDE_DIR})

add_executable(ibrac_volume_test
  segment_table_test.cpp
  transfer_function_test.cpp
  volume_io_test.cpp
  volume_renderer_test.cpp
  volume_slice_test.cpp)
target_link_libraries(ibrac_volume_test PRIVATE ibrac_volume ibrac_fileio TBB::tbb GTest::gtest_main)
# The data sets of scripts/get-data, which the lane march's test also renders when they are there.
target_compile_definitions(ibrac_volume_test PRIVATE IBRAC_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
gtest_discover_tests(ibrac_volume_test)
