// Horizontal wind estimate from GPS velocity, attitude and the pitot airspeed.
//
// The pitot reads the air-relative velocity along its axis (the nose, -z_B), so
// each reading is one linear equation in the wind w:
//     n . (v - w) = V     <=>     n_h . w_h = n . v - V     (vertical wind taken as 0),
// n the nose direction in the world frame, v the ground velocity. Flying one
// heading observes the wind along the nose only; the component across it (what
// makes sideslip) becomes observable once the heading changes. A Kalman filter
// on w_h (random walk) weighs the readings by how much they tell; with no process
// noise it is exactly the recursive least-squares solution with a Gaussian prior.
#pragma once

#include <Eigen/Core>

#include "tiltsitter/control/params.h"

namespace tiltsitter {

class WindEstimator {
 public:
  explicit WindEstimator(const GuidanceParams& p)
      : q_(p.wind_process_noise), r_(p.wind_meas_noise), prior_(p.wind_prior_sigma) {
    Reset();
  }
  // Zero wind, covariance prior_sigma^2 I.
  void Reset();
  // Time update over dt (s): covariance grows by process_noise^2 dt.
  void Predict(double dt);
  // One pitot reading V (m/s, along nose_W, a unit vector in the world frame)
  // at ground velocity v_W. Ignored when the nose is within 60 deg of vertical
  // (|horizontal part| < 0.5: the reading says little about the horizontal wind).
  // Returns whether it was used.
  bool Update(const Eigen::Vector3d& nose_W, const Eigen::Vector3d& v_W, double V);

  // Horizontal wind (m/s, NED, z = 0).
  const Eigen::Vector3d& wind_W() const { return w_; }
  const Eigen::Matrix2d& covariance() const { return P_; }

 private:
  double q_, r_, prior_;  // process noise (m/s/sqrt(s)), reading error (m/s), prior std (m/s)
  Eigen::Vector3d w_ = Eigen::Vector3d::Zero();  // z stays 0
  Eigen::Matrix2d P_ = Eigen::Matrix2d::Zero();
};

}  // namespace tiltsitter
