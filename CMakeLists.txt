cmake_minimum_required(VERSION 3.25)
project(ibrac VERSION 0.1.0 LANGUAGES CXX)

# Layers (docs/architecture.md). The decoder side, base/ and decoder/, builds with the C++
# standard library alone: under emscripten only those two folders and the wasm bindings are
# configured, so a dependency that runs the wrong way fails the WebAssembly build; the
# layering test (tests/layering_test.sh) also rejects includes that cross layers natively.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1")

# Determinism (docs/bitstream.md section 9): no FMA contraction, no fast-math, anywhere.
add_compile_options(-ffp-contract=off -fno-fast-math -Wall -Wextra)

# The sanitizer suite (`make test-sanitize`, in build-asan/; docs/security.md): every target,
# tests and fuzz-corpus replays included, with AddressSanitizer and UndefinedBehaviorSanitizer,
# and any report fatal. Third-party libraries are not instrumented, but their calls into ours are.
option(IBRAC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(IBRAC_SANITIZE AND NOT EMSCRIPTEN)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(src/base)
if(NOT EMSCRIPTEN)
  # Before src/decoder: it has its own test binary.
  find_package(GTest CONFIG REQUIRED)
  enable_testing()
  include(GoogleTest)
endif()
add_subdirectory(src/decoder)

if(EMSCRIPTEN)
  add_subdirectory(web/wasm)
  return()
endif()

find_package(Threads REQUIRED)
find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(assimp REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(zstd REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Boost 1.81 REQUIRED CONFIG)
find_package(PkgConfig REQUIRED)
find_package(benchmark REQUIRED)

add_subdirectory(src/render)
add_subdirectory(src/imageio)
add_subdirectory(src/fileio)
add_subdirectory(src/volume)
add_subdirectory(src/mesh)
add_subdirectory(src/scene)
add_subdirectory(src/video)
add_subdirectory(src/encoder)
add_subdirectory(src/server)
add_subdirectory(web)
add_subdirectory(src/cli)
# Benchmarks measure the optimized build; the sanitizer build skips them.
if(NOT IBRAC_SANITIZE)
  add_subdirectory(bench)
endif()
add_subdirectory(tests)

# Fuzz targets; the corpus replays run as ordinary tests (fuzz/README.md).
add_subdirectory(fuzz)

# The sanitizer build compiles the command line, the server and the tests at -O0. They are
# template-heavy (CLI11, nlohmann/json, Boost.Beast, GoogleTest), and ASan and UBSan make them
# three times slower to compile than the normal build (src/cli/main.cpp: 8 s of CPU at -O1
# without sanitizers, 28 s with them at -O1, 19 s at -O0), while they do little of the
# suite's work. The libraries that render and decode stay at -O2, so the sanitized suite still
# runs about as fast. Only the last -O counts, and target options come after
# CMAKE_CXX_FLAGS_<CONFIG>.
if(IBRAC_SANITIZE)
  function(ibrac_collect_targets dir out)
    get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
    get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
    foreach(sub IN LISTS subdirs)
      ibrac_collect_targets(${sub} more)
      list(APPEND targets ${more})
    endforeach()
    set(${out} ${targets} PARENT_SCOPE)
  endfunction()
  ibrac_collect_targets(${CMAKE_CURRENT_SOURCE_DIR} ibrac_all_targets)
  foreach(t IN LISTS ibrac_all_targets)
    get_target_property(kind ${t} TYPE)
    if(kind MATCHES "EXECUTABLE|LIBRARY" AND NOT kind STREQUAL "INTERFACE_LIBRARY"
       AND (t MATCHES "_test$" OR t MATCHES "^ibrac(_server|_web_record)?$"))
      target_compile_options(${t} PRIVATE -O0)
    endif()
  endforeach()
endif()
