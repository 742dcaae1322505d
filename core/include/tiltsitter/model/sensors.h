// Sensor models of the TRE-tailsitter: IMU (gyro, accelerometer), the AHRS
// attitude estimate, pitot airspeed (SDP33), GPS (u-blox M9N) and LiDAR height
// (TFMini-S). Each sensor samples the true state at its own rate and holds its
// value in between (sample-and-hold). Each sensor draws only from its own Rng
// stream, so adding, removing or retuning one never changes another's noise.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tiltsitter/math/rng.h"
#include "tiltsitter/math/rotation.h"
#include "tiltsitter/model/params.h"
#include "tiltsitter/model/state.h"

namespace tiltsitter {

// Rate gyro (MPU9250 on the Pixracer), measures w_B.
struct GyroParams {
  double rate = 500.0;            // Hz, sample rate (the autopilot loop, airframe PERIODIC_FREQUENCY)
  double noise_sigma = 0.003;     // rad/s, white noise std per sample and axis
  double bias_sigma = 0.005;      // rad/s, std of the constant bias drawn per axis at each reset
  double bias_random_walk = 0.0;  // rad/s/sqrt(s), bias random-walk density (0: constant bias)
  void Visit(ParamVisitor& v);
};

// Accelerometer, measures the specific force f_B = R_BW (a_W - g_W).
struct AccelParams {
  double rate = 500.0;            // Hz, sample rate
  double noise_sigma = 0.05;      // m/s^2, white noise std per sample and axis
  double bias_sigma = 0.05;       // m/s^2, std of the constant bias drawn per axis at each reset
  double bias_random_walk = 0.0;  // m/s^2/sqrt(s), bias random-walk density (0: constant bias)
  void Visit(ParamVisitor& v);
};

// Attitude estimate of the autopilot's AHRS: truth rotated by a small body-frame
// error = constant part (drawn at reset) + white part (per sample).
struct AhrsParams {
  double rate = 500.0;          // Hz, estimate update rate
  double noise_sigma = 0.002;   // rad, white rotation error std per sample and axis
  double bias_sigma = 0.005;    // rad, std of the constant rotation error per axis, drawn at reset
  void Visit(ParamVisitor& v);
};

// Pitot-static airspeed along the pitot axis -z_B. The error is modelled on the
// differential pressure, so it grows as the airspeed falls: V_read =
// sqrt(V^2 + 2 (offset + noise_p) / rho) + noise_v. Near zero airspeed the reading
// is noise-dominated and biased upwards; below min_reliable_speed it is flagged
// invalid (the paper: pitot readings are inaccurate at low airspeed).
struct PitotParams {
  double rate = 50.0;                  // Hz, sample rate
  double noise_sigma = 0.1;            // m/s, white speed noise std per sample
  double pressure_noise = 0.5;         // Pa, white differential-pressure noise std per sample
  double pressure_offset_sigma = 1.0;  // Pa, std of the residual zero offset, drawn at reset
  double air_density = 1.225;          // kg/m^3, density used to turn pressure into speed
  double min_reliable_speed = 3.5;     // m/s, readings below are flagged invalid
  void Visit(ParamVisitor& v);
};

// Fixes waiting out the GPS latency; bounds latency * rate (checked at Reset).
inline constexpr int kGpsMaxPendingFixes = 16;

// GPS position and velocity (u-blox M9N). A fix is taken on the rate grid and
// published `latency` seconds later; gps_t says when it was taken.
struct GpsParams {
  double rate = 10.0;          // Hz, fix rate
  double latency = 0.1;        // s, fix time -> availability
  double pos_sigma_h = 0.3;    // m, white horizontal (N, E) position noise std per fix
  double pos_sigma_v = 0.5;    // m, white vertical (D) position noise std per fix
  double vel_sigma_h = 0.05;   // m/s, white horizontal velocity noise std per fix
  double vel_sigma_v = 0.1;    // m/s, white vertical velocity noise std per fix
  void Visit(ParamVisitor& v);
};

// LiDAR rangefinder (TFMini-S) at the tail, looking along +z_B; measures the
// slant range to the ground plane z_W = 0 along its axis.
struct LidarParams {
  double rate = 100.0;           // Hz, sample rate
  double min_range = 0.1;        // m, blind zone below
  double max_range = 12.0;       // m, no return beyond
  double near_sigma = 0.01;      // m, noise std below far_boundary
  double far_sigma_ratio = 0.01; // -, noise std / range at and beyond far_boundary
  double far_boundary = 6.0;     // m
  double max_tilt = 60.0 * kDegToRad;  // rad, largest axis angle from straight down with a return
  double offset_z = 0.16;        // m, mount position along z_B from the CG (tail, airframe L2)
  void Visit(ParamVisitor& v);
};

struct SensorParams {
  GyroParams gyro;
  AccelParams accel;
  AhrsParams ahrs;
  PitotParams pitot;
  GpsParams gps;
  LidarParams lidar;
  // Sections sensors.gyro, sensors.accel, sensors.ahrs, sensors.pitot, sensors.gps, sensors.lidar.
  void Visit(ParamVisitor& v);
};

// What the sensors look at; the simulator fills it each step and keeps it.
struct SensorTruth {
  BodyState body;
  Eigen::Vector3d accel_W = Eigen::Vector3d::Zero();  // m/s^2, kinematic acceleration of the CG
  Eigen::Vector3d v_air_B = Eigen::Vector3d::Zero();  // m/s, air-relative velocity in B (v_W - wind)
};

// Latest sample of every sensor, held between samples. `*_updated` is true
// only on the Update call that produced a new sample; `*_count` counts samples
// since Reset, so a consumer running at another rate can detect fresh data.
struct Measurements {
  double t = 0.0;  // s, simulation time of the last Update

