# Header-only foundation shared by every layer. Standard library only.
add_library(ibrac_base INTERFACE)
target_include_directories(ibrac_base INTERFACE ${PROJECT_SOURCE_DIR}/src)
