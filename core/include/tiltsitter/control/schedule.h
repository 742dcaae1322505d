// Tilt and elevon input weights of the WLS allocation as functions of pitch.
// A shape is sampled once into a lookup table of pitch breakpoints; the
// controller evaluates the table, and the firmware exporter writes the same
// table, so the aircraft flies exactly what was tuned.
//
// Shapes, chosen per curve (controller.schedule.tilt / .elevon):
//   cosine     the paper's quarter cosine between fwd_start and hover_end,
//              bounded to [w_min, w_max] (the default; shared parameters of
//              controller.schedule);
//   smoothstep log10 w = log10_fwd + (log10_hover - log10_fwd) S(x),
//              S(x) = 3x^2 - 2x^3, x = (pitch - center + width/2) / width
//              clamped to [0, 1] (forward side below, hover side above);
//   pchip      monotone piecewise-cubic Hermite interpolation (Fritsch-Carlson
//              slopes) of log10 w through `knots` points (pitch_i, log10_w_i),
//              constant beyond the first and last knot.
//
// Interpolation rule of the table (also used by the exported C function):
// breakpoints p_0 < p_1 < ... < p_{n-1} evenly spaced; for pitch <= p_0 (or
// NaN) the first value, for pitch >= p_{n-1} the last; otherwise with
// s = (pitch - p_0) / (p_{n-1} - p_0) * (n - 1), i = min(n - 2, floor(s)),
// f = s - i: w_i + f (w_{i+1} - w_i), in double precision, no fused multiply-add.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "tiltsitter/math/rotation.h"
#include "tiltsitter/model/params.h"

namespace tiltsitter {

inline constexpr int kMaxScheduleKnots = 8;  // most knots of a pchip curve

// One weight curve (tilt or elevon) versus pitch.
struct CurveParams {
  std::string shape = "cosine";  // cosine | smoothstep | pchip
  // smoothstep
  double center = -60.0 * kDegToRad;  // rad, pitch of the middle of the step
  double width = 30.0 * kDegToRad;    // rad, pitch span of the step
  double log10_fwd = 0.0;             // -, log10 weight on the forward side (low pitch)
  double log10_hover = 0.0;           // -, log10 weight on the hover side (high pitch)
  // pchip
  int knots = 4;                                     // -, knots used (2..kMaxScheduleKnots)
  std::array<double, kMaxScheduleKnots> knot_pitch{};  // rad, strictly increasing (first `knots`)
  std::array<double, kMaxScheduleKnots> knot_log10_w{};  // -, log10 weight at each knot
  // `section` is the TOML section (controller.schedule.tilt | .elevon).
  void Visit(ParamVisitor& v, std::string_view section, std::string_view doc);
};

// Default curves: tilt expensive in forward flight and cheap in hover, elevon the reverse.
CurveParams DefaultTiltCurve();
CurveParams DefaultElevonCurve();

struct ScheduleParams {
  // Parameters of the cosine shape (the paper's), shared by both curves.
  double hover_end = -45.0 * kDegToRad;  // rad, pitch above which the hover weights hold
  double fwd_start = -75.0 * kDegToRad;  // rad, pitch below which the forward weights hold
  double w_min = 0.001;          // -, lower weight bound
  double w_max = 1.0;            // -, upper weight bound
  double table_min = -120.0 * kDegToRad;  // rad, first table breakpoint
  double table_max = 30.0 * kDegToRad;    // rad, last table breakpoint
  double table_step = 2.5 * kDegToRad;    // rad, breakpoint spacing
  double smoothing = 0.005;      // -, per-update first-order factor on the weights (WU_ALPHA)
  CurveParams tilt = DefaultTiltCurve();
  CurveParams elevon = DefaultElevonCurve();
  void Visit(ParamVisitor& v);
};

// Number of table breakpoints of `p`: round((max - min) / step) + 1, at least 2.
int ScheduleTableSize(const ScheduleParams& p);

class WeightSchedule {
 public:
  WeightSchedule() : WeightSchedule(ScheduleParams{}) {}
  explicit WeightSchedule(const ScheduleParams& p);

  // Exact shape (no table), rad -> weight (> 0).
  double TiltShape(double pitch) const;
  double ElevonShape(double pitch) const;
  // Table lookups: what the controller and the firmware use.
  double TiltWeight(double pitch) const { return Lookup(tilt_, pitch); }
  double ElevonWeight(double pitch) const { return Lookup(elevon_, pitch); }

  const std::vector<double>& breakpoints() const { return pitch_; }   // rad (n)
  const std::vector<double>& tilt_table() const { return tilt_; }     // - (n)
  const std::vector<double>& elevon_table() const { return elevon_; } // - (n)
  const ScheduleParams& params() const { return p_; }

 private:
  double Shape(const CurveParams& c, bool tilt, double pitch) const;
  double Lookup(const std::vector<double>& w, double pitch) const;
  ScheduleParams p_;
  std::vector<double> pitch_, tilt_, elevon_;
};

// Monotone cubic Hermite interpolation through (x_i, y_i), x strictly
// increasing, n >= 2; constant beyond the ends. Exposed for tests.
double PchipEval(const double* x, const double* y, int n, double t);

}  // namespace tiltsitter
