#include "tiltsitter/optim/objective.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "tiltsitter/model/config_io.h"
#include "tiltsitter/model/wind.h"

namespace tiltsitter::optim {

namespace {

constexpr double kLogRate = 50.0;  // Hz, log used for ITAE and energy

}  // namespace

Metrics FailedMetrics() {
  Metrics m{};
  m[MetricIndex("handover_time")] = -1;
  return m;
}

int MetricIndex(const std::string& name) {
  for (int i = 0; i < kNumMetrics; ++i)
    if (name == kMetricNames[i]) return i;
  return -1;
}

Metrics FlyMetrics(const SimConfig& base, const ScenarioSpec& spec, const std::vector<Override>& overrides,
                   std::uint64_t seed) {
  SimConfig cfg = ApplyOverrides(base, overrides, "sweep parameters");
  const Scenario sc = MakeScenario(spec.name);
  if (spec.wind != "base") cfg.wind = WindPreset(spec.wind.empty() ? sc.default_wind : spec.wind);
  FlightOptions opt;
  opt.log_rate = kLogRate;
  opt.max_time = spec.max_time;
  const FlightResult r = RunFlight(cfg, sc, seed, opt);
  const FlightSummary& S = r.summary;
  const double t_max = spec.max_time > 0 ? spec.max_time : sc.max_time;
  Metrics m{};
  auto set = [&](const char* n, double v) { m[MetricIndex(n)] = std::isfinite(v) ? v : 0.0; };
  set("success", S.success ? 1.0 : 0.0);
  set("progress", S.success ? 1.0 : std::clamp(S.duration / t_max, 0.0, 1.0));
  set("pos_error_rms", S.pos_error_rms);
  set("pos_error_mean", S.pos_error_mean);
  set("overshoot_deg", S.takeoff_overshoot * kRadToDeg);
  set("handover_time", S.handover_time);
  set("saturation_any", S.saturation_any);
  set("saturation_tilt", S.saturation_tilt);
  set("saturation_elevon", S.saturation_elevon);
  set("climb_error_mean", S.climb_error_mean);
  set("descent_error_mean", S.descent_error_mean);
  // ITAE and energy from the log (rectangle rule at the log period).
  const FlightLog& L = r.log;
  const int ct = L.column("t"), cph = L.column("phase"), cn = L.column("p_N"), ce = L.column("p_E"),
            cd = L.column("p_D"), rn = L.column("ref_N"), re = L.column("ref_E"), rd = L.column("ref_D"),
            tl = L.column("act_thrust_L"), tr = L.column("act_thrust_R");
  double itae = 0, energy = 0;
  const double dt = 1.0 / kLogRate;
  if (ct >= 0 && cph >= 0 && cn >= 0 && rn >= 0 && tl >= 0 && tr >= 0) {
    const double flight = static_cast<double>(Phase::kFlight);
    for (size_t i = 0; i < L.rows(); ++i) {
      const double TL = std::max(0.0, L.columns[tl][i]), TR = std::max(0.0, L.columns[tr][i]);
      energy += (TL * std::sqrt(TL) + TR * std::sqrt(TR)) * dt;
      if (L.columns[cph][i] != flight) continue;
      const double e = std::sqrt(std::pow(L.columns[cn][i] - L.columns[rn][i], 2) +
                                 std::pow(L.columns[ce][i] - L.columns[re][i], 2) +
                                 std::pow(L.columns[cd][i] - L.columns[rd][i], 2));
      if (std::isfinite(e)) itae += L.columns[ct][i] * e * dt;
    }
  }
  set("itae", itae);
  set("energy", energy);
  return m;
}

Metrics FlyMetricsFromText(const std::string& base_toml, const ScenarioSpec& scenario,
                           const std::vector<Override>& overrides, std::uint64_t seed) {
  SimConfig base;
  if (!base_toml.empty()) LoadToml(base_toml, "sweep base", base);
  // A scenario, wind preset or override path that does not exist is the caller's mistake, not a
  // parameter point the config rejects: it raises instead of passing for a failed flight.
  MakeScenario(scenario.name);
  if (!scenario.wind.empty() && scenario.wind != "base") WindPreset(scenario.wind);
  static const std::set<std::string> kPaths = [] {  // every SimConfig has the same fields
    SimConfig c;
    std::set<std::string> p;
    for (const auto& f : RealConfigFields(c)) p.insert(f.first);
    return p;
  }();
  for (const auto& o : overrides)
    if (!kPaths.count(o.first)) throw ConfigError("override path '" + o.first + "': not a real-valued config path");
  try {
    return FlyMetrics(base, scenario, overrides, seed);
  } catch (const ConfigError&) {
    return FailedMetrics();
  }
}

Objective::Objective(SimConfig base, std::vector<ScenarioSpec> scenarios, std::vector<ConstraintSpec> constraints,
                     double failure_penalty)
    : base_(std::move(base)),
      scenarios_(std::move(scenarios)),
      constraints_(std::move(constraints)),
      penalty_(failure_penalty) {
  for (const auto& s : scenarios_) built_.push_back(MakeScenario(s.name));
}

std::vector<FlightJob> Objective::Jobs(const std::vector<Override>& overrides,
                                       const std::vector<std::uint64_t>& seeds) const {
  std::vector<FlightJob> jobs;
  for (int s = 0; s < static_cast<int>(scenarios_.size()); ++s)
    for (std::uint64_t seed : seeds) jobs.push_back({overrides, s, seed});
  return jobs;
}

std::vector<int> Objective::SetBaseline(const std::vector<Metrics>& flights, int num_seeds,
                                        const std::vector<Metrics>* fallback_means) {
  base_means_.assign(scenarios_.size(), Metrics{});
  std::vector<int> fell_back;
  for (size_t s = 0; s < scenarios_.size(); ++s) {
    int ok = 0;
    for (int k = 0; k < num_seeds; ++k) {
      const Metrics& m = flights[s * num_seeds + k];
      if (m[0] != 1.0) continue;
      ++ok;
      for (int i = 0; i < kNumMetrics; ++i) base_means_[s][i] += m[i];
    }
    if (ok == 0) {
      if (!fallback_means || fallback_means->size() != scenarios_.size())
        throw ConfigError("scenario " + scenarios_[s].name + ": every baseline flight fails; nothing to normalise "
                          "the metrics by (change the base parameters, the wind or the time limit)");
      base_means_[s] = (*fallback_means)[s];
      fell_back.push_back(static_cast<int>(s));
      continue;
    }
    for (int i = 0; i < kNumMetrics; ++i) base_means_[s][i] /= ok;
  }
  has_baseline_ = true;
  base_raw_ = 1.0;
  base_raw_ = RawCost(flights, num_seeds);
  return fell_back;
}

double Objective::FlightCost(int s, const Metrics& m) const {
  // A failure costs at least 1.5 P, a success at most P: a flight that runs to its time limit
  // (progress 1) costs more than any success, and a later failure less than an earlier one.
  if (m[0] != 1.0) return penalty_ * (2.0 - 0.5 * std::clamp(m[1], 0.0, 1.0));
  double sum = 0, wsum = 0;
  for (const auto& [i, w] : scenarios_[s].metrics) {
    const double f = kMetricFloors[i];
    // handover_time is -1 without a pivot: no contribution then
    const double v = std::max(0.0, m[i]), b = std::max(0.0, base_means_[s][i]);
    sum += w * (v + f) / (b + f);
    wsum += w;
  }
  const double c = wsum > 0 ? sum / wsum : 1.0;
  return std::isfinite(c) ? std::min(c, penalty_) : penalty_;
}

double Objective::RawCost(const std::vector<Metrics>& flights, int num_seeds) const {
  double sum = 0, wsum = 0;
  for (size_t s = 0; s < scenarios_.size(); ++s) {
    double c = 0;
    for (int k = 0; k < num_seeds; ++k) c += FlightCost(static_cast<int>(s), flights[s * num_seeds + k]);
    sum += scenarios_[s].weight * c / num_seeds;
    wsum += scenarios_[s].weight;
  }
  return sum / wsum;
}

Evaluation Objective::Reduce(const std::vector<Metrics>& flights, int num_seeds) const {
  Evaluation e;
  e.cost = RawCost(flights, num_seeds) / base_raw_;
  e.flights = flights;
  const int i_success = MetricIndex("success"), i_progress = MetricIndex("progress");
  e.scenario_means.assign(scenarios_.size(), Metrics{});
  e.successes.assign(scenarios_.size(), 0);
  for (size_t s = 0; s < scenarios_.size(); ++s) {
    Metrics& mean = e.scenario_means[s];
    int ok = 0;
    for (int k = 0; k < num_seeds; ++k) {
      const Metrics& m = flights[s * num_seeds + k];
      mean[i_success] += m[i_success] / num_seeds;
      mean[i_progress] += m[i_progress] / num_seeds;
      if (m[0] != 1.0) {
        ++e.failures;
        continue;
      }
      ++ok;
      for (int i = 0; i < kNumMetrics; ++i)
        if (i != i_success && i != i_progress) mean[i] += m[i];
    }
    for (int i = 0; i < kNumMetrics; ++i)
      if (i != i_success && i != i_progress)
        mean[i] = ok > 0 ? mean[i] / ok : std::numeric_limits<double>::quiet_NaN();
    e.successes[s] = ok;
  }
  for (const auto& c : constraints_) {
    double v = -std::numeric_limits<double>::infinity();
    for (size_t s = 0; s < scenarios_.size(); ++s) {
      if (c.scenario >= 0 && c.scenario != static_cast<int>(s)) continue;
      const int ok = e.successes[s];
      double g = e.scenario_means[s][c.metric] - c.max;
      if (ok < num_seeds) {
        // A failed flight violates the constraint: its metric is no measurement to compare.
        const double failed = static_cast<double>(num_seeds - ok) / num_seeds;
        g = (std::isnan(g) ? 0.0 : std::max(g, 0.0)) + failed;
      }
      v = std::max(v, g);
    }
    e.constraints.push_back(v);
  }
  return e;
}

}  // namespace tiltsitter::optim
