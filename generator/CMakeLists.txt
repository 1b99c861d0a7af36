find_package(Torch REQUIRED)
find_package(tomlplusplus REQUIRED)

# The protocol file's top level and [stimuli] table, with the renderer's [render] table reader:
# plain C++ (TOML), no torch, GL or FFmpeg, so every command that reads a protocol (natlab run,
# render, power, export web) checks all of it without loading libtorch or the renderer.
add_library(natlab_protocol protocol.cpp)
add_library(natlab::protocol ALIAS natlab_protocol)
target_link_libraries(natlab_protocol PUBLIC natlab::render_options natlab::motion natlab::core)
natlab_warnings(natlab_protocol)

add_library(natlab_generator
  evaluation.cpp
  latent_prior.cpp
  latent_prior_classes.cpp
  model.cpp
  model_file.cpp
  sample_check.cpp
  vae.cpp
  training.cpp
  stimulus_set.cpp
)
add_library(natlab::generator ALIAS natlab_generator)
target_link_libraries(natlab_generator PUBLIC natlab::protocol natlab::stimuli natlab::stimulus_manifest natlab::motion natlab::core)
# libtorch stays private to generator/: its headers only appear in generator/*.cpp and vae.hpp.
# Only natlab-model, the generator tests and the benchmarks link it (app/CMakeLists.txt).
target_link_libraries(natlab_generator PRIVATE ${TORCH_LIBRARIES})
target_include_directories(natlab_generator SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
natlab_warnings(natlab_generator)
