# natlab::analysis — statistics (ANOVA, Tukey's HSD on our own studentized range distribution,
# repeated measures, rank tests) and the report (JSON, CSV, Markdown/HTML, cairo figure).
# Stands alone: links only natlab::core, Boost.Math (headers), cairo and nlohmann_json; the linear
# mixed model (mixed_model.cpp) also Eigen (headers) and NLopt (BOBYQA, as lme4); the ordinal
# mixed model (ordinal_model.cpp) and the embeddings of the model's figures (embedding.cpp) Eigen.
find_package(Boost 1.71 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

add_library(natlab_analysis STATIC
  correlation.cpp
  cues.cpp
  embedding.cpp
  figure.cpp
  figure_panels.cpp
  format.cpp
  mixed_model.cpp
  model_figures.cpp
  ordinal_model.cpp
  power.cpp
  ratings.cpp
  report.cpp
  report_check.cpp
  report_files.cpp
  report_render.cpp
  results_json.cpp
  statistics.cpp
  studentized_range.cpp
  two_sample_test.cpp
  study.cpp
)
add_library(natlab::analysis ALIAS natlab_analysis)
target_include_directories(natlab_analysis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(natlab_analysis
  PUBLIC natlab::core nlohmann_json::nlohmann_json
  PRIVATE Boost::headers PkgConfig::CAIRO Eigen3::Eigen PkgConfig::NLOPT)
natlab_warnings(natlab_analysis)
