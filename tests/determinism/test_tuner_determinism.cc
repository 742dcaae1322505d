// The tuner: the same sweep gives bitwise the same evaluation history and
// result for 1 and 2 threads; other tuning seeds give another history.
#include <gtest/gtest.h>

#include "../optim/tuner_test_util.h"

namespace tiltsitter::optim {
namespace {

using testing::ExpectSameRecords;
using testing::RunSweep;
using testing::SameBits;
using testing::SmallSweep;

TEST(TunerDeterminism, HistoryIsIdenticalForOneAndTwoThreads) {
  TuneResult r1, r2;
  const auto h1 = RunSweep(SmallSweep("LN_BOBYQA", 4), 1, &r1);
  const auto h2 = RunSweep(SmallSweep("LN_BOBYQA", 4), 2, &r2);
  ASSERT_EQ(h1.size(), 4u);
  ExpectSameRecords(h1, h2);
  EXPECT_TRUE(SameBits(r1.best_x, r2.best_x));
  EXPECT_TRUE(SameBits(std::vector<double>{r1.best_cost}, std::vector<double>{r2.best_cost}));
  EXPECT_EQ(r1.best_start, r2.best_start);
  EXPECT_EQ(r1.best_eval, r2.best_eval);
  // The first evaluation is the initial point = the baseline: cost exactly 1.
  EXPECT_EQ(h1[0].result.cost, 1.0);
  // The optimiser moved: not every point is the same.
  EXPECT_NE(h1[0].x, h1[1].x);
}

TEST(TunerDeterminism, OtherTuningSeedsGiveAnotherHistory) {
  std::string text = SmallSweep("LN_BOBYQA", 2);
  const std::string from = "tuning_seeds = [1, 2]";
  TuneResult r1, r2;
  const auto h1 = RunSweep(text, 2, &r1);
  text.replace(text.find(from), from.size(), "tuning_seeds = [3, 4]");
  const auto h2 = RunSweep(text, 2, &r2);
  ASSERT_EQ(h1.size(), 2u);
  ASSERT_EQ(h2.size(), 2u);
  // Both start at the baseline (cost 1 by construction); the next point's flights differ.
  EXPECT_EQ(h1[0].result.cost, 1.0);
  EXPECT_EQ(h2[0].result.cost, 1.0);
  EXPECT_FALSE(SameBits(h1[0].result.scenario_means, h2[0].result.scenario_means));
}

}  // namespace
}  // namespace tiltsitter::optim
