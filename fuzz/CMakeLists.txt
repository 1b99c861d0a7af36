# libFuzzer targets (NATLAB_FUZZ=ON, clang): each fuzz/*_fuzzer.cpp is one fuzzer linked with the
# libraries it exercises. scripts/fuzz-bvh.sh builds bvh_fuzzer (with NATLAB_SANITIZE=address)
# and runs it on the seed corpus in fuzz/corpus with the dictionary fuzz/bvh.dict.
add_executable(bvh_fuzzer bvh_fuzzer.cpp)
target_link_libraries(bvh_fuzzer PRIVATE natlab::motion)
target_link_options(bvh_fuzzer PRIVATE -fsanitize=fuzzer)
natlab_warnings(bvh_fuzzer)
set_target_properties(bvh_fuzzer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
