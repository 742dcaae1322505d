// Same seed -> bitwise the same closed-loop flight log, run after run in one
// process, with other flights in between, and in flights run concurrently on
// other threads; another seed gives another log.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <thread>

#include "tiltsitter/model/wind.h"
#include "tiltsitter/sim/flight.h"

namespace tiltsitter {
namespace {

FlightResult Fly(const std::string& scenario, std::uint64_t seed, const std::string& wind = "paper_outdoor") {
  SimConfig c;
  c.wind = WindPreset(wind);
  return RunFlight(c, MakeScenario(scenario), seed);
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Every logged value and the summary's flight figures (not its wall time), bitwise.
::testing::AssertionResult SameFlight(const FlightResult& a, const FlightResult& b) {
  if (a.log.names != b.log.names) return ::testing::AssertionFailure() << "different log columns";
  if (a.log.rows() == 0 || a.log.rows() != b.log.rows())
    return ::testing::AssertionFailure() << "log rows " << a.log.rows() << " vs " << b.log.rows();
  for (size_t i = 0; i < a.log.columns.size(); ++i)
    for (size_t k = 0; k < a.log.rows(); ++k)
      if (!SameBits(a.log.columns[i][k], b.log.columns[i][k]))
        return ::testing::AssertionFailure() << a.log.names[i] << " row " << k << ": " << a.log.columns[i][k]
                                             << " vs " << b.log.columns[i][k];
  const FlightSummary &s = a.summary, &t = b.summary;
  const double x[] = {s.duration, s.pos_error_mean, s.pos_error_rms, s.handover_time, s.takeoff_overshoot,
                      s.saturation_any, s.cruise_airspeed_mean, s.final_speed, s.final_pitch, s.liftoff_time};
  const double y[] = {t.duration, t.pos_error_mean, t.pos_error_rms, t.handover_time, t.takeoff_overshoot,
                      t.saturation_any, t.cruise_airspeed_mean, t.final_speed, t.final_pitch, t.liftoff_time};
  for (size_t i = 0; i < std::size(x); ++i)
    if (!SameBits(x[i], y[i])) return ::testing::AssertionFailure() << "summary figure " << i << ": " << x[i] << " vs " << y[i];
  if (s.success != t.success || s.failure != t.failure || s.physics_steps != t.physics_steps ||
      s.events.size() != t.events.size() || s.waypoint_reached != t.waypoint_reached)
    return ::testing::AssertionFailure() << "summaries differ";
  return ::testing::AssertionSuccess();
}

// The whole default mission (ground, pivot take-off, route with transitions,
// pivot landing) in turbulence and gusts, twice, with another flight between.
TEST(FlightDeterminism, SameSeedSameLogBitwiseRunAfterRun) {
  const FlightResult a = Fly("mission", 0);
  const FlightResult other = Fly("hover", 5, "north_4");
  const FlightResult b = Fly("mission", 0);
  EXPECT_TRUE(a.summary.success) << a.summary.failure;
  EXPECT_TRUE(SameFlight(a, b));
  EXPECT_FALSE(SameFlight(a, other));
}

// Flights on two threads at once (independent simulators and controllers)
// equal the same flights run alone, and the two seeds differ.
TEST(FlightDeterminism, ConcurrentFlightsEqualSequentialOnesAndSeedsDiffer) {
  const FlightResult a = Fly("pivot_takeoff", 11), b = Fly("pivot_takeoff", 12);
  FlightResult ca, cb;
  std::thread ta([&] { ca = Fly("pivot_takeoff", 11); });
  std::thread tb([&] { cb = Fly("pivot_takeoff", 12); });
  ta.join();
  tb.join();
  EXPECT_TRUE(SameFlight(a, ca));
  EXPECT_TRUE(SameFlight(b, cb));
  const ::testing::AssertionResult seeds = SameFlight(a, b);
  EXPECT_FALSE(seeds);
  const int pitch = a.log.column("pitch");
  ASSERT_GE(pitch, 0);
  EXPECT_NE(a.log.columns[pitch], b.log.columns[pitch]);
}

}  // namespace
}  // namespace tiltsitter