  Eigen::Vector3d gyro_B = Eigen::Vector3d::Zero();   // rad/s, body rates
  Eigen::Vector3d accel_B = Eigen::Vector3d::Zero();  // m/s^2, specific force
  Eigen::Quaterniond q_WB_est = Eigen::Quaterniond::Identity();  // AHRS attitude estimate

  double airspeed = 0.0;        // m/s, along -z_B, >= 0
  bool airspeed_valid = false;  // false below min_reliable_speed: do not trust `airspeed`

  Eigen::Vector3d gps_p_W = Eigen::Vector3d::Zero();  // m, position of the CG (NED)
  Eigen::Vector3d gps_v_W = Eigen::Vector3d::Zero();  // m/s, velocity of the CG (NED)
  bool gps_valid = false;       // false until the first fix has arrived
  double gps_t = 0.0;           // s, time the fix refers to (t - latency when fresh)

  double lidar_range = 0.0;     // m, slant range along +z_B; 0 when invalid
  bool lidar_valid = false;     // false out of range or with the axis tilted beyond max_tilt

  bool gyro_updated = false;
  bool accel_updated = false;
  bool attitude_updated = false;
  bool airspeed_updated = false;
  bool gps_updated = false;
  bool lidar_updated = false;

  std::uint64_t gyro_count = 0;
  std::uint64_t accel_count = 0;
  std::uint64_t attitude_count = 0;
  std::uint64_t airspeed_count = 0;
  std::uint64_t gps_count = 0;  // fixes published (not taken)
  std::uint64_t lidar_count = 0;
};

// True slant range (m) from a LiDAR at offset_z_B along z_B from the CG, looking
// along +z_B, to the ground plane z_W = 0; +infinity when the axis points at or
// above the horizon, 0 when the sensor is at or below the ground.
double LidarRangeTruth(const BodyState& body, double offset_z_B);

// Specific force (m/s^2) in B that an ideal accelerometer at the CG reads.
Eigen::Vector3d SpecificForceB(const Eigen::Quaterniond& q_WB, const Eigen::Vector3d& accel_W);

class Sensors {
 public:
  Sensors();  // default parameters, seed 0

