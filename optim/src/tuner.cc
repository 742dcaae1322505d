#include "tiltsitter/optim/tuner.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include <nlopt.hpp>
#include <toml++/toml.h>

#include "spec_reader.h"
#include "tiltsitter/model/config_io.h"
#include "tiltsitter/model/wind.h"

namespace tiltsitter::optim {

namespace {

using internal::AlgorithmChoices;
using internal::AlgorithmInfo;
using internal::FindAlgorithm;
using internal::Num;
using internal::Reader;
using internal::ResultName;

// splitmix64: the start points (independent of NLopt's generator).
std::uint64_t SplitMix(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace

std::vector<std::string> TunerAlgorithms() {
  std::vector<std::string> v;
  for (const auto& a : internal::Algorithms()) v.emplace_back(a.name);
  return v;
}

bool AlgorithmTakesConstraints(const std::string& name) {
  const AlgorithmInfo* a = FindAlgorithm(name);
  return a && a->constraints;
}

SweepSpec LoadSweep(const std::string& text, const std::string& origin) {
  const toml::table doc = internal::ParseDocument(text, origin);
  Reader r(origin);
  SweepSpec s;
  s.origin = origin;
  r.Keys(doc, "", {"sweep", "params", "scenarios", "constraints"});

  // [sweep]
  const toml::table* sw = doc["sweep"].as_table();
  if (!sw) {
    r.Error(nullptr, "[sweep]", ": missing table (algorithm, seeds, budget)");
    sw = &doc;  // keep reading nothing
  } else {
    const std::string P = "sweep.";
    r.Keys(*sw, P, {"name", "description", "base", "algorithm", "local_algorithm", "maxeval", "maxtime",
                    "local_maxeval", "starts", "start_seed", "xtol_rel", "ftol_rel", "population",
                    "failure_penalty", "tuning_seeds", "heldout_seeds"});
    r.Str(*sw, P, "name", s.name);
    r.Str(*sw, P, "description", s.description);
    internal::ReadBase(r, *sw, P, s.base_path, s.base_toml, s.base);
    if (r.Str(*sw, P, "algorithm", s.algorithm) && !FindAlgorithm(s.algorithm))
      r.Error(sw->get("algorithm"), "sweep.algorithm", " = \"" + s.algorithm + "\": unknown (choices: " + AlgorithmChoices() + ")");
    if (r.Str(*sw, P, "local_algorithm", s.local_algorithm)) {
      const AlgorithmInfo* a = FindAlgorithm(s.local_algorithm);
      if (!a || !a->local)
        r.Error(sw->get("local_algorithm"), "sweep.local_algorithm",
                " = \"" + s.local_algorithm + "\": unknown local algorithm (choices: " + AlgorithmChoices(true) + ")");
      else if (s.algorithm != "G_MLSL_LDS")
        r.Error(sw->get("local_algorithm"), "sweep.local_algorithm",
                " = \"" + s.local_algorithm + "\": only used by algorithm = \"G_MLSL_LDS\"");
    }
    if (s.algorithm == "G_MLSL_LDS" && s.local_algorithm.empty()) s.local_algorithm = "LN_BOBYQA";
    std::int64_t iv;
    if (r.Int(*sw, P, "maxeval", iv, 1, 1000000)) s.maxeval = static_cast<int>(iv);
    if (r.Int(*sw, P, "local_maxeval", iv, 0, 1000000)) s.local_maxeval = static_cast<int>(iv);
    if (r.Int(*sw, P, "starts", iv, 1, 1000)) s.starts = static_cast<int>(iv);
    if (r.Int(*sw, P, "start_seed", iv, 0, std::numeric_limits<std::int64_t>::max())) s.start_seed = iv;
    if (r.Int(*sw, P, "population", iv, 0, 100000)) s.population = static_cast<int>(iv);
    double dv;
    if (r.Real(*sw, P, "maxtime", dv)) {
      if (dv < 0) r.Error(sw->get("maxtime"), "sweep.maxtime", " = " + Num(dv) + ": must be >= 0 (0: no limit)");
      else s.maxtime = dv;
    }
    if (r.Real(*sw, P, "xtol_rel", dv)) {
      if (dv < 0) r.Error(sw->get("xtol_rel"), "sweep.xtol_rel", " = " + Num(dv) + ": must be >= 0");
      else s.xtol_rel = dv;
    }
    if (r.Real(*sw, P, "ftol_rel", dv)) {
      if (dv < 0) r.Error(sw->get("ftol_rel"), "sweep.ftol_rel", " = " + Num(dv) + ": must be >= 0");
      else s.ftol_rel = dv;
    }
    if (r.Real(*sw, P, "failure_penalty", dv)) {
      // Bounded above so a failed flight's cost, P (2 - progress / 2) x the scenario weights, stays
      // finite (1e308 recorded inf in history.csv, which no resume reads).
      if (!(dv > 1 && dv <= 1e6))
        r.Error(sw->get("failure_penalty"), "sweep.failure_penalty", " = " + Num(dv) + ": must be in (1, 1e6]");
      else s.failure_penalty = dv;
    }
    r.Seeds(*sw, P, "tuning_seeds", s.tuning_seeds);
    r.Seeds(*sw, P, "heldout_seeds", s.heldout_seeds);
    for (std::uint64_t h : s.heldout_seeds)
      if (std::find(s.tuning_seeds.begin(), s.tuning_seeds.end(), h) != s.tuning_seeds.end())
        r.Error(sw->get("heldout_seeds"), "sweep.heldout_seeds",
                " contains " + std::to_string(h) + ": held-out seeds must not be tuning seeds");
  }

  // [params.NAME]
  s.space = internal::ReadParams(r, doc, s.base);
  const toml::table* pt = doc["params"].as_table();

  // [scenarios.NAME]
  const toml::table* st = doc["scenarios"].as_table();
  std::map<std::string, int> scenario_index;
  if (!st || st->empty()) {
    r.Error(doc.get("scenarios"), "[scenarios]", ": missing or empty (at least one [scenarios.NAME] table with metrics)");
  } else {
    for (auto&& [k, v] : *st) {
      const std::string name(k.str());
      const std::string P = "scenarios." + name + ".";
      const toml::table* t = v.as_table();
      if (!t) {
        r.Error(&v, "scenarios." + name, ": must be a table (weight, wind, max_time, metrics)");
        continue;
      }
      r.Keys(*t, P, {"weight", "wind", "max_time", "metrics"});
      ScenarioSpec sc;
      sc.name = name;
      Scenario built;
      try {
        built = MakeScenario(name);
      } catch (const ConfigError& e) {
        r.Error(&v, "scenarios." + name, std::string(": ") + e.what());
        continue;
      }
      double dv;
      if (r.Real(*t, P, "weight", dv)) {
        if (!(dv > 0)) r.Error(t->get("weight"), P + "weight", " = " + Num(dv) + ": must be > 0");
        else sc.weight = dv;
      }
      if (r.Real(*t, P, "max_time", dv)) {
        if (!(dv > 0 && dv <= kMaxFlightTime))
          r.Error(t->get("max_time"), P + "max_time", " = " + Num(dv) + ": must be in (0, " + Num(kMaxFlightTime) + "] s");
        else sc.max_time = dv;
      }
      if (r.Str(*t, P, "wind", sc.wind) && sc.wind != "base") {
        try {
          WindPreset(sc.wind);
        } catch (const std::exception& e) {
          r.Error(t->get("wind"), P + "wind", " = \"" + sc.wind + "\": " + e.what() + " (or \"base\": the base file's wind)");
        }
      }
      const toml::table* mt = t->get("metrics") ? t->get("metrics")->as_table() : nullptr;
      if (!mt || mt->empty()) {
        r.Error(t->get("metrics") ? t->get("metrics") : t, P + "metrics",
                ": must be a non-empty table metric = weight");
      } else {
        for (auto&& [mk, mv] : *mt) {
          const std::string mn(mk.str());
          const int idx = MetricIndex(mn);
          std::string list;
          for (const char* n : kMetricNames) list += (list.empty() ? "" : ", ") + std::string(n);
          if (idx < 0 || mn == "success" || mn == "progress") {
            r.Error(&mv, P + "metrics." + mn, ": unknown metric (choices: " + list.substr(list.find("pos_")) + ")");
            continue;
          }
          if ((mn == "overshoot_deg" || mn == "handover_time") && !built.on_ground) {
            r.Error(&mv, P + "metrics." + mn, ": scenario " + name + " has no pivot take-off");
            continue;
          }
          double w;
          if (!r.Real(*mt, P + "metrics.", mn.c_str(), w)) continue;
          if (!(w > 0)) {
            r.Error(&mv, P + "metrics." + mn, " = " + Num(w) + ": weight must be > 0");
            continue;
          }
          sc.metrics.emplace_back(idx, w);
        }
      }
      scenario_index[name] = static_cast<int>(s.scenarios.size());
      s.scenarios.push_back(sc);
    }
  }

  // [constraints.NAME]
  if (const toml::node* cn = doc.get("constraints")) {
    const toml::table* ct = cn->as_table();
    if (!ct) {
      r.Error(cn, "constraints", ": must be a table of [constraints.NAME] tables");
    } else {
      for (auto&& [k, v] : *ct) {
        const std::string P = "constraints." + std::string(k.str()) + ".";
        const toml::table* t = v.as_table();
        if (!t) {
          r.Error(&v, "constraints." + std::string(k.str()), ": must be a table (metric, max, scenario)");
          continue;
        }
        r.Keys(*t, P, {"metric", "max", "scenario"});
        ConstraintSpec c;
        c.name = std::string(k.str());
        std::string metric, scen;
        bool ok = r.Str(*t, P, "metric", metric, true);
        if (ok && ((c.metric = MetricIndex(metric)) < 0)) {
          r.Error(t->get("metric"), P + "metric", " = \"" + metric + "\": unknown metric");
          ok = false;
        }
        ok = r.Real(*t, P, "max", c.max, true) & ok;
        if (r.Str(*t, P, "scenario", scen)) {
          auto it = scenario_index.find(scen);
          if (it == scenario_index.end()) {
            r.Error(t->get("scenario"), P + "scenario", " = \"" + scen + "\": not one of the sweep's scenarios");
            ok = false;
          } else {
            c.scenario = it->second;
          }
        }
        if (ok) s.constraints.push_back(c);
      }
      if (!ct->empty() && !AlgorithmTakesConstraints(s.algorithm))
        r.Error(cn, "constraints", ": algorithm = \"" + s.algorithm +
                "\" takes no constraints (use LN_COBYLA or GN_ISRES)");
    }
  }
  // A deterministic algorithm that ignores the start point would repeat start 0's search in every start.
  if (const AlgorithmInfo* a = FindAlgorithm(s.algorithm); a && !a->uses_start && s.starts > 1)
    r.Error(sw->get("starts"), "sweep.starts",
            " = " + std::to_string(s.starts) + ": algorithm = \"" + s.algorithm +
                "\" ignores the start point and draws no random numbers, so every start would repeat the same "
                "search (use starts = 1)");
  // A scenario that flies a wind preset replaces the base's [wind] (FlyMetrics): wind.* would change no flight.
  auto preset_scenarios = [&] {
    std::string list;
    for (const auto& sc : s.scenarios)
      if (sc.wind != "base")
        list += (list.empty() ? "" : ", ") + sc.name + " (" +
                (sc.wind.empty() ? "\"" + MakeScenario(sc.name).default_wind + "\", its default" : "\"" + sc.wind + "\"") +
                ")";
    return list;
  };
  if (pt)
    for (const auto& p : s.space.params()) {
      if (p.path.rfind("wind.", 0) != 0) continue;
      const std::string presets = preset_scenarios();
      if (presets.empty()) continue;
      const toml::table* t = (*pt)[p.name].as_table();
      r.Error(t ? t->get("path") : nullptr, "params." + p.name + ".path",
              " = \"" + p.path + "\": has no effect: scenario(s) " + presets +
                  " fly a wind preset, which replaces the base's [wind]; tune wind.* only with wind = \"base\" in "
                  "every scenario");
    }
  if (r.errors.empty() && !s.base_toml.empty() && !s.scenarios.empty()) {
    const toml::table base_doc = internal::ParseDocument(s.base_toml, s.base_path);
    const std::string presets = preset_scenarios();
    bool all_presets = true;
    for (const auto& sc : s.scenarios) all_presets = all_presets && sc.wind != "base";
    if (base_doc.contains("wind") && all_presets)
      s.notes.push_back(s.base_path + ": its [wind] is flown by no scenario: " + presets +
                        " fly a wind preset (wind = \"base\" in a scenario flies the base's wind)");
  }
  if (s.algorithm == "LN_BOBYQA" && pt && pt->size() == 1)
    r.Error(sw ? sw->get("algorithm") : nullptr, "sweep.algorithm",
            " = \"LN_BOBYQA\": needs at least 2 parameters (use LN_SBPLX or LN_COBYLA for one)");
  r.ThrowIfErrors();
  return s;
}

SweepSpec LoadSweepFile(const std::string& path) { return LoadSweep(ReadTextFile(path), path); }

Tuner::Tuner(SweepSpec spec, int threads)
    : spec_(std::move(spec)),
      objective_(spec_.base, spec_.scenarios, spec_.constraints, spec_.failure_penalty),
      pool_(nullptr) {
  if (threads < 1 || threads > kMaxTunerThreads)
    throw std::invalid_argument("threads = " + std::to_string(threads) + ": must be in [1, " +
                                std::to_string(kMaxTunerThreads) + "]");
  pool_ = std::make_unique<ThreadPool>(threads);
  runner_ = [this](const std::vector<FlightJob>& jobs) { return RunLocal(jobs); };
}

std::vector<Metrics> Tuner::RunLocal(const std::vector<FlightJob>& jobs) {
  std::vector<Metrics> out(jobs.size());
  pool_->ParallelFor(jobs.size(), [&](std::size_t i) {
    try {
      out[i] = FlyMetrics(spec_.base, spec_.scenarios[jobs[i].scenario], jobs[i].overrides, jobs[i].seed);
    } catch (const ConfigError&) {
      out[i] = FailedMetrics();
    }
  });
  return out;
}

std::vector<Metrics> Tuner::Baseline() {
  const std::vector<Metrics> f = runner_(objective_.Jobs({}, spec_.tuning_seeds));
  try {
    objective_.SetBaseline(f, static_cast<int>(spec_.tuning_seeds.size()));
  } catch (const ConfigError& e) {
    // The sweep file whose [scenarios.X] and tuning_seeds gave those flights.
    throw ConfigError(spec_.origin + ": " + e.what() + " (on the " + std::to_string(spec_.tuning_seeds.size()) +
                      " tuning_seeds)");
  }
  baseline_eval_ = objective_.Reduce(f, static_cast<int>(spec_.tuning_seeds.size()));
  return f;
}

Evaluation Tuner::Evaluate(const std::vector<double>& x) {
  if (!objective_.has_baseline()) throw std::logic_error("Tuner::Evaluate: Baseline() first (the costs are relative to it)");
  const auto jobs = objective_.Jobs(spec_.space.Overrides(x), spec_.tuning_seeds);
  const auto flights = runner_(jobs);
  if (flights.size() != jobs.size()) throw std::runtime_error("flight runner returned a wrong number of results");
  return objective_.Reduce(flights, static_cast<int>(spec_.tuning_seeds.size()));
}

std::vector<double> Tuner::StartPoint(int s) const {
  if (s < 0 || s >= spec_.starts)
    throw std::invalid_argument("start " + std::to_string(s) + ": the sweep has starts 0 to " +
                                std::to_string(spec_.starts - 1));
  if (s == 0) return spec_.space.Initial();
  std::uint64_t state = spec_.start_seed * 0x100000001B3ull + static_cast<std::uint64_t>(s);
  std::vector<double> u(spec_.space.size());
  for (auto& v : u) v = static_cast<double>(SplitMix(state) >> 11) * 0x1.0p-53;
  return spec_.space.FromUnit(u);
}

namespace {

// The prefix of an error about a recorded evaluation: where it was read from, else "history".
std::string HistoryWhere(const EvalRecord& r) { return (r.where.empty() ? std::string("history") : r.where) + ": "; }

struct RunData {
  Tuner* tuner;
  int start;
  int next = 0;
  const std::map<std::pair<int, int>, const EvalRecord*>* recorded;
  const std::function<void(const EvalRecord&)>* on_eval;
  std::vector<EvalRecord>* all;
  std::vector<double> last_u;
  Evaluation last;
  std::exception_ptr error;
  nlopt::opt* opt = nullptr;
};

const Evaluation& EvaluateAt(RunData& d, const double* u) {
  const int n = d.tuner->spec().space.size();
  std::vector<double> uv(u, u + n);
  if (!d.last_u.empty() && uv == d.last_u) return d.last;
  const std::vector<double> x = d.tuner->spec().space.FromUnit(uv);
  EvalRecord rec;
  rec.start = d.start;
  rec.eval = d.next++;
  rec.x = x;
  auto it = d.recorded->find({rec.start, rec.eval});
  if (it != d.recorded->end()) {
    if (it->second->x != x) {
      const auto& params = d.tuner->spec().space.params();
      std::string diff;
      for (size_t i = 0; i < x.size() && i < it->second->x.size() && i < params.size(); ++i)
        if (it->second->x[i] != x[i]) {
          diff = ": " + params[i].name + " (" + params[i].path + ") recorded " + ShortestDecimal(it->second->x[i]) +
                 ", now " + ShortestDecimal(x[i]);
          break;
        }
      std::string msg = HistoryWhere(*it->second) + "start " + std::to_string(rec.start) + ", evaluation " + std::to_string(rec.eval) +
                        " was recorded at a different point" + diff +
                        " (the file was edited, comes from another sweep, or the sweep or the code changed); run "
                        "without --resume in a new directory";
      throw ConfigError(msg);
    }
    rec = *it->second;
    rec.replayed = true;
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    rec.result = d.tuner->Evaluate(x);
    rec.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rec.feasible = true;
    for (double g : rec.result.constraints) rec.feasible = rec.feasible && g <= 0;
    (*d.on_eval)(rec);
  }
  d.all->push_back(rec);
  d.last_u = uv;
  d.last = rec.result;
  return d.last;
}

double ObjectiveFn(unsigned, const double* u, double*, void* data) {
  RunData& d = *static_cast<RunData*>(data);
  try {
    return EvaluateAt(d, u).cost;
  } catch (...) {
    if (!d.error) d.error = std::current_exception();
    d.opt->force_stop();
    return 1e300;
  }
}

struct ConstraintData {
  RunData* run;
  int index;
};

double ConstraintFn(unsigned, const double* u, double*, void* data) {
  ConstraintData& c = *static_cast<ConstraintData*>(data);
  try {
    return EvaluateAt(*c.run, u).constraints[c.index];
  } catch (...) {
    if (!c.run->error) c.run->error = std::current_exception();
    c.run->opt->force_stop();
    return 0;
  }
}

}  // namespace

void Tuner::CheckRecorded(EvalRecord& r) const {
  const std::string at = HistoryWhere(r);
  const std::string rule = ": the file was edited or comes from another sweep (use another --out)";
  const int ns = static_cast<int>(spec_.tuning_seeds.size());
  const size_t n_flights = spec_.scenarios.size() * spec_.tuning_seeds.size();
  if (r.result.flights.size() != n_flights)
    throw ConfigError(at + "start " + std::to_string(r.start) + ", evaluation " + std::to_string(r.eval) + " records " +
                      std::to_string(r.result.flights.size()) + " flights, the sweep flies " +
                      std::to_string(n_flights) + " per evaluation (scenarios x tuning seeds)" + rule);
  // Everything else of the row is derived from its flights by the code a live run costs them with
  // (under this sweep's weights, failure penalty and the baseline flown now): it must come out
  // bit for bit (history.csv holds every number with all digits).
  const Evaluation e = objective_.Reduce(r.result.flights, ns);
  auto same = [](double a, double b) {
    return (std::isnan(a) && std::isnan(b)) || std::memcmp(&a, &b, sizeof a) == 0;
  };
  auto refuse = [&](const std::string& field, const std::string& recorded, const std::string& derived,
                    const std::string& how = "") {
    throw ConfigError(at + field + " = " + recorded + ", but the recorded flights (the <scenario>.seed<N>.<metric> "
                      "columns) give " + derived + how + rule);
  };
  if (!same(r.result.cost, e.cost))
    refuse("cost", ShortestDecimal(r.result.cost), ShortestDecimal(e.cost),
           " under this sweep's weights, failure penalty and baseline");
  if (r.result.scenario_means.size() != e.scenario_means.size())
    throw ConfigError(at + "records the means of " + std::to_string(r.result.scenario_means.size()) +
                      " scenarios, the sweep has " + std::to_string(e.scenario_means.size()) + rule);
  for (size_t s = 0; s < e.scenario_means.size(); ++s)
    for (int i = 0; i < kNumMetrics; ++i)
      if (!same(r.result.scenario_means[s][i], e.scenario_means[s][i]))
        refuse(spec_.scenarios[s].name + "." + kMetricNames[i], ShortestDecimal(r.result.scenario_means[s][i]),
               ShortestDecimal(e.scenario_means[s][i]));
  if (r.result.constraints.size() != e.constraints.size())
    throw ConfigError(at + "records " + std::to_string(r.result.constraints.size()) + " constraint values, the sweep has " +
                      std::to_string(e.constraints.size()) + " constraints" + rule);
  bool feasible = true;
  for (size_t i = 0; i < e.constraints.size(); ++i) {
    if (!same(r.result.constraints[i], e.constraints[i]))
      refuse("g_" + spec_.constraints[i].name, ShortestDecimal(r.result.constraints[i]),
             ShortestDecimal(e.constraints[i]), " under this sweep's constraints");
    feasible = feasible && e.constraints[i] <= 0;
  }
  if (r.result.failures != e.failures)
    refuse("failures", std::to_string(r.result.failures), std::to_string(e.failures));
  if (r.feasible != feasible) refuse("feasible", r.feasible ? "1" : "0", feasible ? "1" : "0");
  r.result = e;  // the same numbers, with the per-scenario successes
}

TuneResult Tuner::Run(const std::vector<EvalRecord>& history_in,
                      const std::function<void(const EvalRecord&)>& on_eval) {
  if (!objective_.has_baseline()) throw std::logic_error("Tuner::Run: Baseline() first");
  // Every recorded row must be one this sweep makes, and say what its flights give: checked (and
  // refused at the row's own line) before anything flies.
  std::vector<EvalRecord> history(history_in);
  std::map<std::pair<int, int>, const EvalRecord*> recorded;
  for (auto& r : history) {
    if (r.start < 0 || r.start >= spec_.starts)
      throw ConfigError(HistoryWhere(r) + "start " + std::to_string(r.start) + " is not a start of this sweep (starts = " +
                        std::to_string(spec_.starts) + ")");
    if (r.eval < 0 || r.eval >= spec_.maxeval)
      throw ConfigError(HistoryWhere(r) + "eval = " + std::to_string(r.eval) + ": not an evaluation of this sweep (a "
                        "start makes evaluations 0 to maxeval - 1 = " + std::to_string(spec_.maxeval - 1) +
                        "): the file was edited or comes from another sweep (use another --out)");
    if (static_cast<int>(r.x.size()) != spec_.space.size())
      throw ConfigError(HistoryWhere(r) + "start " + std::to_string(r.start) + ", evaluation " + std::to_string(r.eval) +
                        " has " + std::to_string(r.x.size()) + " parameters, the sweep " +
                        std::to_string(spec_.space.size()));
    if (!recorded.emplace(std::make_pair(r.start, r.eval), &r).second)
      throw ConfigError(HistoryWhere(r) + "start " + std::to_string(r.start) + ", evaluation " + std::to_string(r.eval) +
                        " is recorded twice");
    CheckRecorded(r);
  }
  const int n = spec_.space.size();
  const AlgorithmInfo* info = FindAlgorithm(spec_.algorithm);
  if (!info) throw ConfigError("algorithm " + spec_.algorithm + ": unknown");
  std::vector<EvalRecord> all;
  TuneResult res;
  for (int s = 0; s < spec_.starts; ++s) {
    nlopt::opt opt(info->alg, n);
    opt.set_lower_bounds(std::vector<double>(n, 0.0));
    opt.set_upper_bounds(std::vector<double>(n, 1.0));
    opt.set_maxeval(spec_.maxeval);
    if (spec_.maxtime > 0) opt.set_maxtime(spec_.maxtime);
    if (spec_.xtol_rel > 0) opt.set_xtol_rel(spec_.xtol_rel);
    if (spec_.ftol_rel > 0) opt.set_ftol_rel(spec_.ftol_rel);
    if (spec_.population > 0) opt.set_population(spec_.population);
    if (info->alg == nlopt::G_MLSL_LDS) {
      nlopt::opt local(FindAlgorithm(spec_.local_algorithm)->alg, n);
      if (spec_.xtol_rel > 0) local.set_xtol_rel(spec_.xtol_rel);
      if (spec_.ftol_rel > 0) local.set_ftol_rel(spec_.ftol_rel);
      if (spec_.local_maxeval > 0) local.set_maxeval(spec_.local_maxeval);
      opt.set_local_optimizer(local);
    }
    // Initial step: a tenth of the cube (derivative-free local methods).
    if (info->local) opt.set_initial_step(std::vector<double>(n, 0.1));
    nlopt::srand(spec_.start_seed + static_cast<unsigned long>(s));
    RunData d{this, s, 0, &recorded, &on_eval, &all, {}, {}, nullptr, &opt};
    opt.set_min_objective(ObjectiveFn, &d);
    std::vector<ConstraintData> cdata;
    cdata.reserve(spec_.constraints.size());
    for (size_t i = 0; i < spec_.constraints.size(); ++i) cdata.push_back({&d, static_cast<int>(i)});
    for (auto& c : cdata) opt.add_inequality_constraint(ConstraintFn, &c, 0.0);
    std::vector<double> u = spec_.space.ToUnit(StartPoint(s));
    const nlopt::result r = internal::Optimize(opt, u);
    if (d.error) std::rethrow_exception(d.error);
    res.stop_reasons.push_back(ResultName(r));
    // A recorded evaluation the run never reached (the start stopped before it) is no evaluation of
    // this sweep: refused, naming its line (the lowest one).
    if (auto it = recorded.lower_bound({s, d.next}); it != recorded.end() && it->first.first == s)
      throw ConfigError(HistoryWhere(*it->second) + "start " + std::to_string(s) + ", evaluation " +
                        std::to_string(it->first.second) + " is not an evaluation of this sweep: start " +
                        std::to_string(s) + " ends after " + std::to_string(d.next) + " evaluations (" +
                        ResultName(r) + "): the file was edited or comes from another sweep (use another --out)");
  }
  // Best: the lowest cost among the feasible evaluations (earliest on ties);
  // without any feasible one, the lowest cost. The baseline (flown on the
  // tuning seeds, cost 1) is a candidate after the evaluations: an algorithm
  // that never flies the base point (GN_DIRECT_L, a start point elsewhere)
  // cannot end worse than the untuned base.
  EvalRecord base;
  base.start = base.eval = -1;
  base.x = spec_.space.Base();
  base.result = baseline_eval_;
  for (double g : base.result.constraints) base.feasible = base.feasible && g <= 0;
  all.push_back(base);
  const EvalRecord* best = nullptr;
  for (const auto& r : all) {
    if (!best || (r.feasible && !best->feasible) ||
        (r.feasible == best->feasible && r.result.cost < best->result.cost))
      best = &r;
  }
  res.evaluations = static_cast<int>(all.size()) - 1;
  res.best_x = best->x;
  res.best_cost = best->result.cost;
  res.best_feasible = best->feasible;
  res.best_start = best->start;
  res.best_eval = best->eval;
  res.best_is_baseline = best == &all.back();
  res.baseline_feasible = base.feasible;
  return res;
}

Tuner::Comparison Tuner::HeldOut(const std::vector<double>& x) {
  Objective held(spec_.base, spec_.scenarios, spec_.constraints, spec_.failure_penalty);
  const int ns = static_cast<int>(spec_.heldout_seeds.size());
  auto jobs = held.Jobs({}, spec_.heldout_seeds);
  const auto tuned_jobs = held.Jobs(spec_.space.Overrides(x), spec_.heldout_seeds);
  jobs.insert(jobs.end(), tuned_jobs.begin(), tuned_jobs.end());
  const auto flights = runner_(jobs);
  const std::vector<Metrics> base_f(flights.begin(), flights.begin() + jobs.size() / 2);
  const std::vector<Metrics> tuned_f(flights.begin() + jobs.size() / 2, flights.end());
  Comparison c;
  auto seed_list = [](const std::vector<std::uint64_t>& seeds) {
    std::string t;
    for (std::uint64_t v : seeds) t += (t.empty() ? "[" : ", ") + std::to_string(v);
    return t + "]";
  };
  try {
    c.normalised_by_tuning_baseline =
        held.SetBaseline(base_f, ns, objective_.has_baseline() ? &objective_.baseline_means() : nullptr);
  } catch (const ConfigError& e) {  // no tuning baseline to fall back on
    throw ConfigError("held-out seeds " + seed_list(spec_.heldout_seeds) + ": " + e.what());
  }
  for (int s : c.normalised_by_tuning_baseline)
    c.notes.push_back("scenario " + spec_.scenarios[s].name + ": every baseline flight on the held-out seeds " +
                      seed_list(spec_.heldout_seeds) + " fails; its metrics are normalised by the baseline's means "
                      "on the tuning seeds " + seed_list(spec_.tuning_seeds) + " instead");
  const Evaluation eb = held.Reduce(base_f, ns), et = held.Reduce(tuned_f, ns);
  c.baseline_means = eb.scenario_means;
  c.tuned_means = et.scenario_means;
  c.baseline_successes = eb.successes;
  c.tuned_successes = et.successes;
  c.baseline_cost = eb.cost;
  c.tuned_cost = et.cost;
  c.baseline_failures = eb.failures;
  c.tuned_failures = et.failures;
  return c;
}

}  // namespace tiltsitter::optim

namespace tiltsitter::optim {

std::string TunedToml(const SweepSpec& spec, const std::vector<double>& x, const std::string& header) {
  return ParameterFileToml(spec.base_toml, spec.base_path, spec.base, spec.space.Overrides(x), header, "best.toml");
}

}  // namespace tiltsitter::optim
