// Python bindings of the calibration (optim/calibration.h): the validated
// targets file and the NLopt fit.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>

#include "tiltsitter/model/state.h"
#include "tiltsitter/optim/calibration.h"

namespace py = pybind11;
using namespace tiltsitter;
using namespace tiltsitter::optim;

void BindCalibrate(py::module_& m) {
  m.attr("EFFECTIVENESS_ROWS") = py::make_tuple("p", "q", "r", "thrust");

  py::class_<CalibrationSpec>(m, "Calibration", "A validated targets file (free parameters, targets, fit settings)")
      .def_readonly("origin", &CalibrationSpec::origin)
      .def_readonly("base_path", &CalibrationSpec::base_path)
      .def_readonly("algorithm", &CalibrationSpec::algorithm)
      .def_readonly("maxeval", &CalibrationSpec::maxeval)
      .def_readonly("xtol", &CalibrationSpec::xtol)
      .def_readonly("seed", &CalibrationSpec::seed)
      .def_property_readonly("params", [](const CalibrationSpec& s) {
        py::list l;
        for (const auto& p : s.space.params())
          l.append(py::dict(py::arg("name") = p.name, py::arg("path") = p.path, py::arg("lower") = p.lower,
                            py::arg("upper") = p.upper, py::arg("scale") = p.scale == Scale::kLog ? "log" : "lin",
                            py::arg("initial") = p.initial));
        return l;
      })
      .def_property_readonly("targets", [](const CalibrationSpec& s) {
        py::list l;
        for (const auto& g : s.targets)
          l.append(py::dict(py::arg("description") = g.description, py::arg("airspeed") = g.airspeed,
                            py::arg("pitch_deg") = g.pitch_deg, py::arg("actuator") = kActuatorNames[g.actuator],
                            py::arg("row") = kEffectivenessRows[g.row], py::arg("value") = g.value,
                            py::arg("weight") = g.weight));
        return l;
      })
      .def("cost_at", &CalibrationCostAt, py::arg("x"), "Cost at x (file units, params order).")
      .def("fitted_toml", &FittedToml, py::arg("x"), py::arg("header") = "",
           "Parameter file: the base file plus the values x (file units); loadable by `fly --params`.");

  m.def(
      "load_calibration",
      [](const std::string& path, const std::string& algorithm, std::optional<int> maxeval, const std::string& base) {
        return LoadCalibrationFile(path, {algorithm, maxeval, base});
      },
      py::arg("path"), py::arg("algorithm") = "", py::arg("maxeval") = py::none(), py::arg("base") = "",
      "Parse and validate a targets file; algorithm, maxeval and base (command line) override its [fit]. "
      "Raises ConfigError naming file, line, key, value and rule.");
  m.def(
      "load_calibration_string",
      [](const std::string& text, const std::string& origin, const std::string& algorithm, std::optional<int> maxeval,
         const std::string& base) { return LoadCalibration(text, origin, {algorithm, maxeval, base}); },
      py::arg("text"), py::arg("origin") = "<string>", py::arg("algorithm") = "", py::arg("maxeval") = py::none(),
      py::arg("base") = "");

  m.def(
      "calibrate",
      [](const CalibrationSpec& spec) {
        CalibrationResult r;
        {
          py::gil_scoped_release release;
          r = Calibrate(spec);
        }
        py::dict d;
        d["initial_x"] = r.initial_x;
        d["x"] = r.x;
        d["initial_model"] = r.initial_model;
        d["model"] = r.model;
        d["initial_cost"] = r.initial_cost;
        d["cost"] = r.cost;
        d["evaluations"] = r.evaluations;
        d["stop_reason"] = r.stop_reason;
        d["kept_start"] = r.kept_start;
        return d;
      },
      py::arg("spec"),
      "Least-squares fit of the free parameters (NLopt); dict with initial_x, x (file units), initial_model, model "
      "(G entries per target), initial_cost, cost, evaluations, stop_reason.");
}
