find_package(GTest REQUIRED)
include(GoogleTest)

# natlab_add_test(NAME LIBS lib... SOURCES file...): one GoogleTest executable per area.
# Tests find fixtures in tests/data; cases that need ../shared/data skip when it is absent.
function(natlab_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBS;SOURCES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    NATLAB_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data"
    NATLAB_BINARY="$<TARGET_FILE:natlab>")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  natlab_warnings(${name})
  add_dependencies(${name} natlab)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

file(GLOB MOTION_TESTS CONFIGURE_DEPENDS motion/*.cpp)
natlab_add_test(test_motion LIBS natlab::motion SOURCES ${MOTION_TESTS})

file(GLOB STIMULI_TESTS CONFIGURE_DEPENDS stimuli/*.cpp)
natlab_add_test(test_stimuli LIBS natlab::stimuli SOURCES ${STIMULI_TESTS})

file(GLOB GENERATOR_TESTS CONFIGURE_DEPENDS generator/*.cpp)
if(GENERATOR_TESTS)
  natlab_add_test(test_generator LIBS natlab::generator SOURCES ${GENERATOR_TESTS})
endif()

file(GLOB ANALYSIS_TESTS CONFIGURE_DEPENDS analysis/*.cpp)
if(ANALYSIS_TESTS)
  natlab_add_test(test_analysis LIBS natlab::analysis SOURCES ${ANALYSIS_TESTS})
endif()

file(GLOB EXPERIMENT_TESTS CONFIGURE_DEPENDS experiment/*.cpp)
if(EXPERIMENT_TESTS)
  natlab_add_test(test_experiment LIBS natlab::experiment SOURCES ${EXPERIMENT_TESTS})
endif()

file(GLOB APP_TESTS CONFIGURE_DEPENDS app/*.cpp)
natlab_add_test(test_app LIBS natlab::core SOURCES ${APP_TESTS})

file(GLOB CORE_TESTS CONFIGURE_DEPENDS core/*.cpp)
natlab_add_test(test_core LIBS natlab::core SOURCES ${CORE_TESTS})

# The online study (natlab export web): the export, the schedule in JavaScript (node), and the
# exported study end to end in headless chromium (tests/web/run_browser.py); the browser and node
# cases skip with a message where chromium or node is absent.
file(GLOB WEB_TESTS CONFIGURE_DEPENDS web/*.cpp)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
natlab_add_test(test_web LIBS natlab::web natlab::session natlab::analysis PkgConfig::CAIRO SOURCES ${WEB_TESTS})
target_compile_definitions(test_web PRIVATE NATLAB_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")

# natlab stimuli check: clip features, the classifier two-sample test (against scikit-learn) and
# the command.
file(GLOB CHECK_TESTS CONFIGURE_DEPENDS check/*.cpp)
natlab_add_test(test_check LIBS natlab::stimulus_check SOURCES ${CHECK_TESTS} analysis/r_reference.cpp)
