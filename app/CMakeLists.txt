# Three executables, the way git runs its subcommands (app/dispatch.hpp), so that each command
# loads only the libraries it uses:
#   natlab        dataset, analyze, stats, demo, and the help of every command
#   natlab-model  the commands of commands_model.cpp and commands_stimuli.cpp, and the model's
#                 figures (figure latent, trajectory: commands_model_figures.cpp) (generator/: libtorch)
#   natlab-study  run (experiment/: SDL2, OpenGL, video), render and figure (stimuli/: OpenGL, video;
#                 figure training; it hands figure latent and trajectory to natlab-model)
# natlab runs a helper's command from its own folder with execv, argv passed through.
# Each area adds its subcommands from its own commands_*.cpp; a new file goes into natlab unless
# a helper lists it here.
set(NATLAB_MODEL_COMMANDS commands_model.cpp commands_model_figures.cpp commands_stimuli.cpp)
set(NATLAB_STUDY_COMMANDS commands_run.cpp commands_render.cpp commands_figure.cpp)
file(GLOB COMMAND_SOURCES CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} commands_*.cpp)
list(REMOVE_ITEM COMMAND_SOURCES ${NATLAB_MODEL_COMMANDS} ${NATLAB_STUDY_COMMANDS})

add_library(natlab_cli STATIC run_app.cpp progress.cpp)
target_link_libraries(natlab_cli PUBLIC natlab::core CLI11::CLI11)
natlab_warnings(natlab_cli)

# natlab_helper(NAME MAIN SOURCES... LIBS...): the helper executable NAME, and the custom command
# that has it write its part of natlab's command table (NAME_commands.inc).
set(HELPER_PARTS)
function(natlab_helper name main)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${main} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE natlab_cli ${ARG_LIBS})
  natlab_warnings(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  set(part ${PROJECT_BINARY_DIR}/generated/app/${name}_commands.inc)
  add_custom_command(OUTPUT ${part}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/generated/app
    # (no leak report from a sanitized build: the helper only builds its command line)
    COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=0 $<TARGET_FILE:${name}> --list-commands ${part}
    DEPENDS ${name}
    COMMENT "Listing ${name}'s subcommands for natlab --help")
  set(HELPER_PARTS ${HELPER_PARTS} ${part} PARENT_SCOPE)
endfunction()

# (natlab-model lists `stimuli check` beside `stimuli build`; natlab runs it: app/dispatch.hpp)
natlab_helper(natlab-model main_model.cpp SOURCES ${NATLAB_MODEL_COMMANDS} commands_stimuli_check.cpp
  LIBS natlab::generator natlab::stimuli natlab::stimulus_check natlab::analysis)
natlab_helper(natlab-study main_study.cpp SOURCES ${NATLAB_STUDY_COMMANDS} LIBS natlab::protocol natlab::experiment natlab::analysis)

add_executable(natlab main.cpp dispatch.cpp helper_commands.cpp ${COMMAND_SOURCES} ${HELPER_PARTS})
target_link_libraries(natlab PRIVATE natlab_cli natlab::motion natlab::analysis natlab::web
  natlab::stimulus_check)
# natlab power: the whole protocol, its [session] table and the rest (torch- and GL-free readers)
target_link_libraries(natlab PRIVATE natlab::session natlab::protocol)
natlab_warnings(natlab)
set_target_properties(natlab PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

install(TARGETS natlab natlab-model natlab-study RUNTIME DESTINATION bin)
