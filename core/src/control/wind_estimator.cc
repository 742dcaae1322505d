#include "tiltsitter/control/wind_estimator.h"

namespace tiltsitter {

void WindEstimator::Reset() {
  w_.setZero();
  P_ = Eigen::Matrix2d::Identity() * (prior_ * prior_);
}

void WindEstimator::Predict(double dt) {
  P_.diagonal().array() += q_ * q_ * dt;
}

bool WindEstimator::Update(const Eigen::Vector3d& nose_W, const Eigen::Vector3d& v_W, double V) {
  const Eigen::Vector2d H(nose_W.x(), nose_W.y());
  if (H.squaredNorm() < 0.25) return false;
  const double innovation = nose_W.dot(v_W) - V - H.dot(w_.head<2>());
  const Eigen::Vector2d PH = P_ * H;
  const double S = H.dot(PH) + r_ * r_;
  const Eigen::Vector2d K = PH / S;
  w_.head<2>() += K * innovation;
  // Joseph form: stays symmetric and positive definite in floating point.
  const Eigen::Matrix2d IKH = Eigen::Matrix2d::Identity() - K * H.transpose();
  P_ = IKH * P_ * IKH.transpose() + (r_ * r_) * K * K.transpose();
  return true;
}

}  // namespace tiltsitter
