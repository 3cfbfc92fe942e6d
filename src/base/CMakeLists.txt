# Header-only foundation shared by every layer. Standard library only.
add_library(ibrac_base INTERFACE)
# base/version.h is generated from project(VERSION ...), the one place the version is written.
configure_file(version.h.in ${PROJECT_BINARY_DIR}/generated/base/version.h @ONLY)
target_include_directories(ibrac_base INTERFACE ${PROJECT_SOURCE_DIR}/src
                                                ${PROJECT_BINARY_DIR}/generated)
