# The WebAssembly decoder (configured only under emscripten; web/CMakeLists.txt drives this build
# from the native one). The project's decoder sources, unchanged, plus the C bindings of
# wasm_api.cpp; the output ibrac_decoder.js + ibrac_decoder.wasm is what the server serves.
# Flags: MODULARIZE so node can pass wasmBinary; no exceptions (the decoder returns Statuses).
#
# A second build with WebAssembly threads, ibrac_decoder_mt.js + .wasm + .worker.js (issue 10):
# the same sources compiled with -pthread (shared memory needs every object built for it), R_I's
# rows split over a RowPool (decoder/row_pool.h) that ibrac_set_threads starts. It needs a
# cross-origin-isolated page (SharedArrayBuffer); web/decoder_worker.js loads it only there and
# falls back to the plain build elsewhere. The pool's Workers are started with the module
# (PTHREAD_POOL_SIZE from the factory's `ibracWorkers` option), so that starting the RowPool's
# threads never waits for the event loop of the thread that decodes.
#
# Both builds use WebAssembly SIMD128 (-msimd128): R_I's fast path runs the 4-lane walk of
# decoder/walk_lanes.cpp (SegmentKernel::kVec4Generic) as pairs of f64x2 operations, the same
# IEEE operations as the scalar walk (the code is tested natively, compiled for SSE2, against the
# plain walk). There is no second build without SIMD: every current browser has it (Chromium
# 91, Firefox 89, Safari 16.4), and a fallback would double the nested build (four modules
# instead of two). In a browser without it the module fails to compile and the worker reports
# "decoder failed to load" (web/decoder_worker.js).
set(IBRAC_WASM_SIMD -msimd128)
add_executable(ibrac_decoder_wasm wasm_api.cpp)
target_link_libraries(ibrac_decoder_wasm PRIVATE ibrac_decoder)
set_target_properties(ibrac_decoder_wasm PROPERTIES OUTPUT_NAME ibrac_decoder SUFFIX ".js")

get_target_property(decoder_sources ibrac_decoder SOURCES)
get_target_property(decoder_dir ibrac_decoder SOURCE_DIR)
list(TRANSFORM decoder_sources PREPEND ${decoder_dir}/)
add_library(ibrac_decoder_mt STATIC ${decoder_sources})
target_link_libraries(ibrac_decoder_mt PUBLIC ibrac_base)
target_compile_options(ibrac_decoder_mt PRIVATE -O2 ${IBRAC_WASM_SIMD} -pthread)
add_executable(ibrac_decoder_mt_wasm wasm_api.cpp)
target_link_libraries(ibrac_decoder_mt_wasm PRIVATE ibrac_decoder_mt)
set_target_properties(ibrac_decoder_mt_wasm PROPERTIES OUTPUT_NAME ibrac_decoder_mt SUFFIX ".js")

set(IBRAC_WASM_EXPORTS
  _malloc _free _ibrac_create _ibrac_destroy _ibrac_input _ibrac_set_header _ibrac_decode
  _ibrac_preview _ibrac_error _ibrac_width _ibrac_height _ibrac_tolerance _ibrac_rgba
  _ibrac_frame_hash _ibrac_frame_number _ibrac_frame_hidden _ibrac_frame_type _ibrac_residual_pixels
  _ibrac_frame_camera _ibrac_video_set_header _ibrac_video_message _ibrac_video_picture
  _ibrac_video_kind _ibrac_video_key _ibrac_video_has_depth _ibrac_video_payload
  _ibrac_video_payload_size _ibrac_status_code_name _ibrac_frame_stored_slot _ibrac_reduce
  _ibrac_reduced_width _ibrac_reduced_height _ibrac_reduced_rgb _ibrac_reduced_codes
  _ibrac_quick_reference _ibrac_quick_preview _ibrac_quick_width _ibrac_quick_height
  _ibrac_set_threads _ibrac_orbit_camera _ibrac_predict _ibrac_frame_predicted_walks
  _ibrac_view_camera _ibrac_predict_camera)
list(JOIN IBRAC_WASM_EXPORTS "," IBRAC_WASM_EXPORTS_CSV)
target_compile_options(ibrac_decoder_wasm PRIVATE -O2 ${IBRAC_WASM_SIMD})
target_compile_options(ibrac_decoder PRIVATE -O2 ${IBRAC_WASM_SIMD})
set(IBRAC_WASM_LINK
  -O2
  ${IBRAC_WASM_SIMD}
  -sMODULARIZE=1
  -sEXPORT_NAME=IbracDecoder
  -sALLOW_MEMORY_GROWTH=1
  -sENVIRONMENT=web,worker,node
  -sEXPORTED_FUNCTIONS=[${IBRAC_WASM_EXPORTS_CSV}]
  -sEXPORTED_RUNTIME_METHODS=[UTF8ToString])
target_link_options(ibrac_decoder_wasm PRIVATE ${IBRAC_WASM_LINK})
target_compile_options(ibrac_decoder_mt_wasm PRIVATE -O2 ${IBRAC_WASM_SIMD} -pthread)
target_link_options(ibrac_decoder_mt_wasm PRIVATE ${IBRAC_WASM_LINK} -pthread
  -sPTHREAD_POOL_SIZE=Module.ibracWorkers)
