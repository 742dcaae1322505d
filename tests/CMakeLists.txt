find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(core_tests
  core/test_params.cc
  core/test_aero.cc
  core/test_actuators.cc
  core/test_wind.cc
  core/test_sensors.cc
  core/test_simulator.cc
  core/test_fidelity.cc
)
target_link_libraries(core_tests PRIVATE tiltsitter::core GTest::gtest_main)
target_compile_definitions(core_tests PRIVATE
  TILTSITTER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60)
