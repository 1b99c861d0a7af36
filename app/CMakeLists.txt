# The one natlab executable. Each area adds its subcommands from its own commands_*.cpp.
file(GLOB COMMAND_SOURCES CONFIGURE_DEPENDS commands_*.cpp)
add_executable(natlab main.cpp progress.cpp ${COMMAND_SOURCES})
target_link_libraries(natlab PRIVATE natlab::stimuli natlab::generator natlab::experiment natlab::analysis CLI11::CLI11)
natlab_warnings(natlab)
set_target_properties(natlab PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
