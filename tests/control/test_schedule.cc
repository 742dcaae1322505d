// Weight schedule shapes and the lookup table the controller and firmware fly.
#include <gtest/gtest.h>

#include <cmath>

#include "tiltsitter/control/params.h"
#include "tiltsitter/control/schedule.h"
#include "tiltsitter/model/config_io.h"

namespace tiltsitter {
namespace {

// Round-off of a few operations on O(1) values.
constexpr double kTol = 1e-12;

TEST(Schedule, CosineIsThePapersCurve) {
  // Independent form of the paper: w_tilt = cos(3 theta + 5 pi / 4) between -75 and -45 deg.
  const WeightSchedule ws;
  for (double deg = -74.0; deg < -45.0; deg += 0.5) {
    const double th = deg * kDegToRad;
    const double paper = std::cos(3.0 * th + 1.25 * kPi);
    EXPECT_NEAR(ws.TiltShape(th), std::max(0.001, paper), kTol) << deg;
    EXPECT_NEAR(ws.ElevonShape(th), std::clamp(1.0 - paper, 0.001, 1.0), kTol) << deg;
  }
  EXPECT_EQ(ws.TiltShape(-90 * kDegToRad), 1.0);
  EXPECT_EQ(ws.TiltShape(0.0), 0.001);
  EXPECT_EQ(ws.ElevonShape(0.0), 1.0);
  EXPECT_EQ(ws.ElevonShape(-90 * kDegToRad), 0.001);
}

TEST(Schedule, TableLookupRule) {
  const WeightSchedule ws;
  const auto& p = ws.breakpoints();
  const auto& t = ws.tilt_table();
  ASSERT_EQ(p.size(), 61u);  // -120..30 deg every 2.5 deg
  for (size_t i = 0; i < p.size(); ++i) {
    // At a breakpoint the lookup's s is i up to round-off, so the table value up to round-off.
    EXPECT_NEAR(ws.TiltWeight(p[i]), t[i], kTol);
    EXPECT_EQ(t[i], ws.TiltShape(p[i]));
  }
  // Linear between breakpoints, end values outside, first value for NaN.
  for (size_t i = 0; i + 1 < p.size(); ++i) {
    const double mid = 0.5 * (p[i] + p[i + 1]);
    EXPECT_NEAR(ws.ElevonWeight(mid), 0.5 * (ws.elevon_table()[i] + ws.elevon_table()[i + 1]), kTol);
  }
  EXPECT_EQ(ws.TiltWeight(-3.0), t.front());
  EXPECT_EQ(ws.TiltWeight(3.0), t.back());
  EXPECT_EQ(ws.TiltWeight(std::nan("")), t.front());
}

TEST(Schedule, SmoothstepInLog10Space) {
  ScheduleParams sp;
  sp.tilt.shape = "smoothstep";
  sp.tilt.center = -60 * kDegToRad;
  sp.tilt.width = 20 * kDegToRad;
  sp.tilt.log10_fwd = 0.0;
  sp.tilt.log10_hover = -2.0;
  const WeightSchedule ws(sp);
  EXPECT_NEAR(ws.TiltShape(-60 * kDegToRad), 0.1, kTol);  // middle: log10 w = -1
  EXPECT_NEAR(ws.TiltShape(-70 * kDegToRad), 1.0, kTol);
  EXPECT_NEAR(ws.TiltShape(-50 * kDegToRad), 0.01, kTol);
  EXPECT_NEAR(ws.TiltShape(0.0), 0.01, kTol);
  // A quarter into the step: S(0.25) = 0.15625.
  EXPECT_NEAR(std::log10(ws.TiltShape(-65 * kDegToRad)), -2.0 * 0.15625, kTol);
  double prev = 1e9;
  for (double deg = -120; deg <= 30; deg += 0.25) {
    const double w = ws.TiltShape(deg * kDegToRad);
    EXPECT_LE(w, prev + kTol);
    prev = w;
  }
  // The elevon curve keeps its own (cosine) shape.
  EXPECT_EQ(ws.ElevonShape(0.0), 1.0);
}

TEST(Schedule, PchipThroughKnotsMonotoneNoOvershoot) {
  const double x[5] = {-1.5, -1.0, -0.8, -0.3, 0.2};
  const double y[5] = {0.0, -0.1, -2.5, -2.9, -3.0};  // decreasing, very uneven
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(PchipEval(x, y, 5, x[i]), y[i], kTol);
  double prev = 1e9;
  for (double t = -2.0; t <= 0.5; t += 1e-3) {
    const double v = PchipEval(x, y, 5, t);
    EXPECT_LE(v, prev + kTol) << t;   // monotone like the data
    EXPECT_GE(v, -3.0 - kTol);        // no overshoot beyond the data range
    EXPECT_LE(v, 0.0 + kTol);
    prev = v;
  }
  // Linear data give the straight line (all secants equal).
  const double yl[5] = {1.0, 2.0, 2.4, 3.4, 4.4};
  const double xl[5] = {0.0, 1.0, 1.4, 2.4, 3.4};
  for (double t = 0.0; t <= 3.4; t += 0.01) EXPECT_NEAR(PchipEval(xl, yl, 5, t), 1.0 + t, kTol);
  // Two knots: linear; outside: end values.
  EXPECT_NEAR(PchipEval(xl, yl, 2, 0.25), 1.25, kTol);
  EXPECT_EQ(PchipEval(x, y, 5, -9.0), 0.0);
  EXPECT_EQ(PchipEval(x, y, 5, 9.0), -3.0);
  // A local extremum in the data stays flat there (zero slope), so no overshoot.
  const double yb[3] = {0.0, 1.0, 0.0};
  for (double t = 0.0; t <= 2.0; t += 0.01) EXPECT_LE(PchipEval(xl, yb, 3, t), 1.0 + kTol);
}

TEST(Schedule, PchipShapeFromToml) {
  ControllerParams cp;
  LoadToml(
      "[controller.schedule.elevon]\nshape = \"pchip\"\nknots = 3\n"
      "pitch0_deg = -80.0\npitch1_deg = -60.0\npitch2_deg = -40.0\n"
      "log10_w0 = -3.0\nlog10_w1 = -1.0\nlog10_w2 = 0.0\n",
      "test.toml", cp);
  const WeightSchedule ws(cp.schedule);
  EXPECT_NEAR(ws.ElevonShape(-60 * kDegToRad), 0.1, kTol);
  EXPECT_NEAR(ws.ElevonShape(-90 * kDegToRad), 0.001, kTol);
  EXPECT_NEAR(ws.ElevonShape(0.0), 1.0, kTol);
  // TOML written back loads to the same parameters.
  ControllerParams back;
  LoadToml(ToToml(cp), "back.toml", back);
  EXPECT_EQ(back.schedule.elevon.shape, "pchip");
  EXPECT_EQ(back.schedule.elevon.knots, 3);
  EXPECT_EQ(back.schedule.elevon.knot_pitch, cp.schedule.elevon.knot_pitch);
  EXPECT_EQ(WeightSchedule(back.schedule).elevon_table(), ws.elevon_table());
}

TEST(Schedule, BadCurvesAreRejectedWithKeyAndRule) {
  ControllerParams cp;
  try {
    LoadToml("[controller.schedule.tilt]\nshape = \"pchip\"\nknots = 3\npitch0_deg = -10.0\npitch1_deg = -20.0\n"
             "pitch2_deg = 0.0\n",
             "bad.toml", cp);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.toml"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("strictly increasing"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadToml("[controller.schedule.tilt]\nshape = \"spline\"\n", "bad.toml", cp), ConfigError);
  EXPECT_THROW(LoadToml("[controller.schedule.tilt]\nknots = 9\n", "bad.toml", cp), ConfigError);
  EXPECT_THROW(LoadToml("[controller.schedule.elevon]\nlog10_fwd = 7.0\n", "bad.toml", cp), ConfigError);
  EXPECT_THROW(LoadToml("[controller.schedule.elevon]\nwidth_deg = 0.0\n", "bad.toml", cp), ConfigError);
}

}  // namespace
}  // namespace tiltsitter
