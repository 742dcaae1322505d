// Wind field: mean wind + Dryden turbulence (MIL-F-8785C low altitude) +
// discrete 1-cosine gusts, all in the world frame NED and seeded from
// (seed, RngStream::kWind).
//
// Turbulence and gusts depend on time only (Taylor's frozen turbulence seen
// from a point that moves slowly through the air mass; the mean wind also
// depends on the height above the ground, WindAt): the turbulence is advected
// past the vehicle at V = max(mean_speed, 1 m/s), fixed at Reset. This
// ignores the vehicle's own motion through the gust field (in forward flight
// it would meet the eddies faster), but it makes the wind history a property
// of (params, seed, dt) alone, so every controller or gain set evaluated on
// the same seed flies through exactly the same wind (common random numbers).
//
// Turbulence axes: u along the mean wind (downwind; north if calm), v
// horizontal 90 deg to its right seen from above, w down. The filters are the
// exact discretisations for the step actually taken, so statistics do not
// depend on dt. Gusts: 1-cosine bumps of speed along the u axis, one at a
// time; the quiet gap after each gust is exponential with mean
// (gust_mean_interval - gust_duration), so starts are gust_mean_interval
// apart on average and gusts never overlap.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "tiltsitter/math/rng.h"
#include "tiltsitter/model/params.h"

namespace tiltsitter {

struct WindParams {
  std::string preset = "calm";       // preset the values start from (a file naming one loads its values first): calm|paper_outdoor|north_4|fan|custom
  double mean_speed = 0;             // m/s, horizontal mean wind speed
  double from_direction = 0;         // rad (file key from_direction_deg), meteorological: direction the wind blows FROM, 0 = north, pi/2 = east
  double turbulence_sigma_u = 0;     // m/s, longitudinal Dryden intensity (0 = no turbulence)
  double altitude_ref = 10;          // m, reference altitude for the MIL-F-8785C low-altitude scale lengths and sigma ratios (10..1000 ft), and the height of mean_speed
  double roughness_length = 0;       // m, z0 of the log-law mean-wind profile below/above altitude_ref (0 = the mean wind is the same at every height)
  double gust_amplitude = 0;         // m/s, peak of each discrete 1-cosine gust (0 = none)
  double gust_duration = 2.0;        // s, duration of one 1-cosine gust
  double gust_mean_interval = 20.0;  // s, mean time between gust starts (must exceed gust_duration)
  void Visit(ParamVisitor& v);       // section "wind"
};

// Named presets: "calm" (all zero), "paper_outdoor" (6.7 m/s from the west at
// 10 m, turbulence and gusts so that peaks reach about 10.3 m/s, the paper's
// outdoor flight), "north_4" (4 m/s from the north at 10 m, light turbulence;
// the paper's climb/descent test), both with the MIL-F-8785C ground boundary
// layer (z0 = 0.15 ft); "fan" (paper_outdoor's numbers at every height: a fan's
// jet at ground level, the paper's E-vs-TRE fan test). Throws ConfigError
// naming `name` if unknown.
WindParams WindPreset(std::string_view name);

// Dryden scales of MIL-F-8785C low altitude for a parameter set.
struct DrydenScales {
  double airspeed = 1.0;  // m/s, V advecting the frozen turbulence
  double length_u = 1.0;  // m, L_u (longitudinal)
  double length_v = 1.0;  // m, L_v (lateral) = L_u in this form of the model
  double length_w = 1.0;  // m, L_w (vertical) = h
  double sigma_u = 0.0;   // m/s
  double sigma_v = 0.0;   // m/s, = sigma_u
  double sigma_w = 0.0;   // m/s, = sigma_u (0.177 + 0.000823 h_ft)^0.4
};
// Scales for `p` (h = p.altitude_ref, formulas evaluated in feet, results in m).
DrydenScales DrydenLowAltitude(const WindParams& p);

class WindField {
 public:
  // Prepares the filters for `params`; all randomness comes from
  // Rng(seed, RngStream::kWind). Filter states start from their stationary
  // distribution (no start-up transient). Throws ConfigError if params are invalid.
  void Reset(const WindParams& params, std::uint64_t seed);
  // Advances turbulence and gusts by dt (s, > 0). Deterministic, no allocation;
  // filter coefficients are recomputed only when dt changes.
  void Step(double dt);

