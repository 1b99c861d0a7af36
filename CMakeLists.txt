cmake_minimum_required(VERSION 3.25)
project(natlab VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Warnings as errors in our own code; third-party headers come in as SYSTEM includes.
function(natlab_warnings target)
  # -Wrestrict is off: GCC 12 reports false positives inside std::string (GCC bug 105329).
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror -Wno-restrict)
endfunction()

find_package(PkgConfig REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)

# The directory of the repository's shipped data, compiled in so the tool finds its defaults.
set(NATLAB_SOURCE_DIR ${PROJECT_SOURCE_DIR})
configure_file(core/build_info.hpp.in ${PROJECT_BINARY_DIR}/generated/core/build_info.hpp @ONLY)

add_subdirectory(core)       # errors, .npy/.npz files, small shared helpers
add_subdirectory(motion)     # BVH import, skeletons, retargeting, representation, windows, datasets
add_subdirectory(stimuli)    # rendering, headless GL, video, figures
add_subdirectory(generator)  # datasets, the VAE, stimulus sets
add_subdirectory(experiment) # the SDL2 study app
add_subdirectory(analysis)   # statistics and reports (stands alone)
add_subdirectory(app)        # the natlab executable

enable_testing()
add_subdirectory(tests)
add_subdirectory(bench)
