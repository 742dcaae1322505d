#include "tiltsitter/control/wind_estimator.h"

namespace tiltsitter {

void WindEstimator::Reset() {
  w_.setZero();
  P_ = Eigen::Matrix2d::Identity() * (p_.wind_prior_sigma * p_.wind_prior_sigma);
}

void WindEstimator::Predict(double dt) {
  P_.diagonal().array() += p_.wind_process_noise * p_.wind_process_noise * dt;
}

bool WindEstimator::Update(const Eigen::Vector3d& nose_W, const Eigen::Vector3d& v_W, double V) {
  const Eigen::Vector2d H(nose_W.x(), nose_W.y());
  if (H.squaredNorm() < 0.25) return false;
  const double innovation = nose_W.dot(v_W) - V - H.dot(w_);
  const Eigen::Vector2d PH = P_ * H;
  const double S = H.dot(PH) + p_.wind_meas_noise * p_.wind_meas_noise;
  const Eigen::Vector2d K = PH / S;
  w_ += K * innovation;
  // Joseph form: stays symmetric and positive definite in floating point.
  const Eigen::Matrix2d IKH = Eigen::Matrix2d::Identity() - K * H.transpose();
  P_ = IKH * P_ * IKH.transpose() + (p_.wind_meas_noise * p_.wind_meas_noise) * K * K.transpose();
  return true;
}

}  // namespace tiltsitter
