// Outer loop: INDI guidance (paper, Sec. IV; Smeur et al. 2020). PD on the
// position and velocity errors gives an acceleration reference; WLS over
// (roll, pitch, specific thrust) increments with Wu = [1, 1, 1],
// Wv = [100, 100, 1] maps the acceleration error to increments of the
// filtered attitude and thrust. The effectiveness includes the thrust
// vector's rotation and the wing's lift (measured from the specific force
// along -x_B, plus its pitch derivative PITCH_LIFT_EFF V^2). Heading: in
// hover it turns towards the commanded course at a limited rate, in forward
// flight it follows the coordinated-turn rate g tan(roll) / V with a
// proportional sideslip correction.
#pragma once

#include <Eigen/Core>

#include "tiltsitter/control/indi_attitude.h"
#include "tiltsitter/control/ins.h"
#include "tiltsitter/control/params.h"
#include "tiltsitter/control/wind_estimator.h"
#include "tiltsitter/control/wls.h"
#include "tiltsitter/math/filters.h"
#include "tiltsitter/math/rotation.h"
#include "tiltsitter/model/sensors.h"

namespace tiltsitter {

struct GuidanceSetpoint {
  enum class Mode { kPosition, kVelocity };
  Mode mode = Mode::kPosition;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // m, position reference (position mode; z always)
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();  // m/s, velocity reference / feed-forward
  bool hold_altitude = true;  // velocity mode: z tracks p_W.z (else v_W.z is flown)
  bool heading_free = true;   // heading follows the course; false: hold `heading`
  double heading = 0.0;       // rad (NaN with heading_free false: hold the current heading)
};

class IndiGuidance {
 public:
  explicit IndiGuidance(const ControllerParams& p);
  void Reset(const Measurements& m, const Eigen::Vector3d& p_W, const Eigen::Vector3d& v_W,
             double thrust_z);
  // One step at the control rate. `thrust_z` is the inner loop's modelled specific thrust.
  AttitudeSetpoint Update(const Measurements& m, const GuidanceSetpoint& sp, double thrust_z);

  const Ins& ins() const { return ins_; }
  const Eigen::Vector3d& accel_ref() const { return a_ref_; }
  const Eigen::Vector3d& speed_ref() const { return v_sp_; }
  const Eigen::Vector3d& wind_estimate() const { return wind_est_.wind_W(); }
  const EulerZXY& euler_ref() const { return euler_sp_; }
  const Eigen::Matrix3d& G() const { return G_; }
  const WlsResult<3>& wls() const { return wls_; }

 private:
  ControllerParams p_;
  double dt_;
  Ins ins_;
  Butterworth2<3> accel_filter_;
  Butterworth2<3> state_filter_;  // roll, pitch, thrust_z through the same filter as the accelerations
  Eigen::Vector3d a_ref_ = Eigen::Vector3d::Zero(), v_sp_ = Eigen::Vector3d::Zero();
  WindEstimator wind_est_;
  double lift_ = 0;  // m/s^2, specific lift estimate (filtered)
  Butterworth2<1> lift_filter_;
  Butterworth2<1> airspeed_filter_;
  double airspeed_f_ = 0;
  EulerZXY euler_sp_;
  Eigen::Matrix3d G_ = Eigen::Matrix3d::Zero();
  WlsResult<3> wls_;
};

}  // namespace tiltsitter
