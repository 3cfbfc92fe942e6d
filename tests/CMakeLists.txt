# end-to-end tests

# `ibrac render` and the options shared by every rendering command.
add_test(NAME cli_render COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_render_test.sh $<TARGET_FILE:ibrac>)
# --up, --floor, --light: measured on the rendered PNGs.
add_test(NAME cli_view COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_view_test.sh $<TARGET_FILE:ibrac>)
# serve prints addresses that can be opened (--bind 0.0.0.0: the machine's, not 0.0.0.0).
add_test(NAME cli_serve COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_serve_test.sh $<TARGET_FILE:ibrac>)
# Transfer-function presets: --tf list, tf show round trip, unknown names.
add_test(NAME cli_tf COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_tf_test.sh $<TARGET_FILE:ibrac>)

# The decoder side includes only the standard library and its own layers.
add_test(NAME layering COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layering_test.sh)
# ... and rejects the includes it exists for (volume/ or mesh/ including scene/, among others).
add_test(NAME layering_selftest COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layering_selftest.sh)

# `ibrac encode`, `decode`, `info` end to end.
add_test(NAME cli_codec COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_codec_test.sh $<TARGET_FILE:ibrac> ${PROJECT_VERSION})

# The conformance vectors (tests/vectors/README.md): committed streams decode to committed hashes,
# with 1, 3 and all R_I threads; the sanitizer pass decodes each once, with 3 (check_vectors.sh).
if(IBRAC_SANITIZE)
  set(IBRAC_VECTOR_THREADS 3)
else()
  set(IBRAC_VECTOR_THREADS 1,3,0)
endif()
add_test(NAME conformance_vectors
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vectors/check_vectors.sh --threads ${IBRAC_VECTOR_THREADS}
          $<TARGET_FILE:ibrac> ${CMAKE_CURRENT_SOURCE_DIR}/vectors)

# The video stream's conformance vectors (tests/vectors/README.md, docs/video-stream.md).
add_test(NAME conformance_video_vectors
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vectors/check_vectors.sh --video $<TARGET_FILE:ibrac>
          ${CMAKE_CURRENT_SOURCE_DIR}/vectors)
# check_vectors.sh fails on an edited expectation of either format.
add_test(NAME conformance_vectors_selftest
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vectors/check_vectors_selftest.sh $<TARGET_FILE:ibrac>)

# `ibrac encode --transport av1|vp9|h264`, `decode`, `info` of video streams (issue 8).
add_test(NAME cli_video COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_video_test.sh $<TARGET_FILE:ibrac>)

# Every example command of README.md, on built-in scenes at a small size.
add_test(NAME readme_examples COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readme_examples_test.sh
  ${PROJECT_SOURCE_DIR}/README.md $<TARGET_FILE:ibrac>)

# The web client and server (issue 4): tests/web/CMakeLists.txt.
add_subdirectory(web)

# Every C++ file is as clang-format writes it.
add_test(NAME format COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/format_test.sh)
# Checks of the source text, not of compiled code: the sanitizer pass skips them.
set_tests_properties(format layering layering_selftest PROPERTIES LABELS static)
