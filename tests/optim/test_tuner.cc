// Tests of the tuner: sweep validation, parameter spaces, the objective's
// normalisation and penalties, the thread pool and resuming from a recorded
// history (thread-count independence: the determinism suite, tests/determinism).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <thread>



#include "../fork_test_util.h"
#include "tiltsitter/model/config_io.h"
#include "tiltsitter/optim/objective.h"
#include "tiltsitter/optim/space.h"
#include "tiltsitter/optim/thread_pool.h"
#include "tiltsitter/optim/tuner.h"
#include "tuner_test_util.h"

using namespace tiltsitter;
using namespace tiltsitter::optim;
using tiltsitter::optim::testing::ExpectSameRecords;
using tiltsitter::optim::testing::RunSweep;
using tiltsitter::optim::testing::SmallSweep;

namespace {

// Expects LoadSweep to fail with a message containing every string of `parts`.
void ExpectSweepError(const std::string& text, std::initializer_list<std::string> parts) {
  try {
    LoadSweep(text, "bad.toml");
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "missing '" << p << "' in: " << msg;
  }
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t i = s.find(from);
  EXPECT_NE(i, std::string::npos) << from;
  if (i != std::string::npos) s.replace(i, from.size(), to);
  return s;
}

}  // namespace

TEST(Sweep, LoadsTheSmallSweep) {
  const SweepSpec s = LoadSweep(SmallSweep(), "small.toml");
  ASSERT_EQ(s.space.size(), 2);
  // In the order of the parameter names (q, theta).
  EXPECT_EQ(s.space.params()[0].path, "controller.pivot.gain_q");
  EXPECT_EQ(s.space.params()[1].path, "controller.pivot.gain_theta");
  // Initial point: the base (default) values.
  EXPECT_EQ(s.space.params()[0].initial, PivotParams{}.gain_q);
  EXPECT_EQ(s.space.params()[1].initial, PivotParams{}.gain_theta);
  EXPECT_EQ(s.tuning_seeds, (std::vector<std::uint64_t>{1, 2}));
  ASSERT_EQ(s.scenarios.size(), 1u);
  EXPECT_EQ(s.scenarios[0].metrics.size(), 3u);
}

TEST(Sweep, BadFilesNameKeyValueAndRule) {
  ExpectSweepError(Replace(SmallSweep(), "controller.pivot.gain_theta", "controller.pivot.gain_thetaa"),
                   {"bad.toml:", "params.theta.path", "controller.pivot.gain_thetaa", "not a real-valued config path"});
  // A gain of the other form of the pivot law than the base's has no effect on any flight.
  ExpectSweepError(Replace(SmallSweep(), "controller.pivot.gain_theta", "controller.pivot.k1"),
                   {"bad.toml:", "params.theta.path", "controller.pivot.k1",
                    "has no effect with controller.pivot.gains = \"firmware\"", "set gains = \"paper\""});
  ExpectSweepError(Replace(SmallSweep(), "lower = 0.05", "lower = 5.0"),
                   {"params.q.lower", "5", "must be < upper"});
  ExpectSweepError(SmallSweep("LN_FOO"), {"sweep.algorithm", "LN_FOO", "unknown", "LN_BOBYQA"});
  ExpectSweepError(Replace(SmallSweep(), "tuning_seeds = [1, 2]", "tuning_seeds = []"),
                   {"sweep.tuning_seeds", "non-empty"});
  ExpectSweepError(Replace(SmallSweep(), "heldout_seeds = [7]", "heldout_seeds = [2]"),
                   {"sweep.heldout_seeds", "2", "must not be tuning seeds"});
  ExpectSweepError(Replace(SmallSweep(), "overshoot_deg", "overshot"), {"scenarios.pivot_takeoff.metrics.overshot", "unknown metric"});
  ExpectSweepError(Replace(SmallSweep(), "[scenarios.pivot_takeoff]", "[scenarios.pivot]"), {"scenarios.pivot", "unknown scenario"});
  ExpectSweepError(Replace(SmallSweep(), "scale = \"log\"", "scale = \"log2\""), {"params.theta.scale", "log2"});
  ExpectSweepError(Replace(SmallSweep(), "lower = 0.3", "lower = -0.3"), {"params.theta.lower", "-0.3", "> 0 for scale = \"log\""});
  ExpectSweepError(Replace(SmallSweep(), "maxeval = 5", "maxeval = 0"), {"sweep.maxeval", "0", "integer in [1"});
  ExpectSweepError(SmallSweep() + "bogus = 1\n", {"bogus", "unknown key"});
  // Control characters in a string or a quoted key (a fuzz finding: a newline in a path split
  // the error into a line that names no file) are refused or escaped: one error, one line.
  try {
    LoadSweep(Replace(SmallSweep(), "path = \"controller.pivot.gain_q\"", "path = \"controller.pi\\nvot.gain_q\""),
              "nl.toml");
    FAIL() << "a path with a newline loaded";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("path = \"controller.pi\\nvot.gain_q\": must not contain control characters"), std::string::npos)
        << msg;
    std::istringstream lines(msg);
    for (std::string line; std::getline(lines, line);) EXPECT_EQ(line.rfind("nl.toml:", 0), 0u) << line;
  }
  ExpectSweepError(SmallSweep() + "[params.\"a\\tb\"]\npath = \"aero.cd0\"\nlower = 0.01\nupper = 0.03\nbogus = 1\n",
                   {"bad.toml:", "params.a\\tb.bogus: unknown key"});
  // toml++'s own description quotes the input, a newline included (fuzz finding): escaped.
  try {
    LoadSweep(Replace(SmallSweep(), "maxeval = 5\n", "maxeval = 5\nx = t\n\n"), "nl3.toml");
    FAIL() << "a bare t loaded";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    EXPECT_EQ(msg.rfind("nl3.toml:", 0), 0u) << msg;
  }
  // A failed flight's cost P (2 - progress / 2) must stay finite: P is bounded.
  ExpectSweepError(Replace(SmallSweep(), "maxeval = 5\n", "maxeval = 5\nfailure_penalty = 1e308\n"),
                   {"sweep.failure_penalty", "1e+308", "must be in (1, 1e6]"});
  ExpectSweepError(Replace(SmallSweep(), "maxeval = 5\n", "maxeval = 5\nfailure_penalty = 1\n"),
                   {"sweep.failure_penalty", "must be in (1, 1e6]"});
  EXPECT_NO_THROW(LoadSweep(Replace(SmallSweep(), "maxeval = 5\n", "maxeval = 5\nfailure_penalty = 1e6\n"), "ok.toml"));
  // Constraints need an algorithm that takes them.
  ExpectSweepError(SmallSweep() + "[constraints.sat]\nmetric = \"saturation_any\"\nmax = 0.02\n",
                   {"constraints", "LN_BOBYQA", "takes no constraints"});
  // Base value outside the bounds without an explicit initial point.
  ExpectSweepError(Replace(SmallSweep(), "lower = 0.05\nupper = 0.5", "lower = 0.2\nupper = 0.5"),
                   {"params.q", "base value", "outside the bounds"});
  // A bound that is not a valid value of the field (gain_q must be in [0, 10]).
  ExpectSweepError(Replace(SmallSweep(), "path = \"controller.pivot.gain_q\"\nlower = 0.05",
                           "path = \"controller.pivot.gain_q\"\ninitial = 0.1\nlower = -4.0"),
                   {"params.q.lower", "-4", "invalid value of controller.pivot.gain_q"});
  // Every problem is reported at once.
  try {
    LoadSweep(Replace(SmallSweep("LN_FOO"), "lower = 0.05", "lower = 5.0"), "bad.toml");
    FAIL();
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("LN_FOO"), std::string::npos);
    EXPECT_NE(msg.find("params.q.lower"), std::string::npos);
  }
}

