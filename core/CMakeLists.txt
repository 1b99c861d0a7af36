add_library(natlab_core
  npy.cpp
  npz.cpp
  output_file.cpp
  paths.cpp
  toml_section.cpp
)
add_library(natlab::core ALIAS natlab_core)
target_include_directories(natlab_core PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
find_package(tomlplusplus REQUIRED)
target_link_libraries(natlab_core PUBLIC nlohmann_json::nlohmann_json PRIVATE PkgConfig::LIBZIP tomlplusplus::tomlplusplus)
natlab_warnings(natlab_core)
