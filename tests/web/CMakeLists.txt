# The web client and server (issue 4), end to end: node tests over the WebAssembly decoder and
# the WebSocket protocol, and headless Chromium driven by playwright-core. Every test starts its
# own `ibrac serve --port 0` on 127.0.0.1, has a hard time limit, and kills its server.
# They need node and web/node_modules (scripts/setup runs `npm ci` in web/).
find_program(IBRAC_NODE node REQUIRED)

add_executable(ibrac_web_record record_stream.cpp)
target_link_libraries(ibrac_web_record PRIVATE ibrac_encoder ibrac_scene CLI11::CLI11)

set(web_args --ibrac $<TARGET_FILE:ibrac> --site ${IBRAC_WEB_SITE_DIR} --web ${PROJECT_SOURCE_DIR}/web)
set(web_out ${CMAKE_CURRENT_BINARY_DIR})

add_test(NAME web_client_unit
  COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/client_unit_test.js --web ${PROJECT_SOURCE_DIR}/web)
add_test(NAME web_wasm_decode
  COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/wasm_decode_test.js
          --record $<TARGET_FILE:ibrac_web_record> --site ${IBRAC_WEB_SITE_DIR} --out ${web_out}/wasm_decode)
add_test(NAME web_wasm_vectors
  COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/wasm_vectors_test.js
          --site ${IBRAC_WEB_SITE_DIR} --vectors ${PROJECT_SOURCE_DIR}/tests/vectors)
add_test(NAME web_two_clients
  COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/two_clients_test.js ${web_args})
add_test(NAME web_bad_input
  COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/bad_input_test.js ${web_args})
add_test(NAME web_transport
  COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/transport_test.js ${web_args})
# References rendered in the background (issue 10): cameras answered by P-frames meanwhile.
add_test(NAME web_background_reference
  COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/background_reference_test.js ${web_args})
# Reference reuse and P-frames from two references in serve (issue 9, reference_slots.h).
add_test(NAME web_reference_reuse
  COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/reference_reuse_test.js ${web_args})
# References rendered ahead of the motion (issue 10, server/references_ahead.h).
add_test(NAME web_references_ahead
  COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/references_ahead_test.js ${web_args})
# References ahead without background references (issue 10, references_ahead.h).
add_test(NAME web_foreground_references_ahead
  COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/foreground_references_ahead_test.js ${web_args})
# The access token (docs/security.md): refused and accepted upgrades and file requests.
add_test(NAME web_access
  COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/access_test.js ${web_args})
# Per-session limits: messages per second, idle timeout.
add_test(NAME web_limits
  COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/limits_test.js ${web_args})
# Load and faults (tests/web/load.js), small: errors, frames for everyone, memory afterwards.
add_test(NAME web_load
  COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/load_test.js ${web_args})
add_test(NAME web_browser_e2e
  COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser_e2e_test.js ${web_args}
          --out ${web_out}/browser_e2e)
set_tests_properties(web_client_unit web_wasm_decode web_wasm_vectors web_two_clients web_bad_input
  web_transport web_background_reference web_reference_reuse web_references_ahead
  web_access web_limits PROPERTIES TIMEOUT 90)
# Five drags, two of which wait for the idle cores between steps: on a machine whose every core
# is busy (ctest -j2 under ASan) a SCHED_IDLE thread still gets a small share, so the waits end, late.
set_tests_properties(web_foreground_references_ahead PROPERTIES TIMEOUT 420)
# Each phase waits until every client has a frame: minutes on a busy machine under ASan.
set_tests_properties(web_load PROPERTIES TIMEOUT 180)
foreach(codec av1 vp9 h264)
  add_test(NAME web_browser_video_${codec}
    COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser_video_test.js ${web_args}
            --codec ${codec} --out ${web_out}/browser_video_${codec})
  set_tests_properties(web_browser_video_${codec} PROPERTIES TIMEOUT 150 LABELS browser)
endforeach()
add_test(NAME web_browser_camera
  COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser_camera_test.js ${web_args}
          --out ${web_out}/browser_camera)
# The transfer-function editor and the clipping card (issue 12): the image changes where the
# volume is, bit-exactly, and as `ibrac render --tf --clip-plane` renders it.
add_test(NAME web_browser_tf_clip
  COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser_tf_clip_test.js ${web_args}
          --out ${web_out}/browser_tf_clip)
# The slice view (issue 12): the readout under the cursor is the voxel, the file value and the
# sform position of a NIfTI file the test writes.
add_test(NAME web_browser_slice
  COMMAND ${IBRAC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser_slice_test.js ${web_args}
          --out ${web_out}/browser_slice)
set_tests_properties(web_browser_e2e web_browser_camera web_browser_tf_clip web_browser_slice
  PROPERTIES TIMEOUT 150 LABELS browser)
# Labels select what the sanitizer pass of `make test` skips (docs/security.md): `browser`,
# the Chromium tests (minutes under ASan, and Chromium's own code is not ours), and `js`,
# tests that run only JavaScript and WebAssembly, no native code of ours.
set_tests_properties(web_client_unit web_wasm_vectors PROPERTIES LABELS js)
