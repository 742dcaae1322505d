#include <gtest/gtest.h>

#include <cmath>

#include "tiltsitter/model/actuators.h"

namespace tiltsitter {
namespace {

TEST(Actuators, FirstOrderStepResponseMatchesExponential) {
  Airframe a;
  a.actuators.servo_rate = 1e6;  // no rate limit for this check
  Actuators act;
  act.Reset(a, {});
  const double dt = 1e-3, c = 0.1;
  for (int k = 1; k <= 10; ++k) {
    act.Step({c, 0, 1.0, 0, 0, 0}, dt);
    const double t = k * dt;
    EXPECT_NEAR(act.state()[kTiltL], c * (1 - std::exp(-t / a.actuators.servo_tau)), 1e-12);
    EXPECT_NEAR(act.state()[kThrustL], 1.0 * (1 - std::exp(-t / a.actuators.motor_tau)), 1e-12);
  }
}

TEST(Actuators, ServoRateLimitAndSaturation) {
  Airframe a;
  Actuators act;
  act.Reset(a, {});
  const double dt = 1e-3;
  act.Step({10.0, -10.0, 100.0, -5.0, 2.0, -2.0}, dt);
  // A large step moves at exactly the rate limit.
  EXPECT_NEAR(act.state()[kTiltL], a.actuators.servo_rate * dt, 1e-15);
  EXPECT_NEAR(act.state()[kTiltR], -a.actuators.servo_rate * dt, 1e-15);
  EXPECT_TRUE(act.saturated(kTiltL));
  EXPECT_DOUBLE_EQ(act.command()[kThrustL], a.rotor.max_thrust());
  EXPECT_DOUBLE_EQ(act.command()[kThrustR], 0.0);
  for (int k = 0; k < 2000; ++k) act.Step({10.0, -10.0, 100.0, -5.0, 2.0, -2.0}, dt);
  EXPECT_NEAR(act.state()[kTiltL], a.actuators.max_tilt, 1e-9);
  EXPECT_NEAR(act.state()[kElevonR], -a.actuators.max_elevon, 1e-9);
  EXPECT_NEAR(act.state()[kThrustL], a.rotor.max_thrust(), 1e-9);
  EXPECT_NEAR(a.actuators.max_tilt, 63.0 * kDegToRad, 1e-15);
}

TEST(Actuators, ThrustCurveInverse) {
  RotorParams r;
  EXPECT_NEAR(r.max_thrust(), 7.6366, 1e-4);  // K1 9600^2 + K2 9600 + K3 (airframe file)
  for (double x : {500.0, 4350.0, 9000.0}) EXPECT_NEAR(PprzFromThrust(r, ThrustFromPprz(r, x)), x, 1e-8);
}

}  // namespace
}  // namespace tiltsitter
