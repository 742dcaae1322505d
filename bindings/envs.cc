// pybind11 bindings of tiltsitter::envs: the env config, the single env and
// the batched vector env. The python package (tiltsitter/envs) wraps them
// into gymnasium.Env / gymnasium.vector.VectorEnv.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "in_use.h"
#include "tiltsitter/envs/tasks.h"
#include "tiltsitter/envs/vector_env.h"

namespace py = pybind11;
using namespace tiltsitter;
using namespace tiltsitter::envs;

namespace {

std::string ShapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += std::to_string(a.shape(i)) + (a.ndim() == 1 ? "," : (i + 1 < a.ndim() ? ", " : ""));
  return s + ")";
}

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// Actions as float32, read through float64: a finite value beyond float's range is clamped to
// it (the env clips every entry to [-1, 1] anyway; a direct cast made 1e300 an "inf" the user
// never gave); NaN and inf stay as they are and the env rejects them by name. Values in range
// round exactly as numpy's cast. Anything but real numbers (strings, complex, bool, objects such
// as None) is refused naming `what` and the dtype: a cast would read "0.5" as 0.5 or drop an
// imaginary part.
FloatArray ActionsAsFloat(py::handle in, const char* what) {
  // float32 (what gymnasium's Box samples and most policies give) holds no value beyond float's
  // range: used as it is, without a copy (a C-contiguous array is a view).
  if (py::isinstance<py::array_t<float>>(in)) return FloatArray::ensure(in);
  const py::array any = py::array::ensure(in);
  if (!any) throw py::type_error(std::string(what) + " must be an array of real numbers");
  const char kind = any.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw py::type_error(std::string(what) + " must hold real numbers (float or int); got dtype " +
                         std::string(py::str(any.dtype())));
  }
  DoubleArray d = DoubleArray::ensure(any);
  if (!d) return FloatArray();
  std::vector<py::ssize_t> shape(d.shape(), d.shape() + d.ndim());
  FloatArray f(shape);
  const double* src = d.data();
  float* dst = f.mutable_data();
  constexpr double kMax = std::numeric_limits<float>::max();
  for (py::ssize_t i = 0; i < d.size(); ++i) {
    const double x = src[i];
    dst[i] = static_cast<float>(std::isfinite(x) ? std::clamp(x, -kMax, kMax) : x);
  }
  return f;
}

py::array_t<double> Vec3(const Vector3d& v) { return py::array_t<double>(3, v.data()); }

using tiltsitter::bindings::InUse;

py::dict InfoDict(const Env& env) {
  const EnvInfo& i = env.info();
  py::dict d;
  d["t"] = i.t;
  d["episode_steps"] = i.episode_steps;
  d["p_W"] = Vec3(i.body.p_W);
  d["v_W"] = Vec3(i.body.v_W);
  const double q[4] = {i.body.q_WB.w(), i.body.q_WB.x(), i.body.q_WB.y(), i.body.q_WB.z()};
  d["q_WB"] = py::array_t<double>(4, q);
  d["w_B"] = Vec3(i.body.w_B);
  d["wind_W"] = Vec3(i.wind_W);
  d["contact"] = i.contact.any;
  d["tail_contact"] = i.contact.tail;
  d["normal_force"] = i.contact.normal_force;
  d["actuator_state"] = py::array_t<double>(kNumActuators, i.actuator_state.data());
  d["target_W"] = Vec3(i.target.p_W);
  d["target_v_W"] = Vec3(i.target.v_W);
  d["termination"] = std::string(TerminationName(i.termination));
  d["divergence"] = std::string(DivergenceName(i.divergence));
  d["is_success"] = i.success;
  d["action_clipped"] = i.action_clipped;
  d["mass"] = i.mass;
  d["thrust_scale"] = i.thrust_scale;
  return d;
}

// numpy view of a buffer, kept alive by `owner`.
template <class T>
py::array View(std::vector<T>& v, py::ssize_t rows, py::ssize_t cols, const py::object& owner,
               const char* dtype = nullptr) {
  const py::dtype dt = dtype ? py::dtype(dtype) : py::dtype::of<T>();
  if (cols == 0) return py::array(dt, {rows}, {static_cast<py::ssize_t>(sizeof(T))}, v.data(), owner);
  return py::array(dt, {rows, cols}, {static_cast<py::ssize_t>(sizeof(T)) * cols, static_cast<py::ssize_t>(sizeof(T))},
                   v.data(), owner);
}

}  // namespace

