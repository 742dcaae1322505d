// Plain state structs shared by the model, the simulator and the controllers.
#pragma once

#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tiltsitter {

using Eigen::Quaterniond;
using Eigen::Vector3d;

// Actuator order everywhere in the core (the paper's):
// [tilt_L, tilt_R, thrust_L, thrust_R, elevon_L, elevon_R] in (rad, rad, N, N, rad, rad).
// Positive tilt / deflection = upward (towards -x_B), as in the paper.
inline constexpr int kNumActuators = 6;
enum ActuatorIndex : int { kTiltL = 0, kTiltR = 1, kThrustL = 2, kThrustR = 3, kElevonL = 4, kElevonR = 5 };
using ActuatorVector = std::array<double, kNumActuators>;  // (6) in the order above
inline constexpr const char* kActuatorNames[kNumActuators] = {"tilt_L",   "tilt_R",   "thrust_L",
                                                              "thrust_R", "elevon_L", "elevon_R"};

// Rigid-body state of the aircraft (CG), world frame NED.
struct BodyState {
  Vector3d p_W = Vector3d::Zero();               // position of the CG, m
  Vector3d v_W = Vector3d::Zero();               // velocity of the CG, m/s
  Quaterniond q_WB = Quaterniond::Identity();    // attitude, rotates B-vectors into W
  Vector3d w_B = Vector3d::Zero();               // body rates, rad/s
};

// Force and torque about the CG, both in the body frame.
struct Wrench {
  Vector3d force_B = Vector3d::Zero();   // N
  Vector3d torque_B = Vector3d::Zero();  // N m
  Wrench& operator+=(const Wrench& o) {
    force_B += o.force_B;
    torque_B += o.torque_B;
    return *this;
  }
};

}  // namespace tiltsitter