// A weight-curve key the base's shape does not read changes no flight: an error naming the shape.
TEST(Sweep, CurveKeysOfAnotherShapeAreRefused) {
  // The defaults use the cosine curves.
  ExpectSweepError(Replace(SmallSweep(), "controller.pivot.gain_theta", "controller.schedule.tilt.center_deg"),
                   {"bad.toml:", "params.theta.path", "controller.schedule.tilt.center_deg",
                    "has no effect with controller.schedule.tilt.shape = \"cosine\"", "set shape = \"smoothstep\""});
  ExpectSweepError(Replace(SmallSweep(), "controller.pivot.gain_theta", "controller.schedule.elevon.log10_w1"),
                   {"params.theta.path", "controller.schedule.elevon.shape = \"cosine\"", "set shape = \"pchip\""});
  // With a base file: pchip tilt (3 knots), smoothstep elevon.
  const auto dir = std::filesystem::temp_directory_path() / "tiltsitter_curve_keys_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "base.toml") << "[controller.schedule.tilt]\nshape = \"pchip\"\nknots = 3\n"
                                      "[controller.schedule.elevon]\nshape = \"smoothstep\"\n";
  const std::string origin = (dir / "sweep.toml").string();
  auto load = [&](const std::string& path, const std::string& lower, const std::string& upper) -> std::string {
    std::string text = Replace(SmallSweep(), "maxeval = 5\n", "maxeval = 5\nbase = \"base.toml\"\n");
    text = Replace(text, "path = \"controller.pivot.gain_theta\"\nlower = 0.3\nupper = 3.0\nscale = \"log\"",
                   "path = \"" + path + "\"\nlower = " + lower + "\nupper = " + upper);
    try {
      LoadSweep(text, origin);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(load("controller.schedule.tilt.log10_w2", "-3.5", "0.5"), "");       // knot 2 of 3: used
  EXPECT_EQ(load("controller.schedule.tilt.pitch1_deg", "-70.0", "-52.0"), "");   // used
  EXPECT_EQ(load("controller.schedule.elevon.center_deg", "-80.0", "-40.0"), "");  // smoothstep key
  std::string e = load("controller.schedule.tilt.log10_w3", "-3.5", "0.5");
  EXPECT_NE(e.find("has no effect: knot 3 is beyond controller.schedule.tilt.knots = 3"), std::string::npos) << e;
  e = load("controller.schedule.tilt.width_deg", "10.0", "50.0");
  EXPECT_NE(e.find("controller.schedule.tilt.shape = \"pchip\""), std::string::npos) << e;
  // The cosine keys with neither curve a cosine.
  e = load("controller.schedule.hover_end_deg", "-50.0", "-40.0");
  EXPECT_NE(e.find("neither controller.schedule.tilt.shape (\"pchip\") nor controller.schedule.elevon.shape "
                   "(\"smoothstep\") is \"cosine\""),
            std::string::npos)
      << e;
  // With the defaults (cosine) the same key is a real parameter.
  EXPECT_NO_THROW(LoadSweep(Replace(SmallSweep(),
                                    "path = \"controller.pivot.gain_theta\"\nlower = 0.3\nupper = 3.0\nscale = \"log\"",
                                    "path = \"controller.schedule.hover_end_deg\"\nlower = -50.0\nupper = -40.0"),
                            "ok.toml"));
  std::filesystem::remove_all(dir);
}

// A degree-valued default is the decimal the parameter file shows (30, not
// 29.999999999999996): bounds that start at it are accepted, and the base point read back
// through the scale is the stored value exactly (start 0 flies the base bitwise).
TEST(Sweep, DegreeDefaultsAreTheirDecimalsAsBounds) {
  const auto dir = std::filesystem::temp_directory_path() / "tiltsitter_degree_bounds_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "base.toml") << "[controller.schedule.tilt]\nshape = \"smoothstep\"\n";
  std::string text = Replace(SmallSweep(), "maxeval = 5\n", "maxeval = 5\nbase = \"base.toml\"\n");
  text = Replace(text, "path = \"controller.pivot.gain_theta\"\nlower = 0.3\nupper = 3.0\nscale = \"log\"",
                 "path = \"controller.schedule.tilt.width_deg\"\nlower = 30.0\nupper = 60.0");
  SweepSpec spec;
  ASSERT_NO_THROW(spec = LoadSweep(text, (dir / "sweep.toml").string()));
  const std::vector<double> base = spec.space.Base();
  ASSERT_EQ(base.size(), spec.space.params().size());
  bool found = false;
  for (size_t i = 0; i < base.size(); ++i) {
    if (spec.space.params()[i].path != "controller.schedule.tilt.width_deg") continue;
    found = true;
    EXPECT_EQ(base[i], 30.0);
    EXPECT_EQ(base[i] * kDegToRad, SimConfig{}.controller.schedule.tilt.width);
  }
  EXPECT_TRUE(found);
  std::filesystem::remove_all(dir);
}

// Bounds are valid values of their own field; a rule across two tuned fields (fwd_start_deg
// < hover_end_deg) is judged per evaluation, not against the other field's base value (the
// overlapping boxes below were refused). Against a field that is not tuned it still holds.
TEST(Sweep, BoundsAreNotJudgedAgainstAnotherTunedFieldsBase) {
  std::string both = Replace(SmallSweep(), "path = \"controller.pivot.gain_theta\"\nlower = 0.3\nupper = 3.0\nscale = \"log\"",
                             "path = \"controller.schedule.hover_end_deg\"\nlower = -80.0\nupper = -30.0\n"
                             "[params.fwd]\npath = \"controller.schedule.fwd_start_deg\"\nlower = -89.0\nupper = -40.0");
  EXPECT_NO_THROW(LoadSweep(both, "both.toml"));
  // A rule outside a section (rate_cutoff < rate / 2, both tuned) and one written as a key
  // pattern (the pchip knot pitches, strictly increasing) are judged per evaluation too.
  std::string nyquist = Replace(SmallSweep(), "path = \"controller.pivot.gain_theta\"\nlower = 0.3\nupper = 3.0\nscale = \"log\"",
                                "path = \"controller.pivot.rate_cutoff\"\nlower = 1.0\nupper = 300.0\n"
                                "[params.rate]\npath = \"controller.indi.rate\"\nlower = 200.0\nupper = 1000.0");
  EXPECT_NO_THROW(LoadSweep(nyquist, "nyquist.toml"));
  const auto dir = std::filesystem::temp_directory_path() / "tiltsitter_knot_bounds_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "base.toml") << "[controller.schedule.tilt]\nshape = \"pchip\"\n";
  std::string knots = Replace(SmallSweep(), "maxeval = 5\n", "maxeval = 5\nbase = \"base.toml\"\n");
  knots = Replace(knots, "path = \"controller.pivot.gain_theta\"\nlower = 0.3\nupper = 3.0\nscale = \"log\"",
                  "path = \"controller.schedule.tilt.pitch1_deg\"\nlower = -70.0\nupper = -48.0\n"
                  "[params.k2]\npath = \"controller.schedule.tilt.pitch2_deg\"\nlower = -55.0\nupper = -46.0");
  EXPECT_NO_THROW(LoadSweep(knots, (dir / "sweep.toml").string()));
  std::filesystem::remove_all(dir);
  // fwd_start alone: its upper bound -40 is above the (fixed) hover_end -45.
  ExpectSweepError(Replace(SmallSweep(), "path = \"controller.pivot.gain_theta\"\nlower = 0.3\nupper = 3.0\nscale = \"log\"",
                           "path = \"controller.schedule.fwd_start_deg\"\nlower = -89.0\nupper = -40.0"),
                   {"params.theta.upper = -40: invalid value of controller.schedule.fwd_start_deg",
                    "fwd_start_deg < hover_end_deg"});
}

// Sweep files pass the parameter files' guards against toml++ 3.3's defects (an assertion on
// an array element that does not start like a value, undefined behaviour on non-ASCII where
// whitespace may stand), adapted to a document with arrays and free strings; the error names
// file:line:column.
TEST(Sweep, TomlParserDefectsAreRefusedBeforeParsing) {
  const std::string ok = SmallSweep();
  ExpectSweepError(Replace(ok, "tuning_seeds = [", "tuning_seeds = [}, "),
                   {"bad.toml:", "TOML syntax error: expected a value in the array"});
  ExpectSweepError(Replace(ok, "tuning_seeds = [", "tuning_seeds = [,"), {"expected a value in the array"});
  ExpectSweepError(Replace(ok, "[sweep]\n", "[sweep]\nx = 1 \xC3\xA9\n"),
                   {"bad.toml:2:7: TOML syntax error: non-ASCII character outside a comment or a string"});
  ExpectSweepError(Replace(ok, "[sweep]\n", "[[[1]]]\n[sweep]\n"), {"bad.toml:1:3", "expected a key in the table header"});
  ExpectSweepError(Replace(ok, "[sweep]\n", "[sweep]\nx = 1979-05-27\n"), {"'-' after a digit makes a date"});
  // A quote glued to a malformed value ("+++\"x") opens no string for the parser, which scans on
  // through it and reached undefined behaviour on a non-ASCII character (fuzz_sweep finding).
  ExpectSweepError(Replace(ok, "[sweep]\n", "[sweep]\nx = +++c)+++\"DG\xC3\xBC=t\n"),
                   {"bad.toml:2:", "non-ASCII character outside a comment or a string"});
  ExpectSweepError(Replace(ok, "[sweep]\n", "[sweep]\nx = 1.\"\xC3\xBC\"\n"), {"bad.toml:2:", "non-ASCII"});
  // A quoted key part after a dot is a string: it loads.
  EXPECT_NO_THROW(LoadSweep(Replace(ok, "[params.theta]", "[params.\"theta\"]"), "ok.toml"));
  // Comments and strings may hold any text; arrays over several lines with comments load.
  EXPECT_NO_THROW(LoadSweep(Replace(ok, "[sweep]\n", "# r\xC3\xA9glage \xE2\x80\x94 notes\n[sweep]\n"), "ok.toml"));
  EXPECT_NO_THROW(LoadSweep(Replace(ok, "tuning_seeds = [", "tuning_seeds = [ # seeds\n  "), "ok.toml"));
}

TEST(Space, UnitMapsLinAndLogScales) {
  ParameterSpace sp({{"a", "x", 1.0, 100.0, Scale::kLog, 10.0}, {"b", "y", -2.0, 6.0, Scale::kLinear, 0.0}});
  const auto x = sp.FromUnit({0.5, 0.25});
  // Log scale: the middle of the cube is the geometric mean of the bounds.
  EXPECT_NEAR(x[0], 10.0, 1e-12);
  EXPECT_DOUBLE_EQ(x[1], 0.0);
  const auto u = sp.ToUnit(x);
  EXPECT_NEAR(u[0], 0.5, 1e-15);
  EXPECT_NEAR(u[1], 0.25, 1e-15);
  // The ends map exactly onto the bounds.
  EXPECT_EQ(sp.FromUnit({0.0, 1.0}), (std::vector<double>{1.0, 6.0}));
  EXPECT_EQ(sp.FromUnit({1.0, 0.0}), (std::vector<double>{100.0, -2.0}));
  // The initial point comes back exactly.
  ParameterSpace sp3({{"c", "z", 1.0, 9.0, Scale::kLog, 3.0}, {"d", "w", 0.1, 0.7, Scale::kLog, 0.3}});
  EXPECT_EQ(sp3.FromUnit(sp3.ToUnit({3.0, 0.3})), (std::vector<double>{3.0, 0.3}));
}

TEST(Space, OverridesMatchTheTomlLoader) {
  // Independent path: the same values through the TOML loader (degrees converted by it).
  SimConfig viaToml;
  LoadToml("[controller.pivot]\nk1 = 4.5\n[controller.schedule]\nhover_end_deg = -40.0\n", "t", viaToml);
  const SimConfig viaSet = ApplyOverrides(SimConfig{}, {{"controller.pivot.k1", 4.5},
                                                        {"controller.schedule.hover_end_deg", -40.0}}, "t");
  EXPECT_EQ(viaSet.controller.pivot.k1, viaToml.controller.pivot.k1);
  EXPECT_EQ(viaSet.controller.schedule.hover_end, viaToml.controller.schedule.hover_end);
  EXPECT_THROW(ApplyOverrides(SimConfig{}, {{"controller.pivot.nope", 1.0}}, "t"), ConfigError);
  EXPECT_THROW(ApplyOverrides(SimConfig{}, {{"controller.pivot.k1", -1.0}}, "t"), ConfigError);
}

TEST(ThreadPool, RunsEveryIndexOnceAndRethrows) {
  for (int threads : {1, 2, 4}) {
    ThreadPool pool(threads);
    std::vector<std::atomic<int>> hits(1000);
    pool.ParallelFor(hits.size(), [&](std::size_t i) { hits[i]++; });
    for (auto& h : hits) EXPECT_EQ(h.load(), 1);
    EXPECT_THROW(pool.ParallelFor(10, [](std::size_t i) { if (i == 3) throw std::runtime_error("x"); }),
                 std::runtime_error);
    // Still usable after an exception.
    std::atomic<int> n{0};
    pool.ParallelFor(7, [&](std::size_t) { n++; });
    EXPECT_EQ(n.load(), 7);
  }
}

TEST(ThreadPool, AChildOfForkGetsAnErrorInsteadOfWaitingForWorkersItDoesNotHave) {
  ThreadPool pool(2);
  std::atomic<int> n{0};
  pool.ParallelFor(4, [&](std::size_t) { n++; });
  EXPECT_EQ(tiltsitter::testing::InForkedChild([&] {
              try {
                pool.ParallelFor(4, [](std::size_t) {});
              } catch (const std::runtime_error& e) {
                return std::string(e.what()).find("after fork()") != std::string::npos ? 10 : 11;
              }
              return 20;
            }),
            10);
  auto* heap = new ThreadPool(2);
  heap->ParallelFor(4, [](std::size_t) {});  // its worker then waits on the pool's condition variable
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(tiltsitter::testing::InForkedChild([&] {
              delete heap;
              return 0;
            }),
            0);
  delete heap;
  pool.ParallelFor(4, [&](std::size_t) { n++; });
  EXPECT_EQ(n.load(), 8);
}

TEST(Objective, BaselineCostsOneAndFailuresAreFiniteAndGraded) {
  ScenarioSpec sc;
  sc.name = "hover";
  sc.metrics = {{MetricIndex("pos_error_rms"), 2.0}, {MetricIndex("saturation_any"), 1.0}};
  const double P = 10.0;
  Objective obj(SimConfig{}, {sc}, {}, P);
  Metrics ok{};
  ok[0] = 1;
  ok[1] = 1;
  ok[MetricIndex("pos_error_rms")] = 0.2;
  ok[MetricIndex("saturation_any")] = 0.0;  // zero baseline: the floor keeps the ratio finite
  Metrics failed_early = FailedMetrics(), failed_late = FailedMetrics();
  failed_early[1] = 0.1;
  failed_late[1] = 0.9;
  // Baseline: one success, one failure (the failure is left out of the baseline means).
  obj.SetBaseline({ok, failed_late}, 2);
  EXPECT_EQ(obj.Reduce({ok, failed_late}, 2).cost, 1.0);
  // Halving the error: (0.1 + 0.01) / (0.2 + 0.01) on a weight of 2 of 3.
  Metrics better = ok;
  better[MetricIndex("pos_error_rms")] = 0.1;
  // A failure costs P (2 - progress / 2).
  const double raw_base = (1.0 + P * (2 - 0.5 * 0.9)) / 2;
  const double raw_better = ((2.0 * 0.11 / 0.21 + 1.0) / 3.0 + P * (2 - 0.5 * 0.9)) / 2;
  EXPECT_NEAR(obj.Reduce({better, failed_late}, 2).cost, raw_better / raw_base, 1e-14);
  // Failures: finite, above any success, earlier failures cost more.
  const double c_early = obj.Reduce({failed_early, failed_early}, 2).cost;
  const double c_late = obj.Reduce({failed_late, failed_late}, 2).cost;
  EXPECT_TRUE(std::isfinite(c_early));
  EXPECT_GT(c_early, c_late);
  Metrics awful = ok;
  awful[MetricIndex("pos_error_rms")] = 1e300;
  EXPECT_LE(obj.Reduce({awful, awful}, 2).cost, c_late);
  // Every baseline flight failing: no normalisation possible, a clear error.
  Objective obj2(SimConfig{}, {sc}, {}, P);
  EXPECT_THROW(obj2.SetBaseline({failed_late, failed_late}, 2), ConfigError);
}

// A flight that fails by running to its time limit (progress 1) used to cost exactly P, the same
// as a success capped at P; every failure must cost more than any success, later ones less.
TEST(Objective, AFailureAtTheTimeLimitCostsMoreThanAnySuccess) {
  ScenarioSpec sc;
  sc.name = "hover";
  sc.metrics = {{MetricIndex("pos_error_rms"), 1.0}};
  const double P = 10.0;
  Objective obj(SimConfig{}, {sc}, {}, P);
  Metrics ok{};
  ok[0] = ok[1] = 1;
  ok[MetricIndex("pos_error_rms")] = 0.2;
  obj.SetBaseline({ok}, 1);
  Metrics awful = ok;  // capped at P
  awful[MetricIndex("pos_error_rms")] = 1e300;
  Metrics timed_out = FailedMetrics(), late = FailedMetrics(), at_start = FailedMetrics();
  timed_out[1] = 1.0;
  late[1] = 0.9;
  const double c_awful = obj.Reduce({awful}, 1).cost, c_timeout = obj.Reduce({timed_out}, 1).cost;
  const double c_late = obj.Reduce({late}, 1).cost, c_start = obj.Reduce({at_start}, 1).cost;
  EXPECT_EQ(c_awful, P);  // the baseline's raw cost is 1
  EXPECT_GT(c_timeout, c_awful);
  EXPECT_LT(c_timeout, c_late);
  EXPECT_LT(c_late, c_start);
  EXPECT_EQ(c_start, 2 * P);  // invalid parameters: a failure at t = 0
}

// The metric means and the constraints leave failed flights out: a failed take-off has no
// hand-over (handover_time = -1), which used to pull the mean down and satisfy handover_time <= max.
TEST(Objective, MeansAndConstraintsLeaveFailedFlightsOut) {
  ScenarioSpec sc;
  sc.name = "pivot_takeoff";
  sc.metrics = {{MetricIndex("overshoot_deg"), 1.0}};
  const int ih = MetricIndex("handover_time");
  ConstraintSpec con{"handover", ih, -1, 1.4};
  Objective obj(SimConfig{}, {sc}, {con}, 10.0);
  Metrics ok{};
  ok[0] = ok[1] = 1;
  ok[ih] = 1.2;
  ok[MetricIndex("overshoot_deg")] = 2.0;
  Metrics slow = ok;
  slow[ih] = 1.5;
  Metrics failed = FailedMetrics();
  failed[1] = 0.3;
  obj.SetBaseline({ok, ok}, 2);
  // Every flight succeeds: g = mean - max.
  const Evaluation all_ok = obj.Reduce({ok, slow}, 2);
  EXPECT_EQ(all_ok.scenario_means[0][ih], (1.2 + 1.5) / 2);
  EXPECT_EQ(all_ok.constraints[0], (1.2 + 1.5) / 2 - 1.4);
  EXPECT_EQ(all_ok.successes, std::vector<int>{2});
  // One of two fails: the means are the successful flight's, success and progress over both.
  const Evaluation half = obj.Reduce({failed, slow}, 2);
  EXPECT_EQ(half.scenario_means[0][ih], 1.5);
  EXPECT_EQ(half.scenario_means[0][0], 0.5);
  EXPECT_EQ(half.scenario_means[0][1], (0.3 + 1.0) / 2);
  EXPECT_EQ(half.successes, std::vector<int>{1});
  EXPECT_EQ(half.failures, 1);
  // Violated: by the successful flight's excess plus the failed fraction.
  EXPECT_DOUBLE_EQ(half.constraints[0], (1.5 - 1.4) + 0.5);
  // A flight that meets the bound does not make up for a failed one.
  const Evaluation half_ok = obj.Reduce({ok, failed}, 2);
  EXPECT_EQ(half_ok.scenario_means[0][ih], 1.2);
  EXPECT_EQ(half_ok.constraints[0], 0.5);
  // Nothing succeeded: no mean (NaN), the constraint violated by the failed fraction 1.
  const Evaluation none = obj.Reduce({failed, failed}, 2);
  EXPECT_TRUE(std::isnan(none.scenario_means[0][ih]));
  EXPECT_TRUE(std::isnan(none.scenario_means[0][MetricIndex("overshoot_deg")]));
  EXPECT_EQ(none.constraints[0], 1.0);
  EXPECT_EQ(none.successes, std::vector<int>{0});
}

// A scenario whose baseline flights all fail takes the given fallback means (the held-out
// comparison passes the tuning baseline's) instead of throwing.
TEST(Objective, ABaselineThatFailsEverywhereTakesTheFallbackMeans) {
  ScenarioSpec a, b;
  a.name = "hover";
  b.name = "sharp_turn";
  a.metrics = b.metrics = {{MetricIndex("pos_error_rms"), 1.0}};
  Objective obj(SimConfig{}, {a, b}, {}, 10.0);
  Metrics ok{};
  ok[0] = ok[1] = 1;
  ok[MetricIndex("pos_error_rms")] = 0.2;
  Metrics fallback = ok;
  fallback[MetricIndex("pos_error_rms")] = 0.4;
  const std::vector<Metrics> fb = {fallback, fallback};
  const Metrics failed = FailedMetrics();
  const std::vector<int> used = obj.SetBaseline({ok, failed}, 1, &fb);
  EXPECT_EQ(used, std::vector<int>{1});
  EXPECT_EQ(obj.baseline_means()[0][MetricIndex("pos_error_rms")], 0.2);  // its own
  EXPECT_EQ(obj.baseline_means()[1][MetricIndex("pos_error_rms")], 0.4);  // the fallback
  EXPECT_EQ(obj.Reduce({ok, failed}, 1).cost, 1.0);
  // A success in the second scenario is normalised by the fallback: (0.2 + 0.01) / (0.4 + 0.01).
  const double raw_base = (1.0 + 10.0 * 2.0) / 2, raw = (1.0 + 0.21 / 0.41) / 2;
  EXPECT_NEAR(obj.Reduce({ok, ok}, 1).cost, raw / raw_base, 1e-15);
}

TEST(Tuner, ResumeReplaysTheHistoryAndEndsWhereAFullRunEnds) {
  const std::string text = SmallSweep("LN_SBPLX", 3, "starts = 2\n");
  TuneResult full, resumed;
  const auto h = RunSweep(text, 2, &full);
  ASSERT_EQ(h.size(), 6u);
  // Interrupted after 4 evaluations (the second start's first one recorded).
  std::vector<EvalRecord> partial(h.begin(), h.begin() + 4);
  const auto rest = RunSweep(text, 2, &resumed, partial);
  ASSERT_EQ(rest.size(), 2u);  // only the missing ones are flown
  EXPECT_EQ(rest[0].start, 1);
  EXPECT_EQ(rest[0].eval, 1);
  ExpectSameRecords(std::vector<EvalRecord>(h.begin() + 4, h.end()), rest);
  EXPECT_EQ(full.best_x, resumed.best_x);
  EXPECT_EQ(full.best_cost, resumed.best_cost);
  EXPECT_EQ(resumed.evaluations, 6);
  // A history from another sweep is rejected, not silently mixed in.
  std::vector<EvalRecord> wrong = partial;
  wrong[1].x[0] += 0.5;
  TuneResult dummy;
  EXPECT_THROW(RunSweep(text, 1, &dummy, wrong), ConfigError);
}

namespace {

// Expects Run(history) to throw ConfigError before anything flies, its message containing every part.
void ExpectResumeError(const std::string& text, const std::vector<EvalRecord>& history,
                       std::initializer_list<std::string> parts) {
  Tuner t(LoadSweep(text, "small.toml"), 2);
  t.Baseline();
  int flown = 0;
  try {
    t.Run(history, [&](const EvalRecord&) { ++flown; });
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "missing '" << p << "' in: " << msg;
  }
  EXPECT_EQ(flown, 0) << "flew before refusing the history";
}

}  // namespace

TEST(Tuner, ResumeRefusesARecordWhoseNumbersAreNotWhatItsFlightsGive) {
  // The replayed evaluations used to follow their recorded cost whatever it was: an edited cost
  // became the best, and a history of a sweep with other metric weights was replayed.
  const std::string text = SmallSweep("LN_SBPLX", 3, "starts = 2\n");
  TuneResult full;
  const auto h = RunSweep(text, 2, &full);
  ASSERT_EQ(h.size(), 6u);
  for (const auto& r : h) ASSERT_EQ(r.result.flights.size(), 2u);  // 1 scenario x 2 tuning seeds
  std::vector<EvalRecord> partial(h.begin(), h.begin() + 4);
  for (size_t i = 0; i < partial.size(); ++i) partial[i].where = "history.csv:" + std::to_string(i + 2);
  TuneResult resumed;
  const auto rest = RunSweep(text, 1, &resumed, partial);  // unedited: accepted
  ExpectSameRecords(std::vector<EvalRecord>(h.begin() + 4, h.end()), rest);
  EXPECT_EQ(full.best_cost, resumed.best_cost);

  auto edited = [&](int i, const std::function<void(EvalRecord&)>& f) {
    std::vector<EvalRecord> v = partial;
    f(v[i]);
    return v;
  };
  // An edited cost is refused at its own row (the last recorded one, and a middle one).
  const std::string ok = ": the file was edited or comes from another sweep";
  ExpectResumeError(text, edited(3, [](EvalRecord& r) { r.result.cost = 0.01; }),
                    {"history.csv:5: cost = 0.01, but the recorded flights", "give " + ShortestDecimal(h[3].result.cost),
                     "under this sweep's weights", ok});
  ExpectResumeError(text, edited(1, [](EvalRecord& r) { r.result.cost = std::nextafter(r.result.cost, 0.0); }),
                    {"history.csv:3: cost = "});
  const int i_ovs = MetricIndex("overshoot_deg");
  ExpectResumeError(text, edited(2, [&](EvalRecord& r) { r.result.scenario_means[0][i_ovs] *= 0.5; }),
                    {"history.csv:4: pivot_takeoff.overshoot_deg = ", ok});
  // A flight edited alone changes what the row's cost must be.
  ExpectResumeError(text, edited(2, [&](EvalRecord& r) { r.result.flights[1][i_ovs] *= 0.5; }),
                    {"history.csv:4: cost = "});
  ExpectResumeError(text, edited(0, [](EvalRecord& r) { r.result.failures = 1; }),
                    {"history.csv:2: failures = 1, but the recorded flights", "give 0"});
  ExpectResumeError(text, edited(0, [](EvalRecord& r) { r.feasible = false; }), {"history.csv:2: feasible = 0"});
  ExpectResumeError(text, edited(3, [](EvalRecord& r) { r.result.flights.pop_back(); }),
                    {"history.csv:5: start 1, evaluation 0 records 1 flights, the sweep flies 2"});
  // The history of a sweep with the same parameters, scenario and seeds but other metric weights:
  // its first point is the baseline (cost 1 under any weights), its second is refused.
  const std::string other = Replace(text, "overshoot_deg = 1.0", "overshoot_deg = 5.0");
  ASSERT_NE(other, text);
  TuneResult dummy;
  auto foreign = RunSweep(other, 2, &dummy);
  for (size_t i = 0; i < foreign.size(); ++i) foreign[i].where = "history.csv:" + std::to_string(i + 2);
  ASSERT_EQ(foreign[0].result.cost, 1.0);
  ExpectResumeError(text, foreign, {"history.csv:3: cost = ", ok});
}

TEST(Tuner, ResumeRefusesRecordsTheRunDoesNotMake) {
  // Rows with evaluation numbers the sweep never reaches used to be kept (and plotted).
  const std::string text = SmallSweep("LN_SBPLX", 3);
  TuneResult full;
  const auto h = RunSweep(text, 2, &full);
  ASSERT_EQ(h.size(), 3u);
  for (int bad : {-5, 3, 999}) {
    std::vector<EvalRecord> v = h;
    v.push_back(h.back());
    v.back().eval = bad;
    v.back().where = "history.csv:5";
    ExpectResumeError(text, v, {"history.csv:5: eval = " + std::to_string(bad) + ": not an evaluation of this sweep",
                                "maxeval - 1 = 2"});
  }
  // Below maxeval, but after the point where the start stops (xtol): refused once the start ends.
  const std::string early = Replace(SmallSweep("LN_SBPLX", 40), "heldout_seeds", "xtol_rel = 0.3\nheldout_seeds");
  TuneResult r_early;
  const auto e = RunSweep(early, 2, &r_early);
  ASSERT_LT(e.size(), 39u) << "the start did not stop early";
  std::vector<EvalRecord> v = e;
  v.push_back(e.back());
  v.back().eval = static_cast<int>(e.size()) + 1;
  v.back().where = "history.csv:99";
  Tuner t(LoadSweep(early, "small.toml"), 2);
  t.Baseline();
  try {
    t.Run(v, [](const EvalRecord&) {});
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& err) {
    const std::string msg = err.what();
    EXPECT_NE(msg.find("history.csv:99: start 0, evaluation " + std::to_string(e.size() + 1) +
                       " is not an evaluation of this sweep: start 0 ends after " + std::to_string(e.size()) +
                       " evaluations"),
              std::string::npos)
        << msg;
  }
}

TEST(Tuner, CobylaReportsConstraintValues) {
  const std::string text = SmallSweep("LN_COBYLA", 3) +
                           "[constraints.sat]\nmetric = \"saturation_any\"\nmax = 0.02\n";
  TuneResult r;
  const auto h = RunSweep(text, 2, &r);
  ASSERT_EQ(h.size(), 3u);
  for (const auto& e : h) {
    ASSERT_EQ(e.result.constraints.size(), 1u);
    // g = seed mean of the saturation - 0.02
    EXPECT_EQ(e.result.constraints[0], e.result.scenario_means[0][MetricIndex("saturation_any")] - 0.02);
    EXPECT_EQ(e.feasible, e.result.constraints[0] <= 0);
  }
}

TEST(Tuner, StartPointsAreDeterministicAndInsideTheBounds) {
  Tuner a(LoadSweep(SmallSweep("LN_SBPLX", 3, "starts = 3\nstart_seed = 5\n"), "s.toml"), 1);
  Tuner b(LoadSweep(SmallSweep("LN_SBPLX", 3, "starts = 3\nstart_seed = 5\n"), "s.toml"), 1);
  EXPECT_EQ(a.StartPoint(0), a.spec().space.Initial());
  EXPECT_EQ(a.StartPoint(2), b.StartPoint(2));
  EXPECT_NE(a.StartPoint(1), a.StartPoint(2));
  for (int s = 0; s < 3; ++s) {
    const auto x = a.StartPoint(s);
    for (int i = 0; i < 2; ++i) {
      EXPECT_GE(x[i], a.spec().space.params()[i].lower);
      EXPECT_LE(x[i], a.spec().space.params()[i].upper);
    }
  }
}

TEST(Tuner, TunedTomlReadsBackExactlyWithTheBaseFile) {
  // Degrees in the file, a base file with a choice field: best.toml must give
  // exactly the configuration that was flown.
  const std::string dir = std::string(TILTSITTER_SOURCE_DIR) + "/experiments/sweeps/";
  const SweepSpec s = LoadSweepFile(dir + "schedule_shape.toml");
  ASSERT_EQ(s.space.size(), 4);
  EXPECT_EQ(s.base.controller.schedule.tilt.shape, "smoothstep");
  const std::vector<double> x = {-47.123456789, 12.3, -61.0000001, 33.3};
  const std::string text = TunedToml(s, x, "header line");
  SimConfig back;
  LoadToml(text, "best.toml", back);
  const SimConfig want = ApplyOverrides(s.base, s.space.Overrides(x), "x");
  EXPECT_EQ(back.controller.schedule.tilt.shape, "smoothstep");
  EXPECT_EQ(back.controller.schedule.elevon.center, want.controller.schedule.elevon.center);
  EXPECT_EQ(back.controller.schedule.tilt.width, want.controller.schedule.tilt.width);
  EXPECT_EQ(text.rfind("# header line", 0), 0u);
  // The base values given back leave the configuration bit-exact (deg -> rad -> deg).
  const SimConfig same = ApplyOverrides(s.base, s.space.Overrides(s.space.Initial()), "x");
  EXPECT_EQ(same.controller.schedule.tilt.center, s.base.controller.schedule.tilt.center);
  EXPECT_EQ(same.controller.schedule.elevon.width, s.base.controller.schedule.elevon.width);
}

// GN_DIRECT_L starts at the cube's centre, never at the base point: the baseline (cost 1 on the
// tuning seeds) is a candidate, so best.toml is never worse than the untuned base.
TEST(Tuner, TheBaselineIsACandidateForBest) {
  const std::string text = Replace(SmallSweep("GN_DIRECT_L", 3), ", pos_error_rms = 1.0 }", " }");
  Tuner t(LoadSweep(text, "small.toml"), 2);
  t.Baseline();
  std::vector<EvalRecord> recs;
  const TuneResult r = t.Run({}, [&](const EvalRecord& e) { recs.push_back(e); });
  ASSERT_EQ(recs.size(), 3u);
  for (const auto& e : recs) {
    EXPECT_NE(e.x, t.spec().space.Base());  // DIRECT never flew the base point...
    EXPECT_GT(e.result.cost, 1.0);          // ...and found nothing better in 3 evaluations
  }
  EXPECT_EQ(r.evaluations, 3);
  EXPECT_TRUE(r.best_is_baseline);
  EXPECT_EQ(r.best_cost, 1.0);
  EXPECT_EQ(r.best_x, t.spec().space.Base());
  EXPECT_EQ(r.best_start, -1);
  EXPECT_TRUE(r.best_feasible);
  // A local method flies the base point first (cost exactly 1): that evaluation wins the tie.
  TuneResult local;
  const auto h = RunSweep(SmallSweep("LN_SBPLX", 1), 1, &local);
  ASSERT_EQ(h.size(), 1u);
  EXPECT_EQ(h[0].result.cost, 1.0);
  EXPECT_FALSE(local.best_is_baseline);
  EXPECT_EQ(local.best_start, 0);
  EXPECT_EQ(local.best_eval, 0);
}

// GN_DIRECT_L is deterministic and ignores the start point: a second start repeats the first.
TEST(Sweep, ADeterministicAlgorithmThatIgnoresTheStartTakesOneStart) {
  ExpectSweepError(SmallSweep("GN_DIRECT_L", 5, "starts = 2\n"),
                   {"bad.toml:", "sweep.starts", " = 2", "GN_DIRECT_L", "ignores the start point", "starts = 1"});
  EXPECT_NO_THROW(LoadSweep(SmallSweep("GN_DIRECT_L", 5, "starts = 1\n"), "ok.toml"));
  EXPECT_NO_THROW(LoadSweep(SmallSweep("GN_CRS2_LM", 5, "starts = 2\n"), "ok.toml"));
}

// A scenario's wind preset replaces the base's [wind]: a wind.* parameter would change no flight.
TEST(Sweep, WindParametersNeedEveryScenarioToFlyTheBaseWind) {
  const std::string wind_param = "[params.gust]\npath = \"wind.gust_amplitude\"\nlower = 0.0\nupper = 5.0\n";
  const std::string text = Replace(SmallSweep("LN_SBPLX"), "[scenarios.pivot_takeoff]\n",
                                   wind_param + "[scenarios.pivot_takeoff]\n");
  ExpectSweepError(text, {"bad.toml:", "params.gust.path", "wind.gust_amplitude", "has no effect",
                          "pivot_takeoff (\"paper_outdoor\", its default)", "wind = \"base\""});
  ExpectSweepError(Replace(text, "[scenarios.pivot_takeoff]\n", "[scenarios.pivot_takeoff]\nwind = \"calm\"\n"),
                   {"params.gust.path", "pivot_takeoff (\"calm\")"});
  const std::string base_wind =
      Replace(text, "[scenarios.pivot_takeoff]\n", "[scenarios.pivot_takeoff]\nwind = \"base\"\n");
  const SweepSpec s = LoadSweep(base_wind, "ok.toml");
  // ...and then it is flown: two gust amplitudes give two different flights.
  Tuner t(s, 2);
  const auto& p = s.space.params();
  ASSERT_EQ(p[0].path, "wind.gust_amplitude");
  std::vector<double> x0 = s.space.Base(), x1 = x0;
  x0[0] = 0.0;
  x1[0] = 5.0;
  const auto f0 = t.RunLocal(t.objective().Jobs(s.space.Overrides(x0), {1}));
  const auto f1 = t.RunLocal(t.objective().Jobs(s.space.Overrides(x1), {1}));
  EXPECT_NE(f0[0], f1[0]);
}

// A base file's [wind] that no scenario flies is noted (it reaches best.toml's header).
TEST(Sweep, ABaseWindNoScenarioFliesIsNoted) {
  const auto dir = std::filesystem::temp_directory_path() / "tiltsitter_base_wind_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "base.toml") << "[wind]\nmean_speed = 6.0\n";
  const std::string origin = (dir / "sweep.toml").string();
  const std::string text = Replace(SmallSweep(), "maxeval = 5\n", "maxeval = 5\nbase = \"base.toml\"\n");
  const SweepSpec s = LoadSweep(text, origin);
  ASSERT_EQ(s.notes.size(), 1u);
  EXPECT_NE(s.notes[0].find("base.toml: its [wind] is flown by no scenario"), std::string::npos) << s.notes[0];
  EXPECT_NE(s.notes[0].find("pivot_takeoff (\"paper_outdoor\", its default)"), std::string::npos) << s.notes[0];
  const SweepSpec flown = LoadSweep(Replace(text, "[scenarios.pivot_takeoff]\n",
                                            "[scenarios.pivot_takeoff]\nwind = \"base\"\n"), origin);
  EXPECT_TRUE(flown.notes.empty());
  EXPECT_TRUE(LoadSweep(SmallSweep(), origin).notes.empty());  // no base file
  std::filesystem::remove_all(dir);
}

// Held-out seeds on which every baseline flight fails: reported, normalised by the tuning
// baseline, not thrown after all the evaluations (the run's results used to be lost).
TEST(Tuner, AHeldOutBaselineThatFailsEverywhereIsReportedNotThrown) {
  const auto dir = std::filesystem::temp_directory_path() / "tiltsitter_heldout_fail_test";
  std::filesystem::create_directories(dir);
  // Too much pitch damping: the take-off fails in the gusts of seeds 0 and 3, not of 14 and 28.
  std::ofstream(dir / "gq3.toml") << "[controller.pivot]\ngain_q = 3.0\n";
  const std::string text =
      "[sweep]\nbase = \"gq3.toml\"\nalgorithm = \"LN_SBPLX\"\nmaxeval = 1\ntuning_seeds = [14, 28]\n"
      "heldout_seeds = [0, 3]\n"
      "[params.theta]\npath = \"controller.pivot.gain_theta\"\nlower = 0.3\nupper = 3.0\nscale = \"log\"\n"
      "[scenarios.pivot_takeoff]\nmetrics = { overshoot_deg = 1.0, handover_time = 1.0 }\n";
  Tuner t(LoadSweep(text, (dir / "sweep.toml").string()), 2);
  t.Baseline();
  const auto base_x = t.spec().space.Base();
  Tuner::Comparison c;
  ASSERT_NO_THROW(c = t.HeldOut(base_x));
  EXPECT_EQ(c.baseline_failures, 2);
  EXPECT_EQ(c.baseline_successes, std::vector<int>{0});
  EXPECT_EQ(c.normalised_by_tuning_baseline, std::vector<int>{0});
  ASSERT_EQ(c.notes.size(), 1u);
  EXPECT_NE(c.notes[0].find("held-out seeds [0, 3]"), std::string::npos) << c.notes[0];
  EXPECT_NE(c.notes[0].find("tuning seeds [14, 28]"), std::string::npos) << c.notes[0];
  EXPECT_EQ(c.baseline_cost, 1.0);
  EXPECT_EQ(c.tuned_cost, 1.0);  // the base point flies the same flights
  // Without a tuning baseline to fall back on: an error naming the held-out seeds.
  Tuner fresh(LoadSweep(text, (dir / "sweep.toml").string()), 2);
  try {
    fresh.HeldOut(base_x);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("held-out seeds [0, 3]: scenario pivot_takeoff: every baseline flight fails"),
              std::string::npos)
        << e.what();
  }
  std::filesystem::remove_all(dir);
}
