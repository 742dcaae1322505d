#include "tiltsitter/control/schedule.h"

#include <algorithm>
#include <cmath>

namespace tiltsitter {

namespace {

constexpr std::string_view kPitchKeys[kMaxScheduleKnots] = {"pitch0_deg", "pitch1_deg", "pitch2_deg",
                                                            "pitch3_deg", "pitch4_deg", "pitch5_deg",
                                                            "pitch6_deg", "pitch7_deg"};
constexpr std::string_view kLogKeys[kMaxScheduleKnots] = {"log10_w0", "log10_w1", "log10_w2", "log10_w3",
                                                          "log10_w4", "log10_w5", "log10_w6", "log10_w7"};

// Range of log10 weights: 1e-6 .. 1e6 keeps the WLS problem well conditioned.
constexpr double kLog10Bound = 6.0;

double Sign(double v) { return (v > 0) - (v < 0); }

}  // namespace

CurveParams DefaultTiltCurve() {
  CurveParams c;
  c.log10_fwd = 0.0;
  c.log10_hover = -3.0;
  c.knot_pitch = {-75.0 * kDegToRad, -60.0 * kDegToRad, -50.0 * kDegToRad, -45.0 * kDegToRad, 0, 0, 0, 0};
  c.knot_log10_w = {0.0, -0.15, -0.59, -3.0, 0, 0, 0, 0};
  return c;
}

CurveParams DefaultElevonCurve() {
  CurveParams c;
  c.log10_fwd = -3.0;
  c.log10_hover = 0.0;
  c.knot_pitch = {-75.0 * kDegToRad, -60.0 * kDegToRad, -50.0 * kDegToRad, -45.0 * kDegToRad, 0, 0, 0, 0};
  c.knot_log10_w = {-3.0, -0.53, -0.13, 0.0, 0, 0, 0, 0};
  return c;
}

void CurveParams::Visit(ParamVisitor& v, std::string_view section, std::string_view doc) {
  v.BeginSection(section, doc);
  v.Choice(Spec("shape", "-", "convention", "weight curve: cosine (paper) | smoothstep | pchip"), shape,
           {"cosine", "smoothstep", "pchip"});
  v.Real(DegSpec("center_deg", "estimate", "smoothstep: pitch of the middle of the step", Range::Closed(-180, 180)),
         center);
  v.Real(DegSpec("width_deg", "estimate", "smoothstep: pitch span of the step", Range{0, 360, true, false}), width);
  v.Real(Spec("log10_fwd", "-", "estimate", "smoothstep: log10 weight below the step (forward side)",
              Range::Closed(-kLog10Bound, kLog10Bound)), log10_fwd);
  v.Real(Spec("log10_hover", "-", "estimate", "smoothstep: log10 weight above the step (hover side)",
              Range::Closed(-kLog10Bound, kLog10Bound)), log10_hover);
  v.Integer(Spec("knots", "-", "convention", "pchip: number of knots used (the first ones)",
                 Range::Closed(2, kMaxScheduleKnots)), knots);
  for (int i = 0; i < kMaxScheduleKnots; ++i) {
    v.Real(DegSpec(kPitchKeys[i], "estimate", "pchip: knot pitch (strictly increasing over the used knots)",
                   Range::Closed(-180, 180)), knot_pitch[i]);
    v.Real(Spec(kLogKeys[i], "-", "estimate", "pchip: log10 weight at the knot",
                Range::Closed(-kLog10Bound, kLog10Bound)), knot_log10_w[i]);
  }
  bool increasing = true;
  for (int i = 1; i < std::clamp(knots, 2, kMaxScheduleKnots); ++i) increasing &= knot_pitch[i] > knot_pitch[i - 1];
  v.Rule(increasing, "pitch0_deg.. pitch{knots-1}_deg", "knot pitches must be strictly increasing");
  v.EndSection();
}

void ScheduleParams::Visit(ParamVisitor& v) {
  v.BeginSection("controller.schedule", "Tilt/elevon WLS input weights versus pitch");
  v.Real(DegSpec("hover_end_deg", "paper", "cosine: pitch above which the hover weights hold",
                 Range::Closed(-180, 180)), hover_end);
  v.Real(DegSpec("fwd_start_deg", "paper", "cosine: pitch below which the forward weights hold",
                 Range::Closed(-180, 180)), fwd_start);
  v.Rule(fwd_start < hover_end, "fwd_start_deg, hover_end_deg",
         "fwd_start_deg < hover_end_deg" + RuleValues({{"fwd_start_deg", fwd_start}, {"hover_end_deg", hover_end}}));
  v.Real(Spec("w_min", "-", "paper", "cosine: lower weight bound", Range::Positive()), w_min);
  v.Real(Spec("w_max", "-", "paper", "cosine: upper weight bound", Range::Positive()), w_max);
  v.Rule(w_min <= w_max, "w_min, w_max", "w_min <= w_max" + RuleValues({{"w_min", w_min}, {"w_max", w_max}}));
  v.Real(DegSpec("table_min_deg", "convention", "first lookup-table breakpoint",
                 Range::Closed(-180, 180)), table_min);
  v.Real(DegSpec("table_max_deg", "convention", "last lookup-table breakpoint",
                 Range::Closed(-180, 180)), table_max);
  v.Real(DegSpec("table_step_deg", "convention", "breakpoint spacing", Range{0.1, 90}),
         table_step);
  v.Rule(table_min < table_max, "table_min_deg, table_max_deg",
         "table_min_deg < table_max_deg" + RuleValues({{"table_min_deg", table_min}, {"table_max_deg", table_max}}));
  v.Real(Spec("smoothing", "-", "airframe", "first-order factor per update on the weights (WU_ALPHA)",
              Range{0, 1, true, false}), smoothing);
  v.EndSection();
  tilt.Visit(v, "controller.schedule.tilt", "Tilt weight curve");
  elevon.Visit(v, "controller.schedule.elevon", "Elevon weight curve");
}

int ScheduleTableSize(const ScheduleParams& p) {
  return std::max(2, static_cast<int>(std::lround((p.table_max - p.table_min) / p.table_step)) + 1);
}

WeightSchedule::WeightSchedule(const ScheduleParams& p) : p_(p) {
  const int n = ScheduleTableSize(p);
  pitch_.resize(n);
  tilt_.resize(n);
  elevon_.resize(n);
  for (int i = 0; i < n; ++i) {
    const double x = p.table_min + (p.table_max - p.table_min) * i / (n - 1);
    pitch_[i] = x;
    tilt_[i] = TiltShape(x);
    elevon_[i] = ElevonShape(x);
  }
}

double WeightSchedule::TiltShape(double pitch) const { return Shape(p_.tilt, true, pitch); }
double WeightSchedule::ElevonShape(double pitch) const { return Shape(p_.elevon, false, pitch); }

double WeightSchedule::Shape(const CurveParams& c, bool tilt, double pitch) const {
  if (c.shape == "smoothstep") {
    const double x = std::clamp((pitch - c.center + 0.5 * c.width) / c.width, 0.0, 1.0);
    const double s = x * x * (3.0 - 2.0 * x);
    return std::pow(10.0, c.log10_fwd + (c.log10_hover - c.log10_fwd) * s);
  }
  if (c.shape == "pchip") {
    const int n = std::clamp(c.knots, 2, kMaxScheduleKnots);
    return std::pow(10.0, PchipEval(c.knot_pitch.data(), c.knot_log10_w.data(), n, pitch));
  }
  // Paper: cos(3 theta + 5 pi / 4) between -75 and -45 deg, i.e. a quarter
  // cosine from 1 (forward) to 0 (hover) for tilt, 1 - that for the elevons,
  // then bounded to [w_min, w_max].
  double w;  // tilt curve
  if (pitch >= p_.hover_end) {
    w = 0.0;
  } else if (pitch <= p_.fwd_start) {
    w = 1.0;
  } else {
    w = std::cos(0.5 * kPi * (pitch - p_.fwd_start) / (p_.hover_end - p_.fwd_start));
  }
  if (!tilt) {
    if (pitch >= p_.hover_end) {
      w = 1.0;
    } else if (pitch <= p_.fwd_start) {
      w = 0.0;
    } else {
      w = 1.0 - w;
    }
  }
  return std::clamp(w * p_.w_max, p_.w_min, p_.w_max);
}

double WeightSchedule::Lookup(const std::vector<double>& w, double pitch) const {
  const int n = static_cast<int>(pitch_.size());
  if (!(pitch > pitch_.front())) return w.front();  // also catches NaN
  if (pitch >= pitch_.back()) return w.back();
  const double s = (pitch - pitch_.front()) / (pitch_.back() - pitch_.front()) * (n - 1);
  const int i = std::min(n - 2, static_cast<int>(s));
  const double f = s - i;
  return w[i] + f * (w[i + 1] - w[i]);
}

double PchipEval(const double* x, const double* y, int n, double t) {
  if (!(t > x[0])) return y[0];
  if (t >= x[n - 1]) return y[n - 1];
  int k = 0;
  while (k < n - 2 && t >= x[k + 1]) ++k;
  // Secant slopes d and interval widths h around interval k; slopes m at its two ends.
  auto h = [&](int i) { return x[i + 1] - x[i]; };
  auto d = [&](int i) { return (y[i + 1] - y[i]) / h(i); };
  auto slope = [&](int i) -> double {
    if (n == 2) return d(0);
    if (i == 0 || i == n - 1) {
      // One-sided three-point estimate, limited so the curve stays monotone on the end interval.
      const int a = i == 0 ? 0 : n - 2, b = i == 0 ? 1 : n - 3;
      const double ha = h(a), hb = h(b), da = d(a), db = d(b);
      double m = ((2.0 * ha + hb) * da - ha * db) / (ha + hb);
      if (Sign(m) != Sign(da)) {
        m = 0.0;
      } else if (Sign(da) != Sign(db) && std::abs(m) > 3.0 * std::abs(da)) {
        m = 3.0 * da;
      }
      return m;
    }
    const double d0 = d(i - 1), d1 = d(i);
    if (d0 == 0.0 || d1 == 0.0 || Sign(d0) != Sign(d1)) return 0.0;  // local extremum or flat: no overshoot
    // Weighted harmonic mean of the neighbouring secants (Fritsch-Carlson / Butland weights).
    const double w1 = 2.0 * h(i) + h(i - 1), w2 = h(i) + 2.0 * h(i - 1);
    return (w1 + w2) / (w1 / d0 + w2 / d1);
  };
  const double hk = h(k), s = (t - x[k]) / hk;
  const double m0 = slope(k), m1 = slope(k + 1);
  const double s2 = s * s, s3 = s2 * s;
  const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
  return h00 * y[k] + h10 * hk * m0 + h01 * y[k + 1] + h11 * hk * m1;
}

}  // namespace tiltsitter
