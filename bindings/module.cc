// pybind11 module tiltsitter._core: a thin layer over the C++ engine.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "in_use.h"
#include "tiltsitter/math/rotation.h"
#include "tiltsitter/model/actuators.h"
#include "tiltsitter/model/aero.h"
#include "tiltsitter/model/config_io.h"
#include "tiltsitter/model/identification.h"
#include "tiltsitter/sim/simulator.h"

namespace py = pybind11;
using namespace tiltsitter;
using tiltsitter::bindings::InUse;

namespace {

// An array's shape as python prints it, "(2, 3)".
std::string ShapeText(const py::array& a) {
  return py::str(py::tuple(py::cast(std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim()))));
}

using RealArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// `obj` as a float64 array if it holds real numbers (float, int or unsigned dtype); strings,
// complex numbers, booleans and objects are refused (numpy's cast would take "3" as 3.0).
RealArray Reals(const py::handle& obj, const char* what) {
  py::array a = py::array::ensure(obj);
  if (!a) throw py::type_error(std::string(what) + " must be an array of real numbers");
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw py::type_error(std::string(what) + " must hold real numbers (float or int); got dtype " +
                         std::string(py::str(a.dtype())));
  }
  return RealArray::ensure(a);
}

ActuatorVector ToActuators(const py::handle& obj) {
  const RealArray a = Reals(obj, "actuator command");
  if (a.ndim() != 1 || a.shape(0) != kNumActuators) {
    throw py::value_error("actuator command must have shape (6,) in the order "
                          "tilt_L, tilt_R, thrust_L, thrust_R, elevon_L, elevon_R; got shape " + ShapeText(a));
  }
  ActuatorVector u;
  for (int i = 0; i < kNumActuators; ++i) {
    u[i] = a.at(i);
    if (!std::isfinite(u[i])) {
      throw py::value_error(std::string("actuator command ") + kActuatorNames[i] + " = " + std::to_string(u[i]) +
                            ": must be finite");
    }
  }
  return u;
}

// A finite 3-vector from python, named `what` in the error.
Eigen::Vector3d ToVector3(const py::handle& obj, const char* what) {
  const RealArray a = Reals(obj, what);
  if (a.ndim() != 1 || a.shape(0) != 3) {
    throw py::value_error(std::string(what) + " must have shape (3,); got shape " + ShapeText(a));
  }
  Eigen::Vector3d v(a.at(0), a.at(1), a.at(2));
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(v[i])) {
      throw py::value_error(std::string(what) + "[" + std::to_string(i) + "] = " + std::to_string(v[i]) + ": must be finite");
    }
  }
  return v;
}

// Operating points of the trim and effectiveness functions: the force model's envelope.
constexpr double kMaxTrimAirspeed = 100.0;  // m/s
void CheckAirspeed(double airspeed) {
  if (!(airspeed >= 0 && airspeed <= kMaxTrimAirspeed))
    throw py::value_error("airspeed = " + ShortestDecimal(airspeed) + ": must be in [0, " +
                          ShortestDecimal(kMaxTrimAirspeed) + "] m/s");
}
void CheckPitch(double pitch) {
  if (!(std::abs(pitch) <= 2 * kPi))
    throw py::value_error("pitch = " + ShortestDecimal(pitch) + ": must be a finite angle in [-2 pi, 2 pi] rad");
}

// A Simulator getter under the one-thread guard (a getter while another thread steps would read
// a state in the middle of its update).
template <class Fn>
auto Guarded(Fn fn) {
  return [fn](const Simulator& s) {
    InUse guard(&s, "Simulator");
    return fn(s);
  };
}

py::array_t<double> Vec(const Eigen::Vector3d& v) { return py::array_t<double>(3, v.data()); }
py::array_t<double> Quat(const Eigen::Quaterniond& q) {
  const double d[4] = {q.w(), q.x(), q.y(), q.z()};
  return py::array_t<double>(4, d);
}
py::array_t<double> Arr6(const ActuatorVector& a) { return py::array_t<double>(6, a.data()); }

}  // namespace

void BindEnvs(pybind11::module_& m);  // envs.cc
void BindExport(pybind11::module_& m);  // export.cc
void BindFlight(pybind11::module_& m);  // flight.cc
void BindTune(pybind11::module_& m);  // tune.cc
void BindCalibrate(pybind11::module_& m);  // calibrate.cc

