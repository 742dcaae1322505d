// Python bindings of the tuner (optim/tuner.h): sweeps, the pure flight
// function shipped to Dask workers, and the NLopt driver with its history.
#include <pybind11/functional.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <string>

#include "tiltsitter/model/config_io.h"
#include "tiltsitter/optim/tuner.h"

namespace py = pybind11;
using namespace tiltsitter;
using namespace tiltsitter::optim;

namespace {

py::dict ScenarioDict(const ScenarioSpec& s) {
  py::dict d;
  d["name"] = s.name;
  d["weight"] = s.weight;
  d["wind"] = s.wind;
  d["max_time"] = s.max_time;
  py::list m;
  for (const auto& [i, w] : s.metrics) m.append(py::make_tuple(kMetricNames[i], w));
  d["metrics"] = m;
  return d;
}

ScenarioSpec ScenarioFromDict(const py::dict& d) {
  ScenarioSpec s;
  s.name = d["name"].cast<std::string>();
  s.weight = d["weight"].cast<double>();
  s.wind = d["wind"].cast<std::string>();
  s.max_time = d["max_time"].cast<double>();
  for (auto item : d["metrics"].cast<py::list>()) {
    auto t = item.cast<py::tuple>();
    const int idx = MetricIndex(t[0].cast<std::string>());
    if (idx < 0) throw py::value_error("unknown metric " + t[0].cast<std::string>());
    s.metrics.emplace_back(idx, t[1].cast<double>());
  }
  return s;
}

py::list MetricsList(const Metrics& m) {
  py::list l;
  for (double v : m) l.append(v);
  return l;
}

Metrics MetricsFrom(const py::handle& h) {
  const auto v = h.cast<std::vector<double>>();
  if (v.size() != kNumMetrics)
    throw py::value_error("metrics must have " + std::to_string(kNumMetrics) + " values, got " + std::to_string(v.size()));
  Metrics m;
  std::copy(v.begin(), v.end(), m.begin());
  return m;
}

// Metrics a runner returned for one flight: success and progress always finite, and every metric
// of a successful flight (a failed flight's others are not read: its cost is the graded penalty).
Metrics RunnerMetricsFrom(const py::handle& h) {
  const Metrics m = MetricsFrom(h);
  const bool ok = m[MetricIndex("success")] > 0;
  for (int i = 0; i < kNumMetrics; ++i) {
    const bool read = ok || i == MetricIndex("success") || i == MetricIndex("progress");
    if (read && !std::isfinite(m[i]))
      throw py::value_error(std::string("runner result: metric ") + kMetricNames[i] + " = " + ShortestDecimal(m[i]) +
                            ": must be finite" + (ok ? " (a successful flight)" : ""));
  }
  return m;
}

py::dict RecordDict(const EvalRecord& r) {
  py::dict d;
  d["start"] = r.start;
  d["eval"] = r.eval;
  d["x"] = r.x;
  d["cost"] = r.result.cost;
  d["constraints"] = r.result.constraints;
  py::list sm;
  for (const auto& m : r.result.scenario_means) sm.append(MetricsList(m));
  d["scenario_means"] = sm;
  py::list fl;
  for (const auto& m : r.result.flights) fl.append(MetricsList(m));
  d["flights"] = fl;
  d["failures"] = r.result.failures;
  d["successes"] = r.result.successes;
  d["feasible"] = r.feasible;
  d["wall_time"] = r.wall_time;
  d["replayed"] = r.replayed;
  return d;
}

EvalRecord RecordFrom(const py::dict& d) {
  EvalRecord r;
  r.start = d["start"].cast<int>();
  r.eval = d["eval"].cast<int>();
  r.x = d["x"].cast<std::vector<double>>();
  r.result.cost = d["cost"].cast<double>();
  r.result.constraints = d["constraints"].cast<std::vector<double>>();
  for (auto m : d["scenario_means"].cast<py::list>()) r.result.scenario_means.push_back(MetricsFrom(m));
  // The flights the numbers above were reduced from (Tuner::Run recomputes and checks them).
  if (d.contains("flights"))
    for (auto m : d["flights"].cast<py::list>()) r.result.flights.push_back(MetricsFrom(m));
  r.result.failures = d["failures"].cast<int>();
  r.feasible = d["feasible"].cast<bool>();
  r.wall_time = d["wall_time"].cast<double>();
  if (d.contains("where")) r.where = d["where"].cast<std::string>();
  return r;
}

}  // namespace

