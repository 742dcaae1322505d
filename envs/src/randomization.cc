#include "tiltsitter/envs/randomization.h"

#include <cmath>

#include "tiltsitter/model/config_io.h"

namespace tiltsitter::envs {

void RandomizationParams::Visit(ParamVisitor& v) {
  auto frac = [](double hi) { return Range{0.0, hi, false, true}; };
  v.Real(Spec("mass", "-", "convention", "relative spread of the mass", frac(0.9)), mass);
  v.Real(Spec("cg_offset", "m", "convention", "spread of the CG along the chord", Range::Closed(0, 0.05)), cg_offset);
  v.Real(Spec("inertia", "-", "convention", "relative spread of the inertia (one factor)", frac(0.9)), inertia);
  v.Real(Spec("actuator_tau", "-", "convention", "relative spread of servo and motor time constants", frac(0.9)),
         actuator_tau);
  v.Real(Spec("thrust_scale", "-", "convention", "relative spread of the delivered thrust", frac(0.9)),
         thrust_scale);
  v.Real(Spec("flap_efficiency", "-", "convention", "relative spread of the elevon effectiveness", frac(0.9)),
         flap_efficiency);
  v.Real(Spec("wind_intensity_min", "-", "convention", "lowest wind scale", Range::NonNegative()),
         wind_intensity_min);
  v.Real(Spec("wind_intensity_max", "-", "convention", "highest wind scale", Range::NonNegative()),
         wind_intensity_max);
  v.Real(DegSpec("wind_direction_deg", "convention", "spread of the mean wind direction", Range::Closed(0, 180)),
         wind_direction);
  v.Rule(wind_intensity_min <= wind_intensity_max, "wind_intensity_min, wind_intensity_max",
         "min must not exceed max" +
             RuleValues({{"wind_intensity_min", wind_intensity_min}, {"wind_intensity_max", wind_intensity_max}}));
}

void ValidateRandomization(RandomizationParams& p) {
  Validate(p, "domain_randomization");
  for (const auto& name : p.wind_presets) WindPreset(name);  // throws naming an unknown preset
}

RandomizedPlant Randomize(const SimConfig& nominal, const RandomizationParams& p, Rng& rng) {
  RandomizedPlant out{nominal, 1.0};
  // Always the same draws in the same order, so the stream does not depend on the settings.
  auto spread = [&](double x) { return 1.0 + x * rng.Uniform(-1.0, 1.0); };
  const double mass = spread(p.mass);
  const double cg = p.cg_offset * rng.Uniform(-1.0, 1.0);
  const double inertia = spread(p.inertia);
  const double servo_tau = spread(p.actuator_tau);
  const double motor_tau = spread(p.actuator_tau);
  const double thrust = spread(p.thrust_scale);
  const double flap = spread(p.flap_efficiency);
  const double wind_scale = rng.Uniform(p.wind_intensity_min, std::nextafter(p.wind_intensity_max, 1e300));
  const double wind_dir = p.wind_direction * rng.Uniform(-1.0, 1.0);
  const double preset_draw = rng.Uniform();

  Airframe& a = out.config.airframe;
  a.mass.mass *= mass;
  a.mass.cg_from_le += cg;
  a.mass.ixx *= inertia;
  a.mass.iyy *= inertia;
  a.mass.izz *= inertia;
  a.actuators.servo_tau *= servo_tau;
  a.actuators.motor_tau *= motor_tau;
  a.aero.flap_efficiency *= flap;
  // The propeller's thrust at a given motor state: the actuator state the agent observes is
  // the same as the nominal plant's, only the force differs.
  a.rotor.thrust_gain *= thrust;
  out.thrust_scale = thrust;

  WindParams& w = out.config.wind;
  if (!p.wind_presets.empty()) {
    const auto n = p.wind_presets.size();
    const auto k = std::min(n - 1, static_cast<std::size_t>(preset_draw * static_cast<double>(n)));
    w = WindPreset(p.wind_presets[k]);
  }
  w.mean_speed *= wind_scale;
  w.turbulence_sigma_u *= wind_scale;
  w.gust_amplitude *= wind_scale;
  w.from_direction = std::remainder(w.from_direction + wind_dir, 2.0 * kPi);
  if (w.from_direction < 0) w.from_direction += 2.0 * kPi;
  return out;
}

}  // namespace tiltsitter::envs