void BindEnvs(py::module_& m) {
  m.attr("ENV_TASKS") = py::cast(TaskNames());
  m.attr("ACTION_MODES") = py::cast(AvailableActionModes());
  m.attr("OBS_COMMON_DIM") = kObsCommonDim;
  {
    py::list names;
    for (int k = 0; k <= static_cast<int>(Termination::kTimeLimit); ++k) {
      names.append(TerminationName(static_cast<Termination>(k)));
    }
    m.attr("TERMINATION_NAMES") = py::tuple(names);
    py::list div;
    for (int k = 0; k <= static_cast<int>(Divergence::kOverrate); ++k) div.append(DivergenceName(static_cast<Divergence>(k)));
    m.attr("DIVERGENCE_NAMES") = py::tuple(div);
  }
  m.def("task_option_keys", [](const std::string& task) { return OptionKeys(VisitFn::Of(*MakeTask(task))); },
        py::arg("task"), "Names of the task options of `task` (task_options={...}).");
  m.def("randomization_keys", [] {
        RandomizationParams p;
        return OptionKeys(VisitFn::Of(p));
      },
      "Names of the numeric domain-randomisation options.");

  py::class_<EnvConfig>(m, "EnvConfig", "Configuration of one RL env (task, action mode, plant, options)")
      .def(py::init<>())
      .def_readwrite("task", &EnvConfig::task)
      .def_readwrite("action_mode", &EnvConfig::action_mode)
      .def_readwrite("sim", &EnvConfig::sim)
      .def_readwrite("physics_steps_per_action", &EnvConfig::physics_steps_per_action)
      .def_readwrite("observation_source", &EnvConfig::observation_source)
      .def_readwrite("task_options", &EnvConfig::task_options)
      .def_readwrite("residual_scale", &EnvConfig::residual_scale,
                     "residual mode: a full action moves an actuator by this x half its command range")
      .def("set_randomization",
           [](EnvConfig& c, bool enabled, const OptionMap& options, const std::vector<std::string>& wind_presets) {
             RandomizationParams p;
             ApplyOptions(options, "domain_randomization", p);
             p.enabled = enabled;
             p.wind_presets = wind_presets;
             ValidateRandomization(p);
             c.randomization = p;
           },
           py::arg("enabled"), py::arg("options"), py::arg("wind_presets"),
           "Domain randomisation: numeric spreads by name (randomization_keys()) and wind presets.");

  py::class_<Env>(m, "Env", "One RL env (C++); see tiltsitter.envs for the gymnasium wrapper")
      .def(py::init<const EnvConfig&>(), py::arg("config"))
      .def_property_readonly("observation_dim", &Env::observation_dim)
      .def_property_readonly("action_dim", &Env::action_dim)
      .def_property_readonly("control_dt", &Env::control_dt, "s, one env step")
      .def_property_readonly("observation_low", [](const Env& e) { return py::array_t<float>(e.observation_dim(), e.observation_low().data()); })
      .def_property_readonly("observation_high", [](const Env& e) { return py::array_t<float>(e.observation_dim(), e.observation_high().data()); })
      .def_property_readonly("episode_time", [](const Env& e) { return e.task().common().episode_time; })
      .def_property_readonly("episode_seed", &Env::episode_seed, "seed of the current episode's simulator")
      .def_property_readonly("controller_mass", [](const Env& e) { return e.config().sim.controller.model.mass; },
                             "kg, the controller's mass model (specific-thrust setpoints are for this mass)")
      .def("seed", [](Env& e, std::uint64_t seed) {
             InUse guard(&e, "Env");
             e.Seed(seed);
           }, py::arg("seed"), "Reseed the episode stream.")
      .def("reset", [](Env& e) {
             InUse guard(&e, "Env");
             py::array_t<float> obs(e.observation_dim());
             float* p = obs.mutable_data();
             {
               py::gil_scoped_release release;
               e.Reset(p);
             }
             return obs;
           },
           "Start an episode; returns the observation (float32, observation_dim).")
      .def("step", [](Env& e, py::handle action_in) {
             FloatArray action = ActionsAsFloat(action_in, "action");
             if (!action) throw py::value_error("action must be a numeric array of shape (" + std::to_string(e.action_dim()) + ",)");
             if (action.ndim() != 1 || action.shape(0) != e.action_dim()) {
               throw py::value_error("action must have shape (" + std::to_string(e.action_dim()) + ",); got shape " +
                                     ShapeText(action));
             }
             InUse guard(&e, "Env");
             py::array_t<float> obs(e.observation_dim());
             float* p = obs.mutable_data();
             StepResult r;
             {
               py::gil_scoped_release release;
               r = e.Step(action.data(), p);
             }
             return py::make_tuple(obs, r.reward, r.terminated, r.truncated);
           },
           py::arg("action"), "One env step: (obs, reward, terminated, truncated). Raises ValueError on a bad action.")
      .def("info", [](const Env& e) {
             InUse guard(&e, "Env");
             return InfoDict(e);
           }, "Privileged information of the last reset/step (new arrays).");

  py::class_<VectorEnv>(m, "VectorEnv", "N envs stepped by a fixed thread pool into preallocated buffers")
      .def(py::init<const EnvConfig&, int, int>(), py::arg("config"), py::arg("num_envs"), py::arg("num_threads"))
      .def_property_readonly("num_envs", &VectorEnv::num_envs)
      .def_property_readonly("num_threads", &VectorEnv::num_threads)
      .def_property_readonly("observation_dim", &VectorEnv::observation_dim)
      .def_property_readonly("action_dim", &VectorEnv::action_dim)
      .def_property_readonly("current", &VectorEnv::current, "buffer set written by the last call (0 or 1)")
      .def_property_readonly("observation_low", [](const VectorEnv& v) {
        return py::array_t<float>(v.observation_dim(), v.env(0).observation_low().data());
      })
      .def_property_readonly("observation_high", [](const VectorEnv& v) {
        return py::array_t<float>(v.observation_dim(), v.env(0).observation_high().data());
      })
      .def_property_readonly("control_dt", [](const VectorEnv& v) { return v.env(0).control_dt(); })
      .def("reset", [](VectorEnv& v, std::optional<py::array_t<std::uint64_t, py::array::c_style | py::array::forcecast>> seeds,
                       std::optional<py::array_t<bool, py::array::c_style | py::array::forcecast>> mask) {
             const auto n = static_cast<py::ssize_t>(v.num_envs());
             if (seeds && (seeds->ndim() != 1 || seeds->shape(0) != n)) {
               throw py::value_error("seeds must have shape (" + std::to_string(n) + ",); got " + ShapeText(*seeds));
             }
             if (mask && (mask->ndim() != 1 || mask->shape(0) != n)) {
               throw py::value_error("reset_mask must have shape (" + std::to_string(n) + ",); got " + ShapeText(*mask));
             }
             const std::uint64_t* s = seeds ? seeds->data() : nullptr;
             const std::uint8_t* mk = mask ? reinterpret_cast<const std::uint8_t*>(mask->data()) : nullptr;
             InUse guard(&v, "VectorEnv");
             py::gil_scoped_release release;
             v.Reset(s, mk);
           },
           py::arg("seeds") = py::none(), py::arg("mask") = py::none(),
           "Reset the masked envs (all if mask is None), seeding env i with seeds[i] first if given.")
      .def("step", [](VectorEnv& v, py::handle actions_in) {
             FloatArray a = ActionsAsFloat(actions_in, "actions");
             const auto n = static_cast<py::ssize_t>(v.num_envs());
             if (!a || a.ndim() != 2 || a.shape(0) != n || a.shape(1) != v.action_dim()) {
               throw py::value_error("actions must have shape (" + std::to_string(n) + ", " +
                                     std::to_string(v.action_dim()) + "); got " + (a ? ShapeText(a) : std::string("a non-numeric object")));
             }
             InUse guard(&v, "VectorEnv");
             py::gil_scoped_release release;
             v.Step(a.data());
           },
           py::arg("actions"), "Step every env (next-step autoreset). Raises ValueError naming the env of a non-finite action.")
      .def("buffers", [](py::object self, int k) {
             if (k != 0 && k != 1) throw py::value_error("buffer set must be 0 or 1");
             VectorEnv& v = self.cast<VectorEnv&>();
             VectorBuffers& b = v.buffers(k);
             const py::ssize_t n = v.num_envs();
             py::dict d;
             d["obs"] = View(b.obs, n, v.observation_dim(), self);
             d["reward"] = View(b.reward, n, 0, self);
             d["terminated"] = View(b.terminated, n, 0, self, "bool");
             d["truncated"] = View(b.truncated, n, 0, self, "bool");
             d["action_clipped"] = View(b.action_clipped, n, 0, self, "bool");
             d["is_success"] = View(b.success, n, 0, self, "bool");
             d["termination"] = View(b.termination, n, 0, self);
             d["divergence"] = View(b.divergence, n, 0, self);
             d["t"] = View(b.t, n, 0, self);
             d["p_W"] = View(b.p_W, n, 3, self);
             d["v_W"] = View(b.v_W, n, 3, self);
             d["w_B"] = View(b.w_B, n, 3, self);
             d["wind_W"] = View(b.wind_W, n, 3, self);
             d["target_W"] = View(b.target_W, n, 3, self);
             d["q_WB"] = View(b.q_WB, n, 4, self);
             d["actuator_state"] = View(b.actuator_state, n, 6, self);
             d["contact"] = View(b.contact, n, 0, self, "bool");
             return d;
           },
           py::arg("k"), "numpy views (no copies) of buffer set k, valid while the VectorEnv lives.");
}
