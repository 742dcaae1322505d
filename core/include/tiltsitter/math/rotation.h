// Frames and attitude helpers. World W = NED, body B as in the paper.
// Euler angles are ZXY (yaw psi, roll phi, pitch theta): R_WB = Rz(psi) Rx(phi) Ry(theta),
// which has no singularity at pitch +-90 deg (forward flight and lying flat).
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tiltsitter {

struct EulerZXY {
  double roll = 0.0;   // phi, rad
  double pitch = 0.0;  // theta, rad
  double yaw = 0.0;    // psi, rad
};

// Quaternion from ZXY Euler angles (rad).
inline Eigen::Quaterniond QuatFromEulerZXY(const EulerZXY& e) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(e.yaw, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(e.roll, Eigen::Vector3d::UnitX()) *
                            Eigen::AngleAxisd(e.pitch, Eigen::Vector3d::UnitY()));
}

// ZXY Euler angles (rad) of an attitude q_WB.
inline EulerZXY EulerZXYFromQuat(const Eigen::Quaterniond& q_WB) {
  const Eigen::Matrix3d R = q_WB.normalized().toRotationMatrix();
  EulerZXY e;
  e.roll = std::asin(std::clamp(R(2, 1), -1.0, 1.0));
  e.pitch = std::atan2(-R(2, 0), R(2, 2));
  e.yaw = std::atan2(-R(0, 1), R(1, 1));
  return e;
}

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegToRad = kPi / 180.0;
inline constexpr double kRadToDeg = 180.0 / kPi;
inline constexpr double kGravity = 9.81;  // m/s^2, +z in NED

// Angle wrapped into (-pi, pi]. Huge angles (a diverging estimate) are reduced with one
// remainder first, so the loops never run more than a few times; NaN passes through.
inline double WrapPi(double a) {
  if (std::abs(a) > 1e3) a = std::remainder(a, 2 * kPi);
  while (a > kPi) a -= 2 * kPi;
  while (a <= -kPi) a += 2 * kPi;
  return a;
}

}  // namespace tiltsitter
