// libFuzzer harness for the sweep-file reader (LoadSweep: parameters, scenarios, seeds,
// constraints, algorithm; the input TOML that `tiltsitter tune` reads).
//
// Contract checked on every input:
//  - it either loads or throws tiltsitter::ConfigError (any other exception, crash, hang or
//    sanitizer report is a finding);
//  - every line of a ConfigError names the sweep file (origin) and says something after it;
//  - a loaded sweep has at least one parameter and one scenario, each parameter's bounds are
//    ordered with its initial point inside them, and the space maps the initial point to the
//    unit cube and back within rounding.
// A base file named by the input is read relative to the working directory (absent: an error).
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "tiltsitter/optim/tuner.h"

namespace {

constexpr const char* kOrigin = "fuzz_sweep.toml";

[[noreturn]] void Finding(const std::string& what, std::string_view detail = {}) {
  tiltsitter::fuzz::Finding("fuzz_sweep", what, detail);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  tiltsitter::optim::SweepSpec s;
  try {
    s = tiltsitter::optim::LoadSweep(text, kOrigin);
  } catch (const tiltsitter::ConfigError& e) {
    tiltsitter::fuzz::CheckErrorNamesOrigin("fuzz_sweep", kOrigin, "sweep file", e.what());
    return 0;
  } catch (const std::exception& e) {
    Finding(std::string("exception other than ConfigError: ") + e.what());
  }
  if (s.space.size() < 1) Finding("loaded a sweep without parameters");
  if (s.scenarios.empty()) Finding("loaded a sweep without scenarios");
  const auto x0 = s.space.Initial();
  for (int i = 0; i < s.space.size(); ++i) {
    const auto& p = s.space.params()[i];
    if (!(p.lower < p.upper) || !(p.initial >= p.lower && p.initial <= p.upper) || !std::isfinite(p.initial))
      Finding("a parameter's bounds or initial point are out of order", p.name);
  }
  const auto back = s.space.FromUnit(s.space.ToUnit(x0));
  for (int i = 0; i < s.space.size(); ++i) {
    const auto& p = s.space.params()[i];
    if (!(std::abs(back[i] - x0[i]) <= 1e-9 * std::max(1.0, std::abs(p.upper - p.lower))))
      Finding("the unit cube does not map the initial point back", p.name);
  }
  return 0;
}
