#include "tiltsitter/optim/calibration.h"

#include <cmath>
#include <exception>
#include <limits>
#include <map>
#include <set>
#include <tuple>
#include <utility>

#include <nlopt.hpp>
#include <toml++/toml.h>

#include "spec_reader.h"
#include "tiltsitter/model/config_io.h"
#include "tiltsitter/math/rotation.h"
#include "tiltsitter/model/identification.h"

namespace tiltsitter::optim {

namespace {

using internal::AlgorithmChoices;
using internal::FindAlgorithm;
using internal::Num;
using internal::Reader;

constexpr double kMaxAirspeed = 50.0;  // m/s, targets above are outside the model's envelope

std::string Names(const char* const* names, int n) {
  std::string s;
  for (int i = 0; i < n; ++i) s += (s.empty() ? "" : ", ") + std::string(names[i]);
  return s;
}

int IndexOf(const std::string& name, const char* const* names, int n) {
  for (int i = 0; i < n; ++i)
    if (name == names[i]) return i;
  return -1;
}

// `where`: per accepted target, its index in [[targets]] and its table (for messages).
void ReadTargets(Reader& r, const toml::table& doc, std::vector<CalibrationTarget>& out,
                 std::vector<std::pair<size_t, const toml::table*>>& where) {
  const toml::node* n = doc.get("targets");
  const toml::array* a = n ? n->as_array() : nullptr;
  if (!a || a->empty()) {
    r.Error(n, "[[targets]]",
            (n && !a ? Reader::Show(*n) + ": must be an array of tables" : std::string(": missing or empty")) +
                " (at least one [[targets]] table with airspeed, pitch_deg, actuator, row, value)");
    return;
  }
  std::set<std::tuple<double, double, int, int>> seen;
  for (size_t i = 0; i < a->size(); ++i) {
    const std::string P = "targets[" + std::to_string(i) + "].";
    const toml::table* t = (*a)[i].as_table();
    if (!t) {
      r.Error(&(*a)[i], "targets[" + std::to_string(i) + "]", ": must be a table");
      continue;
    }
    r.Keys(*t, P, {"description", "airspeed", "pitch_deg", "actuator", "row", "value", "weight"});
    CalibrationTarget g;
    r.Str(*t, P, "description", g.description);
    bool ok = r.Real(*t, P, "airspeed", g.airspeed, true);
    if (ok && !(g.airspeed >= 0 && g.airspeed <= kMaxAirspeed)) {
      r.Error(t->get("airspeed"), P + "airspeed",
              Reader::Show(*t->get("airspeed")) + ": must be in [0, " + Num(kMaxAirspeed) + "] m/s");
      ok = false;
    }
    if (r.Real(*t, P, "pitch_deg", g.pitch_deg, true)) {
      if (!(g.pitch_deg >= -180 && g.pitch_deg <= 180)) {
        r.Error(t->get("pitch_deg"), P + "pitch_deg", Reader::Show(*t->get("pitch_deg")) + ": must be in [-180, 180] deg");
        ok = false;
      }
    } else {
      ok = false;
    }
    std::string name;
    if (r.Str(*t, P, "actuator", name, true)) {
      g.actuator = IndexOf(name, kActuatorNames, kNumActuators);
      if (g.actuator < 0) {
        r.Error(t->get("actuator"), P + "actuator",
                " = \"" + name + "\": unknown actuator (choices: " + Names(kActuatorNames, kNumActuators) + ")");
        ok = false;
      }
    } else {
      ok = false;
    }
    if (r.Str(*t, P, "row", name, true)) {
      g.row = IndexOf(name, kEffectivenessRows, 4);
      if (g.row < 0) {
        r.Error(t->get("row"), P + "row", " = \"" + name + "\": unknown row (choices: " + Names(kEffectivenessRows, 4) + ")");
        ok = false;
      }
    } else {
      ok = false;
    }
    if (r.Real(*t, P, "value", g.value, true)) {
      if (!(std::abs(g.value) >= kCalibrationMinValue && std::abs(g.value) <= kCalibrationMaxValue)) {
        r.Error(t->get("value"), P + "value",
                Reader::Show(*t->get("value")) + ": |value| must be in [" + Num(kCalibrationMinValue) + ", " +
                    Num(kCalibrationMaxValue) + "] (G's units; the cost compares log(model / target))");
        ok = false;
      }
    } else {
      ok = false;
    }
    if (t->get("weight")) {
      if (!r.Real(*t, P, "weight", g.weight)) {
        ok = false;
      } else if (!(g.weight >= kCalibrationMinWeight && g.weight <= kCalibrationMaxWeight)) {
        r.Error(t->get("weight"), P + "weight",
                Reader::Show(*t->get("weight")) + ": must be in [" + Num(kCalibrationMinWeight) + ", " +
                    Num(kCalibrationMaxWeight) + "]");
        ok = false;
      }
    }
    if (!ok) continue;
    if (!seen.insert({g.airspeed, g.pitch_deg, g.actuator, g.row}).second) {
      r.Error(t, "targets[" + std::to_string(i) + "]",
              ": a second target for " + std::string(kActuatorNames[g.actuator]) + " -> " + kEffectivenessRows[g.row] +
                  " at airspeed " + Num(g.airspeed) + " m/s, pitch " + Num(g.pitch_deg) +
                  " deg (give one target and a weight)");
      continue;
    }
    out.push_back(g);
    where.emplace_back(i, t);
  }
}

}  // namespace

CalibrationSpec LoadCalibration(const std::string& text, const std::string& origin,
                                const CalibrationOverrides& overrides) {
  const toml::table doc = internal::ParseDocument(text, origin);
  Reader r(origin);
  CalibrationSpec s;
  s.origin = origin;
  r.Keys(doc, "", {"fit", "params", "targets"});

  // [fit] (optional)
  if (const toml::node* fn = doc.get("fit")) {
    if (const toml::table* f = fn->as_table()) {
      const std::string P = "fit.";
      r.Keys(*f, P, {"base", "algorithm", "maxeval", "xtol", "seed"});
      if (overrides.base.empty()) {
        internal::ReadBase(r, *f, P, s.base_path, s.base_toml, s.base);
      } else {
        std::string replaced;  // --params replaces it: the file it names is not read
        r.Str(*f, P, "base", replaced);
      }
      if (r.Str(*f, P, "algorithm", s.algorithm) && !FindAlgorithm(s.algorithm))
        r.Error(f->get("algorithm"), P + "algorithm",
                " = \"" + s.algorithm + "\": unknown (choices: " + AlgorithmChoices() + ")");
      std::int64_t iv;
      if (r.Int(*f, P, "maxeval", iv, 1, 1000000)) s.maxeval = static_cast<int>(iv);
      if (r.Int(*f, P, "seed", iv, 0, std::numeric_limits<std::int64_t>::max())) s.seed = static_cast<std::uint64_t>(iv);
      double dv;
      if (r.Real(*f, P, "xtol", dv)) {
        if (!(dv >= 0 && dv < 1))
          r.Error(f->get("xtol"), P + "xtol", Reader::Show(*f->get("xtol")) + ": must be in [0, 1) (unit-cube step; 0: maxeval only)");
        else
          s.xtol = dv;
      }
    } else {
      r.Error(fn, "fit", Reader::Show(*fn) + ": must be a table (base, algorithm, maxeval, xtol, seed)");
    }
  }
  if (!overrides.base.empty()) {
    s.base_path = overrides.base;
    s.base = SimConfig{};
    try {
      s.base_toml = ReadTextFile(s.base_path);
      LoadToml(s.base_toml, s.base_path, s.base);
      Validate(s.base, s.base_path);
    } catch (const ConfigError& e) {
      r.errors.push_back("command line: --params = \"" + s.base_path + "\": " + e.what());
    }
  }
  if (!overrides.algorithm.empty()) {
    s.algorithm = overrides.algorithm;
    if (!FindAlgorithm(s.algorithm))
      r.errors.push_back("command line: --algorithm = \"" + s.algorithm + "\": unknown (choices: " + AlgorithmChoices() + ")");
  }
  if (overrides.maxeval) {
    if (*overrides.maxeval < 1 || *overrides.maxeval > 1000000)
      r.errors.push_back("command line: --maxeval = " + std::to_string(*overrides.maxeval) + ": must be in [1, 1000000]");
    else
      s.maxeval = *overrides.maxeval;
  }

  s.space = internal::ReadParams(r, doc, s.base);
  const toml::table* pt = doc["params"].as_table();
  if (s.algorithm == "LN_BOBYQA" && pt && pt->size() == 1)
    r.errors.push_back(origin + ": algorithm = \"LN_BOBYQA\": needs at least 2 parameters (use LN_SBPLX or LN_COBYLA for one)");
  std::vector<std::pair<size_t, const toml::table*>> target_where;
  ReadTargets(r, doc, s.targets, target_where);
  if (r.errors.empty()) {
    // The start must be a valid configuration as a whole (cross-field rules).
    try {
      const SimConfig start = ApplyOverrides(s.base, s.space.Overrides(s.space.Initial()), origin);
      // Every target is taken at a trim point: one that no thrust balances is no operating point.
      const AeroModel model(start.airframe);
      std::set<std::pair<double, double>> points;
      for (size_t k = 0; k < s.targets.size(); ++k) {
        const auto& g = s.targets[k];
        if (!points.insert({g.airspeed, g.pitch_deg}).second) continue;
        if (SolveTrim(model, g.airspeed, g.pitch_deg * kDegToRad).balanced) continue;
        // Named at the first target of the point.
        r.Error(target_where[k].second, "targets[" + std::to_string(target_where[k].first) + "]",
                ": airspeed = " + Num(g.airspeed) + " m/s, pitch_deg = " + Num(g.pitch_deg) +
                    ": no trim at the initial parameters (no thrust in [0, " + Num(start.airframe.rotor.max_thrust()) +
                    "] N per rotor balances " + (g.airspeed < 1.0 ? "the weight" : "the force along the flight path") +
                    " there)");
      }
    } catch (const ConfigError& e) {
      r.errors.push_back(origin + ": [params] initial point rejected: " + e.what());
    }
  }
  r.ThrowIfErrors();
  return s;
}

CalibrationSpec LoadCalibrationFile(const std::string& path, const CalibrationOverrides& overrides) {
  return LoadCalibration(ReadTextFile(path), path, overrides);
}

namespace {

// Entries of G at the targets, one trim per distinct operating point. With `require_trim`, empty as
// soon as a point has no trim (no thrust in [0, max] balances it): no operating point to take G at.
std::vector<double> ValuesAtTrims(const SimConfig& config, const std::vector<CalibrationTarget>& targets,
                                  bool require_trim) {
  const AeroModel model(config.airframe);
  std::map<std::pair<double, double>, std::pair<TrimPoint, std::map<int, Eigen::Vector4d>>> points;
  std::vector<double> out;
  out.reserve(targets.size());
  for (const auto& g : targets) {
    auto it = points.find({g.airspeed, g.pitch_deg});
    if (it == points.end()) {
      TrimPoint trim = SolveTrim(model, g.airspeed, g.pitch_deg * kDegToRad);
      if (require_trim && !trim.balanced) return {};
      it = points.emplace(std::make_pair(g.airspeed, g.pitch_deg),
                          std::make_pair(std::move(trim), std::map<int, Eigen::Vector4d>{})).first;
    }
    auto& [trim, columns] = it->second;
    auto c = columns.find(g.actuator);
    if (c == columns.end()) c = columns.emplace(g.actuator, EffectivenessColumn(model, trim, g.actuator)).first;
    out.push_back(c->second[g.row]);
  }
  return out;
}

}  // namespace

std::vector<double> CalibrationModelValues(const SimConfig& config, const std::vector<CalibrationTarget>& targets) {
  return ValuesAtTrims(config, targets, false);
}

double CalibrationResidual(double model, double target) {
  if (!std::isfinite(model) || !std::isfinite(target) || target == 0) return kCalibrationRejectedResidual;
  // model / target overflows for a large model over a small target: then both logs apart.
  const double ratio = model / target;
  const double log_target = std::log(std::abs(target));
  if (ratio > kCalibrationMinRatio)
    return std::isfinite(ratio) ? std::log(ratio) : std::log(std::abs(model)) - log_target;
  // log(min) - log(1 + (min - ratio) / min) = 2 log(min) - log(2 min - ratio).
  const double log_far = std::isfinite(ratio) ? std::log(2.0 * kCalibrationMinRatio - ratio)
                                              : std::log(std::abs(2.0 * kCalibrationMinRatio * target - model)) - log_target;
  return 2.0 * std::log(kCalibrationMinRatio) - log_far;
}

double CalibrationCost(const std::vector<double>& model, const std::vector<CalibrationTarget>& targets) {
  double c = 0;
  for (size_t i = 0; i < targets.size(); ++i) {
    const double r = CalibrationResidual(model[i], targets[i].value);
    c += targets[i].weight * r * r;
  }
  return c;
}

namespace {

double RejectedCost(const std::vector<CalibrationTarget>& targets) {
  double w = 0;
  for (const auto& g : targets) w += g.weight;
  return w * kCalibrationRejectedResidual * kCalibrationRejectedResidual;
}

// Model values at x, or empty if the config rejects x or a target's operating point has no trim there.
std::vector<double> ModelAt(const CalibrationSpec& spec, const std::vector<double>& x) {
  SimConfig c;
  try {
    c = ApplyOverrides(spec.base, spec.space.Overrides(x), spec.origin);
  } catch (const ConfigError&) {
    return {};
  }
  return ValuesAtTrims(c, spec.targets, true);
}

double CostOf(const CalibrationSpec& spec, const std::vector<double>& model) {
  if (model.empty()) return RejectedCost(spec.targets);
  const double c = CalibrationCost(model, spec.targets);
  return std::isfinite(c) ? c : RejectedCost(spec.targets);
}

struct FitData {
  const CalibrationSpec* spec;
  int evaluations = 0;
  bool budget_spent = false;  // stopped here at maxeval
  bool found = false;         // best_x holds an evaluated point the model accepts (config valid, every trim)
  std::vector<double> best_x;
  double best_cost = 0;
  std::exception_ptr error;
  nlopt::opt* opt = nullptr;
};

double FitObjective(unsigned n, const double* u, double*, void* data) {
  FitData& d = *static_cast<FitData*>(data);
  try {
    // Some global algorithms (GN_CRS2_LM's initial population) overrun NLopt's maxeval.
    if (d.evaluations >= d.spec->maxeval) {
      d.budget_spent = true;
      d.opt->force_stop();
      return RejectedCost(d.spec->targets);
    }
    const std::vector<double> x = d.spec->space.FromUnit(std::vector<double>(u, u + n));
    const std::vector<double> model = ModelAt(*d.spec, x);
    const double c = CostOf(*d.spec, model);
    ++d.evaluations;
    // A rejected point (the config refuses it, a target has no trim) is never the fit.
    if (!model.empty() && std::isfinite(CalibrationCost(model, d.spec->targets)) && (!d.found || c < d.best_cost)) {
      d.found = true;
      d.best_cost = c;
      d.best_x = x;
    }
    return c;
  } catch (...) {
    if (!d.error) d.error = std::current_exception();
    d.opt->force_stop();
    return RejectedCost(d.spec->targets);
  }
}

}  // namespace

double CalibrationCostAt(const CalibrationSpec& spec, const std::vector<double>& x) {
  return CostOf(spec, ModelAt(spec, x));
}

CalibrationResult Calibrate(const CalibrationSpec& spec) {
  const internal::AlgorithmInfo* info = FindAlgorithm(spec.algorithm);
  if (!info) throw ConfigError(spec.origin + ": algorithm = \"" + spec.algorithm + "\": unknown");
  const int n = spec.space.size();
  nlopt::opt opt(info->alg, n);
  opt.set_lower_bounds(std::vector<double>(n, 0.0));
  opt.set_upper_bounds(std::vector<double>(n, 1.0));
  opt.set_maxeval(spec.maxeval);
  if (spec.xtol > 0) opt.set_xtol_abs(spec.xtol);
  if (info->alg == nlopt::G_MLSL_LDS) {
    nlopt::opt local(n >= 2 ? nlopt::LN_BOBYQA : nlopt::LN_SBPLX, n);
    if (spec.xtol > 0) local.set_xtol_abs(spec.xtol);
    opt.set_local_optimizer(local);
  }
  // Initial step: a tenth of the cube (derivative-free local methods).
  if (info->local) opt.set_initial_step(std::vector<double>(n, 0.1));
  nlopt::srand(spec.seed);
  FitData d;
  d.spec = &spec;
  d.opt = &opt;
  opt.set_min_objective(FitObjective, &d);

  CalibrationResult res;
  res.initial_x = spec.space.Initial();
  res.initial_model = ModelAt(spec, res.initial_x);
  res.initial_cost = CostOf(spec, res.initial_model);
  std::vector<double> u = spec.space.ToUnit(res.initial_x);
  const nlopt::result r = internal::Optimize(opt, u);
  if (d.error) std::rethrow_exception(d.error);
  res.stop_reason = internal::ResultName(d.budget_spent ? nlopt::MAXEVAL_REACHED : r);
  res.evaluations = d.evaluations;
  // The start is a candidate too (LoadCalibration checked it is valid and trimmed): a fit never ends
  // worse than where it began (a start a bound's step away is moved before it is evaluated, and
  // GN_DIRECT_L starts at the centre of the box); on a tie the start is kept.
  res.kept_start = !(d.found && d.best_cost < res.initial_cost);
  res.x = res.kept_start ? res.initial_x : d.best_x;
  res.model = res.kept_start ? res.initial_model : ModelAt(spec, res.x);
  res.cost = res.kept_start ? res.initial_cost : CostOf(spec, res.model);
  return res;
}

std::string FittedToml(const CalibrationSpec& spec, const std::vector<double>& x, const std::string& header) {
  return ParameterFileToml(spec.base_toml, spec.base_path, spec.base, spec.space.Overrides(x), header, "fitted.toml");
}

}  // namespace tiltsitter::optim
