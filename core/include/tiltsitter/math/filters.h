// Discrete filters for the controllers (fixed size, no allocation).
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace tiltsitter {

// Second-order Butterworth low-pass (bilinear transform with pre-warping),
// applied independently to each component of an N-vector.
template <int N>
class Butterworth2 {
 public:
  using Vec = Eigen::Matrix<double, N, 1>;
  Butterworth2() = default;
  Butterworth2(double cutoff_hz, double sample_hz) { Design(cutoff_hz, sample_hz); }

  void Design(double cutoff_hz, double sample_hz) {
    const double k = std::tan(M_PI * cutoff_hz / sample_hz);
    const double norm = 1.0 / (1.0 + std::sqrt(2.0) * k + k * k);
    b0_ = k * k * norm;
    b1_ = 2.0 * b0_;
    a1_ = 2.0 * (k * k - 1.0) * norm;
    a2_ = (1.0 - std::sqrt(2.0) * k + k * k) * norm;
  }
  // Starts at steady state on x.
  void Reset(const Vec& x) { x1_ = x2_ = y1_ = y2_ = x; }
  const Vec& Update(const Vec& x) {
    const Vec y = b0_ * (x + x2_) + b1_ * x1_ - a1_ * y1_ - a2_ * y2_;
    x2_ = x1_;
    x1_ = x;
    y2_ = y1_;
    y1_ = y;
    return y1_;
  }
  const Vec& output() const { return y1_; }
  const Vec& previous_output() const { return y2_; }

 private:
  double b0_ = 1, b1_ = 0, a1_ = 0, a2_ = 0;
  Vec x1_ = Vec::Zero(), x2_ = Vec::Zero(), y1_ = Vec::Zero(), y2_ = Vec::Zero();
};

}  // namespace tiltsitter
