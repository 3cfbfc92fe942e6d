# The `ibrac` command: one file per subcommand, each registering itself (cli/command.h).
file(GLOB IBRAC_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
file(GLOB IBRAC_CLI_HELPERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli_*.cpp)
add_executable(ibrac main.cpp ${IBRAC_CLI_COMMANDS} ${IBRAC_CLI_HELPERS})
target_link_libraries(ibrac PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json
  ibrac_scene ibrac_imageio ibrac_encoder ibrac_decoder)
if(TARGET ibrac_server)
  target_link_libraries(ibrac PRIVATE ibrac_server)
endif()
set_target_properties(ibrac PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
