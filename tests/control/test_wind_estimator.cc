// The guidance's wind estimator against independent computations: batch least
// squares, the unobservable direction, and the covariance's time update.
#include <cmath>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "tiltsitter/control/wind_estimator.h"

namespace tiltsitter {
namespace {

// The pitot's reading of air-relative velocity v - w along the unit nose n.
double Reading(const Eigen::Vector3d& n, const Eigen::Vector3d& v, const Eigen::Vector3d& w) {
  return n.dot(v - w);
}

// Nose at heading psi, pitched down from horizontal by gamma (forward flight: the nose is
// nearly horizontal).
Eigen::Vector3d Nose(double psi, double gamma) {
  return Eigen::Vector3d(std::cos(gamma) * std::cos(psi), std::cos(gamma) * std::sin(psi), std::sin(gamma));
}

TEST(WindEstimator, WithoutProcessNoiseItIsTheRegularisedLeastSquaresSolution) {
  GuidanceParams p;
  p.wind_process_noise = 0.0;
  p.wind_meas_noise = 0.8;
  p.wind_prior_sigma = 4.0;
  WindEstimator est(p);
  const Eigen::Vector3d w(-1.5, 7.2, 0.0);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ang(-3.14159, 3.14159), pitch(-0.3, 0.3), spd(10.0, 18.0);
  std::normal_distribution<double> noise(0.0, p.wind_meas_noise);
  // Information form of the same problem, accumulated independently.
  Eigen::Matrix2d info = Eigen::Matrix2d::Identity() / (p.wind_prior_sigma * p.wind_prior_sigma);
  Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
  const double r2 = p.wind_meas_noise * p.wind_meas_noise;
  for (int k = 0; k < 300; ++k) {
    const Eigen::Vector3d n = Nose(ang(rng), pitch(rng));
    const Eigen::Vector3d v = w + spd(rng) * n + Eigen::Vector3d(0.5 * noise(rng), 0.5 * noise(rng), 0.0);
    const double V = Reading(n, v, w) + noise(rng);
    ASSERT_TRUE(est.Update(n, v, V));
    const Eigen::Vector2d H(n.x(), n.y());
    info += H * H.transpose() / r2;
    rhs += H * (n.dot(v) - V) / r2;
  }
  const Eigen::Vector2d batch = info.ldlt().solve(rhs);
  EXPECT_NEAR(est.wind_W().x(), batch.x(), 1e-9);
  EXPECT_NEAR(est.wind_W().y(), batch.y(), 1e-9);
  EXPECT_EQ(est.wind_W().z(), 0.0);
  const Eigen::Matrix2d cov = info.inverse();
  EXPECT_TRUE(est.covariance().isApprox(cov, 1e-9)) << est.covariance() << "\nvs\n" << cov;
  // And with 300 readings over all headings it is close to the truth.
  EXPECT_NEAR(est.wind_W().x(), w.x(), 0.3);
  EXPECT_NEAR(est.wind_W().y(), w.y(), 0.3);
}

TEST(WindEstimator, OneHeadingObservesOnlyTheWindAlongTheNose) {
  GuidanceParams p;
  p.wind_process_noise = 0.0;
  WindEstimator est(p);
  const Eigen::Vector3d w(-1.5, 7.2, 0.0);
  const Eigen::Vector3d n = Nose(0.0, 0.15);  // flying north, nose a little above the horizon
  for (int k = 0; k < 500; ++k) {
    const Eigen::Vector3d v(16.0, 0.0, 0.0);  // the track held north: the crosswind is not seen
    est.Update(n, v, Reading(n, v, w));
  }
  EXPECT_NEAR(est.wind_W().x(), w.x(), 1e-3);
  EXPECT_EQ(est.wind_W().y(), 0.0);  // across the nose: nothing learnt
  EXPECT_EQ(est.covariance()(1, 1), p.wind_prior_sigma * p.wind_prior_sigma);
  EXPECT_LT(est.covariance()(0, 0), 0.01);
}

TEST(WindEstimator, LearnsTheCrosswindOnceTheHeadingTurns) {
  GuidanceParams p;  // defaults, with their process noise
  WindEstimator est(p);
  const Eigen::Vector3d w(-1.5, 7.2, 0.0);
  const double dt = 1.0 / 25.0;  // pitot rate
  auto fly = [&](double psi, int steps) {
    const Eigen::Vector3d n = Nose(psi, 0.1);
    for (int k = 0; k < steps; ++k) {
      est.Predict(dt);
      const Eigen::Vector3d v = Eigen::Vector3d(16.0 * std::cos(psi), 16.0 * std::sin(psi), 0.0);
      est.Update(n, v, Reading(n, v, w));
    }
  };
  fly(0.0, 250);  // 10 s north
  EXPECT_NEAR(est.wind_W().x(), w.x(), 0.05);
  EXPECT_NEAR(est.wind_W().y(), 0.0, 1e-12);
  fly(0.5 * M_PI, 250);  // 10 s east
  EXPECT_NEAR(est.wind_W().x(), w.x(), 0.05);
  EXPECT_NEAR(est.wind_W().y(), w.y(), 0.05);
}

TEST(WindEstimator, IgnoresReadingsWithTheNoseNearVertical) {
  GuidanceParams p;
  WindEstimator est(p);
  const Eigen::Matrix2d P0 = est.covariance();
  // Hover: nose up; 61 deg above the horizon still ignored, 59 deg used.
  EXPECT_FALSE(est.Update(Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(1, 2, 0), 9.0));
  EXPECT_FALSE(est.Update(Nose(0.3, -61.0 * M_PI / 180.0), Eigen::Vector3d(1, 2, 0), 9.0));
  EXPECT_EQ(est.wind_W(), Eigen::Vector3d::Zero());
  EXPECT_EQ(est.covariance(), P0);
  EXPECT_TRUE(est.Update(Nose(0.3, -59.0 * M_PI / 180.0), Eigen::Vector3d(1, 2, 0), 9.0));
  EXPECT_NE(est.wind_W(), Eigen::Vector3d::Zero());
}

TEST(WindEstimator, PredictAddsTheRandomWalkAndResetRestoresThePrior) {
  GuidanceParams p;
  p.wind_process_noise = 0.4;
  p.wind_prior_sigma = 3.0;
  WindEstimator est(p);
  EXPECT_EQ(est.covariance(), Eigen::Matrix2d::Identity() * 9.0);
  est.Update(Nose(1.0, 0.0), Eigen::Vector3d(10, 3, 0), 12.0);
  const Eigen::Matrix2d P1 = est.covariance();
  est.Predict(0.5);
  EXPECT_NEAR(est.covariance()(0, 0) - P1(0, 0), 0.16 * 0.5, 1e-15);
  EXPECT_NEAR(est.covariance()(1, 1) - P1(1, 1), 0.16 * 0.5, 1e-15);
  EXPECT_EQ(est.covariance()(0, 1), P1(0, 1));
  est.Reset();
  EXPECT_EQ(est.wind_W(), Eigen::Vector3d::Zero());
  EXPECT_EQ(est.covariance(), Eigen::Matrix2d::Identity() * 9.0);
}

}  // namespace
}  // namespace tiltsitter
