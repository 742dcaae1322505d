add_library(tiltsitter_core STATIC
  src/math/rng.cc
  src/model/params.cc
  src/model/config_io.cc
  src/model/airframe.cc
  src/model/actuators.cc
  src/model/aero.cc
  src/model/identification.cc
  src/model/wind.cc
  src/model/sensors.cc
  src/sim/world.cc
  src/sim/simulator.cc
)
add_library(tiltsitter::core ALIAS tiltsitter_core)
target_include_directories(tiltsitter_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tiltsitter_core PUBLIC Eigen3::Eigen PkgConfig::BULLET PRIVATE tomlplusplus::tomlplusplus)
