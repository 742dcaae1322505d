// A small inertial navigation filter for the guidance loop: position and
// velocity propagated with the accelerometer (rotated by the AHRS attitude)
// at the control rate and corrected by each GPS fix at the time the fix refers
// to (the GPS latency is compensated with a short history of estimates).
#pragma once

#include <array>

#include <Eigen/Core>

#include "tiltsitter/model/sensors.h"

namespace tiltsitter {

struct InsGains {
  double pos = 0.25;       // -, share of the position innovation applied per fix
  double vel = 0.25;       // -, share of the velocity innovation applied per fix
  double pos_to_vel = 0.3; // 1/s, position innovation -> velocity correction
  double accel_bias = 0.02;  // 1/s, velocity innovation -> accelerometer bias (W) per fix
};

class Ins {
 public:
  static constexpr int kHistory = 128;  // entries; must cover the GPS latency at the update rate

  explicit Ins(double rate_hz, InsGains gains = {}) : dt_(1.0 / rate_hz), gains_(gains) {}
  void Reset(const Eigen::Vector3d& p_W, const Eigen::Vector3d& v_W);
  // One step at the control rate.
  void Update(const Measurements& m);

  const Eigen::Vector3d& p_W() const { return p_; }
  const Eigen::Vector3d& v_W() const { return v_; }
  // Kinematic acceleration estimate in W (m/s^2), before bias correction is filtered.
  const Eigen::Vector3d& accel_W() const { return a_; }
  bool initialised() const { return initialised_; }

 private:
  struct Entry {
    double t = -1;
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  };
  double dt_;
  InsGains gains_;
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero(), v_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_ = Eigen::Vector3d::Zero(), bias_W_ = Eigen::Vector3d::Zero();
  std::array<Entry, kHistory> hist_{};
  int head_ = 0;
  std::uint64_t gps_seen_ = 0;
  bool initialised_ = false;
};

}  // namespace tiltsitter
