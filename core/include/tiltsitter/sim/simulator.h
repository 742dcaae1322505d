// The step loop: measure -> (controller, outside) -> actuate -> wind -> forces
// -> integrate -> observe. One Simulator owns one Bullet world, the actuators,
// the wind field, the sensors and their random streams.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "tiltsitter/control/params.h"
#include "tiltsitter/model/actuators.h"
#include "tiltsitter/model/aero.h"
#include "tiltsitter/model/airframe.h"
#include "tiltsitter/model/sensors.h"
#include "tiltsitter/model/wind.h"
#include "tiltsitter/sim/world.h"

namespace tiltsitter {

struct SimParams {
  double physics_dt = 0.001;  // s, fixed Bullet step
  WorldParams world;
  void Visit(ParamVisitor& v);  // section "sim"
};

// Everything a simulator is built from; loadable from one TOML file.
struct SimConfig {
  Airframe airframe;
  SensorParams sensors;
  SimParams sim;
  WindParams wind;
  ControllerParams controller;  // the baseline controller (the plant ignores it)
  void Visit(ParamVisitor& v);
};

struct InitialCondition {
  BodyState body;                  // rigid-body state
  ActuatorVector actuators{};      // initial actuator state
};

// Initial condition of the aircraft lying belly-down on the ground (pitch -90
// deg, CG at its resting height), rotors at `tilt` (rad), heading `yaw` (rad).
InitialCondition LyingOnGround(const Airframe& a, double tilt = 0.0, double yaw = 0.0);
// Hover at position p_W (identity attitude up to yaw), actuators at zero.
InitialCondition HoverAt(const Vector3d& p_W, double yaw = 0.0);

class Simulator {
 public:
  explicit Simulator(const SimConfig& config);
  ~Simulator();

  // Restarts time at 0 from `ic`; all random streams seeded from `seed`.
  void Reset(std::uint64_t seed, const InitialCondition& ic);
  // One physics step with the actuator command (order of state.h).
  // Throws std::invalid_argument on a non-finite command.
  void Step(const ActuatorVector& command);

  double time() const { return time_; }
  std::int64_t steps() const { return steps_; }
  const BodyState& state() const { return state_; }
  const ActuatorVector& actuator_state() const { return actuators_.state(); }
  const Actuators& actuators() const { return actuators_; }
  const Vector3d& wind_W() const { return wind_.wind_W(); }
  const Measurements& measurements() const { return sensors_.measurements(); }
  const Wrench& wrench_B() const { return wrench_; }
  const Vector3d& accel_W() const { return accel_W_; }
  const ContactInfo& contacts() const { return contacts_; }
  // Air-relative velocity of the CG in B (m/s).
  Vector3d v_air_B() const;
  const SimConfig& config() const { return config_; }
  const AeroModel& aero() const { return aero_; }
  ForceOptions& force_options() { return force_options_; }
  // Switch sensors off for speed (measurements then stay at their reset values).
  void set_sensors_enabled(bool on) { sensors_enabled_ = on; }
  void set_wind_enabled(bool on) { wind_enabled_ = on; }

 private:
  SimConfig config_;
  AeroModel aero_;
  std::unique_ptr<BulletWorld> world_;
  Actuators actuators_;
  WindField wind_;
  Sensors sensors_;
  ForceOptions force_options_;
  BodyState state_;
  Wrench wrench_;
  Vector3d accel_W_ = Vector3d::Zero();
  ContactInfo contacts_;
  double time_ = 0;
  std::int64_t steps_ = 0;
  std::uint64_t seed_ = 0;
  bool sensors_enabled_ = true, wind_enabled_ = true;
};

}  // namespace tiltsitter
