#include "tiltsitter/model/sensors.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "tiltsitter/model/config_io.h"

namespace tiltsitter {
namespace {

// Small rotation by the rotation vector theta (rad): normalised (1, theta / 2),
// whose angle 2 atan(|theta| / 2) equals |theta| to third order (1e-8 rad at
// 0.005 rad) at a fraction of the cost of sin/cos; exactly identity for theta = 0.
Quaterniond SmallRotation(const Vector3d& theta) {
  const Vector3d half = 0.5 * theta;
  const double x = half.squaredNorm();
  // 1 / sqrt(1 + x): the series is exact to rounding for x <= 1e-4 (|theta| <= 0.02 rad,
  // remainder < 3e-17) and avoids a sqrt and a division per sample.
  const double inv_norm =
      x <= 1e-4 ? 1.0 + x * (-0.5 + x * (0.375 - 0.3125 * x)) : 1.0 / std::sqrt(1.0 + x);
  return Quaterniond(inv_norm, inv_norm * half.x(), inv_norm * half.y(), inv_norm * half.z());
}

// Visits the fields shared by the gyro and the accelerometer.
void VisitImuChannel(ParamVisitor& v, std::string_view section, std::string_view doc,
                     std::string_view unit, std::string_view walk_unit, double& rate,
                     double& noise_sigma, double& bias_sigma, double& bias_random_walk) {
  v.BeginSection(section, doc);
  v.Real(Spec("rate", "Hz", "airframe", "sample rate (autopilot loop PERIODIC_FREQUENCY)",
              Range::Positive()),
         rate);
  v.Real(Spec("noise_sigma", unit, "estimate", "white noise std per sample and axis",
              Range::NonNegative()),
         noise_sigma);
  v.Real(Spec("bias_sigma", unit, "estimate",
              "std of the constant bias per axis, drawn at each reset", Range::NonNegative()),
         bias_sigma);
  v.Real(Spec("bias_random_walk", walk_unit, "estimate",
              "bias random-walk density (0: constant bias)", Range::NonNegative()),
         bias_random_walk);
  v.EndSection();
}

}  // namespace

// Draws in sequence: the evaluation order of constructor arguments is
// unspecified, and the sequence must be the same with every compiler.
Vector3d Sensors::Normal3(FastRng& rng) {
  const double x = rng.Normal();
  const double y = rng.Normal();
  const double z = rng.Normal();
  return Vector3d(x, y, z);
}

void GyroParams::Visit(ParamVisitor& v) {
  VisitImuChannel(v, "sensors.gyro", "rate gyro (MPU9250), measures w_B", "rad/s",
                  "rad/s/sqrt(s)", rate, noise_sigma, bias_sigma, bias_random_walk);
}

void AccelParams::Visit(ParamVisitor& v) {
  VisitImuChannel(v, "sensors.accel",
                  "accelerometer (MPU9250), measures the specific force R_BW (a_W - g_W)",
                  "m/s^2", "m/s^2/sqrt(s)", rate, noise_sigma, bias_sigma, bias_random_walk);
}

void AhrsParams::Visit(ParamVisitor& v) {
  v.BeginSection("sensors.ahrs",
                 "attitude estimate of the autopilot: truth rotated by a small body-frame error");
  v.Real(Spec("rate", "Hz", "airframe", "estimate update rate (autopilot loop)", Range::Positive()),
         rate);
  v.Real(Spec("noise_sigma", "rad", "estimate", "white rotation error std per sample and axis",
              Range::NonNegative()),
         noise_sigma);
  v.Real(Spec("bias_sigma", "rad", "estimate",
              "std of the constant rotation error per axis, drawn at each reset",
              Range::NonNegative()),
         bias_sigma);
  v.EndSection();
}

void PitotParams::Visit(ParamVisitor& v) {
  v.BeginSection("sensors.pitot",
                 "pitot airspeed (SDP33) along -z_B; error on the differential pressure, "
                 "unreliable at low airspeed");
  v.Real(Spec("rate", "Hz", "estimate", "sample rate", Range::Positive()), rate);
  v.Real(Spec("noise_sigma", "m/s", "estimate", "white speed noise std per sample",
              Range::NonNegative()),
         noise_sigma);
  v.Real(Spec("pressure_noise", "Pa", "estimate",
              "white differential-pressure noise std per sample", Range::NonNegative()),
         pressure_noise);
  v.Real(Spec("pressure_offset_sigma", "Pa", "estimate",
              "std of the residual zero offset, drawn at each reset", Range::NonNegative()),
         pressure_offset_sigma);
  v.Real(Spec("air_density", "kg/m^3", "estimate",
              "density used to convert the pressure error into speed", Range::Positive()),
         air_density);
  v.Real(Spec("min_reliable_speed", "m/s", "paper",
              "readings below are flagged invalid (paper: inaccurate at low airspeed; value "
              "estimated)",
              Range::NonNegative()),
         min_reliable_speed);
  v.EndSection();
}

void GpsParams::Visit(ParamVisitor& v) {
  v.BeginSection("sensors.gps", "GPS position and velocity (u-blox M9N), published after a latency");
  v.Real(Spec("rate", "Hz", "estimate", "fix rate", Range::Positive()), rate);
  v.Real(Spec("latency", "s", "estimate", "delay from taking a fix to its availability",
              Range::NonNegative()),
         latency);
  v.Real(Spec("pos_sigma_h", "m", "estimate", "white horizontal position noise std per fix",
              Range::NonNegative()),
         pos_sigma_h);
  v.Real(Spec("pos_sigma_v", "m", "estimate", "white vertical position noise std per fix",
              Range::NonNegative()),
         pos_sigma_v);
  v.Real(Spec("vel_sigma_h", "m/s", "estimate", "white horizontal velocity noise std per fix",
              Range::NonNegative()),
         vel_sigma_h);
  v.Real(Spec("vel_sigma_v", "m/s", "estimate", "white vertical velocity noise std per fix",
              Range::NonNegative()),
         vel_sigma_v);
  // Fixes in flight: at most floor(latency * rate) + 1, plus one taken in the same step.
  v.Rule(latency * rate <= kGpsMaxPendingFixes - 2, "latency, rate",
         "latency * rate must be <= 14 (pending-fix buffer)" + RuleValues({{"latency", latency}, {"rate", rate}}));
  v.EndSection();
}

void LidarParams::Visit(ParamVisitor& v) {
  v.BeginSection("sensors.lidar",
                 "LiDAR rangefinder (TFMini-S) at the tail looking along +z_B; slant range to "
                 "the ground");
  v.Real(Spec("rate", "Hz", "estimate", "sample rate (TFMini-S default)", Range::Positive()),
         rate);
  v.Real(Spec("min_range", "m", "estimate", "blind zone below (TFMini-S)", Range::NonNegative()),
         min_range);
  v.Real(Spec("max_range", "m", "estimate", "no return beyond (TFMini-S)", Range::Positive()),
         max_range);
  v.Real(Spec("near_sigma", "m", "estimate", "noise std below far_boundary", Range::NonNegative()),
         near_sigma);
  v.Real(Spec("far_sigma_ratio", "-", "estimate", "noise std / range at and beyond far_boundary",
              Range::NonNegative()),
         far_sigma_ratio);
  v.Real(Spec("far_boundary", "m", "estimate", "range where the noise turns relative",
              Range::NonNegative()),
         far_boundary);
  v.Real(DegSpec("max_tilt_deg", "estimate", "largest axis angle from straight down with a return",
                 Range{0.0, 90.0, true, false}),
         max_tilt);
  v.Real(Spec("offset_z", "m", "airframe", "mount position along z_B from the CG (tail, L2)"),
         offset_z);
  v.Rule(min_range < max_range, "min_range, max_range",
         "min_range must be < max_range" + RuleValues({{"min_range", min_range}, {"max_range", max_range}}));
  v.EndSection();
}

void SensorParams::Visit(ParamVisitor& v) {
  gyro.Visit(v);
  accel.Visit(v);
  ahrs.Visit(v);
  pitot.Visit(v);
  gps.Visit(v);
  lidar.Visit(v);
}

double LidarRangeTruth(const BodyState& body, double offset_z_B) {
  const Quaterniond& q = body.q_WB;
  // z component of the sensor axis R_WB e_z in W (down positive): cosine of its angle from down.
  const double cos_down = 1.0 - 2.0 * (q.x() * q.x() + q.y() * q.y());
  if (cos_down <= 0.0) return std::numeric_limits<double>::infinity();
  const double height = -(body.p_W.z() + offset_z_B * cos_down);  // sensor above the ground
  if (height <= 0.0) return 0.0;
  return height / cos_down;
}

Vector3d SpecificForceB(const Quaterniond& q_WB, const Vector3d& accel_W) {
  return q_WB.conjugate() * (accel_W - Vector3d(0.0, 0.0, kGravity));
}

void Sensors::SampleClock::Reset(double rate) {
  rate_ = rate;
  period_ = 1.0 / rate;
  k_ = 0.0;
  t0_ = 0.0;
  next_due_ = -std::numeric_limits<double>::infinity();
  started_ = false;
}

bool Sensors::SampleClock::Advance(double t) {
  if (!started_) {
    t0_ = t;
    k_ = 1.0;
    started_ = true;
  } else {
    k_ += 1.0;
    // A caller slower than the sensor stepped over slots: one sample per call at most.
    if (t >= SlotTime(k_)) k_ = std::floor((t - t0_) * rate_ + kTolerance) + 1.0;
  }
  next_due_ = SlotTime(k_);
  return true;
}

Sensors::Sensors() { Reset(SensorParams{}, 0); }

void Sensors::Reset(const SensorParams& params, std::uint64_t seed) {
  SensorParams checked = params;
  Validate(checked, "sensors");
  params_ = checked;
  m_ = Measurements{};

  gyro_rng_.Seed(seed, RngStream::kGyro);
  accel_rng_.Seed(seed, RngStream::kAccel);
  ahrs_rng_.Seed(seed, RngStream::kAhrs);
  pitot_rng_.Seed(seed, RngStream::kPitot);
  gps_rng_.Seed(seed, RngStream::kGps);
  lidar_rng_.Seed(seed, RngStream::kLidar);

  gyro_clock_.Reset(params_.gyro.rate);
  accel_clock_.Reset(params_.accel.rate);
  ahrs_clock_.Reset(params_.ahrs.rate);
  pitot_clock_.Reset(params_.pitot.rate);
  gps_clock_.Reset(params_.gps.rate);
  lidar_clock_.Reset(params_.lidar.rate);

  // Constant errors first, so each stream's per-sample draws follow a fixed prefix.
  gyro_bias_B_ = params_.gyro.bias_sigma * Normal3(gyro_rng_);
  accel_bias_B_ = params_.accel.bias_sigma * Normal3(accel_rng_);
  ahrs_bias_B_ = params_.ahrs.bias_sigma * Normal3(ahrs_rng_);
  pitot_offset_ = params_.pitot.pressure_offset_sigma * pitot_rng_.Normal();
  gyro_walk_B_.setZero();
  accel_walk_B_.setZero();
  gyro_walk_step_ = params_.gyro.bias_random_walk * std::sqrt(gyro_clock_.period());
  accel_walk_step_ = params_.accel.bias_random_walk * std::sqrt(accel_clock_.period());
  lidar_cos_max_tilt_ = std::cos(params_.lidar.max_tilt);

  gps_head_ = 0;
  gps_size_ = 0;
}

void Sensors::Update(const SensorTruth& truth, double t) {
  assert(t >= m_.t || m_.gyro_count == 0);
  m_.t = t;
  if ((m_.gyro_updated = gyro_clock_.Due(t))) SampleGyro(truth);
  if ((m_.accel_updated = accel_clock_.Due(t))) SampleAccel(truth);
  if ((m_.attitude_updated = ahrs_clock_.Due(t))) SampleAttitude(truth);
  if ((m_.airspeed_updated = pitot_clock_.Due(t))) SamplePitot(truth);
  if (gps_clock_.Due(t)) TakeGpsFix(truth, t);
  m_.gps_updated = false;
  if (gps_size_ > 0) PublishGpsFixes(t);
  if ((m_.lidar_updated = lidar_clock_.Due(t))) SampleLidar(truth);
}

void Sensors::SampleGyro(const SensorTruth& truth) {
  const Vector3d noise = params_.gyro.noise_sigma * Normal3(gyro_rng_);
  if (gyro_walk_step_ > 0.0) gyro_walk_B_ += gyro_walk_step_ * Normal3(gyro_rng_);
  m_.gyro_B = truth.body.w_B + gyro_bias_B_ + gyro_walk_B_ + noise;
  ++m_.gyro_count;
}

void Sensors::SampleAccel(const SensorTruth& truth) {
  const Vector3d noise = params_.accel.noise_sigma * Normal3(accel_rng_);
  if (accel_walk_step_ > 0.0) accel_walk_B_ += accel_walk_step_ * Normal3(accel_rng_);
  m_.accel_B = SpecificForceB(truth.body.q_WB, truth.accel_W) + accel_bias_B_ + accel_walk_B_ +
               noise;
  ++m_.accel_count;
}

void Sensors::SampleAttitude(const SensorTruth& truth) {
  const Vector3d error_B = ahrs_bias_B_ + params_.ahrs.noise_sigma * Normal3(ahrs_rng_);
  // Product of unit quaternions: unit to rounding, and exact truth for a zero error.
  m_.q_WB_est = truth.body.q_WB * SmallRotation(error_B);
  ++m_.attitude_count;
}

void Sensors::SamplePitot(const SensorTruth& truth) {
  const PitotParams& p = params_.pitot;
  const double pressure_noise = p.pressure_noise * pitot_rng_.Normal();
  const double speed_noise = p.noise_sigma * pitot_rng_.Normal();
  const double speed = std::max(0.0, -truth.v_air_B.z());
  // Pressure error -> speed: sqrt(V^2 + 2 dp / rho); the sensor cannot read a negative pressure.
  const double v2 = speed * speed + 2.0 * (pitot_offset_ + pressure_noise) / p.air_density;
  m_.airspeed = std::max(0.0, std::sqrt(std::max(0.0, v2)) + speed_noise);
  // The autopilot only knows its reading, so validity is judged on it.
  m_.airspeed_valid = m_.airspeed >= p.min_reliable_speed;
  ++m_.airspeed_count;
}

void Sensors::TakeGpsFix(const SensorTruth& truth, double t) {
  const GpsParams& p = params_.gps;
  const Vector3d pos_n = Normal3(gps_rng_);
  const Vector3d vel_n = Normal3(gps_rng_);
  assert(gps_size_ < kGpsMaxPendingFixes);
  if (gps_size_ == kGpsMaxPendingFixes) {  // unreachable after validation; drop the oldest
    gps_head_ = (gps_head_ + 1) % kGpsMaxPendingFixes;
    --gps_size_;
  }
  GpsFix& fix = gps_pending_[(gps_head_ + gps_size_) % kGpsMaxPendingFixes];
  fix.t = t;
  fix.p_W = truth.body.p_W +
            Vector3d(p.pos_sigma_h * pos_n.x(), p.pos_sigma_h * pos_n.y(), p.pos_sigma_v * pos_n.z());
  fix.v_W = truth.body.v_W +
            Vector3d(p.vel_sigma_h * vel_n.x(), p.vel_sigma_h * vel_n.y(), p.vel_sigma_v * vel_n.z());
  ++gps_size_;
}

void Sensors::PublishGpsFixes(double t) {
  // Same tolerance as the clocks, so a latency that is a whole number of steps is exact.
  const double due = t + SampleClock::kTolerance * gps_clock_.period() - params_.gps.latency;
  while (gps_size_ > 0 && gps_pending_[gps_head_].t <= due) {
    const GpsFix& fix = gps_pending_[gps_head_];
    m_.gps_p_W = fix.p_W;
    m_.gps_v_W = fix.v_W;
    m_.gps_t = fix.t;
    m_.gps_valid = true;
    m_.gps_updated = true;
    ++m_.gps_count;
    gps_head_ = (gps_head_ + 1) % kGpsMaxPendingFixes;
    --gps_size_;
  }
}

void Sensors::SampleLidar(const SensorTruth& truth) {
  const LidarParams& p = params_.lidar;
  const double n = lidar_rng_.Normal();
  const Quaterniond& q = truth.body.q_WB;
  const double cos_down = 1.0 - 2.0 * (q.x() * q.x() + q.y() * q.y());
  const double range = LidarRangeTruth(truth.body, p.offset_z);
  m_.lidar_valid = cos_down >= lidar_cos_max_tilt_ && range >= p.min_range && range <= p.max_range;
  if (m_.lidar_valid) {
    const double sigma = range < p.far_boundary ? p.near_sigma : p.far_sigma_ratio * range;
    m_.lidar_range = range + sigma * n;
  } else {
    m_.lidar_range = 0.0;
  }
  ++m_.lidar_count;
}

}  // namespace tiltsitter
