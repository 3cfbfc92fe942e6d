# Fuzz targets: one per entry point that reads untrusted bytes (fuzz/README.md). Each
# fuzz_<name>.cpp defines LLVMFuzzerTestOneInput.
#
# Always: ibrac_fuzz_replay_<name>, the target with a small main() that runs every file of
# corpus/<name>/ through it, registered as the CTest test fuzz_replay_<name>.
# With -DIBRAC_FUZZ=ON and clang (-DCMAKE_CXX_COMPILER=clang++-14): ibrac_fuzz_<name>, real
# libFuzzer binaries with AddressSanitizer and UndefinedBehaviorSanitizer; the project libraries
# they link are instrumented too, and the CTest tests replay the corpus through them instead.
option(IBRAC_FUZZ "Build libFuzzer fuzz targets (needs clang with libFuzzer)" OFF)

# name -> the project libraries it needs
set(ibrac_fuzz_targets
  sequence_header frame_record index_stream decoder video_stream
  volume_den volume_nifti volume_nrrd volume_raw
  mesh png camera keyframes)
set(ibrac_fuzz_libs_sequence_header ibrac_decoder)
set(ibrac_fuzz_libs_frame_record ibrac_decoder)
set(ibrac_fuzz_libs_index_stream ibrac_decoder)
set(ibrac_fuzz_libs_decoder ibrac_decoder)
set(ibrac_fuzz_libs_video_stream ibrac_decoder)
set(ibrac_fuzz_libs_volume_den ibrac_scene ibrac_volume)
set(ibrac_fuzz_libs_volume_nifti ibrac_scene ibrac_volume ibrac_fileio)
set(ibrac_fuzz_libs_volume_nrrd ibrac_scene ibrac_volume ibrac_fileio)
set(ibrac_fuzz_libs_volume_raw ibrac_scene ibrac_volume ibrac_fileio)
set(ibrac_fuzz_libs_mesh ibrac_mesh ibrac_fileio)
set(ibrac_fuzz_libs_png ibrac_imageio)
set(ibrac_fuzz_libs_camera ibrac_scene ibrac_decoder)
set(ibrac_fuzz_libs_keyframes ibrac_scene ibrac_decoder)

set(ibrac_fuzz_dir ${CMAKE_CURRENT_LIST_DIR})
add_library(ibrac_fuzz_support STATIC ${ibrac_fuzz_dir}/fuzz_support.cpp)
target_link_libraries(ibrac_fuzz_support PUBLIC ibrac_base)

if(IBRAC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "IBRAC_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++-14), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  # address,undefined by default. `undefined` alone is for targets whose time goes to large
  # allocations in uninstrumented libraries, which AddressSanitizer maps and faults in afresh
  # on every input (the mesh target: assimp's OBJ reader zeroes 16 MiB per file); their
  # corpora are then replayed under both (fuzz/README.md, sixth campaign).
  set(IBRAC_FUZZ_SANITIZE "address,undefined" CACHE STRING
      "Sanitizers of the libFuzzer build: address,undefined or undefined")
  set(ibrac_sanitizers -fsanitize=${IBRAC_FUZZ_SANITIZE} -fno-sanitize-recover=undefined
      -fno-omit-frame-pointer)
  # Coverage and sanitizers in the project code the targets reach, not only in the targets:
  # that is where the bugs are. Whatever else links these libraries gets the runtimes too.
  foreach(lib ibrac_decoder ibrac_render ibrac_fileio ibrac_volume ibrac_mesh ibrac_imageio
          ibrac_scene ibrac_fuzz_support)
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link ${ibrac_sanitizers})
    target_link_options(${lib} INTERFACE -fsanitize=${IBRAC_FUZZ_SANITIZE})
  endforeach()
  add_custom_target(ibrac_fuzz)
  foreach(t IN LISTS ibrac_fuzz_targets)
    add_executable(ibrac_fuzz_${t} ${ibrac_fuzz_dir}/fuzz_${t}.cpp)
    target_link_libraries(ibrac_fuzz_${t} PRIVATE ibrac_fuzz_support ${ibrac_fuzz_libs_${t}})
    target_compile_options(ibrac_fuzz_${t} PRIVATE -fsanitize=fuzzer ${ibrac_sanitizers})
    target_link_options(ibrac_fuzz_${t} PRIVATE -fsanitize=fuzzer ${ibrac_sanitizers})
    add_dependencies(ibrac_fuzz ibrac_fuzz_${t})
    # -runs=0: run every corpus file once, then stop.
    add_test(NAME fuzz_replay_${t}
             COMMAND ibrac_fuzz_${t} -runs=0 ${ibrac_fuzz_dir}/corpus/${t})
    # Third-party leaks we cannot avoid, each explained in the file.
    set_tests_properties(fuzz_replay_${t} PROPERTIES TIMEOUT 120
                         ENVIRONMENT "LSAN_OPTIONS=suppressions=${ibrac_fuzz_dir}/lsan.supp")
  endforeach()
else()
  foreach(t IN LISTS ibrac_fuzz_targets)
    add_executable(ibrac_fuzz_replay_${t} ${ibrac_fuzz_dir}/fuzz_${t}.cpp ${ibrac_fuzz_dir}/replay_main.cpp)
    target_link_libraries(ibrac_fuzz_replay_${t} PRIVATE ibrac_fuzz_support ${ibrac_fuzz_libs_${t}})
    add_test(NAME fuzz_replay_${t}
             COMMAND ibrac_fuzz_replay_${t} ${ibrac_fuzz_dir}/corpus/${t})
    # A hang reproducer must fail the test, not stall the suite.
    set_tests_properties(fuzz_replay_${t} PROPERTIES TIMEOUT 60)
  endforeach()
endif()
