// The step loop: measure -> (controller, outside) -> actuate -> wind -> forces
// -> integrate -> observe. One Simulator owns one Bullet world, the actuators,
// the wind field, the sensors and their random streams.
#pragma once

#include <algorithm>
#include <cmath>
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
  // Divergence bounds: a step that leaves them ends the run (Simulator::diverged()).
  double max_speed = 100.0;         // m/s, bound on |v_W| (about 4x the aircraft's top speed)
  double max_body_rate = 200.0;     // rad/s, bound on |w_B| (ground impacts below ~30 m/s stay under it)
  double max_distance = 1e5;        // m, bound on |p_W|
  double max_position_jump = 0.1;   // m, bound on |dp - v dt| in one step (Bullet's penetration push-out)
  void Visit(ParamVisitor& v);  // section "sim"
};

// Why a simulator stopped: the first bound a step violated. Terminal until Reset.
enum class Divergence : int {
  kNone = 0,
  kNanWind,        // the wind sample is NaN/inf
  kNanWrench,      // the force model (plus disturbance) returned NaN/inf
  kNanState,       // Bullet returned a NaN/inf state or contact force
  kPhysicsBlowup,  // the position jumped by more than the velocity explains (max_position_jump)
  kOutOfBounds,    // |p_W| > max_distance
  kOverspeed,      // |v_W| > max_speed
  kOverrate,       // |w_B| > max_body_rate
};
// Stable snake_case name: "none", "nan_wind", "nan_wrench", "nan_state",
// "physics_blowup", "out_of_bounds", "overspeed", "overrate".
const char* DivergenceName(Divergence d);

// Everything a simulator is built from; loadable from one TOML file.
struct SimConfig {
  Airframe airframe;
  SensorParams sensors;
  SimParams sim;
  WindParams wind;
  ControllerParams controller;  // the baseline controller (the plant ignores it)
  void Visit(ParamVisitor& v);
};

// Physics steps per control step, 1 / (rate physics_dt): a whole number >= 1 in a valid config
// (SimConfig's rule), since the controller runs every that many steps and assumes dt = 1 / rate.
inline double PhysicsStepsPerControl(double rate, double physics_dt) { return 1.0 / (rate * physics_dt); }
// The same as the whole number the flight loops count by.
inline int ControlEvery(const SimConfig& c) {
  return std::max(1, static_cast<int>(std::lround(PhysicsStepsPerControl(c.controller.indi.rate, c.sim.physics_dt))));
}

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

  // Restarts time at 0 from `ic`; all random streams seeded from `seed`;
  // clears any divergence. Throws std::invalid_argument on a non-finite `ic`
  // or a zero quaternion. An `ic` outside the divergence bounds (or a wind
  // that is NaN at t = 0) leaves the simulator diverged from the start.
  void Reset(std::uint64_t seed, const InitialCondition& ic);
  // One physics step with the actuator command (order of state.h).
  // Throws std::invalid_argument on a non-finite command. If the step would
  // violate a divergence bound, the simulator becomes diverged() and keeps
  // every output (state, wrench, actuators, wind, measurements, time) at the
  // last good step, so no NaN is ever exposed. Step() on a diverged simulator
  // is a no-op (after the command check) until the next Reset().
  void Step(const ActuatorVector& command);

  // True once a step violated a bound of SimParams (terminal until Reset).
  bool diverged() const { return divergence_ != Divergence::kNone; }
  Divergence divergence() const { return divergence_; }
  // DivergenceName(divergence()): "none" while not diverged.
  const char* divergence_reason() const { return DivergenceName(divergence_); }
  // One line with the offending value and the bound ("" while not diverged).
  const std::string& divergence_detail() const { return divergence_detail_; }
  // External disturbance wrench (N, N m in B) added to the force model on
  // every step until changed; zero after construction (Reset keeps it).
  // Not validated: a non-finite value makes the next step end in "nan_wrench",
  // the path a NaN from the force model takes (tests use it as that hook).
  void set_disturbance_B(const Wrench& w) { disturbance_B_ = w; }
  const Wrench& disturbance_B() const { return disturbance_B_; }

  double time() const { return time_; }
  std::int64_t steps() const { return steps_; }
  const BodyState& state() const { return state_; }
  const ActuatorVector& actuator_state() const { return actuators_.state(); }
  const Actuators& actuators() const { return actuators_; }
  const Vector3d& wind_W() const { return wind_W_; }  // m/s, NED, of the last good step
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
  Vector3d wind_W_ = Vector3d::Zero();
  Wrench disturbance_B_;
  Divergence divergence_ = Divergence::kNone;
  std::string divergence_detail_;
  double time_ = 0;
  std::int64_t steps_ = 0;
  std::uint64_t seed_ = 0;
  bool sensors_enabled_ = true, wind_enabled_ = true;

  // First bound that `next` violates after a step from `prev` (kNone if none);
  // `prev` null at Reset. Fills `detail` only on a violation.
  Divergence Check(const BodyState* prev, const BodyState& next, const ContactInfo& contacts,
                   std::string& detail) const;
  void Diverge(Divergence d, std::string detail);
  void DivergeInStep(Divergence d, const std::string& detail);  // adds the step number and time
};

}  // namespace tiltsitter
