// The scenarios added for `tiltsitter reproduce` (pivot_gusts, e_takeoff,
// e_takeoff_crosswind, transitions, roll_zigzag, climb_descent_back / _span) and
// the summary metrics they need (transition windows, forward-flight roll
// tracking, upright start).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "tiltsitter/sim/flight.h"

namespace tiltsitter {
namespace {

FlightResult FlyExtra(const std::string& scenario, const std::string& variant, const std::string& wind,
                      std::uint64_t seed, bool plant_effectiveness = true) {
  SimConfig c;
  c.controller.variant = variant;
  c.wind = WindPreset(wind);
  FlightOptions opt;
  opt.log_rate = 0;  // summaries only
  opt.plant_effectiveness = plant_effectiveness;
  return RunFlight(c, MakeScenario(scenario), seed, opt);
}

TEST(ScenariosExtra, ListedAndBuildable) {
  for (const char* n : {"pivot_gusts", "e_takeoff", "e_takeoff_crosswind", "transitions", "roll_zigzag",
                        "climb_descent_back", "climb_descent_span"}) {
    bool listed = false;
    for (const auto& [name, desc] : ScenarioList()) listed = listed || name == n;
    EXPECT_TRUE(listed) << n;
    EXPECT_NO_THROW(MakeScenario(n)) << n;
  }
  EXPECT_TRUE(MakeScenario("e_takeoff").upright_on_ground);
  EXPECT_FALSE(MakeScenario("e_takeoff").on_ground);
  EXPECT_FALSE(MakeScenario("mission").upright_on_ground);
}

// In calm air an upright E-tailsitter has nothing to tip it: it spools up, lifts
// off after arm + spool time (1 s with the defaults) and completes the hover.
TEST(ScenariosExtra, UprightTakeoffInCalmLiftsOff) {
  const FlightResult r = FlyExtra("e_takeoff", "e", "calm", 1);
  EXPECT_TRUE(r.summary.success) << r.summary.failure;
  EXPECT_FALSE(r.summary.tipped_over);
  const double hold = FlightOptions{}.arm_time + ControllerParams{}.pivot.spool_time;
  EXPECT_GE(r.summary.liftoff_time, hold - 0.05);  // cannot lift before the thrust reaches the weight
  EXPECT_LT(r.summary.liftoff_time, hold + 0.5);
}

// Standing on a ~1 cm base with the belly into a 6.7 m/s wind, the wind's moment
// on the wing (about 0.37 N m at the mean speed) dwarfs the weight's restoring
// moment (about 0.02 N m): the aircraft must tip over before the motors spool up.
TEST(ScenariosExtra, UprightStartTipsOverBroadsideToTheWind) {
  const FlightResult r = FlyExtra("e_takeoff", "e", "paper_outdoor", 1);
  EXPECT_FALSE(r.summary.success);
  EXPECT_TRUE(r.summary.tipped_over);
  EXPECT_LT(r.summary.liftoff_time, 0.0);
}

// A TRE hover -> forward -> hover flight completes one transition each way, in
// order, with the statistics inside their bounds.
TEST(ScenariosExtra, TransitionWindows) {
  const FlightResult r = FlyExtra("transitions", "tre", "calm", 1);
  ASSERT_TRUE(r.summary.success) << r.summary.failure;
  // Completed windows: exactly one each way, hover -> forward first; attempts
  // (pitch excursions into the band and back) may come in between.
  std::vector<TransitionStats> done;
  for (const auto& t : r.summary.transitions) {
    EXPECT_LT(t.t_start, t.t_end);
    if (t.completed) done.push_back(t);
  }
  ASSERT_EQ(done.size(), 2u);
  const TransitionStats& h2f = done[0];
  const TransitionStats& f2h = done[1];
  EXPECT_TRUE(h2f.to_forward);
  EXPECT_FALSE(f2h.to_forward);
  for (const TransitionStats* t : {&h2f, &f2h}) {
    EXPECT_GT(t->plant_tilt_eff, 0);
    EXPECT_GT(t->plant_elevon_eff, 0);
    EXPECT_NEAR(t->tilt_share + t->elevon_share, 1.0, 1e-9);
    EXPECT_GE(t->saturation_tilt, 0);
    EXPECT_LE(t->saturation_elevon, 1);
  }
  EXPECT_LT(h2f.t_end, f2h.t_start);
  // Independent rigid-body estimate of the plant's tilt column: the rotor-arm
  // term 2 l T / Iyy at hover thrust T = m g / 2; accelerating into forward
  // flight needs at least that thrust, and the wash on the wing changes it by
  // far less than half, hence the loose lower bound.
  const SimConfig c;
  const double hover_pair = 2 * c.airframe.rotor.arm_z * 0.5 * c.airframe.mass.mass * kGravity / c.airframe.mass.iyy;
  EXPECT_GT(h2f.plant_tilt_eff, 0.5 * hover_pair);
}

// Without FlightOptions::plant_effectiveness the windows, saturation, airspeed and the
// model's effectiveness are the same; only the plant columns and shares are absent.
// The option only reads the state: the flight itself is bitwise the same.
TEST(ScenariosExtra, PlantEffectivenessIsOptionalAndPassive) {
  const FlightResult on = FlyExtra("transitions", "tre", "north_4", 2, true);
  const FlightResult off = FlyExtra("transitions", "tre", "north_4", 2, false);
  ASSERT_FALSE(on.summary.transitions.empty());
  ASSERT_EQ(on.summary.transitions.size(), off.summary.transitions.size());
  EXPECT_EQ(on.summary.duration, off.summary.duration);
  EXPECT_EQ(on.summary.pos_error_rms, off.summary.pos_error_rms);
  for (size_t i = 0; i < on.summary.transitions.size(); ++i) {
    const TransitionStats &a = on.summary.transitions[i], &b = off.summary.transitions[i];
    EXPECT_TRUE(a.plant_effectiveness);
    EXPECT_FALSE(b.plant_effectiveness);
    EXPECT_GT(a.plant_tilt_eff, 0);
    EXPECT_EQ(b.plant_tilt_eff, 0.0);
    EXPECT_EQ(b.plant_elevon_eff, 0.0);
    EXPECT_EQ(b.tilt_share + b.elevon_share, 0.0);
    EXPECT_EQ(a.t_start, b.t_start);
    EXPECT_EQ(a.t_end, b.t_end);
    EXPECT_EQ(a.model_tilt_eff, b.model_tilt_eff);
    EXPECT_EQ(a.model_elevon_eff, b.model_elevon_eff);
    EXPECT_EQ(a.saturation_tilt, b.saturation_tilt);
    EXPECT_EQ(a.airspeed_mean, b.airspeed_mean);
  }
}

// The E variant never moves the tilt: its tilt share is zero.
TEST(ScenariosExtra, ElevonOnlyCarriesNoTiltShare) {
  const FlightResult r = FlyExtra("transitions", "e", "calm", 1);
  ASSERT_FALSE(r.summary.transitions.empty());
  EXPECT_TRUE(r.summary.transitions[0].to_forward);
  EXPECT_EQ(r.summary.transitions[0].tilt_share, 0.0);
  EXPECT_NEAR(r.summary.transitions[0].elevon_share, 1.0, 1e-12);
}

TEST(ScenariosExtra, ForwardFlightRollMetrics) {
  const FlightResult tre = FlyExtra("roll_zigzag", "tre", "calm", 1);
  const FlightResult tr = FlyExtra("roll_zigzag", "tr", "calm", 1);
  for (const FlightResult* r : {&tre, &tr}) {
    EXPECT_GT(r->summary.forward_samples, 1000);
    EXPECT_GT(r->summary.roll_error_mean, 0);
    EXPECT_GE(r->summary.roll_error_max, r->summary.roll_error_mean);
  }
  EXPECT_EQ(tr.summary.forward_saturation_elevon, 0.0);  // TR has no elevons to saturate
}

TEST(ScenariosExtra, SameSeedSameSummary) {
  const FlightResult a = FlyExtra("transitions", "tre", "north_4", 3);
  const FlightResult b = FlyExtra("transitions", "tre", "north_4", 3);
  ASSERT_EQ(a.summary.transitions.size(), b.summary.transitions.size());
  for (size_t i = 0; i < a.summary.transitions.size(); ++i) {
    EXPECT_EQ(a.summary.transitions[i].plant_tilt_eff, b.summary.transitions[i].plant_tilt_eff);
    EXPECT_EQ(a.summary.transitions[i].tilt_share, b.summary.transitions[i].tilt_share);
  }
  EXPECT_EQ(a.summary.roll_error_mean, b.summary.roll_error_mean);
}

// Mean elevon deflection (positive trailing edge up) over the climb leg, in flight.
double MeanClimbElevon(const FlightResult& r) {
  const FlightLog& L = r.log;
  const int leg = L.column("leg"), phase = L.column("phase");
  const int el = L.column("act_elevon_L"), er = L.column("act_elevon_R");
  double sum = 0;
  int n = 0;
  for (size_t i = 0; i < L.rows(); ++i) {
    if (L.columns[leg][i] != 1 || L.columns[phase][i] != static_cast<double>(Phase::kFlight)) continue;
    sum += 0.5 * (L.columns[el][i] + L.columns[er][i]);
    ++n;
  }
  EXPECT_GT(n, 100);
  return n ? sum / n : 0.0;
}

// The wing has no camber, so the wind's pitching moment on the upright wing changes sign
// with the face it meets: the elevon-only aircraft trims against it with up-elevon when the
// belly faces the north_4 wind and with as much down-elevon when the back does; along the
// span the wing meets the wind edge-on and needs almost none.
TEST(ScenariosExtra, ClimbDescentHeadingsMirrorTheElevonTrim) {
  SimConfig c;
  c.controller.variant = "e";
  c.wind = WindPreset("north_4");
  FlightOptions opt;
  opt.log_rate = 50;
  const double belly = MeanClimbElevon(RunFlight(c, MakeScenario("climb_descent"), 1, opt));
  const double back = MeanClimbElevon(RunFlight(c, MakeScenario("climb_descent_back"), 1, opt));
  const double span = MeanClimbElevon(RunFlight(c, MakeScenario("climb_descent_span"), 1, opt));
  EXPECT_GT(belly, 10.0 * kDegToRad);
  EXPECT_LT(back, -10.0 * kDegToRad);
  EXPECT_NEAR(belly + back, 0.0, 0.15 * belly);
  EXPECT_LT(std::abs(span), 0.2 * belly);
  EXPECT_DOUBLE_EQ(MakeScenario("climb_descent_back").start_yaw, kPi);
  EXPECT_DOUBLE_EQ(MakeScenario("climb_descent_span").start_yaw, 0.5 * kPi);
}


// A transition that reaches the other side just before the flight fails is the
// tumble into the failure, not a completed transition: a TRE sent to a waypoint
// 5 m underground from a few metres up pitches over past -70 deg and hits the
// ground. Every window that ends less than kTransitionHoldTime before the
// failure is an attempt; the scan covers the case (the pitch reached forward
// flight, then the crash) and, from higher up, a crossing that held longer.
TEST(ScenariosExtra, ATransitionThatEndsInACrashIsAnAttempt) {
  int tumbles = 0, held = 0;
  for (double alt : {5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 12.0}) {
    Scenario s = MakeScenario("transitions");
    s.start_W.z() = -alt;
    for (auto& l : s.plan.legs) l.target_W.z() = -alt;
    s.plan.legs[1].target_W.z() = 5.0;  // the forward leg's waypoint is underground
    FlightOptions opt;
    opt.log_rate = 0;
    const FlightResult r = RunFlight(SimConfig{}, s, 1, opt);
    ASSERT_FALSE(r.summary.failure.empty()) << alt;
    const auto& w = r.summary.transitions;
    for (size_t i = 0; i < w.size(); ++i) {
      const bool late = w[i].t_end > r.summary.duration - kTransitionHoldTime;
      if (late) {
        EXPECT_FALSE(w[i].completed) << alt << " m: window " << i << " ends " << w[i].t_end;
      }
      // Reached forward flight: the next window starts from the forward side.
      const bool reached = w[i].to_forward && i + 1 < w.size() && !w[i + 1].to_forward;
      if (reached && late) ++tumbles;
      if (reached && !late) {
        EXPECT_TRUE(w[i].completed) << alt;
        ++held;
      }
    }
  }
  EXPECT_GT(tumbles, 0) << "no flight reached forward flight within 1 s of its crash";
  EXPECT_GT(held, 0);
}
}  // namespace
}  // namespace tiltsitter
