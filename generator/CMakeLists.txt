add_library(natlab_generator
  dataset.cpp
  dataset_builder.cpp
)
add_library(natlab::generator ALIAS natlab_generator)
target_link_libraries(natlab_generator PUBLIC natlab::stimuli natlab::core)
natlab_warnings(natlab_generator)
