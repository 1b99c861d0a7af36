add_library(natlab_generator
  dataset.cpp
  dataset_builder.cpp
  protocol.cpp
  naturalness_cues.cpp
  stimulus_set.cpp
)
add_library(natlab::generator ALIAS natlab_generator)
target_link_libraries(natlab_generator PUBLIC natlab::stimuli natlab::core)
# The protocol parser (protocol.cpp) reads TOML.
find_package(tomlplusplus REQUIRED)
target_link_libraries(natlab_generator PRIVATE tomlplusplus::tomlplusplus)
natlab_warnings(natlab_generator)
