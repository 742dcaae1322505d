#include "tiltsitter/model/wind.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "tiltsitter/math/rotation.h"
#include "tiltsitter/model/config_io.h"

namespace tiltsitter {
namespace {

constexpr double kFeetPerMeter = 1.0 / 0.3048;
// MIL-F-8785C low-altitude model is defined for 10 ft < h < 1000 ft.
constexpr double kMinAltitude = 10.0 / kFeetPerMeter;    // m
constexpr double kMaxAltitude = 1000.0 / kFeetPerMeter;  // m
// MIL-F-8785C wind shear: z0 = 0.15 ft for category C flight phases (terminal: take-off, approach, landing).
constexpr double kRoughnessTakeoffLanding = 0.15 / kFeetPerMeter;  // m
// Floor on the advection speed: with no mean wind, frozen turbulence would not move.
constexpr double kMinAdvectionSpeed = 1.0;  // m/s
const double kSqrt3 = std::sqrt(3.0);

// I_n = integral_0^T s^n exp(-k s) ds for n = 0, 1, 2 (entries of the discrete
// process-noise covariance). Series for small k T, where the closed forms cancel.
void ExpMoments(double k, double T, double& i0, double& i1, double& i2) {
  const double x = k * T;
  if (x < 1.0) {
    // I_n = T^(n+1) sum_m (-x)^m / (m! (n + m + 1))
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, term = 1.0;  // term = (-x)^m / m!
    for (int m = 0; m < 40; ++m) {
      s0 += term / (m + 1);
      s1 += term / (m + 2);
      s2 += term / (m + 3);
      term *= -x / (m + 1);
      if (std::abs(term) < 1e-18) break;
    }
    i0 = T * s0;
    i1 = T * T * s1;
    i2 = T * T * T * s2;
    return;
  }
  const double e = std::exp(-x);
  i0 = (1.0 - e) / k;
  i1 = (1.0 - e * (1.0 + x)) / (k * k);
  i2 = (2.0 - e * (x * x + 2.0 * x + 2.0)) / (k * k * k);
}

// Lower Cholesky factor of the symmetric 2x2 matrix [p11 p12; p12 p22].
void Cholesky2(double p11, double p12, double p22, double& l11, double& l21, double& l22) {
  l11 = std::sqrt(p11);
  l21 = l11 > 0.0 ? p12 / l11 : 0.0;
  l22 = std::sqrt(std::max(0.0, p22 - l21 * l21));
}

}  // namespace

void WindParams::Visit(ParamVisitor& v) {
  v.BeginSection("wind", "mean wind + Dryden turbulence (MIL-F-8785C low altitude) + 1-cosine gusts");
  const std::string before = preset;
  v.Choice(Spec("preset", "-", "convention",
                "preset the section starts from (the keys given override its values; custom: none)"),
           preset, {"calm", "paper_outdoor", "north_4", "fan", "custom"});
  // A file that names another preset starts from that preset's values (only a loader changes
  // the field here); the keys it gives after it override them.
  if (preset != before && preset != "custom") *this = WindPreset(preset);
  v.Real(Spec("mean_speed", "m/s", "paper", "horizontal mean wind speed at altitude_ref", Range::NonNegative()),
         mean_speed);
  v.Real(DegSpec("from_direction_deg", "convention",
                 "direction the wind blows from: 0 north, 90 east, 270 west", Range::Closed(0, 360)),
         from_direction);
  v.Real(Spec("turbulence_sigma_u", "m/s", "paper",
              "longitudinal Dryden intensity (0 = no turbulence)", Range::NonNegative()),
         turbulence_sigma_u);
  v.Real(Spec("altitude_ref", "m", "estimate",
              "altitude of mean_speed and the Dryden scale lengths (model valid 10..1000 ft)",
              Range::Closed(kMinAltitude, kMaxAltitude)),
         altitude_ref);
  v.Real(Spec("roughness_length", "m", "estimate",
              "z0 of the log-law mean wind: mean_speed at altitude_ref, ln(h/z0)/ln(altitude_ref/z0) of it at "
              "height h, none at or below z0 (MIL-F-8785C take-off/landing: 0.0457); 0 = none",
              Range::Closed(0.0, 1.0)),  // below altitude_ref's 10 ft minimum
         roughness_length);
  v.Real(Spec("gust_amplitude", "m/s", "estimate", "peak of each 1-cosine gust (0 = none)",
              Range::NonNegative()),
         gust_amplitude);
  v.Real(Spec("gust_duration", "s", "estimate", "duration of one 1-cosine gust", Range::Positive()),
         gust_duration);
  v.Real(Spec("gust_mean_interval", "s", "estimate", "mean time between gust starts",
              Range::Positive()),
         gust_mean_interval);
  v.Rule(gust_mean_interval > gust_duration, "gust_mean_interval, gust_duration",
         "gust_mean_interval must be > gust_duration (gusts never overlap)" +
             RuleValues({{"gust_mean_interval", gust_mean_interval}, {"gust_duration", gust_duration}}));
  v.EndSection();
}

WindParams WindPreset(std::string_view name) {
  WindParams p;
  if (name == "calm") return p;
  if (name == "paper_outdoor" || name == "fan") {
    // Paper, outdoor flights: mean 6.7 m/s from the west, peak gust 10.28 m/s.
    // sigma_u = 1.2 puts mean + 3 sigma at 10.3 m/s; with the occasional 1 m/s
    // discrete gust the peak |wind| over 5 min has median 10.2 m/s (5-95 %:
    // 9.4-11.4 m/s over 200 seeds). The mean is the 10 m wind of a weather
    // report; near the ground it follows the log law with MIL-F-8785C's
    // roughness for take-off and landing (0.15 ft), the turbulence does not
    // (in the surface layer sigma_u ~ 2.4 u* is about constant with height).
    // "fan": the same numbers at every height (a fan's jet at ground level,
    // the paper's fan test; the fan's speed is not given).
    p.preset = std::string(name);
    p.roughness_length = name == "fan" ? 0.0 : kRoughnessTakeoffLanding;
    p.mean_speed = 6.7;
    p.from_direction = 270.0 * kDegToRad;
    p.turbulence_sigma_u = 1.2;
    p.gust_amplitude = 1.0;
    p.gust_duration = 2.0;
    p.gust_mean_interval = 30.0;
    return p;
  }
  if (name == "north_4") {
    // Paper, climb/descent test: 4 m/s from the north; light turbulence (estimate).
    p.preset = "north_4";
    p.roughness_length = kRoughnessTakeoffLanding;
    p.mean_speed = 4.0;
    p.from_direction = 0.0;
    p.turbulence_sigma_u = 0.4;
    return p;
  }
  throw ConfigError("wind preset '" + std::string(name) +
                    "': unknown; choose one of calm, paper_outdoor, north_4, fan");
}

DrydenScales DrydenLowAltitude(const WindParams& p) {
  // MIL-F-8785C low altitude, h in feet inside the formulas.
  const double h_ft = std::clamp(p.altitude_ref, kMinAltitude, kMaxAltitude) * kFeetPerMeter;
  const double base = 0.177 + 0.000823 * h_ft;
  DrydenScales s;
  s.airspeed = std::max(p.mean_speed, kMinAdvectionSpeed);
  s.length_u = h_ft / std::pow(base, 1.2) / kFeetPerMeter;
  s.length_v = s.length_u;
  s.length_w = h_ft / kFeetPerMeter;
  s.sigma_u = p.turbulence_sigma_u;
  s.sigma_v = p.turbulence_sigma_u;                        // sigma_v / sigma_w = sigma_u / sigma_w
  s.sigma_w = p.turbulence_sigma_u * std::pow(base, 0.4);  // sigma_u / sigma_w = 1 / base^0.4
  return s;
}

void WindField::Reset(const WindParams& params, std::uint64_t seed) {
  WindParams checked = params;
  Validate(checked, "WindField::Reset");
  params_ = params;
  scales_ = DrydenLowAltitude(params);
  turbulent_ = params.turbulence_sigma_u > 0.0;
  Rng root(seed, RngStream::kWind);
  rng_.Seed(root);
  gust_rng_.Seed(root);

  // Towards-direction of the mean wind in NED (north when there is no mean wind).
  if (params.mean_speed > 0.0) {
    const double to = params.from_direction + kPi;
    dir_u_W_ = Eigen::Vector3d(std::cos(to), std::sin(to), 0.0);
  } else {
    dir_u_W_ = Eigen::Vector3d::UnitX();
  }
  dir_v_W_ = Eigen::Vector3d(-dir_u_W_.y(), dir_u_W_.x(), 0.0);
  mean_W_ = params.mean_speed * dir_u_W_;
  inv_log_ref_ = params.roughness_length > 0.0 ? 1.0 / std::log(params.altitude_ref / params.roughness_length) : 0.0;

  // Second-order filters: driven by unit white noise the stationary output
  // variance is exactly lambda, so noise intensity gain2 = sigma^2 / lambda.
  const double V = scales_.airspeed;
  v_ = SecondOrder{};
  w_ = SecondOrder{};
  v_.lambda = V / scales_.length_v;
  w_.lambda = V / scales_.length_w;
  v_.gain2 = scales_.sigma_v * scales_.sigma_v / v_.lambda;
  w_.gain2 = scales_.sigma_w * scales_.sigma_w / w_.lambda;
  for (SecondOrder* f : {&v_, &w_}) {
    // H(s) = (1 + sqrt(3) s / lambda) / (1 + s / lambda)^2 realised as the cascade
    // x1' = -lambda x1 + n, x2' = -lambda x2 + x1, so x2 = n / (s + lambda)^2 and
    // y = lambda^2 x2 + sqrt(3) lambda s x2 = sqrt(3) lambda x1 + (1 - sqrt(3)) lambda^2 x2.
    f->c1 = kSqrt3 * f->lambda;
    f->c2 = (1.0 - kSqrt3) * f->lambda * f->lambda;
  }

  u_ = 0.0;
  coeff_dt_ = -1.0;
  if (turbulent_) {
    // Stationary start: u ~ N(0, sigma_u^2); (x1, x2) ~ N(0, gain2 * P) with P the
    // unit-noise stationary covariance [1/(2l), 1/(4l^2); 1/(4l^2), 1/(4l^3)].
    u_ = scales_.sigma_u * rng_.Normal();
    for (SecondOrder* f : {&v_, &w_}) {
      const double l = f->lambda;
      double l11, l21, l22;
      Cholesky2(f->gain2 / (2 * l), f->gain2 / (4 * l * l), f->gain2 / (4 * l * l * l), l11, l21, l22);
      const double n1 = rng_.Normal();
      const double n2 = rng_.Normal();
      f->x1 = l11 * n1;
      f->x2 = l21 * n1 + l22 * n2;
    }
  }

  time_ = 0.0;
  gust_speed_ = 0.0;
  gust_start_ = params.gust_amplitude > 0.0 ? DrawGustGap() : 0.0;
  Compose();
}

double WindField::DrawGustGap() {
  // Exponential quiet gaps of mean (interval - duration) between gusts: starts
  // are gust_mean_interval apart on average and gusts never overlap.
  const double mean_gap = params_.gust_mean_interval - params_.gust_duration;
  return -mean_gap * std::log1p(-gust_rng_.Uniform());
}

void WindField::UpdateCoefficients(double dt) {
  coeff_dt_ = dt;
  const double V = scales_.airspeed;
  // First order: exact AR(1) with stationary variance sigma_u^2.
  u_a_ = std::exp(-V * dt / scales_.length_u);
  u_b_ = scales_.sigma_u * std::sqrt(-std::expm1(-2.0 * V * dt / scales_.length_u));
  for (SecondOrder* f : {&v_, &w_}) {
    // exp(A dt) = e^(-l dt) [1 0; dt 1] for A = [-l 0; 1 -l]; the process noise
    // integral_0^dt exp(A s) B B^T exp(A s)^T ds has entries I0, I1, I2 of exp(-2 l s).
    const double l = f->lambda;
    f->e = std::exp(-l * dt);
    f->e_dt = f->e * dt;
    double i0, i1, i2;
    ExpMoments(2.0 * l, dt, i0, i1, i2);
    Cholesky2(f->gain2 * i0, f->gain2 * i1, f->gain2 * i2, f->l11, f->l21, f->l22);
  }
}

void WindField::StepSecondOrder(SecondOrder& f) {
  const double n1 = rng_.Normal();
  const double n2 = rng_.Normal();
  const double x1 = f.e * f.x1 + f.l11 * n1;
  f.x2 = f.e_dt * f.x1 + f.e * f.x2 + f.l21 * n1 + f.l22 * n2;
  f.x1 = x1;
}

void WindField::Step(double dt) {
  assert(dt > 0.0);
  time_ += dt;
  if (turbulent_) {
    if (dt != coeff_dt_) UpdateCoefficients(dt);
    u_ = u_a_ * u_ + u_b_ * rng_.Normal();
    StepSecondOrder(v_);
    StepSecondOrder(w_);
  }
  if (params_.gust_amplitude > 0.0) {
    const double D = params_.gust_duration;
    while (time_ >= gust_start_ + D) gust_start_ += D + DrawGustGap();
    const double t_in = time_ - gust_start_;
    gust_speed_ = t_in > 0.0
                      ? 0.5 * params_.gust_amplitude * (1.0 - std::cos(2.0 * kPi * t_in / D))
                      : 0.0;
  }
  Compose();
}

double WindField::MeanFactor(double height) const {
  if (inv_log_ref_ == 0.0) return 1.0;
  const double z0 = params_.roughness_length;
  return height > z0 ? std::log(height / z0) * inv_log_ref_ : 0.0;
}

Eigen::Vector3d WindField::WindAt(double height) const {
  if (inv_log_ref_ == 0.0) return wind_W_;
  return mean_W_ * MeanFactor(height) + turbulence_W_ + gust_W_;
}

void WindField::Compose() {
  if (turbulent_) {
    turbulence_W_ = u_ * dir_u_W_ + v_.Output() * dir_v_W_;
    turbulence_W_.z() = w_.Output();  // w positive down
  } else {
    turbulence_W_.setZero();
  }
  gust_W_ = gust_speed_ * dir_u_W_;
  wind_W_ = mean_W_ + turbulence_W_ + gust_W_;
}

}  // namespace tiltsitter
