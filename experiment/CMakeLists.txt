# The study app. The schedule, protocol and data log are plain C++ (tested without a display);
# the SDL2 layer draws, reads input and stamps times.
find_package(tomlplusplus REQUIRED)
add_library(natlab_experiment
  session_protocol.cpp
  schedule.cpp
  data_log.cpp
  session_plan.cpp
  overlay.cpp
  study_app.cpp
  stimulus_list.cpp
)
find_package(SDL2 REQUIRED)
pkg_check_modules(SDL2_TTF REQUIRED IMPORTED_TARGET SDL2_ttf)
add_library(natlab::experiment ALIAS natlab_experiment)
target_link_libraries(natlab_experiment PUBLIC natlab::stimuli natlab::core PRIVATE tomlplusplus::tomlplusplus SDL2::SDL2 PkgConfig::SDL2_TTF)
natlab_warnings(natlab_experiment)
