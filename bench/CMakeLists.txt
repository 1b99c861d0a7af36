# Every bench/bench_*.cpp is one benchmark program that prints its figures; scripts/bench.sh
# runs them all. They are built with the project but never run by the tests.
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS bench_*.cpp)
foreach(src ${BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE natlab::stimuli natlab::generator natlab::analysis
    natlab::stimulus_check)
  target_compile_definitions(${name} PRIVATE NATLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}" NATLAB_BINARY_DIR="${PROJECT_BINARY_DIR}")
  natlab_warnings(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endforeach()
