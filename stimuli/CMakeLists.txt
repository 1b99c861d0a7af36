add_library(natlab_stimuli
  skeleton.cpp
  bvh.cpp
  kinematics.cpp
  retarget.cpp
  resample.cpp
  representation.cpp
  windowing.cpp
  import.cpp
  motion_io.cpp
)
add_library(natlab::stimuli ALIAS natlab_stimuli)
find_package(tomlplusplus REQUIRED)
target_link_libraries(natlab_stimuli PUBLIC natlab::core PRIVATE tomlplusplus::tomlplusplus)
natlab_warnings(natlab_stimuli)
