// Parameters of the baseline cascaded controller (pivot, INDI attitude, INDI
// guidance, navigation, weight schedule, flight manager). Defaults are the
// real airframe file's values where it has them, otherwise the paper's.
// The controller's own vehicle model (mass, inertia, arms) is deliberately
// separate from the plant's: a controller only knows what the autopilot knows.
#pragma once

#include <array>
#include <string>

#include "tiltsitter/control/schedule.h"
#include "tiltsitter/math/rotation.h"
#include "tiltsitter/model/params.h"

namespace tiltsitter {

// What the autopilot believes about the vehicle (airframe CONTROL_EFFECTIVENESS).
struct ControlModelParams {
  double mass = 0.4561;    // kg, MASS
  double ixx = 0.0072;     // kg m^2, I_XX (flight-tuned)
  double iyy = 0.0031;     // kg m^2, I_YY
  double izz = 0.011;      // kg m^2, I_ZZ
  double arm_y = 0.16;     // m, b: CG -> tilt axis along y_B (Y_DIST)
  double arm_z = 0.075;    // m, l: CG -> tilt axis along -z_B (Z_DIST)
  double max_thrust = 7.6; // N, per rotor command limit (static thrust at full throttle)
  double min_thrust = 0.0; // N, per rotor lower command limit in flight
  double max_tilt = 63.0 * kDegToRad;    // rad, tilt command limit
  double max_elevon = 63.0 * kDegToRad;  // rad, elevon command limit
  double servo_tau = 0.00325;  // s, modelled servo time constant (paper)
  double servo_rate = 12.54;   // rad/s, modelled servo rate limit (paper)
  double motor_tau = 0.00707;  // s, modelled motor time constant (paper)
  void Visit(ParamVisitor& v);
};

// Elevon effectiveness schedule of the paper (G_E25, G_E35 vs pitch and airspeed).
struct ElevonEffParams {
  double pitch_hover = 13.10;   // (rad/s^2)/rad, G_E25 at r_theta = 0
  double pitch_fwd = 21.83;     // (rad/s^2)/rad, G_E25 at r_theta = 1 (V < v_switch)
  double pitch_v2 = 0.1746;     // (rad/s^2)/rad/(m/s)^2, G_E25 slope in V^2 above v_switch
  double yaw_hover = 15.72;     // (rad/s^2)/rad, G_E35 at r_theta = 0
  double yaw_fwd = 26.19;       // (rad/s^2)/rad, G_E35 at r_theta = 1
  double yaw_v2 = 0.0873;       // (rad/s^2)/rad/(m/s)^2
  double v_switch = 12.0;       // m/s, airspeed above which the V^2 law applies
  double r_theta_start = -30.0 * kDegToRad;  // rad, pitch where r_theta leaves 0
  double r_theta_end = -60.0 * kDegToRad;    // rad, pitch where r_theta reaches 1
  void Visit(ParamVisitor& v);
};

struct IndiParams {
  double ref_err_p = 80.0, ref_err_q = 90.0, ref_err_r = 80.0;  // 1/s^2 per (quaternion vector)
  double ref_rate_p = 8.0, ref_rate_q = 8.0, ref_rate_r = 8.0;  // 1/s
  double max_rate_p = 100.0 * kDegToRad;  // rad/s, rate setpoint limit
  double max_rate_q = 100.0 * kDegToRad;
  double max_rate_r = 100.0 * kDegToRad;
  double filt_cutoff = 20.0;   // Hz, 2nd-order Butterworth on gyro and modelled actuators
  double rate = 500.0;         // Hz, control loop rate
  double gamma = 1e4;          // -, WLS objective scale
  std::array<double, 4> wv{10.0, 10.0, 0.1, 1.0};  // -, WLS_PRIORITIES (p, q, r, thrust)
  double wu_thrust = 0.001;    // -, thrust input weight
  int wls_max_iter = 100;      // -, active-set iteration cap
  void Visit(ParamVisitor& v);
};

struct GuidanceParams {
  double pos_gain = 0.6;        // 1/s, horizontal position -> speed
  double speed_gain = 2.0;      // 1/s, horizontal speed -> acceleration
  double pos_gainz = 1.5;       // 1/s
  double speed_gainz = 2.8;     // 1/s
  double heading_bank_gain = 15.0;  // deg/s, yaw-rate limit per unit roll in hover-speed turns (HEADING_BANK_GAIN)
  double fwd_sideslip_gain = 0.06;  // rad/s per m/s^2 of lateral specific force
  double max_airspeed = 16.0;   // m/s, cruise airspeed (MAX_AIRSPEED)
  double max_speed_hover = 5.0; // m/s, speed setpoint limit for position holds
  double max_vz = 3.0;          // m/s, vertical speed setpoint limit
  double pitch_lift_eff = 0.12; // (m/s^2)/rad/(m/s)^2, lift derivative vs pitch
  double accel_cutoff = 1.0;    // Hz, 2nd-order Butterworth on accelerometer (FILTER_CUTOFF)
  double max_roll = 45.0 * kDegToRad;   // rad
  double max_pitch_up = 25.0 * kDegToRad;    // rad, most positive pitch (backwards)
  double max_pitch_down = -120.0 * kDegToRad; // rad, most negative pitch (nose forward)
  double min_spec_thrust = 5.0;  // m/s^2, lower limit on commanded specific thrust: about the cruise trim (16 m/s), so cruise keeps its differential-thrust heading authority
  double max_spec_thrust = 25.0; // m/s^2
  double fwd_airspeed = 8.0;    // m/s, above: heading follows the velocity (coordinated)
  double max_accel_h = 6.0;     // m/s^2, horizontal acceleration reference limit
  double max_accel_v = 5.0;     // m/s^2, vertical acceleration reference limit
  double heading_gain = 1.0;    // 1/s, hover heading error -> heading rate
  double heading_min_speed = 1.0;  // m/s, hover: the heading follows the course above this speed
  double airspeed_gain = 2.0;   // 1/s, forward flight: airspeed error -> acceleration along the path
  double airspeed_cutoff = 2.0; // Hz, Butterworth on the pitot airspeed for that loop
  double max_accel_long = 3.0;  // m/s^2, forward flight: along-path acceleration limit
  // Wind estimator (a Kalman filter on the pitot-axis reading, WindEstimator).
  double wind_process_noise = 0.3;  // m/s/sqrt(s), random walk of the wind it follows
  double wind_meas_noise = 1.0;     // m/s, std of one reading's error (pitot noise, turbulence)
  double wind_prior_sigma = 5.0;    // m/s, std of the wind before the first reading
  std::array<double, 3> wu{1.0, 1.0, 1.0};      // roll, pitch, thrust
  std::array<double, 3> wv{100.0, 100.0, 1.0};  // north, east, down
  void Visit(ParamVisitor& v);
};

// Upper bound of the firmware-form pivot torque gains: the pivot torque l1 * 2 T_max is about 3.5 N m,
// so 10 N m/rad saturates it at 20 deg of pitch error; larger values are typing errors, not tunings.
inline constexpr double kMaxPivotTorqueGain = 10.0;

struct PivotParams {
  // Which gains the pivot law uses: "paper" (k1, k2 of the Lyapunov law) or
  // "firmware" (the airframe's torque gains gain_theta, gain_q, gain_i).
  std::string gains = "firmware";
  double k1 = 3.0;          // 1/s, pitch error decay rate
  double k2 = 10.0;         // 1/s, auxiliary state decay rate
  double gain_theta = 0.77; // N m/rad, firmware form: pitch-error torque gain (PIVOT_GAIN_THETA)
  double gain_q = 0.16;     // N m s/rad, firmware form: pitch-rate torque gain (PIVOT_GAIN_Q)
  double gain_i = 0.14;     // N m/rad, firmware form: PIVOT_GAIN_I (restarts every step: a second pitch-error gain)
  double rate_cutoff = 5.0; // Hz, first-order low pass on q in the pivot law (TAKEOFF_CUTOFF_Q); 0: unfiltered gyro
  double l1 = 0.23;         // m, tilt axis -> tail (L1)
  double l2 = 0.16;         // m, CG -> tail (L2)
  double weight_t = 8.56;   // N, thrust scale in W (WEIGHT_T)
  double weight_tilt = 63.0 * kDegToRad;  // rad, tilt scale in W
  double theta_ref_takeoff = 0.0;          // rad, target pitch of the take-off
  double theta_ref_landing = -90.0 * kDegToRad;  // rad, target pitch of the landing
  double ramp_rate = 1.0888;  // rad/s, theta_d ramp (0: step to the target); the firmware take-off module's rate
  double handover_pitch = 5.4 * kDegToRad;  // rad, |pitch| to hand over to INDI
  double handover_rate = 0.1;              // rad/s, |q| to hand over to INDI
  double landing_height = 0.15;            // m, LiDAR range that triggers the landing pivot
  double rest_pitch = -80.0 * kDegToRad;   // rad, pitch below which the landing is at rest
  double spool_time = 0.5;  // s, rotors tilt to the maximum and spool up before pivoting
  void Visit(ParamVisitor& v);
};

struct NavParams {
  double arrival_radius = 10.0;  // m, waypoint reached within this horizontal distance
  double hover_radius = 1.0;     // m, hover points reached within this distance
  double cross_gain = 0.3;       // 1/s, cross-track error -> lateral speed
  double max_cross_speed = 8.0;  // m/s
  double climb_speed = 1.5;      // m/s (NAV_CLIMB_VSPEED)
  double descend_speed = 0.8;    // m/s (NAV_DESCEND_VSPEED)
  void Visit(ParamVisitor& v);
};

struct ControllerParams {
  std::string variant = "tre";  // tre | e (elevons only) | tr (tilt only)
  ControlModelParams model;
  ElevonEffParams elevon_eff;
  ScheduleParams schedule;
  IndiParams indi;
  GuidanceParams guidance;
  PivotParams pivot;
  NavParams nav;
  void Visit(ParamVisitor& v);
};

}  // namespace tiltsitter
