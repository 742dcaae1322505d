// Python bindings of the closed-loop flights (scenarios, RunFlight).
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>

#include "tiltsitter/model/config_io.h"
#include "tiltsitter/sim/flight.h"

namespace py = pybind11;
using namespace tiltsitter;

namespace {

py::dict SummaryDict(const FlightSummary& S) {
  py::dict d;
  d["success"] = S.success;
  d["failure"] = S.failure;
  d["duration_s"] = S.duration;
  d["phase_time_s"] = S.phase_time;
  py::list ev;
  for (const auto& e : S.events) {
    py::dict x;
    x["t"] = e.t;
    x["from"] = PhaseName(e.from);
    x["to"] = PhaseName(e.to);
    x["reason"] = e.reason;
    ev.append(x);
  }
  d["events"] = ev;
  py::list wps;
  for (size_t i = 0; i < S.waypoint_names.size(); ++i) {
    py::dict w;
    w["name"] = S.waypoint_names[i];
    w["closest_m"] = S.waypoint_miss[i];
    w["reached"] = static_cast<bool>(S.waypoint_reached[i]);
    wps.append(w);
  }
  d["waypoints"] = wps;
  d["cruise_airspeed"] = py::dict(py::arg("mean") = S.cruise_airspeed_mean, py::arg("p05") = S.cruise_airspeed_p05,
                                  py::arg("p95") = S.cruise_airspeed_p95, py::arg("min") = S.cruise_airspeed_min,
                                  py::arg("max") = S.cruise_airspeed_max, py::arg("samples") = S.cruise_samples);
  py::dict sat;
  for (int i = 0; i < kNumActuators; ++i) sat[kActuatorNames[i]] = S.saturation[i];
  sat["any"] = S.saturation_any;
  sat["tilt"] = S.saturation_tilt;
  sat["elevon"] = S.saturation_elevon;
  d["saturation_fraction"] = sat;
  d["position_error_m"] = py::dict(py::arg("mean") = S.pos_error_mean, py::arg("rms") = S.pos_error_rms,
                                   py::arg("climb_mean") = S.climb_error_mean,
                                   py::arg("descent_mean") = S.descent_error_mean,
                                   py::arg("climb_mean_3d") = S.climb_error3d_mean,
                                   py::arg("descent_mean_3d") = S.descent_error3d_mean,
                                   py::arg("climb_mean_est") = S.climb_error_est_mean,
                                   py::arg("descent_mean_est") = S.descent_error_est_mean);
  d["pivot"] = py::dict(py::arg("handover_time_s") = S.handover_time,
                        py::arg("overshoot_deg") = S.takeoff_overshoot * kRadToDeg);
  d["landing"] = py::dict(py::arg("at_rest") = S.landed_at_rest, py::arg("final_speed") = S.final_speed,
                          py::arg("final_pitch_deg") = S.final_pitch * kRadToDeg);
  py::list trs;
  for (const auto& t : S.transitions) {
    py::dict x;
    x["direction"] = t.to_forward ? "hover_to_forward" : "forward_to_hover";
    x["completed"] = t.completed;
    x["t_start_s"] = t.t_start;
    x["t_end_s"] = t.t_end;
    // The plant's columns and the shares exist only when asked for (None otherwise).
    auto plant = [&](double v) { return t.plant_effectiveness ? py::object(py::float_(v)) : py::object(py::none()); };
    x["plant_tilt_eff"] = plant(t.plant_tilt_eff);
    x["plant_elevon_eff"] = plant(t.plant_elevon_eff);
    x["model_tilt_eff"] = t.model_tilt_eff;
    x["model_elevon_eff"] = t.model_elevon_eff;
    x["tilt_share"] = plant(t.tilt_share);
    x["elevon_share"] = plant(t.elevon_share);
    x["saturation_tilt"] = t.saturation_tilt;
    x["saturation_elevon"] = t.saturation_elevon;
    x["airspeed_mean"] = t.airspeed_mean;
    trs.append(x);
  }
  d["transitions"] = trs;  // pitch effectiveness in (rad/s^2)/rad, see TransitionStats
  d["forward_flight"] = py::dict(py::arg("roll_error_mean_deg") = S.roll_error_mean * kRadToDeg,
                                 py::arg("roll_error_max_deg") = S.roll_error_max * kRadToDeg,
                                 py::arg("sideslip_mean_deg") = S.sideslip_mean * kRadToDeg,
                                 py::arg("sideslip_max_deg") = S.sideslip_max * kRadToDeg,
                                 py::arg("saturation_tilt") = S.forward_saturation_tilt,
                                 py::arg("saturation_elevon") = S.forward_saturation_elevon,
                                 py::arg("samples") = S.forward_samples);
  d["upright_start"] = py::dict(py::arg("liftoff_time_s") = S.liftoff_time, py::arg("tipped_over") = S.tipped_over);
  d["wall_time_s"] = S.wall_time;
  d["physics_steps"] = S.physics_steps;
  d["real_time_factor"] = S.wall_time > 0 ? S.duration / S.wall_time : 0.0;
  return d;
}

}  // namespace

void BindFlight(py::module_& m) {
  m.def("scenarios", &ScenarioList, "built-in scenarios: [(name, description)]");
  m.def(
      "scenario_default_wind", [](const std::string& name) { return MakeScenario(name).default_wind; },
      py::arg("scenario"));
  m.def(
      "run_flight",
      [](const SimConfig& config, const std::string& scenario, std::uint64_t seed, double log_rate,
         double max_time, py::object progress, bool plant_effectiveness) {
        const Scenario sc = MakeScenario(scenario);
        // (A rate above the physics rate logs every physics step: RunFlight's decimation is at least 1.)
        if (!(log_rate == 0 || log_rate >= 1e-3))
          throw py::value_error("log_rate = " + ShortestDecimal(log_rate) + ": must be 0 (no log) or >= 0.001 Hz");
        if (!(max_time >= 0 && std::isfinite(max_time)))
          throw py::value_error("max_time = " + ShortestDecimal(max_time) +
                                ": must be a finite number of seconds >= 0 (0: the scenario's own limit)");
        FlightOptions opt;
        opt.log_rate = log_rate;
        opt.max_time = max_time;
        opt.plant_effectiveness = plant_effectiveness;
        if (!progress.is_none()) {
          opt.progress = [progress](double t, const char* phase) {
            py::gil_scoped_acquire gil;
            progress(t, phase);
          };
        }
        FlightResult r;
        {
          py::gil_scoped_release release;
          r = RunFlight(config, sc, seed, opt);
        }
        py::dict log;
        for (size_t i = 0; i < r.log.names.size(); ++i) {
          const auto& c = r.log.columns[i];
          log[py::str(r.log.names[i])] = py::array_t<double>(c.size(), c.data());
        }
        py::dict out;
        out["log"] = log;
        out["summary"] = SummaryDict(r.summary);
        out["columns"] = r.log.names;
        return out;
      },
      py::arg("config"), py::arg("scenario") = "mission", py::arg("seed") = 0, py::arg("log_rate") = 100.0,
      py::arg("max_time") = 0.0, py::arg("progress") = py::none(), py::arg("plant_effectiveness") = false,
      "Fly a built-in scenario with the baseline controller; returns {'log': {column: array}, 'summary': {...}}.\n"
      "The wind is the config's: a scenario's default preset is not applied here (set it with\n"
      "config.set_wind_preset(name), as `tiltsitter fly` does).\n"
      "plant_effectiveness: also record the plant's pitch effectiveness in each transition window\n"
      "(finite differences of the force model; slower).");
}
