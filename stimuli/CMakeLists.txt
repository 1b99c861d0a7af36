# What a stimulus looks like and how its video is encoded: the style, camera and encoder options,
# their ranges and the protocol's [render] table reader. Plain C++ (no GL, FFmpeg or cairo), so
# the protocol reader and natlab's own commands (power, export web) check them without the renderer.
add_library(natlab_render_options camera.cpp render_style.cpp video_options.cpp render_table.cpp)
add_library(natlab::render_options ALIAS natlab_render_options)
target_link_libraries(natlab_render_options PUBLIC natlab::motion natlab::core)
natlab_warnings(natlab_render_options)

add_library(natlab_stimuli
  gl_api.cpp
  render.cpp
  gl_context.cpp
  render_video.cpp
  video.cpp
  figure.cpp
)
add_library(natlab::stimuli ALIAS natlab_stimuli)
find_package(Threads REQUIRED)
# Rendering: OpenGL through libglvnd (GL entry points resolved with eglGetProcAddress at run
# time, so only EGL is linked), video through FFmpeg, figures and PNG files through cairo.
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavcodec libavformat libswscale libavutil)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
target_link_libraries(natlab_stimuli PUBLIC natlab::render_options natlab::motion natlab::core
  PRIVATE OpenGL::EGL PkgConfig::FFMPEG PkgConfig::CAIRO Threads::Threads)
natlab_warnings(natlab_stimuli)

# The stimulus set's manifest (written by generator/, read by experiment/): plain JSON, no GL or
# FFmpeg, so natlab's own executable (export web) reads it too.
add_library(natlab_stimulus_manifest stimulus_manifest.cpp)
add_library(natlab::stimulus_manifest ALIAS natlab_stimulus_manifest)
target_link_libraries(natlab_stimulus_manifest PUBLIC natlab::core)
natlab_warnings(natlab_stimulus_manifest)

# natlab stimuli check: per-clip features and the classifier two-sample test of a stimulus set
# (torch- and GL-free, so it runs in natlab itself).
add_library(natlab_stimulus_check stimulus_check.cpp)
add_library(natlab::stimulus_check ALIAS natlab_stimulus_check)
target_link_libraries(natlab_stimulus_check
  PUBLIC natlab::stimulus_manifest natlab::motion natlab::analysis natlab::core)
natlab_warnings(natlab_stimulus_check)
