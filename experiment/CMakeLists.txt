# The study app. The schedule, protocol and data log are plain C++ (tested without a display);
# the SDL2 layer draws, reads input and stamps times.
find_package(tomlplusplus REQUIRED)
add_library(natlab_experiment
  session_protocol.cpp
  schedule.cpp
  data_log.cpp
)
add_library(natlab::experiment ALIAS natlab_experiment)
target_link_libraries(natlab_experiment PUBLIC natlab::stimuli natlab::core PRIVATE tomlplusplus::tomlplusplus)
natlab_warnings(natlab_experiment)
