# The study app. The schedule, protocol and data log are plain C++ (tested without a display);
# the SDL2 layer draws, reads input and stamps times.
find_package(tomlplusplus REQUIRED)

# The protocol's [session] table and the schedule: plain C++, shared by the study app and the
# online export.
add_library(natlab_session session_protocol.cpp schedule.cpp)
add_library(natlab::session ALIAS natlab_session)
target_link_libraries(natlab_session PUBLIC natlab::core PRIVATE tomlplusplus::tomlplusplus)
natlab_warnings(natlab_session)

# `natlab export web`: the study as a jsPsych site. No SDL, GL or FFmpeg, so the natlab
# executable runs it; its browser files are experiment/web/.
add_library(natlab_web web_export.cpp mp4_info.cpp)
add_library(natlab::web ALIAS natlab_web)
# natlab::protocol (generator/protocol.cpp) checks the protocol's other tables; torch- and GL-free.
target_link_libraries(natlab_web PUBLIC natlab::session natlab::core PRIVATE natlab::protocol natlab::stimulus_manifest tomlplusplus::tomlplusplus PkgConfig::LIBZIP)
natlab_warnings(natlab_web)

add_library(natlab_experiment
  data_log.cpp
  session_plan.cpp
  overlay.cpp
  session_guards.cpp
  study_app.cpp
  stimulus_list.cpp
)
find_package(SDL2 REQUIRED)
pkg_check_modules(SDL2_TTF REQUIRED IMPORTED_TARGET SDL2_ttf)
add_library(natlab::experiment ALIAS natlab_experiment)
target_link_libraries(natlab_experiment PUBLIC natlab::session natlab::stimuli natlab::stimulus_manifest natlab::core PRIVATE tomlplusplus::tomlplusplus SDL2::SDL2 PkgConfig::SDL2_TTF)
natlab_warnings(natlab_experiment)
