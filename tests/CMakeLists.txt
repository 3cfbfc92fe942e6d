# end-to-end tests

# `ibrac render` and the options shared by every rendering command.
add_test(NAME cli_render COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_render_test.sh $<TARGET_FILE:ibrac>)
