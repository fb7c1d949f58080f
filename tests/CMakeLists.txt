find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per kind of test; CTest labels them unit / verification / regression.
# `ctest -j 2` runs two OpenMP tests side by side on this 2-core machine, where threads that
# spin while they wait slow each other down (two copies of one coupling test: 76 s spinning,
# 20 s passive, docs/performance.md); the tests therefore wait passively.
set(test_environment "OMP_WAIT_POLICY=PASSIVE")
file(GLOB unit_sources CONFIGURE_DEPENDS unit/*.cpp)
add_executable(unit_tests ${unit_sources})
target_link_libraries(unit_tests PRIVATE millsim_app GTest::gtest_main)
target_compile_definitions(unit_tests PRIVATE MILLSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(unit_tests PROPERTIES LABELS unit ENVIRONMENT ${test_environment}
                       DISCOVERY_TIMEOUT 60)

file(GLOB verification_sources CONFIGURE_DEPENDS verification/*.cpp)
if(verification_sources)
  add_executable(verification_tests ${verification_sources})
  target_link_libraries(verification_tests PRIVATE millsim_app GTest::gtest_main)
  target_compile_definitions(verification_tests PRIVATE MILLSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(verification_tests PROPERTIES LABELS verification
                       ENVIRONMENT ${test_environment} DISCOVERY_TIMEOUT 60)
endif()

file(GLOB regression_sources CONFIGURE_DEPENDS regression/*.cpp)
if(regression_sources)
  add_executable(regression_tests ${regression_sources})
  target_link_libraries(regression_tests PRIVATE millsim_app GTest::gtest_main)
  target_compile_definitions(regression_tests PRIVATE MILLSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             MILLSIM_BINARY="$<TARGET_FILE:millsim>")
  add_dependencies(regression_tests millsim)
  gtest_discover_tests(regression_tests PROPERTIES LABELS regression
                       ENVIRONMENT ${test_environment} DISCOVERY_TIMEOUT 60)
endif()

# The self-test of tools/plot_run.py (synthetic runs; needs /usr/bin/python3 with matplotlib,
# which scripts/install-deps.sh installs: without it the test fails).
add_test(NAME PlotRun.SelfTest COMMAND bash ${PROJECT_SOURCE_DIR}/tools/test_plot_run.sh)
set_tests_properties(PlotRun.SelfTest PROPERTIES LABELS regression)

# The averaging window's halves (tools/run_with_window_halves.sh, tools/window_halves.py): a short
# quick-DEM run split at its window's middle, the derived second half against an independent run
# that averages only that half, and the tool's refusals (needs /usr/bin/python3 with matplotlib).
add_test(NAME WindowHalves.Exactness
         COMMAND bash ${PROJECT_SOURCE_DIR}/tools/test_window_halves.sh $<TARGET_FILE:millsim>)
set_tests_properties(WindowHalves.Exactness PROPERTIES LABELS regression TIMEOUT 600)
