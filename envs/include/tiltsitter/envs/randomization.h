// Domain randomisation of the plant, drawn per episode from the env's seeded
// episode stream. Every field is a spread around the nominal configuration;
// 0 switches that part off. Disabled as a whole unless `enabled`.
#pragma once

#include <string>
#include <vector>

#include "tiltsitter/math/rng.h"
#include "tiltsitter/model/params.h"
#include "tiltsitter/sim/simulator.h"

namespace tiltsitter::envs {

struct RandomizationParams {
  bool enabled = false;
  double mass = 0.1;            // -, mass scaled by U(1 - mass, 1 + mass)
  double cg_offset = 0.005;     // m, CG moved along the chord by U(-x, x)
  double inertia = 0.15;        // -, all three moments scaled by one factor U(1 - x, 1 + x) (keeps the triangle inequalities)
  double actuator_tau = 0.3;    // -, servo and motor time constants each scaled by U(1 - x, 1 + x)
  double thrust_scale = 0.1;    // -, rotor.thrust_gain x U(1 - x, 1 + x): delivered thrust per motor state, hidden from the agent
  double flap_efficiency = 0.2; // -, elevon effectiveness (aero.flap_efficiency) scaled by U(1 - x, 1 + x)
  double wind_intensity_min = 1.0;  // -, wind speeds (mean, turbulence, gusts) scaled by U(min, max)
  double wind_intensity_max = 1.0;  // -
  double wind_direction = 0.0;  // rad, mean wind direction moved by U(-x, x)
  std::vector<std::string> wind_presets;  // if not empty: each episode's wind is one of these, uniformly
  void Visit(ParamVisitor& v);  // the numeric fields ("enabled" and the presets are set directly)
};

// One episode's draw.
struct RandomizedPlant {
  SimConfig config;          // the plant to simulate
  double thrust_scale = 1.0; // -, the factor applied to config.airframe.rotor.thrust_gain
};

// Throws ConfigError naming a bad field or an unknown preset.
void ValidateRandomization(RandomizationParams& p);
// Draws a plant around `nominal` (a fixed number of draws, whatever is enabled).
RandomizedPlant Randomize(const SimConfig& nominal, const RandomizationParams& p, Rng& rng);

}  // namespace tiltsitter::envs
