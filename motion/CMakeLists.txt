# Motion capture in, training windows out: BVH import, skeletons, forward kinematics,
# retargeting, resampling, the joint-position representation, windowing and datasets.
# No GL and no torch: a dataset needs no model.
add_library(natlab_motion
  skeleton.cpp
  bvh.cpp
  kinematics.cpp
  retarget.cpp
  reference_skeleton.cpp
  resample.cpp
  representation.cpp
  windowing.cpp
  import.cpp
  motion_io.cpp
  dataset.cpp
  clip_codes.cpp
  dataset_builder.cpp
  naturalness_cues.cpp
  motion_measures.cpp
  foot_lock.cpp
  two_bone_ik.cpp
  smoothing.cpp
  bone_conform.cpp
  stimulus_steps.cpp
  clip_features.cpp
)
add_library(natlab::motion ALIAS natlab_motion)
find_package(tomlplusplus REQUIRED)
find_package(Threads REQUIRED)
target_link_libraries(natlab_motion PUBLIC natlab::core PRIVATE tomlplusplus::tomlplusplus Threads::Threads)
natlab_warnings(natlab_motion)
