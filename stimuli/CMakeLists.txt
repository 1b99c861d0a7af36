add_library(natlab_stimuli
  camera.cpp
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
target_link_libraries(natlab_stimuli PUBLIC natlab::motion natlab::core
  PRIVATE OpenGL::EGL PkgConfig::FFMPEG PkgConfig::CAIRO Threads::Threads)
natlab_warnings(natlab_stimuli)

# The stimulus set's manifest (written by generator/, read by experiment/): plain JSON, no GL or
# FFmpeg, so natlab's own executable (export web) reads it too.
add_library(natlab_stimulus_manifest stimulus_manifest.cpp)
add_library(natlab::stimulus_manifest ALIAS natlab_stimulus_manifest)
target_link_libraries(natlab_stimulus_manifest PUBLIC natlab::core)
natlab_warnings(natlab_stimulus_manifest)
