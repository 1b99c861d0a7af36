find_package(Torch REQUIRED)

add_library(natlab_generator
  model.cpp
  vae.cpp
  training.cpp
  protocol.cpp
  stimulus_set.cpp
)
add_library(natlab::generator ALIAS natlab_generator)
target_link_libraries(natlab_generator PUBLIC natlab::stimuli natlab::motion natlab::core)
# libtorch stays private to generator/: its headers only appear in generator/*.cpp and vae.hpp.
target_link_libraries(natlab_generator PRIVATE ${TORCH_LIBRARIES})
target_include_directories(natlab_generator SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
# The protocol parser (protocol.cpp) reads TOML.
find_package(tomlplusplus REQUIRED)
target_link_libraries(natlab_generator PRIVATE tomlplusplus::tomlplusplus)
natlab_warnings(natlab_generator)
