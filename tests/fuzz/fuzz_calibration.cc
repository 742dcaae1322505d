// libFuzzer harness for the calibration targets reader (LoadCalibration: [fit], [params],
// [[targets]]; the input TOML that `tiltsitter calibrate` reads) and the cost at its start.
//
// Contract checked on every input:
//  - it either loads or throws tiltsitter::ConfigError (any other exception, crash, hang or
//    sanitizer report is a finding);
//  - every line of a ConfigError names the targets file (origin) and says something after it;
//  - a loaded file has at least one parameter (bounds ordered, the start inside them) and one
//    target, each target within the documented ranges (airspeed, pitch, |value| and weight
//    bounds), maxeval in [1, 1000000], xtol in [0, 1);
//  - the cost at the start is finite and >= 0, and the model gives one finite-or-NaN entry per
//    target there (no evaluation throws).
// A base file named by the input is read relative to the working directory (absent: an error).
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "tiltsitter/model/config_io.h"
#include "tiltsitter/optim/calibration.h"

namespace {

constexpr const char* kOrigin = "fuzz_calibration.toml";

[[noreturn]] void Finding(const std::string& what, std::string_view detail = {}) {
  tiltsitter::fuzz::Finding("fuzz_calibration", what, detail);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tiltsitter::optim;
  const std::string text(reinterpret_cast<const char*>(data), size);
  CalibrationSpec s;
  try {
    s = LoadCalibration(text, kOrigin);
  } catch (const tiltsitter::ConfigError& e) {
    tiltsitter::fuzz::CheckErrorNamesOrigin("fuzz_calibration", kOrigin, "targets file", e.what());
    return 0;
  } catch (const std::exception& e) {
    Finding(std::string("exception other than ConfigError: ") + e.what());
  }
  if (s.space.size() < 1) Finding("loaded a targets file without parameters");
  if (s.targets.empty()) Finding("loaded a targets file without targets");
  if (!(s.maxeval >= 1 && s.maxeval <= 1000000) || !(s.xtol >= 0 && s.xtol < 1)) Finding("fit settings out of range");
  for (int i = 0; i < s.space.size(); ++i) {
    const auto& p = s.space.params()[i];
    if (!(p.lower < p.upper) || !(p.initial >= p.lower && p.initial <= p.upper) || !std::isfinite(p.initial))
      Finding("a parameter's bounds or initial point are out of order", p.name);
  }
  for (const auto& g : s.targets) {
    if (!(g.airspeed >= 0 && g.airspeed <= 50) || !(g.pitch_deg >= -180 && g.pitch_deg <= 180))
      Finding("a target's operating point is out of range", g.description);
    if (!(std::abs(g.value) >= kCalibrationMinValue && std::abs(g.value) <= kCalibrationMaxValue) ||
        !(g.weight >= kCalibrationMinWeight && g.weight <= kCalibrationMaxWeight))
      Finding("a target's value or weight is out of its bounds", g.description);
    if (g.actuator < 0 || g.actuator >= tiltsitter::kNumActuators || g.row < 0 || g.row >= 4)
      Finding("a target's entry of G is out of range", g.description);
  }
  try {
    const double c = CalibrationCostAt(s, s.space.Initial());
    if (!(std::isfinite(c) && c >= 0)) Finding("the cost at the start is not a finite number >= 0");
    const auto start = ApplyOverrides(s.base, s.space.Overrides(s.space.Initial()), kOrigin);
    if (CalibrationModelValues(start, s.targets).size() != s.targets.size())
      Finding("the model does not give one entry per target");
  } catch (const std::exception& e) {
    Finding(std::string("the cost at a loaded file's start threw: ") + e.what());
  }
  return 0;
}
