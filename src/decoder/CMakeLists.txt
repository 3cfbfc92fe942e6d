# The decoder side: stream parsing, the image-based renderer R_I, residual decoding.
# Standard library only (it links nothing but ibrac_base); web/wasm compiles the same sources
# with emscripten.
add_library(ibrac_decoder STATIC bitstream.cpp decoder.cpp epipolar_walk.cpp)
target_link_libraries(ibrac_decoder PUBLIC ibrac_base)
if(NOT EMSCRIPTEN)
  find_package(Threads REQUIRED)
  target_link_libraries(ibrac_decoder PRIVATE Threads::Threads)
endif()
