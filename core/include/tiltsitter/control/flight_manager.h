// The baseline controller: a state machine
//   ground -> spool-up -> pivot take-off -> flight (mission) -> pivot landing -> disarmed
// over the pivot controller, the INDI guidance and the INDI attitude loop.
// It sees only measurements, its parameters and its own vehicle model.
#pragma once

#include <string>
#include <vector>

#include "tiltsitter/control/indi_attitude.h"
#include "tiltsitter/control/indi_guidance.h"
#include "tiltsitter/control/navigation.h"
#include "tiltsitter/control/params.h"
#include "tiltsitter/control/pivot.h"

namespace tiltsitter {

enum class Phase : int { kGround = 0, kSpool, kPivotTakeoff, kFlight, kPivotLanding, kDisarmed };
const char* PhaseName(Phase p);

struct PhaseEvent {
  double t;
  Phase from, to;
  std::string reason;
};

class FlightManager {
 public:
  FlightManager(const ControllerParams& p, FlightPlan plan);

  // on_ground: start lying on the ground (pivot take-off first), otherwise in
  // flight at the actuator state u. p_W, v_W: the INS initialisation (what the
  // autopilot's navigation knows at arming).
  void Reset(const Measurements& m, const ActuatorVector& u, bool on_ground, const Eigen::Vector3d& p_W,
             const Eigen::Vector3d& v_W, double arm_time = 0.0);
  // One control step (at params.indi.rate); returns the actuator command.
  ActuatorVector Update(const Measurements& m);

  Phase phase() const { return phase_; }
  const std::vector<PhaseEvent>& events() const { return events_; }
  const IndiAttitude& attitude() const { return att_; }
  const IndiGuidance& guidance() const { return guid_; }
  const Navigator& navigator() const { return nav_; }
  const PivotController& pivot() const { return pivot_; }
  const PivotOutput& pivot_output() const { return pivot_out_; }
  // Current references (for logging).
  const AttitudeSetpoint& attitude_setpoint() const { return att_sp_; }
  const GuidanceSetpoint& guidance_setpoint() const { return guid_sp_; }
  double pitch_reference() const { return theta_d_; }
  const ActuatorVector& command() const { return cmd_; }
  bool mission_done() const { return nav_.done(); }

 private:
  void Enter(Phase to, double t, std::string reason);
  ActuatorVector PivotCommand(const Measurements& m, double theta_target);

  ControllerParams p_;
  Variant variant_;
  IndiAttitude att_;
  IndiGuidance guid_;
  Navigator nav_;
  PivotController pivot_;
  PivotOutput pivot_out_;
  Phase phase_ = Phase::kGround;
  std::vector<PhaseEvent> events_;
  AttitudeSetpoint att_sp_;
  GuidanceSetpoint guid_sp_;
  ActuatorVector cmd_{};
  double t_phase_ = 0, arm_time_ = 0, theta_d_ = 0, rest_since_ = -1;
  double dt_;
};

}  // namespace tiltsitter
