// Sensor models: exact truth without noise, sample-and-hold rates, noise
// statistics against their parameters, GPS latency, pitot and LiDAR validity,
// seeded determinism and the independence of the sensors' random streams.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "tiltsitter/math/rotation.h"
#include "tiltsitter/model/sensors.h"

namespace tiltsitter {
namespace {

constexpr double kDt = 0.001;  // s, the simulator's default physics step
// A few ulps of O(10) quantities through one rotation computed two ways.
constexpr double kRoundoff = 1e-12;
// Relative error of a sample std over N draws is ~1/sqrt(2N) (0.5% at N = 20000);
// 5% is about 10 of those, so the check fails only on a wrong model.
constexpr double kStdRelTol = 0.05;
constexpr int kNoiseSamples = 20000;

SensorParams NoiseFree() {
  SensorParams p;
  p.gyro.noise_sigma = p.gyro.bias_sigma = p.gyro.bias_random_walk = 0.0;
  p.accel.noise_sigma = p.accel.bias_sigma = p.accel.bias_random_walk = 0.0;
  p.ahrs.noise_sigma = p.ahrs.bias_sigma = 0.0;
  p.pitot.noise_sigma = p.pitot.pressure_noise = p.pitot.pressure_offset_sigma = 0.0;
  p.gps.pos_sigma_h = p.gps.pos_sigma_v = p.gps.vel_sigma_h = p.gps.vel_sigma_v = 0.0;
  p.lidar.near_sigma = p.lidar.far_sigma_ratio = 0.0;
  return p;
}

// A smooth, fully three-dimensional flight to sample.
SensorTruth Trajectory(double t) {
  SensorTruth s;
  s.body.p_W = Vector3d(5.0 * t, 1.0 * std::sin(t), -4.0 - 0.5 * t);
  s.body.v_W = Vector3d(5.0, std::cos(t), -0.5);
  s.body.q_WB = QuatFromEulerZXY({0.1 * std::sin(2.0 * t), -0.4 + 0.1 * t, 0.3 * t});
  s.body.w_B = Vector3d(0.2 * std::sin(3.0 * t), 0.1, -0.3 * std::cos(t));
  s.accel_W = Vector3d(0.0, -std::sin(t), 0.0);
  s.v_air_B = Vector3d(0.5, -0.2, -8.0 - std::sin(t));
  return s;
}

// Runs `steps` physics steps of kDt and records the measurements after each.
std::vector<Measurements> Record(const SensorParams& p, std::uint64_t seed, int steps,
                                 const std::function<SensorTruth(double)>& truth = Trajectory) {
  Sensors s;
  s.Reset(p, seed);
  std::vector<Measurements> out;
  out.reserve(steps);
  for (int n = 0; n < steps; ++n) {
    const double t = n * kDt;
    s.Update(truth(t), t);
    out.push_back(s.measurements());
  }
  return out;
}

double Mean(const std::vector<double>& x) {
  double sum = 0.0;
  for (double v : x) sum += v;
  return sum / static_cast<double>(x.size());
}

double StdDev(const std::vector<double>& x) {
  const double m = Mean(x);
  double sum = 0.0;
  for (double v : x) sum += (v - m) * (v - m);
  return std::sqrt(sum / static_cast<double>(x.size() - 1));
}

// Bitwise equality of everything a controller can see.
bool SameMeasurements(const Measurements& a, const Measurements& b) {
  return a.t == b.t && a.gyro_B == b.gyro_B && a.accel_B == b.accel_B &&
         a.q_WB_est.coeffs() == b.q_WB_est.coeffs() && a.airspeed == b.airspeed &&
         a.airspeed_valid == b.airspeed_valid && a.gps_p_W == b.gps_p_W &&
         a.gps_v_W == b.gps_v_W && a.gps_valid == b.gps_valid && a.gps_t == b.gps_t &&
         a.lidar_range == b.lidar_range && a.lidar_valid == b.lidar_valid &&
         a.gyro_count == b.gyro_count && a.accel_count == b.accel_count &&
         a.attitude_count == b.attitude_count && a.airspeed_count == b.airspeed_count &&
         a.gps_count == b.gps_count && a.lidar_count == b.lidar_count;
}

TEST(SensorsTest, NoiseFreeMeasurementsEqualTruth) {
  SensorParams p = NoiseFree();
  p.gps.latency = 0.0;
  Sensors s;
  s.Reset(p, 1);
  const SensorTruth truth = Trajectory(0.7);
  s.Update(truth, 0.7);
  const Measurements& m = s.measurements();

  EXPECT_EQ(m.gyro_B, truth.body.w_B);
  // Specific force through the rotation matrix, independently of the quaternion rotation.
  const Vector3d f_B = truth.body.q_WB.toRotationMatrix().transpose() *
                       (truth.accel_W - Vector3d(0.0, 0.0, kGravity));
  EXPECT_LT((m.accel_B - f_B).norm(), kRoundoff);
  EXPECT_EQ(m.q_WB_est.coeffs(), truth.body.q_WB.coeffs());
  EXPECT_EQ(m.airspeed, -truth.v_air_B.z());
  EXPECT_TRUE(m.airspeed_valid);
  EXPECT_EQ(m.gps_p_W, truth.body.p_W);
  EXPECT_EQ(m.gps_v_W, truth.body.v_W);
  EXPECT_TRUE(m.gps_valid);
  EXPECT_EQ(m.gps_t, 0.7);
  EXPECT_TRUE(m.lidar_valid);
  EXPECT_EQ(m.lidar_range, LidarRangeTruth(truth.body, p.lidar.offset_z));
  EXPECT_EQ(m.t, 0.7);
}

TEST(SensorsTest, AccelerometerReadsSpecificForce) {
  Sensors s;
  s.Reset(NoiseFree(), 1);
  double t = 0.0;
  auto read = [&](const Quaterniond& q_WB, const Vector3d& accel_W) {
    SensorTruth truth;
    truth.body.q_WB = q_WB;
    truth.accel_W = accel_W;
    t += 1.0;  // a full second: every sensor samples
    s.Update(truth, t);
    return s.measurements().accel_B;
  };
  // Hovering at rest: thrust along -z_B holds the weight, so the reading is -g on z_B.
  EXPECT_LT((read(Quaterniond::Identity(), Vector3d::Zero()) - Vector3d(0, 0, -kGravity)).norm(),
            kRoundoff);
  // Lying belly-down (pitch -90 deg): the ground pushes on the belly, along -x_B.
  const Quaterniond lying = QuatFromEulerZXY({0.0, -kPi / 2, 0.0});
  EXPECT_LT((read(lying, Vector3d::Zero()) - Vector3d(-kGravity, 0, 0)).norm(), kRoundoff);
  // Free fall reads nothing.
  EXPECT_LT(read(lying, Vector3d(0, 0, kGravity)).norm(), kRoundoff);
  // Climbing with 2 m/s^2 upwards (-z_W) in hover attitude.
  EXPECT_LT((read(Quaterniond::Identity(), Vector3d(0, 0, -2.0)) -
             Vector3d(0, 0, -kGravity - 2.0)).norm(),
            kRoundoff);
}

TEST(SensorsTest, SampleAndHoldAtConfiguredRates) {
  SensorParams p = NoiseFree();
  p.gps.latency = 0.0;  // count fixes taken, not only those already published
  const std::vector<Measurements> ms = Record(p, 3, 1000);  // t in [0, 1)
  const Measurements& last = ms.back();
  EXPECT_EQ(last.gyro_count, 500u);
  EXPECT_EQ(last.accel_count, 500u);
  EXPECT_EQ(last.attitude_count, 500u);
  EXPECT_EQ(last.airspeed_count, 50u);
  EXPECT_EQ(last.gps_count, 10u);
  EXPECT_EQ(last.lidar_count, 100u);

  // Values are held between samples although the truth moves every step.
  int gyro_fresh = 0;
  for (size_t n = 1; n < ms.size(); ++n) {
    if (ms[n].gyro_updated) {
      ++gyro_fresh;
      EXPECT_EQ(ms[n].gyro_count, ms[n - 1].gyro_count + 1);
    } else {
      EXPECT_EQ(ms[n].gyro_B, ms[n - 1].gyro_B);
    }
    if (!ms[n].gps_updated) {
      EXPECT_EQ(ms[n].gps_p_W, ms[n - 1].gps_p_W);
    }
    if (!ms[n].lidar_updated) {
      EXPECT_EQ(ms[n].lidar_range, ms[n - 1].lidar_range);
    }
  }
  EXPECT_EQ(gyro_fresh, 499);  // the first sample is at step 0

  // A rate that does not divide the step rate, and rates at and above it.
  for (const double rate : {300.0, 1000.0, 2500.0}) {
    SensorParams q = NoiseFree();
    q.gyro.rate = rate;
    const std::vector<Measurements> mq = Record(q, 3, 1000);
    EXPECT_EQ(mq.back().gyro_count, static_cast<std::uint64_t>(std::min(rate, 1000.0)))
        << "rate " << rate;
  }
}

TEST(SensorsTest, SampleTimingRobustToAccumulatedTime) {
  // An accumulated t += dt drifts from n * dt by rounding; no sample may be skipped or doubled.
  Sensors s;
  s.Reset(NoiseFree(), 3);
  const SensorTruth truth;
  double t = 0.0;
  constexpr int kSteps = 100000;  // 100 s
  int last_fresh = -2;
  for (int n = 0; n < kSteps; ++n) {
    s.Update(truth, t);
    if (s.measurements().gyro_updated) {
      if (n > 0) {
        EXPECT_EQ(n - last_fresh, 2) << "step " << n;
      }
      last_fresh = n;
    }
    t += kDt;
  }
  EXPECT_EQ(s.measurements().gyro_count, 50000u);
  EXPECT_EQ(s.measurements().airspeed_count, 5000u);
}

TEST(SensorsTest, WhiteNoiseStdMatchesParameters) {
  SensorParams p = NoiseFree();
  p.gyro.noise_sigma = 0.02;
  p.accel.noise_sigma = 0.3;
  p.ahrs.noise_sigma = 0.01;
  p.gps.pos_sigma_h = 0.4;
  p.gps.pos_sigma_v = 0.9;
  p.gps.vel_sigma_h = 0.05;
  p.gps.vel_sigma_v = 0.15;
  p.gps.latency = 0.0;
  // One sample per step for every sensor.
  p.gyro.rate = p.accel.rate = p.ahrs.rate = p.pitot.rate = p.gps.rate = p.lidar.rate = 1000.0;
  p.lidar.near_sigma = 0.01;
  p.lidar.far_sigma_ratio = 0.01;

  const SensorTruth truth = Trajectory(0.3);
  Sensors s;
  s.Reset(p, 11);
  std::vector<double> gx, gz, ax, ay, rx, rz, pn, pd, ve, vd;
  for (int n = 0; n < kNoiseSamples; ++n) {
    s.Update(truth, n * kDt);
    const Measurements& m = s.measurements();
    gx.push_back(m.gyro_B.x() - truth.body.w_B.x());
    gz.push_back(m.gyro_B.z() - truth.body.w_B.z());
    const Vector3d f_B = SpecificForceB(truth.body.q_WB, truth.accel_W);
    ax.push_back(m.accel_B.x() - f_B.x());
    ay.push_back(m.accel_B.y() - f_B.y());
    // Body-frame rotation error: 2 vec(q_true^-1 q_est) equals the rotation vector to
    // third order (1e-6 relative at these angles).
    const Vector3d err_B = 2.0 * (truth.body.q_WB.conjugate() * m.q_WB_est).vec();
    rx.push_back(err_B.x());
    rz.push_back(err_B.z());
    pn.push_back(m.gps_p_W.x() - truth.body.p_W.x());
    pd.push_back(m.gps_p_W.z() - truth.body.p_W.z());
    ve.push_back(m.gps_v_W.y() - truth.body.v_W.y());
    vd.push_back(m.gps_v_W.z() - truth.body.v_W.z());
  }
  const auto expect_std = [](const std::vector<double>& x, double sigma, const char* what) {
    EXPECT_NEAR(StdDev(x), sigma, kStdRelTol * sigma) << what;
    // Zero mean (no bias configured): within 5 standard errors.
    EXPECT_NEAR(Mean(x), 0.0, 5.0 * sigma / std::sqrt(static_cast<double>(x.size()))) << what;
  };
  expect_std(gx, 0.02, "gyro x");
  expect_std(gz, 0.02, "gyro z");
  expect_std(ax, 0.3, "accel x");
  expect_std(ay, 0.3, "accel y");
  expect_std(rx, 0.01, "ahrs x");
  expect_std(rz, 0.01, "ahrs z");
  expect_std(pn, 0.4, "gps north");
  expect_std(pd, 0.9, "gps down");
  expect_std(ve, 0.05, "gps v east");
  expect_std(vd, 0.15, "gps v down");

  // LiDAR: absolute noise below 6 m, relative beyond.
  for (const double height : {3.0, 10.0}) {
    SensorTruth level;
    level.body.p_W = Vector3d(0, 0, -height);
    s.Reset(p, 12);
    std::vector<double> err;
    const double range = height - p.lidar.offset_z;  // level: straight down from the tail
    for (int n = 0; n < kNoiseSamples; ++n) {
      s.Update(level, n * kDt);
      ASSERT_TRUE(s.measurements().lidar_valid);
      err.push_back(s.measurements().lidar_range - range);
    }
    const double sigma = range < 6.0 ? 0.01 : 0.01 * range;
    EXPECT_NEAR(StdDev(err), sigma, kStdRelTol * sigma) << "height " << height;
  }
}

TEST(SensorsTest, NoiseIsGaussian) {
  // Shape of the white noise, not only its std: probabilities of the normal law.
  SensorParams p = NoiseFree();
  p.gyro.noise_sigma = 1.0;
  p.gyro.rate = 1000.0;
  Sensors s;
  s.Reset(p, 31);
  const SensorTruth still;
  constexpr int kSteps = 200000;  // 600000 draws over the three axes
  constexpr double kTail = 3.5;  // far tail: E[|x| - kTail | |x| > kTail] = phi / Q - kTail
  double inside1 = 0, outside2 = 0, outside3 = 0, m2 = 0, m4 = 0, tail_n = 0, tail_excess = 0;
  for (int n = 0; n < kSteps; ++n) {
    s.Update(still, n * kDt);
    for (int axis = 0; axis < 3; ++axis) {
      const double x = s.measurements().gyro_B[axis];
      inside1 += std::abs(x) < 1.0;
      outside2 += std::abs(x) > 2.0;
      outside3 += std::abs(x) > 3.0;
      m2 += x * x;
      m4 += x * x * x * x;
      if (std::abs(x) > kTail) {
        ++tail_n;
        tail_excess += std::abs(x) - kTail;
      }
    }
  }
  const double n = 3.0 * kSteps;
  // Tolerances are ~8 binomial standard errors sqrt(p (1 - p) / n) at n = 600000
  // (0.0006, 0.00027, 0.000067); the kurtosis has a standard error of sqrt(96 / n) = 0.013.
  EXPECT_NEAR(inside1 / n, 0.682689, 0.005);
  EXPECT_NEAR(outside2 / n, 0.045500, 0.002);
  EXPECT_NEAR(outside3 / n, 0.002700, 0.0005);
  EXPECT_NEAR((m4 / n) / std::pow(m2 / n, 2), 3.0, 0.1);
  // ~280 draws beyond 3.5 with an excess std of ~0.25: standard error 0.015, tolerance 5 of those.
  const double phi = std::exp(-0.5 * kTail * kTail) / std::sqrt(2.0 * kPi);
  const double q = 0.5 * std::erfc(kTail / std::sqrt(2.0));
  EXPECT_NEAR(tail_excess / tail_n, phi / q - kTail, 0.075);
}

TEST(SensorsTest, BiasesAreConstantPerResetAndSpreadAcrossSeeds) {
  SensorParams p = NoiseFree();
  p.gyro.bias_sigma = 0.01;
  p.accel.bias_sigma = 0.1;
  constexpr int kSeeds = 2000;  // std of a std over 2000 draws: 1.6%; 10% is 6 of those
  constexpr double kSeedStdTol = 0.10;
  std::vector<double> gyro_bias, accel_bias;
  const SensorTruth truth = Trajectory(0.0);
  Sensors s;
  for (int seed = 0; seed < kSeeds; ++seed) {
    s.Reset(p, seed);
    s.Update(truth, 0.0);
    const Vector3d first = s.measurements().gyro_B;
    s.Update(truth, 0.5);
    EXPECT_EQ(s.measurements().gyro_B, first);  // constant within a run
    gyro_bias.push_back(first.y() - truth.body.w_B.y());
    accel_bias.push_back(s.accel_bias_B().x());
  }
  EXPECT_NEAR(StdDev(gyro_bias), 0.01, kSeedStdTol * 0.01);
  EXPECT_NEAR(StdDev(accel_bias), 0.1, kSeedStdTol * 0.1);
}

TEST(SensorsTest, GyroRandomWalkGrowsWithSqrtTime) {
  SensorParams p = NoiseFree();
  p.gyro.bias_random_walk = 0.01;  // rad/s/sqrt(s)
  constexpr int kSeeds = 500;      // std of a std over 500 draws: 3.2%; 15% is ~5 of those
  constexpr double kWalkStdTol = 0.15;
  constexpr int kSteps = 1000;     // 1 s at 1 kHz, 500 gyro samples
  const SensorTruth truth;
  std::vector<double> drift;
  for (int seed = 0; seed < kSeeds; ++seed) {
    Sensors s;
    s.Reset(p, seed);
    for (int n = 0; n < kSteps; ++n) s.Update(truth, n * kDt);
    drift.push_back(s.measurements().gyro_B.x());
  }
  const double elapsed = 500 * (1.0 / p.gyro.rate);  // 500 increments of one period
  EXPECT_NEAR(StdDev(drift), 0.01 * std::sqrt(elapsed), kWalkStdTol * 0.01 * std::sqrt(elapsed));
}

TEST(SensorsTest, GpsReturnsTruthFromLatencyAgo) {
  // Accelerating truth, so a wrong delay shows in both position and velocity.
  const Vector3d p0(10.0, -3.0, -20.0), v0(12.0, 2.0, -1.0), a(1.5, -0.5, 0.2);
  const auto truth = [&](double t) {
    SensorTruth s;
    s.body.p_W = p0 + v0 * t + 0.5 * a * t * t;
    s.body.v_W = v0 + a * t;
    return s;
  };
  for (const double latency : {0.1, 0.25}) {
    SensorParams p = NoiseFree();
    p.gps.latency = latency;
    const std::vector<Measurements> ms = Record(p, 5, 3000, truth);
    int fresh = 0;
    for (size_t n = 0; n < ms.size(); ++n) {
      const Measurements& m = ms[n];
      if (m.t < latency - 1e-9) {
        EXPECT_FALSE(m.gps_valid) << "t " << m.t;
      }
      if (!m.gps_updated) continue;
      ++fresh;
      const double t_fix = m.t - latency;
      // The physics step is 1 ms and both latencies are whole steps.
      EXPECT_NEAR(m.gps_t, t_fix, 1e-9);
      const SensorTruth then = truth(t_fix);
      EXPECT_LT((m.gps_p_W - then.body.p_W).norm(), 1e-9) << "t " << m.t;
      EXPECT_LT((m.gps_v_W - then.body.v_W).norm(), 1e-9) << "t " << m.t;
      // A zero-latency reading would be this far off: the check can tell.
      ASSERT_GT((truth(m.t).body.p_W - then.body.p_W).norm(), 1.0);
    }
    // Fixes at 0, 0.1, ..., 2.9 s; those older than t_end - latency are out.
    EXPECT_EQ(fresh, static_cast<int>(std::floor((2.999 - latency) / 0.1 + 1e-9)) + 1)
        << "latency " << latency;
  }
}

TEST(SensorsTest, PitotInvalidBelowReliableSpeed) {
  const SensorParams p;  // realistic noise
  const auto valid_fraction = [&](double speed, std::uint64_t seed) {
    Sensors s;
    s.Reset(p, seed);
    SensorTruth truth;
    truth.v_air_B = Vector3d(0.0, 0.0, -speed);
    int valid = 0, samples = 0;
    for (int n = 0; n < 20000; ++n) {  // 400 pitot samples
      s.Update(truth, n * kDt);
      if (!s.measurements().airspeed_updated) continue;
      ++samples;
      valid += s.measurements().airspeed_valid;
    }
    return static_cast<double>(valid) / samples;
  };
  // Realistic noise; the reliable speed (3.5 m/s) is many error sigmas from these speeds.
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    EXPECT_EQ(valid_fraction(0.0, seed), 0.0) << "hover, seed " << seed;
    EXPECT_EQ(valid_fraction(1.5, seed), 0.0) << "1.5 m/s, seed " << seed;
    EXPECT_EQ(valid_fraction(8.0, seed), 1.0) << "8 m/s, seed " << seed;
    EXPECT_EQ(valid_fraction(16.0, seed), 1.0) << "16 m/s, seed " << seed;
  }
}

TEST(SensorsTest, PitotErrorGrowsAsAirspeedFalls) {
  // Pressure noise only: to first order the speed error is sigma_p / (rho V).
  SensorParams p = NoiseFree();
  p.pitot.pressure_noise = 1.0;
  p.pitot.rate = 1000.0;
  const auto rms_error = [&](double speed) {
    Sensors s;
    s.Reset(p, 8);
    SensorTruth truth;
    truth.v_air_B = Vector3d(0.0, 0.0, -speed);
    double sq = 0.0;
    for (int n = 0; n < kNoiseSamples; ++n) {
      s.Update(truth, n * kDt);
      sq += std::pow(s.measurements().airspeed - speed, 2);
    }
    return std::sqrt(sq / kNoiseSamples);
  };
  const double fast = rms_error(16.0);
  const double first_order = 1.0 / (p.pitot.air_density * 16.0);
  EXPECT_NEAR(fast, first_order, kStdRelTol * first_order);
  EXPECT_GT(rms_error(2.0), 5.0 * fast);  // first order: 8x
}

TEST(SensorsTest, PitotTailFirstFlowReadsNothing) {
  SensorParams p = NoiseFree();
  Sensors s;
  s.Reset(p, 1);
  SensorTruth backwards;
  backwards.v_air_B = Vector3d(0.0, 0.0, 10.0);
  s.Update(backwards, 0.0);
  EXPECT_EQ(s.measurements().airspeed, 0.0);
  EXPECT_FALSE(s.measurements().airspeed_valid);
}

TEST(SensorsTest, PitotAtRestIsBiasedByPressureNoise) {
  // With pressure noise sigma_p only, the reading at zero airspeed is
  // sqrt(2 max(X, 0) / rho), X ~ N(0, sigma_p): mean sqrt(2 sigma_p / rho) E[sqrt(Z+)],
  // E[sqrt(Z+)] = 2^(1/4) Gamma(3/4) / (2 sqrt(pi)).
  SensorParams p = NoiseFree();
  p.pitot.pressure_noise = 1.0;
  p.pitot.rate = 1000.0;
  Sensors s;
  s.Reset(p, 4);
  const SensorTruth still;
  std::vector<double> reading;
  for (int n = 0; n < kNoiseSamples; ++n) {
    s.Update(still, n * kDt);
    reading.push_back(s.measurements().airspeed);
    EXPECT_FALSE(s.measurements().airspeed_valid);
  }
  const double expected = std::sqrt(2.0 * 1.0 / p.pitot.air_density) * std::pow(2.0, 0.25) *
                          std::tgamma(0.75) / (2.0 * std::sqrt(kPi));
  // Reading std ~0.35 m/s around a mean of ~0.52 m/s: the standard error of the mean over
  // 20000 samples is 0.5%, so 3% is 6 of those.
  EXPECT_NEAR(Mean(reading), expected, 0.03 * expected);
}

TEST(SensorsTest, LidarSlantRangeAndValidity) {
  SensorParams p = NoiseFree();
  p.lidar.rate = 1000.0;
  Sensors s;
  s.Reset(p, 1);
  double t = 0.0;
  const auto measure = [&](const Vector3d& p_W, const Quaterniond& q_WB) {
    SensorTruth truth;
    truth.body.p_W = p_W;
    truth.body.q_WB = q_WB;
    s.Update(truth, t);
    t += kDt;
    EXPECT_TRUE(s.measurements().lidar_updated);
    return s.measurements();
  };
  const double h = 5.0, l = p.lidar.offset_z;
  for (const double deg : {0.0, 20.0, 45.0, 59.0}) {
    const double a = deg * kDegToRad;
    // Tilted in pitch and in roll: the tail sits l cos(a) below the CG and the beam is
    // slanted by a, so the range is (h - l cos a) / cos a.
    for (const EulerZXY e : {EulerZXY{0.0, a, 0.7}, EulerZXY{-a, 0.0, -1.0}}) {
      const Measurements m = measure(Vector3d(1, 2, -h), QuatFromEulerZXY(e));
      EXPECT_TRUE(m.lidar_valid) << deg << " deg";
      EXPECT_NEAR(m.lidar_range, h / std::cos(a) - l, kRoundoff) << deg << " deg";
    }
  }
  // Offset-free sensor: h / cos(angle), the textbook slant range.
  BodyState b;
  b.p_W = Vector3d(0, 0, -h);
  b.q_WB = QuatFromEulerZXY({0.0, 0.6, 0.0});
  EXPECT_NEAR(LidarRangeTruth(b, 0.0), h / std::cos(0.6), kRoundoff);

  const auto valid_at = [&](const Vector3d& p_W, const Quaterniond& q_WB) {
    const Measurements m = measure(p_W, q_WB);
    if (!m.lidar_valid) {
      EXPECT_EQ(m.lidar_range, 0.0);
    }
    return m.lidar_valid;
  };
  const Quaterniond level = Quaterniond::Identity();
  EXPECT_TRUE(valid_at(Vector3d(0, 0, -(11.9 + l)), level));
  EXPECT_FALSE(valid_at(Vector3d(0, 0, -(12.1 + l)), level));  // beyond 12 m
  EXPECT_FALSE(valid_at(Vector3d(0, 0, -(0.05 + l)), level));  // blind zone
  EXPECT_FALSE(valid_at(Vector3d(0, 0, -2.0), QuatFromEulerZXY({0.0, 61.0 * kDegToRad, 0.0})));
  EXPECT_FALSE(valid_at(Vector3d(0, 0, -0.3), QuatFromEulerZXY({0.0, -kPi / 2, 0.0})));  // lying
  EXPECT_FALSE(valid_at(Vector3d(0, 0, -5.0), QuatFromEulerZXY({0.0, kPi, 0.0})));  // pointing up
  b.q_WB = QuatFromEulerZXY({0.0, kPi, 0.0});
  EXPECT_TRUE(std::isinf(LidarRangeTruth(b, 0.0)));
}

TEST(SensorsTest, SameSeedSameSequenceDifferentSeedDifferent) {
  const SensorParams p;  // every noise source on
  const std::vector<Measurements> a = Record(p, 42, 3000);
  const std::vector<Measurements> b = Record(p, 42, 3000);
  const std::vector<Measurements> c = Record(p, 43, 3000);
  ASSERT_EQ(a.size(), b.size());
  for (size_t n = 0; n < a.size(); ++n) ASSERT_TRUE(SameMeasurements(a[n], b[n])) << "step " << n;
  bool gyro_differs = false, accel_differs = false, ahrs_differs = false, pitot_differs = false,
       gps_differs = false, lidar_differs = false;
  for (size_t n = 0; n < a.size(); ++n) {
    gyro_differs |= a[n].gyro_B != c[n].gyro_B;
    accel_differs |= a[n].accel_B != c[n].accel_B;
    ahrs_differs |= a[n].q_WB_est.coeffs() != c[n].q_WB_est.coeffs();
    pitot_differs |= a[n].airspeed != c[n].airspeed;
    gps_differs |= a[n].gps_p_W != c[n].gps_p_W;
    lidar_differs |= a[n].lidar_range != c[n].lidar_range;
  }
  EXPECT_TRUE(gyro_differs && accel_differs && ahrs_differs && pitot_differs && gps_differs &&
              lidar_differs);

  // Reset replays from scratch, pending GPS fixes included.
  Sensors s;
  s.Reset(p, 42);
  for (int n = 0; n < 1234; ++n) s.Update(Trajectory(n * kDt), n * kDt);
  s.Reset(p, 42);
  for (size_t n = 0; n < a.size(); ++n) {
    s.Update(Trajectory(n * kDt), n * kDt);
    ASSERT_TRUE(SameMeasurements(s.measurements(), a[n])) << "step " << n;
  }
}

TEST(SensorsTest, StreamsAreIndependent) {
  const SensorParams base;
  SensorParams other = base;  // retune everything but the IMU and the AHRS
  other.gps.pos_sigma_h = 3.0;
  other.gps.rate = 5.0;
  other.pitot.pressure_noise = 4.0;
  other.lidar.near_sigma = 0.2;
  const std::vector<Measurements> a = Record(base, 7, 2000);
  const std::vector<Measurements> b = Record(other, 7, 2000);
  bool gps_differs = false;
  for (size_t n = 0; n < a.size(); ++n) {
    ASSERT_EQ(a[n].gyro_B, b[n].gyro_B) << "step " << n;
    ASSERT_EQ(a[n].accel_B, b[n].accel_B) << "step " << n;
    ASSERT_EQ(a[n].q_WB_est.coeffs(), b[n].q_WB_est.coeffs()) << "step " << n;
    gps_differs |= a[n].gps_p_W != b[n].gps_p_W;
  }
  EXPECT_TRUE(gps_differs);

  SensorParams imu = base;  // and the other way round
  imu.gyro.noise_sigma = 0.05;
  imu.gyro.rate = 1000.0;
  const std::vector<Measurements> c = Record(imu, 7, 2000);
  for (size_t n = 0; n < a.size(); ++n) {
    ASSERT_EQ(a[n].gps_p_W, c[n].gps_p_W) << "step " << n;
    ASSERT_EQ(a[n].airspeed, c[n].airspeed) << "step " << n;
    ASSERT_EQ(a[n].lidar_range, c[n].lidar_range) << "step " << n;
    ASSERT_EQ(a[n].accel_B, c[n].accel_B) << "step " << n;
  }
}

TEST(SensorsTest, AttitudeEstimateIsUnitAndClose) {
  const SensorParams p;
  const std::vector<Measurements> ms = Record(p, 21, 2000);
  // Per-axis bias 0.005 rad and noise 0.002 rad: 8 sigma of the combined error.
  const double max_error = 8.0 * std::sqrt(3.0) * std::hypot(p.ahrs.bias_sigma, p.ahrs.noise_sigma);
  for (size_t n = 0; n < ms.size(); ++n) {
    EXPECT_NEAR(ms[n].q_WB_est.norm(), 1.0, kRoundoff);
    EXPECT_LT(ms[n].q_WB_est.angularDistance(Trajectory(n * kDt).body.q_WB), max_error)
        << "step " << n;
  }
}

TEST(SensorsTest, ResetRejectsInvalidParams) {
  Sensors s;
  const auto expect_rejected = [&](const std::function<void(SensorParams&)>& edit,
                                   const char* what) {
    SensorParams p;
    edit(p);
    EXPECT_THROW(s.Reset(p, 1), ConfigError) << what;
  };
  expect_rejected([](SensorParams& p) { p.gyro.rate = 0.0; }, "zero rate");
  expect_rejected([](SensorParams& p) { p.accel.noise_sigma = -1.0; }, "negative sigma");
  expect_rejected([](SensorParams& p) { p.pitot.air_density = 0.0; }, "zero density");
  expect_rejected([](SensorParams& p) { p.gps.latency = std::nan(""); }, "NaN latency");
  expect_rejected([](SensorParams& p) { p.gps.latency = 2.0; }, "latency beyond the buffer");
  expect_rejected([](SensorParams& p) { p.lidar.min_range = 20.0; }, "min_range > max_range");
  expect_rejected([](SensorParams& p) { p.lidar.max_tilt = 0.0; }, "zero cone");
  EXPECT_NO_THROW(s.Reset(SensorParams{}, 1));
}

// Every field declares a unit, a known source and a doc line.
class FieldChecker : public ParamVisitor {
 public:
  void BeginSection(std::string_view name, std::string_view) override {
    section_ = std::string(name);
    EXPECT_EQ(section_.rfind("sensors.", 0), 0u) << section_;
  }
  void EndSection() override {}
  void Real(const FieldSpec& spec, double& value) override {
    ++fields;
    EXPECT_FALSE(spec.unit.empty()) << section_ << "." << spec.key;
    EXPECT_FALSE(spec.doc.empty()) << section_ << "." << spec.key;
    EXPECT_TRUE(spec.source == "paper" || spec.source == "airframe" || spec.source == "estimate")
        << section_ << "." << spec.key;
    EXPECT_TRUE(std::isfinite(value)) << section_ << "." << spec.key;
  }
  void Integer(const FieldSpec& spec, int&) override { ADD_FAILURE() << spec.key; }
  void Choice(const FieldSpec& spec, std::string&, std::initializer_list<std::string_view>) override {
    ADD_FAILURE() << spec.key;
  }
  void Rule(bool holds, std::string_view keys, std::string_view) override {
    EXPECT_TRUE(holds) << section_ << ": " << keys;
  }
  int fields = 0;

 private:
  std::string section_;
};

TEST(SensorsTest, ParamsDeclareUnitsAndSources) {
  SensorParams p;
  FieldChecker checker;
  p.Visit(checker);
  EXPECT_EQ(checker.fields, 4 + 4 + 3 + 6 + 6 + 8);
}

}  // namespace
}  // namespace tiltsitter
