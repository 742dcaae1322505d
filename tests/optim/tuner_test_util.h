// Helpers shared by the tuner tests and the determinism suite.
#pragma once

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "tiltsitter/optim/tuner.h"

namespace tiltsitter::optim::testing {

// A small sweep: two pivot torque gains (the default firmware form), the pivot take-off cut to 4 s, 2 seeds.
inline std::string SmallSweep(const std::string& algorithm = "LN_BOBYQA", int maxeval = 5,
                              const std::string& extra = "") {
  return "[sweep]\n"
         "algorithm = \"" + algorithm + "\"\n"
         "maxeval = " + std::to_string(maxeval) + "\n"
         "tuning_seeds = [1, 2]\n"
         "heldout_seeds = [7]\n" + extra +
         "[params.theta]\npath = \"controller.pivot.gain_theta\"\nlower = 0.3\nupper = 3.0\nscale = \"log\"\n"
         "[params.q]\npath = \"controller.pivot.gain_q\"\nlower = 0.05\nupper = 0.5\n"
         "[scenarios.pivot_takeoff]\n"
         "metrics = { overshoot_deg = 1.0, handover_time = 1.0, pos_error_rms = 1.0 }\n";
}

// Runs the sweep `text` on `threads` threads (after `history`); returns the new records.
inline std::vector<EvalRecord> RunSweep(const std::string& text, int threads, TuneResult* out,
                                        const std::vector<EvalRecord>& history = {}) {
  Tuner t(LoadSweep(text, "small.toml"), threads);
  t.Baseline();
  std::vector<EvalRecord> recs;
  *out = t.Run(history, [&](const EvalRecord& r) { recs.push_back(r); });
  return recs;
}

// Same bits (NaN and signed zero included).
template <class T>
bool SameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// Every recorded value of the evaluations bitwise equal (the wall time aside).
inline void ExpectSameRecords(const std::vector<EvalRecord>& a, const std::vector<EvalRecord>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].start, b[i].start) << i;
    EXPECT_EQ(a[i].eval, b[i].eval) << i;
    EXPECT_TRUE(SameBits(a[i].x, b[i].x)) << i;
    EXPECT_TRUE(SameBits(std::vector<double>{a[i].result.cost}, std::vector<double>{b[i].result.cost})) << i;
    EXPECT_TRUE(SameBits(a[i].result.scenario_means, b[i].result.scenario_means)) << i;
    EXPECT_TRUE(SameBits(a[i].result.constraints, b[i].result.constraints)) << i;
    EXPECT_EQ(a[i].result.failures, b[i].result.failures) << i;
    EXPECT_EQ(a[i].feasible, b[i].feasible) << i;
  }
}

}  // namespace tiltsitter::optim::testing