  // Wind velocity (m/s, NED) at time() at the reference height altitude_ref: mean + turbulence + gust.
  const Eigen::Vector3d& wind_W() const { return wind_W_; }
  // Mean-wind profile factor at `height` (m above the ground): ln(h / z0) / ln(altitude_ref / z0)
  // (MIL-F-8785C's log law), 0 at and below z0; exactly 1 at every height when roughness_length is 0.
  double MeanFactor(double height) const;
  // Wind velocity (m/s, NED) at time() at `height` m above the ground: the mean wind scaled by
  // MeanFactor(height), turbulence and gust as in wind_W() (the same at every height). Equals
  // wind_W() bitwise when roughness_length is 0.
  Eigen::Vector3d WindAt(double height) const;
  // Components of wind_W() (m/s, NED), for logging and tests.
  Eigen::Vector3d mean_W() const { return mean_W_; }
  Eigen::Vector3d turbulence_W() const { return turbulence_W_; }
  Eigen::Vector3d gust_W() const { return gust_W_; }
  // Time since Reset, s.
  double time() const { return time_; }
  // Dryden scales in use (valid after Reset).
  const DrydenScales& scales() const { return scales_; }

 private:
  // Second-order Dryden filter (lateral or vertical): 2-state cascade driven by
  // unit white noise, output y = c1 x1 + c2 x2. Discrete: x <- e [1 0; dt 1] x + L n.
  struct SecondOrder {
    double x1 = 0.0, x2 = 0.0;   // filter states
    double c1 = 0.0, c2 = 0.0;   // output row
    double e = 0.0, e_dt = 0.0;  // exp(-lambda dt), exp(-lambda dt) * dt
    double l11 = 0.0, l21 = 0.0, l22 = 0.0;  // Cholesky factor L of the discrete process noise
    double lambda = 1.0;         // 1/s, V / L_v or V / L_w
    double gain2 = 0.0;          // noise intensity sigma^2 / lambda (stationary output variance sigma^2)
    double Output() const { return c1 * x1 + c2 * x2; }
  };

  // Exact discrete coefficients of the three filters for one step of dt.
  void UpdateCoefficients(double dt);
  // Advances one second-order filter by the cached step.
  void StepSecondOrder(SecondOrder& f);
  // Draws the quiet gap (s) between the end of one gust and the start of the next.
  double DrawGustGap();
  // Recomputes the NED vectors from the filter outputs and the gust speed.
  void Compose();

  WindParams params_;
  DrydenScales scales_;
  bool turbulent_ = false;  // sigma_u > 0
  double inv_log_ref_ = 0;  // 1 / ln(altitude_ref / z0); 0 when roughness_length is 0 (no profile)
  FastRng rng_;             // turbulence draws
  FastRng gust_rng_;        // gust timing: own stream, so gusts do not shift the turbulence draws

  // Unit vectors (NED): downwind direction of the mean wind (north if calm) and
  // the lateral axis, 90 deg to its right seen from above.
  Eigen::Vector3d dir_u_W_ = Eigen::Vector3d::UnitX();
  Eigen::Vector3d dir_v_W_ = Eigen::Vector3d::UnitY();

  // First-order longitudinal filter u[k+1] = a u[k] + b n.
  double u_ = 0.0;  // m/s
  double u_a_ = 0.0, u_b_ = 0.0;
  SecondOrder v_, w_;       // lateral, vertical (w positive down)
  double coeff_dt_ = -1.0;  // s, dt the coefficients were computed for (< 0: none)

  // Gusts: one 1-cosine gust at a time, starting at gust_start_.
  double gust_start_ = 0.0;  // s
  double gust_speed_ = 0.0;  // m/s, current gust speed along dir_u_W_

  double time_ = 0.0;  // s
  Eigen::Vector3d mean_W_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d turbulence_W_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gust_W_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d wind_W_ = Eigen::Vector3d::Zero();
};

}  // namespace tiltsitter
