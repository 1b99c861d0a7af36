cmake_minimum_required(VERSION 3.25)
project(natlab VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Warnings in our own code (third-party headers come in as SYSTEM includes); errors with
# NATLAB_WERROR, which CI and `make test` turn on and a user's build leaves off, so that a newer
# compiler's new warning cannot break it.
option(NATLAB_WERROR "Treat warnings in natlab's own code as errors" OFF)
function(natlab_warnings target)
  # -Wrestrict is off: GCC 12 reports false positives inside std::string (GCC bug 105329).
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic $<$<BOOL:${NATLAB_WERROR}>:-Werror>
    $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
endfunction()

# NATLAB_SANITIZE=address (AddressSanitizer + UndefinedBehaviorSanitizer) or thread
# (ThreadSanitizer): every target of the tree compiled and linked with it. Use its own build
# folder, as `make sanitize` (scripts/sanitize.sh) does.
set(NATLAB_SANITIZE "" CACHE STRING "Sanitizers for every target: address (ASan + UBSan), thread (TSan), or empty")
set_property(CACHE NATLAB_SANITIZE PROPERTY STRINGS "" address thread)
if(NATLAB_SANITIZE STREQUAL "address")
  set(NATLAB_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined)
elseif(NATLAB_SANITIZE STREQUAL "thread")
  set(NATLAB_SANITIZE_FLAGS -fsanitize=thread)
elseif(NOT NATLAB_SANITIZE STREQUAL "")
  message(FATAL_ERROR "NATLAB_SANITIZE must be address, thread or empty, not '${NATLAB_SANITIZE}'")
endif()
if(NATLAB_SANITIZE_FLAGS)
  add_compile_options(${NATLAB_SANITIZE_FLAGS} -fno-omit-frame-pointer)
  add_link_options(${NATLAB_SANITIZE_FLAGS})
endif()

# NATLAB_FUZZ: the libFuzzer targets in fuzz/ (clang only, as fmt's FMT_FUZZ); the libraries are
# compiled with coverage for the fuzzer. scripts/fuzz-bvh.sh configures and runs it.
option(NATLAB_FUZZ "Build the libFuzzer targets in fuzz/ (clang)" OFF)
if(NATLAB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "NATLAB_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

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
add_subdirectory(generator)  # protocols; the VAE and stimulus sets (libtorch)
add_subdirectory(experiment) # the SDL2 study app
add_subdirectory(analysis)   # statistics and reports (stands alone)
add_subdirectory(app)        # natlab and its helpers natlab-model, natlab-study
if(NATLAB_FUZZ)
  add_subdirectory(fuzz)     # libFuzzer targets
endif()

enable_testing()
add_subdirectory(tests)
option(NATLAB_BENCH "Build the benchmark programs in bench/ (scripts/bench.sh)" ON)
if(NATLAB_BENCH)
  add_subdirectory(bench)
endif()
