// libFuzzer harness for the TOML config loader (LoadToml on a SimConfig).
//
// Contract checked on every input:
//  - it either loads or throws tiltsitter::ConfigError (any other exception,
//    crash, hang or sanitizer report is a finding);
//  - every line of a ConfigError names the origin, and the target is left
//    unchanged on error;
//  - a loaded config passes Validate, and ToToml -> LoadToml gives back the
//    same values (the writer's output is always loadable);
//  - a loaded config builds a Simulator that exposes only finite values for
//    a few steps from hover and from the ground (diverging is allowed: that
//    is the handled way out for absurd but valid parameters).
// A violation aborts, which libFuzzer records as a crash with its input.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "fuzz_util.h"

namespace {

using tiltsitter::ConfigError;
using tiltsitter::SimConfig;
using tiltsitter::fuzz::Collect;
using tiltsitter::fuzz::Values;

constexpr const char* kOrigin = "fuzz.toml";

[[noreturn]] void Finding(const std::string& what, std::string_view detail = {}) {
  tiltsitter::fuzz::Finding("fuzz_toml", what, detail);
}

// Bitwise equality (the unchanged-on-error check).
bool Identical(const Values& a, const Values& b) {
  if (a.reals.size() != b.reals.size() || a.ints != b.ints || a.texts != b.texts) return false;
  for (size_t i = 0; i < a.reals.size(); ++i) {
    if (std::memcmp(&a.reals[i], &b.reals[i], sizeof(double)) != 0) return false;
  }
  return true;
}

// Equality through one write/read: degrees are stored as rad (one multiplication
// and one division each way), so allow a few ulps, and an absolute floor for
// subnormals that the scaling flushes.
bool RoundTripEqual(const Values& a, const Values& b) {
  if (a.reals.size() != b.reals.size() || a.ints != b.ints || a.texts != b.texts) return false;
  for (size_t i = 0; i < a.reals.size(); ++i) {
    const double x = a.reals[i], y = b.reals[i];
    if (std::abs(x - y) > 8 * 2.220446049250313e-16 * std::max(std::abs(x), std::abs(y)) + 1e-300) return false;
  }
  return true;
}

bool Finite(const tiltsitter::Simulator& s) {
  const auto& b = s.state();
  const auto& m = s.measurements();
  bool ok = b.p_W.allFinite() && b.v_W.allFinite() && b.q_WB.coeffs().allFinite() && b.w_B.allFinite() &&
            s.wrench_B().force_B.allFinite() && s.wrench_B().torque_B.allFinite() && s.accel_W().allFinite() &&
            s.wind_W().allFinite() && std::isfinite(s.contacts().normal_force) && m.gyro_B.allFinite() &&
            m.accel_B.allFinite() && m.q_WB_est.coeffs().allFinite() && std::isfinite(m.airspeed) &&
            m.gps_p_W.allFinite() && m.gps_v_W.allFinite() && std::isfinite(m.lidar_range);
  for (double u : s.actuator_state()) ok = ok && std::isfinite(u);
  return ok;
}

// A short flight from hover with an asymmetric command, then a short ground run.
void FlyBriefly(const SimConfig& config) {
  tiltsitter::Simulator sim(config);
  const auto& a = config.airframe;
  const double t = 0.3 * a.rotor.max_thrust();
  const tiltsitter::ActuatorVector u{0.5 * a.actuators.max_tilt, -0.2, t, 0.8 * t, 0.3, -0.3};
  for (int phase = 0; phase < 2; ++phase) {
    if (phase == 0) sim.Reset(1, tiltsitter::HoverAt(tiltsitter::Vector3d(0, 0, -5)));
    if (phase == 1) sim.Reset(2, tiltsitter::LyingOnGround(a, a.actuators.max_tilt));
    if (!Finite(sim)) Finding("non-finite output after Reset", sim.divergence_detail());
    for (int k = 0; k < 40; ++k) {
      sim.Step(u);
      if (!Finite(sim)) Finding("non-finite output after a step", sim.divergence_detail());
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  SimConfig defaults;
  const Values expected_on_error = Collect(defaults);
  SimConfig config;
  try {
    tiltsitter::LoadToml(text, kOrigin, config);
  } catch (const ConfigError& e) {
    const std::string_view msg = e.what();
    size_t start = 0;
    while (start <= msg.size()) {
      const size_t end = std::min(msg.find('\n', start), msg.size());
      if (msg.substr(start, end - start).rfind(kOrigin, 0) != 0) Finding("error line without the origin", msg);
      start = end + 1;
    }
    if (!Identical(Collect(config), expected_on_error)) Finding("the target changed on error", msg);
    return 0;
  }
  try {
    tiltsitter::Validate(config, "loaded");
  } catch (const ConfigError& e) {
    Finding("a loaded config does not validate", e.what());
  }
  const std::string written = tiltsitter::ToToml(config);
  SimConfig again;
  try {
    tiltsitter::LoadToml(written, "written.toml", again);
  } catch (const ConfigError& e) {
    Finding("the written config does not load", std::string(e.what()) + "\n--- written:\n" + written);
  }
  if (!RoundTripEqual(Collect(config), Collect(again))) Finding("write/load changed a value", written);
  FlyBriefly(config);
  return 0;
}