PYBIND11_MODULE(_core, m) {
  m.doc() = "tiltsitter C++ engine: plant, force model and identification tools";
  py::register_exception<ConfigError>(m, "ConfigError", PyExc_ValueError);

  m.attr("ACTUATOR_NAMES") = py::make_tuple("tilt_L", "tilt_R", "thrust_L", "thrust_R", "elevon_L", "elevon_R");

  py::class_<SimConfig>(m, "SimConfig", "Airframe, sensors, simulation and wind parameters (embedded defaults)")
      .def(py::init<>())
      .def("copy", [](const SimConfig& c) { return SimConfig(c); }, "An independent copy.")
      .def("__copy__", [](const SimConfig& c) { return SimConfig(c); })
      .def("__deepcopy__", [](const SimConfig& c, py::dict) { return SimConfig(c); }, py::arg("memo"))
      // Pickled as its TOML text (every field, shortest round-trip decimals: the same bits back), so
      // env factories that take a SimConfig reach spawned processes (AsyncVectorEnv, SubprocVecEnv).
      .def(py::pickle([](SimConfig& c) { return py::make_tuple(ToToml(c, "")); },
                      [](const py::tuple& state) {
                        if (state.size() != 1 || !py::isinstance<py::str>(state[0]))
                          throw std::runtime_error("SimConfig pickle state: expected (TOML text,)");
                        SimConfig c;
                        LoadToml(state[0].cast<std::string>(), "<pickled SimConfig>", c);
                        return c;
                      }))
      .def("load_file", [](SimConfig& c, const std::string& path) { LoadTomlFile(path, c); }, py::arg("path"),
           "Override fields from a TOML file (partial). Raises ConfigError naming file, key, value, rule.")
      .def("load_string", [](SimConfig& c, const std::string& text, const std::string& origin) { LoadToml(text, origin, c); },
           py::arg("text"), py::arg("origin") = "<string>")
      .def("set_wind_preset", [](SimConfig& c, const std::string& name) { c.wind = WindPreset(name); }, py::arg("name"))
      .def("to_toml", [](SimConfig& c, const std::string& header) { return ToToml(c, header); }, py::arg("header") = "")
      .def("fields", [](SimConfig& c) {
        py::list out;
        for (const auto& f : FlattenParams(c)) {
          py::dict d;
          d["path"] = f.path;
          d["value"] = f.text.empty() ? py::cast(f.value) : py::cast(f.text);
          d["unit"] = f.unit;
          d["source"] = f.source;
          d["doc"] = f.doc;
          d["rule"] = f.rule;
          out.append(d);
        }
        return out;
      })
      .def_property_readonly("mass", [](const SimConfig& c) { return c.airframe.mass.mass; })
      .def_property_readonly("inertia", [](const SimConfig& c) {
        return Vec(Eigen::Vector3d(c.airframe.mass.ixx, c.airframe.mass.iyy, c.airframe.mass.izz));
      })
      .def_property_readonly("max_thrust", [](const SimConfig& c) { return c.airframe.rotor.max_thrust(); })
      .def_property_readonly("max_deflection", [](const SimConfig& c) { return c.airframe.actuators.max_elevon; })
      .def_property("physics_dt", [](const SimConfig& c) { return c.sim.physics_dt; },
                    [](SimConfig& c, double dt) {
                      SimConfig next = c;  // a refused value leaves the config as it was
                      next.sim.physics_dt = dt;
                      Validate(next, "physics_dt");
                      c = std::move(next);
                    });

  m.def("write_file_atomic", [](const std::string& path, const std::string& content) {
        // The C library would end the name at the first NUL and write another file.
        if (path.find('\0') != std::string::npos) throw py::value_error("path holds a NUL character");
        WriteFileAtomic(path, content);
      },
      py::arg("path"), py::arg("content"));

  py::class_<Simulator>(m, "Simulator", "One aircraft in one Bullet world (fixed physics step)")
      .def(py::init<const SimConfig&>(), py::arg("config"))
      .def("reset_hover", [](Simulator& s, std::uint64_t seed, const py::object& p_W, double yaw, double thrust) {
             InUse guard(&s, "Simulator");
             const Vector3d p = ToVector3(p_W, "p_W");
             if (!std::isfinite(yaw)) throw py::value_error("yaw = " + ShortestDecimal(yaw) + ": must be finite");
             const double max = s.config().airframe.rotor.max_thrust();
             if (!(thrust >= 0 && thrust <= max)) {
               throw py::value_error("thrust = " + ShortestDecimal(thrust) + ": must be in [0, " + ShortestDecimal(max) +
                                     "] N (the rotors' static thrust range)");
             }
             InitialCondition ic = HoverAt(p, yaw);
             ic.actuators = {0, 0, thrust, thrust, 0, 0};
             s.Reset(seed, ic);
           },
           py::arg("seed"), py::arg("p_W"), py::arg("yaw") = 0.0, py::arg("thrust") = 0.0,
           "Reset hovering at p_W (m, NED) with both motors at `thrust` (N).")
      .def("reset_on_ground", [](Simulator& s, std::uint64_t seed, double tilt, double yaw) {
             InUse guard(&s, "Simulator");
             if (!std::isfinite(yaw)) throw py::value_error("yaw = " + ShortestDecimal(yaw) + ": must be finite");
             const double max = s.config().airframe.actuators.max_tilt;
             if (!(tilt >= -max && tilt <= max)) {
               throw py::value_error("tilt = " + ShortestDecimal(tilt) + ": must be in [-" + ShortestDecimal(max) + ", " +
                                     ShortestDecimal(max) + "] rad (the tilt servos' travel)");
             }
             s.Reset(seed, LyingOnGround(s.config().airframe, tilt, yaw));
           },
           py::arg("seed"), py::arg("tilt") = 0.0, py::arg("yaw") = 0.0,
           "Reset lying belly-down on the ground, rotors at `tilt` (rad).")
      .def("step", [](Simulator& s, const py::object& command, int n) {
             InUse guard(&s, "Simulator");
             const ActuatorVector u = ToActuators(command);
             if (n < 1) throw py::value_error("n = " + std::to_string(n) + ": must be >= 1");
             // In chunks, with python's signal handlers run between them: Ctrl-C stops a long call.
             constexpr int kChunk = 2000;
             for (int done = 0; done < n;) {
               const int k = std::min(kChunk, n - done);
               {
                 py::gil_scoped_release release;
                 for (int i = 0; i < k; ++i) s.Step(u);
               }
               done += k;
               if (done < n && PyErr_CheckSignals() != 0) throw py::error_already_set();
             }
           },
           py::arg("command"), py::arg("n") = 1, "Advance n physics steps holding the command (6,).")
      .def_property_readonly("time", Guarded([](const Simulator& s) { return s.time(); }))
      .def_property_readonly("p_W", Guarded([](const Simulator& s) { return Vec(s.state().p_W); }))
      .def_property_readonly("v_W", Guarded([](const Simulator& s) { return Vec(s.state().v_W); }))
      .def_property_readonly("q_WB", Guarded([](const Simulator& s) { return Quat(s.state().q_WB); }), "(w, x, y, z)")
      .def_property_readonly("w_B", Guarded([](const Simulator& s) { return Vec(s.state().w_B); }))
      .def_property_readonly("euler_zxy", Guarded([](const Simulator& s) {
        const EulerZXY e = EulerZXYFromQuat(s.state().q_WB);
        return Vec(Eigen::Vector3d(e.roll, e.pitch, e.yaw));
      }), "(roll, pitch, yaw) rad, ZXY")
      .def_property_readonly("actuator_state", Guarded([](const Simulator& s) { return Arr6(s.actuator_state()); }))
      .def_property_readonly("wind_W", Guarded([](const Simulator& s) { return Vec(s.wind_W()); }))
      .def_property_readonly("force_B", Guarded([](const Simulator& s) { return Vec(s.wrench_B().force_B); }))
      .def_property_readonly("torque_B", Guarded([](const Simulator& s) { return Vec(s.wrench_B().torque_B); }))
      .def_property_readonly("contact", Guarded([](const Simulator& s) { return s.contacts().any; }))
      .def_property_readonly("tail_contact", Guarded([](const Simulator& s) { return s.contacts().tail; }))
      .def_property_readonly("diverged", Guarded([](const Simulator& s) { return s.diverged(); }),
                             "True once a step violated a divergence bound; step() is then a no-op until reset")
      .def_property_readonly("divergence_reason",
                             Guarded([](const Simulator& s) { return std::string(s.divergence_reason()); }),
                             "'none', 'nan_wind', 'nan_wrench', 'nan_state', 'physics_blowup', 'out_of_bounds', "
                             "'overspeed' or 'overrate'")
      .def("measurements", Guarded([](const Simulator& s) {
        const Measurements& m = s.measurements();
        py::dict d;
        d["gyro_B"] = Vec(m.gyro_B);
        d["accel_B"] = Vec(m.accel_B);
        d["q_WB_est"] = Quat(m.q_WB_est);
        d["airspeed"] = m.airspeed;
        d["airspeed_valid"] = m.airspeed_valid;
        d["gps_p_W"] = Vec(m.gps_p_W);
        d["gps_v_W"] = Vec(m.gps_v_W);
        d["gps_valid"] = m.gps_valid;
        d["lidar_range"] = m.lidar_range;
        d["lidar_valid"] = m.lidar_valid;
        return d;
      }));

  m.def("effectiveness", [](const SimConfig& c, double airspeed, double pitch) {
        CheckAirspeed(airspeed);
        CheckPitch(pitch);
        AeroModel model(c.airframe);
        const TrimPoint t = SolveTrim(model, airspeed, pitch);
        Eigen::Matrix<double, 4, 6> G = Effectiveness(model, t);
        return py::make_tuple(Eigen::MatrixXd(G), t.thrust);
      },
      py::arg("config"), py::arg("airspeed") = 0.0, py::arg("pitch") = 0.0,
      "Finite-difference effectiveness G (4x6) at a trim point and the trim thrust per rotor (N).");
  m.def("trim", [](const SimConfig& c, double airspeed, double pitch) {
        CheckAirspeed(airspeed);
        CheckPitch(pitch);
        AeroModel model(c.airframe);
        const TrimPoint t = SolveTrim(model, airspeed, pitch);
        py::dict d;
        d["thrust"] = t.thrust;
        d["balanced"] = t.balanced;
        d["max_thrust"] = c.airframe.rotor.max_thrust();
        return d;
      },
      py::arg("config"), py::arg("airspeed") = 0.0, py::arg("pitch") = 0.0,
      "The trim of `effectiveness`: {'thrust': N per rotor, 'balanced': whether a thrust in [0, max_thrust]\n"
      "balances it (below 1 m/s the weight, above it the force along the flight path), 'max_thrust'}.");
  m.def("section_coefficients",
        [](const SimConfig& c, py::array_t<double, py::array::c_style | py::array::forcecast> alpha) {
          if (alpha.ndim() > 1)
            throw py::value_error("section_coefficients: alpha must be a number or a 1-D array; got shape " +
                                  ShapeText(alpha));
          const AeroModel model(c.airframe);
          const double ar = c.airframe.wing.aspect_ratio();
          py::array_t<double> cl(alpha.size()), cd(alpha.size()), cm(alpha.size());
          const double* a = alpha.data();
          for (py::ssize_t i = 0; i < alpha.size(); ++i) {
            if (!std::isfinite(a[i])) throw py::value_error("section_coefficients: alpha must be finite");
            const SectionCoefficients s =
                Section(c.airframe.aero, model.lift_slope(), ar, a[i], 0.0, 0.0, c.airframe.wing.elevon_chord_ratio);
            cl.mutable_data()[i] = s.cl;
            cd.mutable_data()[i] = s.cd;
            cm.mutable_data()[i] = s.cm;
          }
          return py::make_tuple(cl, cd, cm);
        },
        py::arg("config"), py::arg("alpha"),
        "The strip model's section (cl, cd, cm about the quarter chord) at angles of attack alpha (rad, array), "
        "elevon neutral, with the wing's finite-aspect-ratio lift slope: the polar every strip uses.");
  m.def("wing_area", [](const SimConfig& c) { return c.airframe.wing.area(); }, py::arg("config"),
        "Planform area of the wing (m^2).");
  m.def("wind_tunnel_moments", [](const SimConfig& c, double airspeed, double throttle, const std::string& actuator,
                                  double deflection) {
        int idx;
        if (actuator == "tilt") idx = kTiltL;
        else if (actuator == "elevon") idx = kElevonL;
        else throw py::value_error("actuator = '" + actuator + "': must be 'tilt' or 'elevon'");
        CheckAirspeed(airspeed);
        if (!(throttle >= 0 && throttle <= 1))
          throw py::value_error("throttle = " + ShortestDecimal(throttle) + ": must be in [0, 1]");
        // Not the airframe's travel: the tunnel sweeps the paper's angles (up to 63 deg) on any airframe.
        if (!(std::abs(deflection) <= kPi / 2))
          throw py::value_error("deflection = " + ShortestDecimal(deflection) + " rad: must be within +-pi/2 (90 deg)");
        AeroModel model(c.airframe);
        return WindTunnelMoments(model, airspeed, throttle, idx, deflection);
      },
      py::arg("config"), py::arg("airspeed"), py::arg("throttle"), py::arg("actuator"), py::arg("deflection"),
      "(pitch, roll) moments in N m with one left actuator deflected (rad), zero angle of attack.");
  m.def("aero_wrench", [](const SimConfig& c, const py::object& euler, const py::object& v_W, const py::object& w_B,
                          const py::object& actuators, const py::object& wind_W) {
        const Eigen::Vector3d e = ToVector3(euler, "euler_zxy");
        BodyState body;
        body.q_WB = QuatFromEulerZXY({e[0], e[1], e[2]});
        body.v_W = ToVector3(v_W, "v_W");
        body.w_B = ToVector3(w_B, "w_B");
        const Eigen::Vector3d wind = ToVector3(wind_W, "wind_W");
        // Within the simulator's divergence bounds (sim.max_speed, sim.max_body_rate): beyond them
        // no flight gets there, and the force model overflows to NaN for huge values.
        const auto bounded = [](const Eigen::Vector3d& x, double max, const char* what, const char* unit) {
          const double norm = x.stableNorm();
          if (!(norm <= max))
            throw py::value_error(std::string("|") + what + "| = " + ShortestDecimal(norm) + " " + unit +
                                  ": must be at most " + ShortestDecimal(max) + " (the config's divergence bound, at most 1000)");
        };
        // Capped too: a config may raise its bounds past where the force model stays finite.
        const double max_speed = std::min(c.sim.max_speed, 1000.0);
        bounded(body.v_W, max_speed, "v_W", "m/s");
        bounded(wind, max_speed, "wind_W", "m/s");
        bounded(body.w_B, std::min(c.sim.max_body_rate, 1000.0), "w_B", "rad/s");
        const ActuatorVector act = ToActuators(actuators);
        const ActuatorVector lo = ActuatorLower(c.airframe), hi = ActuatorUpper(c.airframe);
        for (int i = 0; i < kNumActuators; ++i) {
          if (act[i] < lo[i] || act[i] > hi[i]) {
            throw py::value_error(std::string("actuator state ") + kActuatorNames[i] + " = " + ShortestDecimal(act[i]) +
                                  ": must be in [" + ShortestDecimal(lo[i]) + ", " + ShortestDecimal(hi[i]) +
                                  "] (the airframe's limits; rad, N)");
          }
        }
        AeroModel model(c.airframe);
        const Wrench w = model.Compute(body, act, ActuatorVector{}, wind);
        return py::make_tuple(Vec(w.force_B), Vec(w.torque_B));
      },
      py::arg("config"), py::arg("euler_zxy"), py::arg("v_W"), py::arg("w_B"), py::arg("actuators"),
      py::arg("wind_W"),
      "(force_B, torque_B): the force model's wrench about the CG (N, N m; body frame: x_B normal to the wing "
      "on the belly side, y_B along the right wing, z_B along the chord to the trailing edge) at attitude "
      "euler_zxy (roll, pitch, yaw; rad, R_WB = Rz(yaw) Rx(roll) Ry(pitch); all 0 is upright hover with the belly "
      "to the north), velocity v_W and wind wind_W (m/s, NED), body rates w_B (rad/s) and actuator state "
      "(6,) (tilt_L, tilt_R, thrust_L, thrust_R, elevon_L, elevon_R; rad, static thrust N, within the "
      "airframe's limits), actuators at rest. Aerodynamics and rotors only: no gravity, no ground.");
  m.def("wind_mean_profile", [](const SimConfig& c, py::array_t<double, py::array::c_style | py::array::forcecast> h) {
        if (h.ndim() > 1)
          throw py::value_error("wind_mean_profile: height must be a number or a 1-D array; got shape " + ShapeText(h));
        WindField f;
        f.Reset(c.wind, 0);
        py::array_t<double> out(h.size());
        const double* in = h.data();
        double* o = out.mutable_data();
        for (py::ssize_t i = 0; i < h.size(); ++i) {
          if (!std::isfinite(in[i]))
            throw py::value_error("wind_mean_profile: height[" + std::to_string(i) + "] = " + ShortestDecimal(in[i]) +
                                  ": must be finite");
          o[i] = f.MeanFactor(in[i]);
        }
        return py::make_tuple(out, Vec(f.mean_W()));
      },
      py::arg("config"), py::arg("height"),
      "(factor, mean_W): the mean-wind profile factor of the config's wind at each height (m above the "
      "ground) and its mean wind at altitude_ref (m/s, NED); the vehicle meets factor * mean_W plus "
      "turbulence and gusts.");
  BindEnvs(m);
  BindExport(m);
  BindFlight(m);
  BindTune(m);
  BindCalibrate(m);
}