void BindTune(py::module_& m) {
  m.attr("METRIC_NAMES") = py::cast(std::vector<std::string>(kMetricNames.begin(), kMetricNames.end()));
  m.attr("TUNER_ALGORITHMS") = py::cast(TunerAlgorithms());

  py::class_<SweepSpec>(m, "Sweep", "A validated sweep file (parameter space, scenarios, seeds, algorithm)")
      .def_readonly("origin", &SweepSpec::origin)
      .def_readonly("name", &SweepSpec::name)
      .def_readonly("description", &SweepSpec::description)
      .def_readonly("base_path", &SweepSpec::base_path)
      .def_readonly("base_toml", &SweepSpec::base_toml)
      .def_readonly("algorithm", &SweepSpec::algorithm)
      .def_readonly("local_algorithm", &SweepSpec::local_algorithm)
      .def_readonly("maxeval", &SweepSpec::maxeval)
      .def_readonly("maxtime", &SweepSpec::maxtime)
      .def_readonly("starts", &SweepSpec::starts)
      .def_readonly("tuning_seeds", &SweepSpec::tuning_seeds)
      .def_readonly("heldout_seeds", &SweepSpec::heldout_seeds)
      .def_readonly("failure_penalty", &SweepSpec::failure_penalty)
      .def_readonly("notes", &SweepSpec::notes)
      .def_property_readonly("params", [](const SweepSpec& s) {
        py::list l;
        for (const auto& p : s.space.params()) {
          py::dict d;
          d["name"] = p.name;
          d["path"] = p.path;
          d["lower"] = p.lower;
          d["upper"] = p.upper;
          d["scale"] = p.scale == Scale::kLog ? "log" : "lin";
          d["initial"] = p.initial;
          d["base"] = p.base;
          l.append(d);
        }
        return l;
      })
      .def_property_readonly("scenarios", [](const SweepSpec& s) {
        py::list l;
        for (const auto& sc : s.scenarios) l.append(ScenarioDict(sc));
        return l;
      })
      .def_property_readonly("constraints", [](const SweepSpec& s) {
        py::list l;
        for (const auto& c : s.constraints)
          l.append(py::dict(py::arg("name") = c.name, py::arg("metric") = kMetricNames[c.metric],
                            py::arg("scenario") = c.scenario < 0 ? std::string() : s.scenarios[c.scenario].name,
                            py::arg("max") = c.max));
        return l;
      })
      .def("tuned_toml", &TunedToml, py::arg("x"), py::arg("header") = "",
           "Parameter file: the base file plus the tuned values x (file units); loadable by `fly --params`.");

  m.def("load_sweep", &LoadSweepFile, py::arg("path"),
        "Parse and validate a sweep TOML file; raises ConfigError naming file, key, value and rule.");
  m.def("load_sweep_string", &LoadSweep, py::arg("text"), py::arg("origin") = "<string>");

  m.def(
      "flight_metrics",
      [](const std::string& base_toml, const py::dict& scenario, const std::vector<std::pair<std::string, double>>& overrides,
         std::uint64_t seed) {
        const ScenarioSpec sc = ScenarioFromDict(scenario);
        Metrics r;
        {
          py::gil_scoped_release release;
          r = FlyMetricsFromText(base_toml, sc, overrides, seed);
        }
        return std::vector<double>(r.begin(), r.end());
      },
      py::arg("base_toml"), py::arg("scenario"), py::arg("overrides"), py::arg("seed"),
      "The unit of work: one flight (base file text, scenario dict, [(path, value)], seed) -> metrics "
      "(METRIC_NAMES order). Pure: plain data in and out.");

  py::class_<Tuner>(m, "Tuner", "NLopt over a sweep; flights of one evaluation on a thread pool")
      .def(py::init<SweepSpec, int>(), py::arg("sweep"), py::arg("threads") = 1)
      .def_property_readonly("sweep", &Tuner::spec)
      .def(
          "set_runner",
          [](Tuner& t, py::function fn) {
            // fn(jobs: [{"overrides": [(path, value)], "scenario": int, "seed": int}]) -> [[metrics]]
            t.SetRunner([fn](const std::vector<FlightJob>& jobs) {
              py::gil_scoped_acquire gil;
              py::list pj;
              for (const auto& j : jobs)
                pj.append(py::dict(py::arg("overrides") = j.overrides, py::arg("scenario") = j.scenario,
                                   py::arg("seed") = j.seed));
              py::list res = fn(pj);
              std::vector<Metrics> out;
              for (auto r : res) out.push_back(RunnerMetricsFrom(r));
              return out;
            });
          },
          py::arg("runner"), "Replace the thread pool by runner(jobs) -> metrics per job (e.g. a Dask client).")
      .def(
          "baseline",
          [](Tuner& t) {
            std::vector<Metrics> r;
            {
              py::gil_scoped_release release;
              r = t.Baseline();
            }
            py::list l;
            for (const auto& m : r) l.append(MetricsList(m));
            return l;
          },
          "Fly the baseline flights on the tuning seeds; returns them (metrics per flight).")
      .def("baseline_means", [](const Tuner& t) {
        py::list l;
        for (const auto& m : t.objective().baseline_means()) l.append(MetricsList(m));
        return l;
      })
      .def("start_point", &Tuner::StartPoint, py::arg("start"))
      .def(
          "evaluate",
          [](Tuner& t, const std::vector<double>& x) {
            Evaluation e;
            {
              py::gil_scoped_release release;
              e = t.Evaluate(x);
            }
            EvalRecord r;
            r.x = x;
            r.result = e;
            return RecordDict(r);
          },
          py::arg("x"))
      .def(
          "run",
          [](Tuner& t, const py::list& history, py::function on_eval) {
            std::vector<EvalRecord> hist;
            for (auto h : history) hist.push_back(RecordFrom(h.cast<py::dict>()));
            TuneResult res;
            {
              py::gil_scoped_release release;
              res = t.Run(hist, [&](const EvalRecord& r) {
                py::gil_scoped_acquire gil;
                on_eval(RecordDict(r));
              });
            }
            py::dict d;
            d["best_x"] = res.best_x;
            d["best_cost"] = res.best_cost;
            d["best_feasible"] = res.best_feasible;
            d["best_start"] = res.best_start;
            d["best_eval"] = res.best_eval;
            d["best_is_baseline"] = res.best_is_baseline;
            d["baseline_feasible"] = res.baseline_feasible;
            d["evaluations"] = res.evaluations;
            d["stop_reasons"] = res.stop_reasons;
            return d;
          },
          py::arg("history"), py::arg("on_eval"),
          "Minimise; history: recorded evaluations (dicts as passed to on_eval, with their flights; each is checked "
          "against them) to replay; on_eval(record) per new one.")
      .def(
          "held_out",
          [](Tuner& t, const std::vector<double>& x) {
            Tuner::Comparison c;
            {
              py::gil_scoped_release release;
              c = t.HeldOut(x);
            }
            py::list b, tu;
            for (const auto& m : c.baseline_means) b.append(MetricsList(m));
            for (const auto& m : c.tuned_means) tu.append(MetricsList(m));
            py::dict d;
            d["baseline_means"] = b;
            d["tuned_means"] = tu;
            d["baseline_cost"] = c.baseline_cost;
            d["tuned_cost"] = c.tuned_cost;
            d["baseline_failures"] = c.baseline_failures;
            d["tuned_failures"] = c.tuned_failures;
            d["baseline_successes"] = c.baseline_successes;
            d["tuned_successes"] = c.tuned_successes;
            py::list nb;
            for (int s : c.normalised_by_tuning_baseline) nb.append(t.spec().scenarios[s].name);
            d["normalised_by_tuning_baseline"] = nb;
            d["notes"] = c.notes;
            return d;
          },
          py::arg("x"), "Baseline vs x on the held-out seeds (cost normalised by the held-out baseline).");
}