  // Validates `params` (throws ConfigError naming the field), redraws the
  // biases and re-arms every sensor: the next Update samples all of them.
  void Reset(const SensorParams& params, std::uint64_t seed);

  // Samples each sensor whose period has elapsed at time t (s). Call once per
  // physics step with non-decreasing t. Does not allocate.
  void Update(const SensorTruth& truth, double t);

  const Measurements& measurements() const { return m_; }
  const SensorParams& params() const { return params_; }
  // Constant errors drawn at the last Reset (for logging and tests).
  const Eigen::Vector3d& gyro_bias_B() const { return gyro_bias_B_; }
  const Eigen::Vector3d& accel_bias_B() const { return accel_bias_B_; }

 private:
  // Sampling grid t0 + k / rate; robust to rounding in the caller's time.
  class SampleClock {
   public:
    void Reset(double rate);
    // True when a sample is due at t; then advances to the next grid slot.
    bool Due(double t) { return t >= next_due_ && Advance(t); }
    double period() const { return period_; }
    // A sample may come this fraction of a period early, so rounding in an
    // accumulated simulation time never skips or doubles one.
    static constexpr double kTolerance = 1e-3;

   private:
    bool Advance(double t);
    // Grid time of slot k, less a small tolerance; from t0, so no drift over long runs.
    double SlotTime(double k) const { return t0_ + (k - kTolerance) * period_; }
    double rate_ = 1.0;     // Hz
    double period_ = 1.0;   // s
    double t0_ = 0.0;       // s, time of the first sample
    double k_ = 0.0;        // index of the next slot (a double: exact up to 2^53)
    double next_due_ = 0.0; // s
    bool started_ = false;
  };

  struct GpsFix {
    double t;
    Eigen::Vector3d p_W, v_W;
  };

  static Eigen::Vector3d Normal3(FastRng& rng);  // three draws in a fixed order
  void SampleGyro(const SensorTruth& truth);
  void SampleAccel(const SensorTruth& truth);
  void SampleAttitude(const SensorTruth& truth);
  void SamplePitot(const SensorTruth& truth);
  void TakeGpsFix(const SensorTruth& truth, double t);
  void PublishGpsFixes(double t);
  void SampleLidar(const SensorTruth& truth);

  SensorParams params_;
  Measurements m_;

  // One generator per sensor, each seeded from Rng(seed, its RngStream).
  FastRng gyro_rng_, accel_rng_, ahrs_rng_, pitot_rng_, gps_rng_, lidar_rng_;
  SampleClock gyro_clock_, accel_clock_, ahrs_clock_, pitot_clock_, gps_clock_, lidar_clock_;

  Eigen::Vector3d gyro_bias_B_ = Eigen::Vector3d::Zero();   // rad/s, constant part
  Eigen::Vector3d gyro_walk_B_ = Eigen::Vector3d::Zero();   // rad/s, random-walk part
  Eigen::Vector3d accel_bias_B_ = Eigen::Vector3d::Zero();  // m/s^2, constant part
  Eigen::Vector3d accel_walk_B_ = Eigen::Vector3d::Zero();  // m/s^2, random-walk part
  Eigen::Vector3d ahrs_bias_B_ = Eigen::Vector3d::Zero();   // rad, constant rotation error
  double gyro_walk_step_ = 0.0;   // rad/s, random-walk std per sample
  double accel_walk_step_ = 0.0;  // m/s^2, random-walk std per sample
  double pitot_offset_ = 0.0;     // Pa, zero offset
  double lidar_cos_max_tilt_ = 0.5;

  std::array<GpsFix, kGpsMaxPendingFixes> gps_pending_{};  // ring buffer of fixes in flight
  int gps_head_ = 0;   // oldest pending fix
  int gps_size_ = 0;
};

}  // namespace tiltsitter
