# The browser client: the page (plain HTML, CSS and JavaScript), the WebAssembly decoder built
# from src/decoder by a nested emscripten build of this same project (web/wasm), and the table
# that embeds all of it into `ibrac serve`. Everything lands in <build>/web/site/ too, which is
# what the node tests load and what `ibrac serve --web-root` can serve during development.
set(IBRAC_WEB_PAGE_FILES index.html style.css app.js decoder.js orbit.js session.js stats.js
  transport.js video_source.js video_worker.js tf_editor.js decoder_worker.js worker_decoder.js
  clip_controls.js slice_view.js)
set(site ${CMAKE_CURRENT_BINARY_DIR}/site)
set(IBRAC_WEB_SITE_DIR ${site} CACHE INTERNAL "where the built web client lives")

find_program(IBRAC_EMCMAKE emcmake)
find_program(IBRAC_NODE node)
set(site_names ${IBRAC_WEB_PAGE_FILES})
set(site_files "")
foreach(f IN LISTS IBRAC_WEB_PAGE_FILES)
  add_custom_command(OUTPUT ${site}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${site}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f})
  list(APPEND site_files ${site}/${f})
endforeach()

# The sanitizer build takes the WebAssembly decoder of the normal build (make test builds that
# first): the WebAssembly is not what ASan checks, and its nested build would cost minutes.
# The plain WebAssembly decoder, and the one with threads (web/wasm/CMakeLists.txt).
set(IBRAC_WASM_FILES ibrac_decoder.js ibrac_decoder.wasm ibrac_decoder_mt.js ibrac_decoder_mt.wasm
    ibrac_decoder_mt.worker.js)
set(IBRAC_WASM_PREBUILT "" CACHE PATH
    "A built web/site folder whose ibrac_decoder.js and .wasm to use instead of building them")
if(IBRAC_WASM_PREBUILT)
  foreach(f IN LISTS IBRAC_WASM_FILES)
    add_custom_command(OUTPUT ${site}/${f}
      COMMAND ${CMAKE_COMMAND} -E copy ${IBRAC_WASM_PREBUILT}/${f} ${site}/${f}
      DEPENDS ${IBRAC_WASM_PREBUILT}/${f})
    list(APPEND site_files ${site}/${f})
    list(APPEND site_names ${f})
  endforeach()
elseif(IBRAC_EMCMAKE AND IBRAC_NODE)
  # The nested build is incremental: its own Ninja decides what to rebuild, and the copies
  # below only run when its outputs change.
  include(ExternalProject)
  set(wasm_dir ${CMAKE_BINARY_DIR}/wasm)
  set(wasm_out ${wasm_dir}/web/wasm)
  ExternalProject_Add(ibrac_wasm
    SOURCE_DIR ${PROJECT_SOURCE_DIR}
    BINARY_DIR ${wasm_dir}
    LIST_SEPARATOR |
    CONFIGURE_COMMAND ${CMAKE_COMMAND} -E env NODE_PATH=/usr/share/nodejs
      ${IBRAC_EMCMAKE} ${CMAKE_COMMAND} -S <SOURCE_DIR> -B <BINARY_DIR> -G ${CMAKE_GENERATOR}
      -DCMAKE_BUILD_TYPE=Release
      -DCMAKE_CROSSCOMPILING_EMULATOR=${IBRAC_NODE}|--no-experimental-fetch
    BUILD_COMMAND ${CMAKE_COMMAND} -E env NODE_PATH=/usr/share/nodejs
      ${CMAKE_COMMAND} --build <BINARY_DIR> --parallel 2
    BUILD_ALWAYS TRUE
    INSTALL_COMMAND ""
    BUILD_BYPRODUCTS ${wasm_out}/ibrac_decoder.js ${wasm_out}/ibrac_decoder.wasm
      ${wasm_out}/ibrac_decoder_mt.js ${wasm_out}/ibrac_decoder_mt.wasm
      ${wasm_out}/ibrac_decoder_mt.worker.js)
  foreach(f IN LISTS IBRAC_WASM_FILES)
    add_custom_command(OUTPUT ${site}/${f}
      COMMAND ${CMAKE_COMMAND} -E copy ${wasm_out}/${f} ${site}/${f}
      DEPENDS ${wasm_out}/${f} ibrac_wasm)
    list(APPEND site_files ${site}/${f})
    list(APPEND site_names ${f})
  endforeach()
else()
  message(WARNING "emscripten (emcmake) or node not found: `ibrac serve` will have no "
                  "WebAssembly decoder; install them with scripts/setup")
endif()

list(JOIN site_names "," site_names_csv)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp -DSITE=${site}
    -DNAMES=${site_names_csv} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_files.cmake
  DEPENDS ${site_files} ${CMAKE_CURRENT_SOURCE_DIR}/embed_files.cmake
  COMMENT "Embedding the web client into the server")
add_custom_target(ibrac_web_site DEPENDS ${site_files})
add_library(ibrac_web_assets STATIC ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
target_link_libraries(ibrac_web_assets PRIVATE ibrac_base)
