// Inner loop: INDI attitude control with WLS allocation (paper, Sec. III-B).
// attitude error -> rate reference -> angular-acceleration reference
// (REF_ERR / REF_RATE); the angular acceleration comes from the filtered
// derivative of the gyro, and the same filter is applied to the modelled
// actuator state, so the increment du = WLS(G, nu - filtered) is added to the
// filtered actuator state.
#pragma once

#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tiltsitter/control/params.h"
#include "tiltsitter/control/schedule.h"
#include "tiltsitter/control/wls.h"
#include "tiltsitter/math/filters.h"
#include "tiltsitter/model/sensors.h"
#include "tiltsitter/model/state.h"

namespace tiltsitter {

// What the inner loop tracks.
struct AttitudeSetpoint {
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();  // attitude reference
  double thrust_z = kGravity;     // m/s^2, specific thrust along -z_B
  bool rate_mode = false;         // true: track rate_B directly, ignore q_WB
  Eigen::Vector3d rate_B = Eigen::Vector3d::Zero();  // rad/s, rate setpoint (rate_mode) or feed-forward
};

// Which actuators a variant may use.
enum class Variant { kTre, kE, kTr };
Variant ParseVariant(const std::string& name);  // throws std::invalid_argument

class IndiAttitude {
 public:
  explicit IndiAttitude(const ControllerParams& p);

  // Starts from the actuator state `u` (the modelled actuators and filters at rest there).
  void Reset(const ActuatorVector& u, const Measurements& m);
  // One control step (called at params.indi.rate). Returns the actuator command.
  ActuatorVector Update(const Measurements& m, const AttitudeSetpoint& sp);

  // Diagnostics of the last update.
  const ActuatorVector& modelled_actuators() const { return u_model_; }
  const Eigen::Vector3d& angular_accel_filtered() const { return ang_acc_f_; }
  const Eigen::Vector3d& rate_ref() const { return rate_ref_; }
  const Eigen::Matrix<double, 4, 1>& nu() const { return nu_; }
  const Eigen::Matrix<double, 4, 6>& G() const { return G_; }
  double tilt_weight() const { return wt_; }
  double elevon_weight() const { return we_; }
  // Per actuator: the command sits on a limit.
  const std::array<bool, 6>& saturated() const { return saturated_; }
  const WlsResult<6>& wls() const { return wls_; }
  Variant variant() const { return variant_; }
  const WeightSchedule& schedule() const { return schedule_; }

 private:
  ControllerParams p_;
  Variant variant_;
  WeightSchedule schedule_;
  double dt_;
  double a_servo_ = 0, a_motor_ = 0;  // discrete first-order factors of the actuator model
  Eigen::Vector3d rate_gain_, err_over_rate_, max_rate_;  // REF_RATE, REF_ERR / REF_RATE, MAX_P/Q/R
  Butterworth2<3> gyro_filter_;
  Butterworth2<6> act_filter_;
  ActuatorVector u_model_{}, u_cmd_{};
  Eigen::Vector3d rate_prev_f_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d ang_acc_f_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d rate_ref_ = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 4, 1> nu_ = Eigen::Matrix<double, 4, 1>::Zero();
  Eigen::Matrix<double, 4, 6> G_ = Eigen::Matrix<double, 4, 6>::Zero();
  double wt_ = 0, we_ = 0;
  bool first_ = true;
  std::array<bool, 6> saturated_{};
  WlsResult<6> wls_;
};

// Command limits of the variant (tilt/elevon fixed at 0 where unused).
void ActuatorLimits(const ControllerParams& p, Variant v, ActuatorVector& umin, ActuatorVector& umax);

}  // namespace tiltsitter
