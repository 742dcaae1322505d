#include "tiltsitter/optim/paparazzi.h"

#include <pugixml.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <locale.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "tiltsitter/control/effectiveness.h"
#include "tiltsitter/control/schedule.h"
#include "tiltsitter/model/airframe.h"
#include "tiltsitter/model/config_io.h"

namespace tiltsitter::paparazzi {

namespace {

// The C locale, for parsing numbers as C writes them whatever the process's locale is.
locale_t CLocale() {
  static const locale_t c = ::newlocale(LC_ALL_MASK, "C", static_cast<locale_t>(nullptr));
  if (c == static_cast<locale_t>(nullptr)) throw ConfigError(std::string("cannot create the C locale (") +
                                                              std::strerror(errno) + ")");
  return c;
}

// Values computed by a unit conversion are rounded to 15 significant digits:
// every double prints back to them, so a converted value reads "1.5" and not
// "1.4999999999999998", in both directions (export and import).
double Round15(double v) {
  if (!std::isfinite(v) || v == 0.0) return v == 0.0 ? 0.0 : v;
  // to_chars / from_chars: the C locale's decimal separator whatever the process's locale is.
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 15);
  double out = v;
  std::from_chars(buf, r.ptr, out);
  return out;
}

// An imported value computed from the file (a reciprocal, a product with the servo mapping, a
// unit conversion) as the shortest decimal, in the unit the parameter file shows it in
// (`stored_per_shown`: 1, or kDegToRad for a *_deg key, as the parameter file's reader
// multiplies), whose export gives the file's value
// again: 63 deg, not 63.00000000000014, from a 15-digit MAPPING. The export (and so a merge)
// is unchanged by construction; without such a decimal (a file value of more than 15
// digits) the computed value stays.
double ShortestPreimage(double computed, double stored_per_shown, const std::function<double(double)>& exported,
                        double file_value) {
  if (computed == 0.0) return computed;
  const auto shown = ShortestDecimalWhere(computed / stored_per_shown, [&](double d) {
    return exported(d * stored_per_shown) == file_value;
  });
  return shown ? *shown * stored_per_shown : computed;
}

bool IsAngleUnit(const std::string& u) { return u == "deg" || u == "deg/s"; }
// Units the firmware's code generator leaves unchanged (SI).
bool IsSiUnit(const std::string& u) {
  static const std::set<std::string> k = {"m", "m/s", "m/s2", "s", "kg", "Hz", "N", "rad", "rad/s", "kg.m2", "1/s"};
  return k.count(u) > 0;
}

std::string Trim(std::string s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

FirmwareDefine Def(std::string name, std::string section, std::string prefix, std::vector<double> v, bool array,
                   std::string doc, std::string unit = "") {
  FirmwareDefine d;
  d.name = std::move(name);
  d.section = std::move(section);
  d.prefix = std::move(prefix);
  d.values = std::move(v);
  d.array = array;
  d.doc = std::move(doc);
  d.unit = std::move(unit);
  return d;
}

// `d` computed from the config keys `from`.
FirmwareDefine From(FirmwareDefine d, std::vector<std::string> from) {
  d.from = std::move(from);
  return d;
}

const std::string kIndiSec = "STABILIZATION_ATTITUDE_INDI", kIndiPre = "STABILIZATION_INDI_";
const std::string kPivotGainTheta = kIndiPre + "PIVOT_GAIN_THETA", kPivotGainQ = kIndiPre + "PIVOT_GAIN_Q";
const std::string kEffSec = "CONTROL_EFFECTIVENESS", kEffPre = "CTRL_EFF_CALC_";
const std::string kGuidSec = "GUIDANCE_INDI";
const std::string kSchedSec = "TILTSITTER_WEIGHT_SCHEDULE", kSchedPre = "WEIGHT_SCHEDULE_";

// A computed define the file could not hold: the define and the rule it breaks.
struct Unexportable {
  const FirmwareDefine* define = nullptr;
  std::string rule;
};

// The first computed define that the importer would refuse: a value that is
// not finite (out of the range of a double), or a pivot torque gain computed
// from the paper-form gains outside the bounds of the firmware form. `define`
// is nullptr when every value can be written.
Unexportable FirstUnexportable(const std::vector<FirmwareDefine>& defs) {
  for (const auto& d : defs) {
    if (d.from.empty()) continue;  // written as the validated config holds it
    for (double v : d.values)
      if (!std::isfinite(v)) return {&d, "must be finite"};
    const bool torque_gain = d.name == kPivotGainTheta || d.name == kPivotGainQ;
    for (double v : d.values)
      if (torque_gain && !(v >= 0 && v <= kMaxPivotTorqueGain))
        return {&d, "must be in [0, " + FormatNumber(kMaxPivotTorqueGain) + "] as a firmware-form gain"};
  }
  return {};
}

// "D = value: rule (computed from a, b)".
std::string UnexportableText(const Unexportable& u) {
  std::string keys;
  for (const auto& k : u.define->from) keys += (keys.empty() ? "" : ", ") + (k.back() == '.' ? k + "*" : k);
  return u.define->name + " = " + FormatValue(*u.define) + ": " + u.rule + " (computed from " + keys + ")";
}

double Mapping(const SimConfig& cfg) { return cfg.controller.model.max_tilt / kPprzMax; }

// d T / d x (N per PPRZ) of the thrust curve at the hover point.
double ThrustSlopeAtHover(const SimConfig& cfg) {
  const double x = PprzFromThrust(cfg.airframe.rotor, HoverTrim(cfg)[kThrustL]);
  return 2.0 * cfg.airframe.rotor.k1 * x + cfg.airframe.rotor.k2;
}

// Unit (core unit per PPRZ, signed) of firmware actuator f.
double UnitPerPprz(const SimConfig& cfg, int f) {
  if (f == 2 || f == 3) return kServoDirection[f] * ThrustSlopeAtHover(cfg);
  return kServoDirection[f] * Mapping(cfg);
}

struct CurveNames {
  const char* key;  // TILT | ELEVON
  const CurveParams* c;
};

void AddCurve(std::vector<FirmwareDefine>& out, const std::string& key, const CurveParams& c) {
  FirmwareDefine s;
  s.name = kSchedPre + key + "_SHAPE";
  s.section = kSchedSec;
  s.prefix = kSchedPre;
  s.text = c.shape;
  s.doc = "shape of the " + key + " curve (cosine | smoothstep | pchip); the table below is what flies";
  out.push_back(s);
  if (c.shape == "smoothstep") {
    out.push_back(Def(kSchedPre + key + "_CENTER", kSchedSec, kSchedPre, {Round15(c.center * kRadToDeg)}, false,
                      "smoothstep centre", "deg"));
    out.push_back(Def(kSchedPre + key + "_WIDTH", kSchedSec, kSchedPre, {Round15(c.width * kRadToDeg)}, false,
                      "smoothstep width", "deg"));
    out.push_back(Def(kSchedPre + key + "_LOG10_FWD", kSchedSec, kSchedPre, {c.log10_fwd}, false,
                      "log10 weight on the forward side"));
    out.push_back(Def(kSchedPre + key + "_LOG10_HOVER", kSchedSec, kSchedPre, {c.log10_hover}, false,
                      "log10 weight on the hover side"));
  } else if (c.shape == "pchip") {
    std::vector<double> p, w;
    for (int i = 0; i < c.knots; ++i) {
      p.push_back(Round15(c.knot_pitch[i] * kRadToDeg));
      w.push_back(c.knot_log10_w[i]);
    }
    out.push_back(Def(kSchedPre + key + "_KNOT_PITCH_DEG", kSchedSec, kSchedPre, p, true,
                      "pchip knot pitches in deg (strictly increasing)"));
    out.push_back(Def(kSchedPre + key + "_KNOT_LOG10_W", kSchedSec, kSchedPre, w, true, "pchip log10 weights"));
  }
}

}  // namespace

std::vector<double> FirmwareDefine::CodeValues() const {
  std::vector<double> v = values;
  if (IsAngleUnit(unit))
    for (double& x : v) x *= kDegToRad;
  return v;
}

std::string FormatNumber(double v) {
  if (v == 0.0) return "0";
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string FormatValue(const FirmwareDefine& d) {
  if (d.values.empty()) return d.text;
  std::string s;
  for (size_t i = 0; i < d.values.size(); ++i) s += (i ? ", " : "") + FormatNumber(d.values[i]);
  return d.array ? "{" + s + "}" : s;
}

ActuatorVector HoverTrim(const SimConfig& cfg) {
  const double t = 0.5 * cfg.controller.model.mass * kGravity;
  return {0.0, 0.0, t, t, 0.0, 0.0};
}

std::array<std::array<double, 6>, 4> FirmwareG1(const SimConfig& cfg) {
  const auto& c = cfg.controller;
  const Eigen::Matrix<double, 4, 6> G = IndiEffectiveness(c.model, c.elevon_eff, HoverTrim(cfg), 0.0, 0.0, false);
  std::array<std::array<double, 6>, 4> g1{};
  for (int r = 0; r < 4; ++r)
    for (int f = 0; f < 6; ++f) g1[r][f] = Round15(kGScaling * kRowSign[r] * G(r, kFirmwareToCore[f]) * UnitPerPprz(cfg, f));
  return g1;
}

double PivotInertia(const SimConfig& cfg) {
  const auto& c = cfg.controller;
  return c.model.iyy + c.model.mass * c.pivot.l2 * c.pivot.l2;
}

namespace {

// FirmwareDefines without the finiteness check (the importer names the defines of its file).
std::vector<FirmwareDefine> ComputeDefines(const SimConfig& cfg_in) {
  SimConfig cfg = cfg_in;
  Validate(cfg, "<export>");
  const auto& c = cfg.controller;
  if (c.model.max_tilt != c.model.max_elevon) {
    throw ConfigError("<export>: controller.model: max_tilt_deg = " + FormatNumber(Round15(c.model.max_tilt * kRadToDeg)) +
                      ", max_elevon_deg = " + FormatNumber(Round15(c.model.max_elevon * kRadToDeg)) +
                      ": must be equal for the firmware (one CTRL_EFF_CALC_MAPPING for all servos)");
  }
  const double M = Mapping(cfg);
  std::vector<FirmwareDefine> out;
  FirmwareDefine pf;
  pf.name = "PERIODIC_FREQUENCY";
  pf.configure = true;
  pf.values = {c.indi.rate};
  pf.doc = "control loop rate, Hz";
  out.push_back(pf);

  // STABILIZATION_INDI_
  const auto g1 = FirmwareG1(cfg);
  const char* rows[4] = {"G1_ROLL", "G1_PITCH", "G1_YAW", "G1_THRUST"};
  for (int r = 0; r < 4; ++r)
    out.push_back(From(Def(kIndiPre + rows[r], kIndiSec, kIndiPre, std::vector<double>(g1[r].begin(), g1[r].end()),
                           true, "effectiveness x 1000 at hover trim, per PPRZ (tilt_L, tilt_R, motor_R, motor_L, "
                                 "elevon_L, elevon_R)"),
                       {"controller.model.", "controller.elevon_eff.", "rotor."}));
  out.push_back(Def(kIndiPre + "G2", kIndiSec, kIndiPre, {0, 0, 0, 0, 0, 0}, true,
                    "rotor spin-up yaw effectiveness: not modelled by the controller"));
  const auto& ip = c.indi;
  out.push_back(Def(kIndiPre + "REF_ERR_P", kIndiSec, kIndiPre, {ip.ref_err_p}, false, "1/s^2"));
  out.push_back(Def(kIndiPre + "REF_ERR_Q", kIndiSec, kIndiPre, {ip.ref_err_q}, false, "1/s^2"));
  out.push_back(Def(kIndiPre + "REF_ERR_R", kIndiSec, kIndiPre, {ip.ref_err_r}, false, "1/s^2"));
  out.push_back(Def(kIndiPre + "REF_RATE_P", kIndiSec, kIndiPre, {ip.ref_rate_p}, false, "1/s"));
  out.push_back(Def(kIndiPre + "REF_RATE_Q", kIndiSec, kIndiPre, {ip.ref_rate_q}, false, "1/s"));
  out.push_back(Def(kIndiPre + "REF_RATE_R", kIndiSec, kIndiPre, {ip.ref_rate_r}, false, "1/s"));
  out.push_back(From(Def(kIndiPre + "MAX_P", kIndiSec, kIndiPre, {Round15(ip.max_rate_p * kRadToDeg)}, false,
                        "roll-rate setpoint limit", "deg/s"),
                    {"controller.indi.max_rate_p_deg"}));
  out.push_back(From(Def(kIndiPre + "MAX_Q", kIndiSec, kIndiPre, {Round15(ip.max_rate_q * kRadToDeg)}, false,
                        "pitch-rate setpoint limit", "deg/s"),
                    {"controller.indi.max_rate_q_deg"}));
  out.push_back(From(Def(kIndiPre + "MAX_R", kIndiSec, kIndiPre, {Round15(ip.max_rate_r * kRadToDeg)}, false,
                        "yaw-rate setpoint limit", "deg/s"),
                    {"controller.indi.max_rate_r_deg"}));
  const double fs = Round15(1.0 / c.model.servo_tau), fm = Round15(1.0 / c.model.motor_tau);
  out.push_back(From(Def(kIndiPre + "ACT_FREQ", kIndiSec, kIndiPre, {fs, fs, fm, fm, fs, fs}, true,
                        "first-order actuator bandwidth 1/tau, rad/s"),
                    {"controller.model.servo_tau", "controller.model.motor_tau"}));
  const double rl = Round15(c.model.servo_rate / ip.rate / M);
  out.push_back(From(Def(kIndiPre + "ACT_RATE_LIMIT", kIndiSec, kIndiPre, {rl, rl, kPprzMax, kPprzMax, rl, rl}, true,
                        "PPRZ per control step (motors: no limit)"),
                    {"controller.model.servo_rate", "controller.indi.rate", "controller.model.max_tilt_deg"}));
  out.push_back(Def(kIndiPre + "ACT_IS_SERVO", kIndiSec, kIndiPre, {1, 1, 0, 0, 1, 1}, true, "servo flags"));
  out.push_back(Def(kIndiPre + "WLS_PRIORITIES", kIndiSec, kIndiPre, {ip.wv[0], ip.wv[1], ip.wv[2], ip.wv[3]}, true,
                    "WLS output priorities (p, q, r, thrust)"));
  const WeightSchedule ws(c.schedule);
  const double wt = ws.TiltWeight(0.0), we = ws.ElevonWeight(0.0);
  out.push_back(Def(kIndiPre + "WLS_WU", kIndiSec, kIndiPre, {wt, wt, ip.wu_thrust, ip.wu_thrust, we, we}, true,
                    "WLS input weights at hover (tilt and elevon entries scheduled by the table below)"));
  const double ipiv = PivotInertia(cfg);
  const auto& pp = c.pivot;
  if (pp.gains == "firmware") {
    // The airframe's own torque gains, written as given.
    out.push_back(Def(kIndiPre + "PIVOT_GAIN_THETA", kIndiSec, kIndiPre, {pp.gain_theta}, false,
                      "pivot pitch-error torque gain, N m/rad"));
    out.push_back(Def(kIndiPre + "PIVOT_GAIN_Q", kIndiSec, kIndiPre, {pp.gain_q}, false,
                      "pivot pitch-rate torque gain, N m s/rad"));
    out.push_back(Def(kIndiPre + "PIVOT_GAIN_I", kIndiSec, kIndiPre, {pp.gain_i}, false,
                      "pivot 'integral' gain (restarts every step: adds to GAIN_THETA), N m/rad"));
  } else {
    const std::vector<std::string> from = {"controller.model.iyy", "controller.model.mass", "controller.pivot.l2",
                                           "controller.pivot.k1", "controller.pivot.k2"};
    out.push_back(From(Def(kIndiPre + "PIVOT_GAIN_THETA", kIndiSec, kIndiPre, {Round15(ipiv * pp.k1 * pp.k2)}, false,
                           "pivot pitch-error gain I' k1 k2, N m/rad"),
                       from));
    out.push_back(From(Def(kIndiPre + "PIVOT_GAIN_Q", kIndiSec, kIndiPre, {Round15(ipiv * (pp.k1 + pp.k2))}, false,
                           "pivot pitch-rate gain I' (k1 + k2), N m s/rad"),
                       from));
    out.push_back(Def(kIndiPre + "PIVOT_GAIN_I", kIndiSec, kIndiPre, {0}, false,
                      "pivot integral gain: 0 in the paper's law"));
  }
  if (pp.rate_cutoff > 0)
    out.push_back(Def(kIndiPre + "TAKEOFF_CUTOFF_Q", kIndiSec, kIndiPre, {pp.rate_cutoff}, false,
                      "first-order low pass on the pitch rate of the pivot law, Hz"));
  out.push_back(Def(kIndiPre + "L1", kIndiSec, kIndiPre, {pp.l1}, false, "tilt axis -> tail, m"));
  out.push_back(Def(kIndiPre + "L2", kIndiSec, kIndiPre, {pp.l2}, false, "CG -> tail, m"));
  out.push_back(Def(kIndiPre + "WEIGHT_T", kIndiSec, kIndiPre, {pp.weight_t}, false, "pivot thrust scale, N"));
  const double wsc = kFirmwarePivotTiltScale / pp.weight_tilt;
  out.push_back(From(Def(kIndiPre + "WEIGHT_S", kIndiSec, kIndiPre, {Round15(wsc * wsc)}, false,
                        "pivot tilt weight (63 deg / weight_tilt)^2"),
                    {"controller.pivot.weight_tilt_deg"}));
  out.push_back(Def(kIndiPre + "WU_ALPHA", kIndiSec, kIndiPre, {c.schedule.smoothing}, false,
                    "first-order factor per update on the scheduled weights"));

  // CTRL_EFF_CALC_
  const auto& m = c.model;
  const auto& r = cfg.airframe.rotor;
  out.push_back(Def(kEffPre + "MASS", kEffSec, kEffPre, {m.mass}, false, "kg"));
  out.push_back(Def(kEffPre + "I_XX", kEffSec, kEffPre, {m.ixx}, false, "kg m^2"));
  out.push_back(Def(kEffPre + "I_YY", kEffSec, kEffPre, {m.iyy}, false, "kg m^2"));
  out.push_back(Def(kEffPre + "I_ZZ", kEffSec, kEffPre, {m.izz}, false, "kg m^2"));
  out.push_back(Def(kEffPre + "K1", kEffSec, kEffPre, {r.k1}, false, "thrust curve T = K1 x^2 + K2 x + K3, N/PPRZ^2"));
  out.push_back(Def(kEffPre + "K2", kEffSec, kEffPre, {r.k2}, false, "N/PPRZ"));
  out.push_back(Def(kEffPre + "K3", kEffSec, kEffPre, {r.k3}, false, "N"));
  out.push_back(Def(kEffPre + "Y_DIST", kEffSec, kEffPre, {m.arm_y}, false, "CG -> tilt axis along y_B, m"));
  out.push_back(Def(kEffPre + "Z_DIST", kEffSec, kEffPre, {m.arm_z}, false, "CG -> tilt axis along -z_B, m"));
  out.push_back(Def(kEffPre + "MAPPING", kEffSec, kEffPre, {Round15(M)}, false, "servo rad per PPRZ"));
  out.push_back(From(Def(kEffPre + "PITCH_EFF_AT_60", kEffSec, kEffPre,
                         {Round15(c.elevon_eff.pitch_fwd * M * kGScaling)}, false,
                         "elevon pitch effectiveness x 1000 per PPRZ in forward attitude"),
                     {"controller.elevon_eff.pitch_fwd", "controller.model.max_tilt_deg"}));
  out.push_back(From(Def(kEffPre + "YAW_EFF_AT_60", kEffSec, kEffPre, {Round15(c.elevon_eff.yaw_fwd * M * kGScaling)},
                         false, "elevon yaw effectiveness x 1000 per PPRZ in forward attitude"),
                     {"controller.elevon_eff.yaw_fwd", "controller.model.max_tilt_deg"}));

  // Guidance (no prefix)
  const auto& g = c.guidance;
  out.push_back(Def("GUIDANCE_INDI_POS_GAIN", kGuidSec, "", {g.pos_gain}, false, "1/s"));
  out.push_back(Def("GUIDANCE_INDI_SPEED_GAIN", kGuidSec, "", {g.speed_gain}, false, "1/s"));
  out.push_back(Def("GUIDANCE_INDI_POS_GAINZ", kGuidSec, "", {g.pos_gainz}, false, "1/s"));
  out.push_back(Def("GUIDANCE_INDI_SPEED_GAINZ", kGuidSec, "", {g.speed_gainz}, false, "1/s"));
  out.push_back(Def("GUIDANCE_INDI_MAX_AIRSPEED", kGuidSec, "", {g.max_airspeed}, false, "m/s"));
  out.push_back(Def("GUIDANCE_INDI_FILTER_CUTOFF", kGuidSec, "", {g.accel_cutoff}, false, "Hz"));
  out.push_back(Def("GUIDANCE_INDI_HYBRID_WLS_PRIORITIES", kGuidSec, "", {g.wv[0], g.wv[1], g.wv[2]}, true,
                    "guidance WLS priorities (north, east, down)"));
  out.push_back(Def("GUIDANCE_INDI_HYBRID_WLS_WU", kGuidSec, "", {g.wu[0], g.wu[1], g.wu[2]}, true,
                    "guidance WLS input weights (roll, pitch, thrust)"));
  out.push_back(Def("FWD_SIDESLIP_GAIN", "MISC", "", {g.fwd_sideslip_gain}, false, "rad/s per m/s^2"));
  out.push_back(Def("NAV_CLIMB_VSPEED", "NAV", "", {c.nav.climb_speed}, false, "m/s"));
  out.push_back(Def("NAV_DESCEND_VSPEED", "NAV", "", {-c.nav.descend_speed}, false, "m/s (negative)"));

  // Weight schedule
  const auto& sp = c.schedule;
  out.push_back(Def(kSchedPre + "HOVER_END", kSchedSec, kSchedPre, {Round15(sp.hover_end * kRadToDeg)}, false,
                    "cosine: hover weights above", "deg"));
  out.push_back(Def(kSchedPre + "FWD_START", kSchedSec, kSchedPre, {Round15(sp.fwd_start * kRadToDeg)}, false,
                    "cosine: forward weights below", "deg"));
  out.push_back(Def(kSchedPre + "W_MIN", kSchedSec, kSchedPre, {sp.w_min}, false, "cosine: lower bound"));
  out.push_back(Def(kSchedPre + "W_MAX", kSchedSec, kSchedPre, {sp.w_max}, false, "cosine: upper bound"));
  out.push_back(Def(kSchedPre + "TABLE_MIN", kSchedSec, kSchedPre, {Round15(sp.table_min * kRadToDeg)}, false,
                    "first breakpoint", "deg"));
  out.push_back(Def(kSchedPre + "TABLE_MAX", kSchedSec, kSchedPre, {Round15(sp.table_max * kRadToDeg)}, false,
                    "last breakpoint", "deg"));
  out.push_back(Def(kSchedPre + "TABLE_STEP", kSchedSec, kSchedPre, {Round15(sp.table_step * kRadToDeg)}, false,
                    "breakpoint spacing", "deg"));
  AddCurve(out, "TILT", sp.tilt);
  AddCurve(out, "ELEVON", sp.elevon);
  const int n = static_cast<int>(ws.breakpoints().size());
  auto exact = [&](FirmwareDefine d) {
    d.exact = true;
    return d;
  };
  out.push_back(exact(Def(kSchedPre + "N", kSchedSec, kSchedPre, {double(n)}, false, "table size")));
  out.push_back(exact(Def(kSchedPre + "PITCH_FIRST", kSchedSec, kSchedPre, {ws.breakpoints().front()}, false,
                          "first breakpoint, rad")));
  out.push_back(exact(Def(kSchedPre + "PITCH_LAST", kSchedSec, kSchedPre, {ws.breakpoints().back()}, false,
                          "last breakpoint, rad (evenly spaced in between)")));
  out.push_back(exact(Def(kSchedPre + "TILT", kSchedSec, kSchedPre, ws.tilt_table(), true, "tilt weights")));
  out.push_back(exact(Def(kSchedPre + "ELEVON", kSchedSec, kSchedPre, ws.elevon_table(), true, "elevon weights")));
  return out;
}

}  // namespace

std::vector<FirmwareDefine> FirmwareDefines(const SimConfig& cfg) {
  auto out = ComputeDefines(cfg);
  if (const Unexportable u = FirstUnexportable(out); u.define) throw ConfigError("<export>: " + UnexportableText(u));
  return out;
}

// ------------------------------------------------------------------- export
std::string ExportAirframeXml(const SimConfig& cfg, const std::string& airframe_name) {
  // The name lands in an XML attribute (and in file names of the firmware build): a plain name only.
  const bool plain = !airframe_name.empty() && airframe_name.size() <= 64 &&
                     std::all_of(airframe_name.begin(), airframe_name.end(), [](unsigned char c) {
                       return std::isalnum(c) || c == '_' || c == '-' || c == '.';
                     });
  if (!plain)
    throw ConfigError("<export>: airframe name '" + airframe_name +
                      "': must be 1 to 64 letters, digits, '_', '-' or '.'");
  const auto defs = FirmwareDefines(cfg);
  std::ostringstream os;
  os << "<?xml version=\"1.0\"?>\n"
     << "<!-- Controller parameters exported by tiltsitter (docs/paparazzi.md): actuator order\n"
     << "     tilt_L, tilt_R, motor_R, motor_L, elevon_L, elevon_R; PPRZ units; G1/G2 x 1000.\n"
     << "     To merge them into a full airframe file, use the export command with its airframe option. -->\n"
     << "<airframe name=\"" << airframe_name << "\">\n";
  os << "  <firmware name=\"rotorcraft\">\n";
  for (const auto& d : defs)
    if (d.configure) os << "    <configure name=\"" << d.name << "\" value=\"" << FormatValue(d) << "\"/>\n";
  os << "  </firmware>\n";
  std::vector<std::pair<std::string, std::string>> sections;
  for (const auto& d : defs) {
    if (d.configure) continue;
    if (std::find(sections.begin(), sections.end(), std::make_pair(d.section, d.prefix)) == sections.end())
      sections.emplace_back(d.section, d.prefix);
  }
  for (const auto& [sec, pre] : sections) {
    os << "\n  <section name=\"" << sec << "\"" << (pre.empty() ? "" : " prefix=\"" + pre + "\"") << ">\n";
    if (sec == kSchedSec) {
      os << "    <!-- Lookup table of the WLS input weights versus pitch (rad): n evenly spaced breakpoints\n"
         << "         from PITCH_FIRST to PITCH_LAST; below the first / above the last the end value; else\n"
         << "         s = (pitch - PITCH_FIRST) / (PITCH_LAST - PITCH_FIRST) * (N - 1), i = min(N - 2, floor(s)),\n"
         << "         w = T[i] + (s - i) (T[i+1] - T[i]). The shape defines are for re-import only. -->\n";
    }
    for (const auto& d : defs) {
      if (d.configure || d.section != sec) continue;
      os << "    <define name=\"" << d.name.substr(pre.size()) << "\" value=\"" << FormatValue(d) << "\"";
      if (!d.unit.empty()) os << " unit=\"" << d.unit << "\"";
      if (!d.text.empty()) os << " type=\"string\"";
      std::string doc = d.doc;  // "--" may not appear inside an XML comment
      for (size_t k; (k = doc.find("--")) != std::string::npos;) doc.replace(k, 2, "- -");
      os << "/> <!-- " << doc << " -->\n";
    }
    os << "  </section>\n";
  }
  os << "</airframe>\n";
  return os.str();
}

std::string ExportCHeader(const SimConfig& cfg) {
  const auto defs = FirmwareDefines(cfg);
  std::ostringstream os;
  os << "/* Controller parameters exported by tiltsitter (docs/paparazzi.md).\n"
     << " * Firmware names and code units (rad, rad/s); actuator order tilt_L, tilt_R,\n"
     << " * motor_R, motor_L, elevon_L, elevon_R; G1/G2 scaled by 1000. C99.\n"
     << " * Compile without fused multiply-add contraction (ISO C mode or\n"
     << " * -ffp-contract=off) for results identical to the simulator's.\n"
     << " * Each firmware name is defined only where nothing defined it before (the\n"
     << " * firmware's convention for defaults): included after generated/airframe.h,\n"
     << " * the airframe's values stay in force (merge the same parameters into the\n"
     << " * airframe, `tiltsitter export --airframe`, so that both agree); the weight\n"
     << " * schedule below uses its own TILTSITTER_SCHEDULE_* names either way. */\n"
     << "#ifndef TILTSITTER_PAPARAZZI_PARAMS_H\n#define TILTSITTER_PAPARAZZI_PARAMS_H\n\n";
  std::map<std::string, std::string> sched;  // the lookup's own copies of the table's size and ends
  for (const auto& d : defs) {
    if (d.name.rfind(kSchedPre, 0) == 0 && (d.array && d.exact)) continue;  // tables below as arrays
    std::string v;
    if (!d.text.empty()) {
      v = "\"" + d.text + "\"";
    } else {
      FirmwareDefine code = d;
      code.values = d.CodeValues();
      v = FormatValue(code);
    }
    os << "#ifndef " << d.name << "\n#define " << d.name << " " << v << "  /* " << d.doc
       << (IsAngleUnit(d.unit) ? " (converted to rad)" : "") << " */\n#endif\n";
    for (const char* k : {"N", "PITCH_FIRST", "PITCH_LAST"})
      if (d.name == kSchedPre + k) sched[k] = v;
  }
  if (sched.size() != 3) throw std::logic_error("ExportCHeader: the weight schedule's size or ends are not exported");
  os << "\n/* The schedule table's size and first / last breakpoint (rad), for the lookup. */\n";
  for (const char* k : {"N", "PITCH_FIRST", "PITCH_LAST"})
    os << "#define TILTSITTER_SCHEDULE_" << k << " " << sched[k] << "\n";
  const WeightSchedule ws(cfg.controller.schedule);
  auto table = [&](const char* name, const std::vector<double>& t) {
    os << "static const double " << name << "[TILTSITTER_SCHEDULE_N] = {";
    for (size_t i = 0; i < t.size(); ++i) os << (i ? ", " : "") << (i % 6 == 0 ? "\n  " : "") << FormatNumber(t[i]);
    os << "\n};\n";
  };
  os << "\n/* Weight schedule: table lookup identical to tiltsitter's WeightSchedule. */\n";
  table("tiltsitter_tilt_table", ws.tilt_table());
  table("tiltsitter_elevon_table", ws.elevon_table());
  os << "\n/* w: table of TILTSITTER_SCHEDULE_N values; pitch in rad. */\n"
     << "static inline double tiltsitter_schedule_lookup(const double *w, double pitch)\n{\n"
     << "  const int n = TILTSITTER_SCHEDULE_N;\n"
     << "  const double p0 = TILTSITTER_SCHEDULE_PITCH_FIRST, p1 = TILTSITTER_SCHEDULE_PITCH_LAST;\n"
     << "  double s, f;\n  int i;\n"
     << "  if (!(pitch > p0)) return w[0]; /* also NaN */\n"
     << "  if (pitch >= p1) return w[n - 1];\n"
     << "  s = (pitch - p0) / (p1 - p0) * (n - 1);\n"
     << "  i = (int)s;\n  if (i > n - 2) i = n - 2;\n"
     << "  f = s - i;\n"
     << "  return w[i] + f * (w[i + 1] - w[i]);\n}\n\n"
     << "static inline double tiltsitter_tilt_weight(double pitch)\n{\n"
     << "  return tiltsitter_schedule_lookup(tiltsitter_tilt_table, pitch);\n}\n\n"
     << "static inline double tiltsitter_elevon_weight(double pitch)\n{\n"
     << "  return tiltsitter_schedule_lookup(tiltsitter_elevon_table, pitch);\n}\n\n"
     << "#endif /* TILTSITTER_PAPARAZZI_PARAMS_H */\n";
  return os.str();
}

// ------------------------------------------------------------- XML helpers
namespace {

struct Doc {
  std::string text, origin;
  pugi::xml_document doc;
  std::vector<size_t> newlines;  // offsets of the '\n' of `text` (set by Parse)
  int Line(size_t off) const {
    return 1 + static_cast<int>(std::lower_bound(newlines.begin(), newlines.end(), off) - newlines.begin());
  }
  std::string Where(const pugi::xml_node& n) const { return origin + ":" + std::to_string(Line(n.offset_debug())); }
};

void Parse(Doc& d) {
  d.newlines.clear();
  for (size_t p = d.text.find('\n'); p != std::string::npos; p = d.text.find('\n', p + 1)) d.newlines.push_back(p);
  const auto r = d.doc.load_buffer(d.text.data(), d.text.size(), pugi::parse_default, pugi::encoding_utf8);
  if (!r) {
    const size_t off = std::min<size_t>(static_cast<size_t>(std::max<ptrdiff_t>(r.offset, 0)), d.text.size());
    throw ConfigError(d.origin + ":" + std::to_string(d.Line(off)) + ": malformed XML: " + r.description());
  }
  // pugixml accepts several top-level elements; XML has one root element (a second
  // <airframe> would be found by some lookups and not by others).
  int roots = 0;
  for (pugi::xml_node n = d.doc.first_child(); n; n = n.next_sibling()) {
    if (n.type() == pugi::node_element && ++roots > 1) {
      throw ConfigError(d.origin + ":" + std::to_string(d.Line(static_cast<size_t>(n.offset_debug()))) +
                        ": malformed XML: a second root element <" + n.name() + "> (a document has one)");
    }
  }
  // pugixml accepts an attribute given twice; XML does not (and which one counts would be ambiguous).
  std::vector<pugi::xml_node> stack = {d.doc};
  while (!stack.empty()) {
    const pugi::xml_node n = stack.back();
    stack.pop_back();
    std::vector<std::string_view> names;
    for (pugi::xml_attribute a = n.first_attribute(); a; a = a.next_attribute()) names.emplace_back(a.name());
    std::sort(names.begin(), names.end());
    if (auto twice = std::adjacent_find(names.begin(), names.end()); twice != names.end())
      throw ConfigError(d.Where(n) + ": malformed XML: attribute " + std::string(*twice) + " given twice in <" +
                        n.name() + ">");
    for (pugi::xml_node c = n.first_child(); c; c = c.next_sibling())
      if (c.type() == pugi::node_element) stack.push_back(c);
  }
  if (!d.doc.child("airframe")) throw ConfigError(d.origin + ": not an airframe file (no <airframe> root element)");
}

struct Attr {
  size_t begin, end;  // raw value [begin, end) in the text
};
struct StartTag {
  std::map<std::string, Attr> attrs;
  size_t end = std::string::npos;  // one past '>' (npos: not a complete start tag)
  bool self_closing = false;
};

bool IsXmlSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

// One past the first `s` at or after `from`, npos if there is none.
size_t After(const std::string& t, size_t from, std::string_view s) {
  const size_t p = t.find(s, from);
  return p == std::string::npos ? p : p + s.size();
}

// Scans the raw start tag of an element whose name begins at `off` (as reported
// by the parser, which has already checked that the document is well formed).
// end is npos if the text there is not a complete start tag.
StartTag ScanStartTag(const std::string& t, size_t off) {
  StartTag st;
  size_t p = off;
  while (p < t.size() && !IsXmlSpace(t[p]) && t[p] != '/' && t[p] != '>') ++p;
  while (p < t.size()) {
    while (p < t.size() && IsXmlSpace(t[p])) ++p;
    if (p >= t.size()) break;
    if (t[p] == '/') {
      st.self_closing = true;
      st.end = After(t, p, ">");
      return st;
    }
    if (t[p] == '>') {
      st.end = p + 1;
      return st;
    }
    const size_t nb = p;
    while (p < t.size() && t[p] != '=' && !IsXmlSpace(t[p])) ++p;
    const std::string name = t.substr(nb, p - nb);
    while (p < t.size() && t[p] != '"' && t[p] != '\'') ++p;
    if (p >= t.size()) break;
    const size_t ve = t.find(t[p], p + 1);
    if (ve == std::string::npos) break;
    st.attrs.emplace(name, Attr{p + 1, ve});
    p = ve + 1;
  }
  st.end = std::string::npos;
  return st;
}

// Offset of the '<' of the end tag of the element whose start tag is `st`
// (not self-closing), npos if it is not found.
size_t EndTagOffset(const std::string& t, const StartTag& st) {
  size_t p = st.end;
  int depth = 1;
  while (p != std::string::npos && (p = t.find('<', p)) != std::string::npos) {
    if (t.compare(p, 4, "<!--") == 0) {  // "<!-->" does not end the comment
      p = After(t, p + 4, "-->");
    } else if (t.compare(p, 9, "<![CDATA[") == 0) {
      p = After(t, p + 9, "]]>");
    } else if (t.compare(p, 2, "<?") == 0) {
      p = After(t, p + 2, "?>");
    } else if (t.compare(p, 2, "</") == 0) {
      if (--depth == 0) return p;
      p = After(t, p + 2, ">");
    } else {
      const StartTag inner = ScanStartTag(t, p + 1);
      if (!inner.self_closing) ++depth;
      p = inner.end;
    }
  }
  return std::string::npos;
}

// Whitespace indent of the line on which the element starting at `lt` ('<') stands, if only blanks precede it.
std::optional<std::string> LineIndent(const std::string& t, size_t lt) {
  size_t b = lt;
  while (b > 0 && (t[b - 1] == ' ' || t[b - 1] == '\t')) --b;
  if (b == 0 || t[b - 1] == '\n') return t.substr(b, lt - b);
  return std::nullopt;
}

// A <define> or <configure> element found in the document.
struct Found {
  pugi::xml_node node;
  std::string full;     // prefix + name
  std::string value;    // decoded value attribute
  std::string unit;
  pugi::xml_node container;
};

std::vector<Found> CollectValues(const Doc& d) {
  std::vector<Found> out;
  // Walk the tree to know the section prefix of each define.
  std::vector<pugi::xml_node> stack = {d.doc.child("airframe")};
  while (!stack.empty()) {
    pugi::xml_node n = stack.back();
    stack.pop_back();
    for (pugi::xml_node c : n.children()) {
      if (c.type() != pugi::node_element) continue;
      const std::string nm = c.name();
      if (nm == "define" || nm == "configure") {
        std::string prefix;
        if (std::string(n.name()) == "section") prefix = n.attribute("prefix").value();
        out.push_back({c, prefix + c.attribute("name").value(), c.attribute("value").value(),
                       c.attribute("unit").value(), n});
      } else {
        stack.push_back(c);
      }
    }
  }
  std::sort(out.begin(), out.end(),
            [](const Found& a, const Found& b) { return a.node.offset_debug() < b.node.offset_debug(); });
  return out;
}

// Parses a numeric value text: a number or {a, b, ...}.
bool ParseNumbers(const std::string& raw, std::vector<double>& out, bool& is_array, std::string& why) {
  std::string s = Trim(raw);
  out.clear();
  is_array = false;
  if (!s.empty() && s.front() == '{') {
    if (s.back() != '}') {
      why = "must be a number or an array {a, b, ...}";
      return false;
    }
    is_array = true;
    s = s.substr(1, s.size() - 2);
  }
  std::stringstream ss(s);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    tok = Trim(tok);
    if (tok.empty()) {
      why = "has an empty element";
      return false;
    }
    // strtod in the C locale, not the process's: a '.' is the decimal point whatever locale the
    // program that links this has set (under a German locale "0.5" was not a number).
    char* end = nullptr;
    const double v = ::strtod_l(tok.c_str(), &end, CLocale());
    if (end != tok.c_str() + tok.size()) {
      why = "'" + tok + "' is not a number";
      return false;
    }
    if (std::isnan(v)) {
      why = "must not be NaN";
      return false;
    }
    if (!std::isfinite(v)) {
      why = "must be finite";
      return false;
    }
    out.push_back(v);
  }
  if (out.empty()) {
    why = "is empty";
    return false;
  }
  return true;
}

bool Close(double a, double b) { return a == b || std::abs(a - b) <= 1e-12 * std::max(std::abs(a), std::abs(b)); }

}  // namespace

// -------------------------------------------------------------------- merge
MergeResult MergeAirframe(const std::string& xml, const std::string& origin, const SimConfig& cfg) {
  const auto defs = FirmwareDefines(cfg);
  Doc d;
  d.text = xml;
  d.origin = origin;
  Parse(d);
  // What the document itself means: its own import (on top of cfg for what it
  // does not define), exported. A define whose value is the same for cfg as for
  // that meaning is not changed by cfg, so its text stays as it is, also where
  // the file's number is not what the exporter would write (G1 rotor entries
  // and WLS_WU tilt/elevon entries are derived; the file's may be flight-tuned).
  // A document that does not import (not this aircraft's) gets every value.
  std::vector<FirmwareDefine> meant;
  std::string not_imported;
  try {
    meant = FirmwareDefines(ImportAirframe(xml, origin, cfg).config);
  } catch (const ConfigError& e) {
    meant.clear();
    not_imported = e.what();
  }
  auto unchanged = [&](const FirmwareDefine& def) {
    for (const auto& m : meant) {
      if (m.name != def.name || m.configure != def.configure) continue;
      // Close, not ==: the meaning and cfg reach a value by different roundings
      // (e.g. ACT_RATE_LIMIT through the servo rate at another PERIODIC_FREQUENCY).
      bool same = m.values.size() == def.values.size() && m.text == def.text && m.unit == def.unit;
      for (size_t i = 0; same && i < m.values.size(); ++i) same = Close(m.values[i], def.values[i]);
      return same;
    }
    return false;
  };
  const std::string& t = d.text;
  const auto found = CollectValues(d);

  struct Edit {
    size_t begin, end;
    std::string text;
  };
  std::vector<Edit> edits;
  MergeResult res;
  std::vector<const FirmwareDefine*> missing;
  if (!not_imported.empty()) {
    // The import's error, its lines joined (they name the file, line, define and rule).
    std::string why = not_imported;
    for (size_t at = why.find('\n'); at != std::string::npos; at = why.find('\n', at)) why.replace(at, 1, " ");
    res.notes.push_back(origin + ": does not import as this aircraft's airframe (" + why +
                        "): every value is written from the parameters, flight-tuned ones (G1, WLS_WU, ...) included");
  }

  for (const auto& def : defs) {
    bool any = false;
    for (const auto& f : found) {
      if (f.full != def.name || (std::string_view(f.node.name()) == "configure") != def.configure) continue;
      any = true;
      if (unchanged(def)) continue;
      const std::string where = d.Where(f.node);
      // Value text in the unit of the existing element.
      FirmwareDefine w = def;
      if (IsAngleUnit(def.unit)) {
        if (f.unit.empty() || f.unit == "rad" || f.unit == "rad/s") {
          w.values = def.CodeValues();
          w.unit = "";
        } else if (!IsAngleUnit(f.unit)) {
          throw ConfigError(where + ": define " + def.name + " unit=\"" + f.unit +
                            "\": unsupported unit (expected deg, deg/s, rad, rad/s or none)");
        }
      } else if (!f.unit.empty() && !IsSiUnit(f.unit)) {
        throw ConfigError(where + ": define " + def.name + " unit=\"" + f.unit +
                          "\": unsupported unit (the exported value is SI; expected no unit)");
      }
      const std::string new_text = FormatValue(w);
      std::vector<double> old;
      bool arr;
      std::string why;
      bool same;
      if (def.values.empty()) {
        same = Trim(f.value) == def.text;
      } else {
        same = ParseNumbers(f.value, old, arr, why) && old.size() == w.values.size();
        for (size_t i = 0; same && i < old.size(); ++i) same = Close(old[i], w.values[i]);
      }
      if (same) continue;
      const StartTag st = ScanStartTag(t, f.node.offset_debug());
      if (st.end == std::string::npos) throw ConfigError(where + ": cannot read the start tag of " + def.name);
      auto it = st.attrs.find("value");
      if (it == st.attrs.end()) {  // <define name="X"/> without value: add the attribute after the element name
        const size_t name_end = f.node.offset_debug() + std::strlen(f.node.name());
        edits.push_back({name_end, name_end, " value=\"" + new_text + "\""});
      } else {
        edits.push_back({it->second.begin, it->second.end, new_text});
      }
      res.changes.push_back(where + ": " + def.name + ": " + Trim(f.value) + " -> " + new_text);
    }
    if (!any) missing.push_back(&def);
  }
  if (cfg.controller.pivot.rate_cutoff == 0) {
    bool present = false;
    for (const auto& f : found) {
      if (f.full != kIndiPre + "TAKEOFF_CUTOFF_Q") continue;
      present = true;
      res.notes.push_back(d.Where(f.node) + ": " + f.full + " = " + Trim(f.value) +
                          " kept: controller.pivot.rate_cutoff = 0 (no filter) has no firmware form, the aircraft "
                          "filters the pivot's pitch rate at this cutoff");
    }
    if (!present)
      res.notes.push_back(origin + ": " + kIndiPre + "TAKEOFF_CUTOFF_Q not written: controller.pivot.rate_cutoff = 0 "
                          "(no filter) has no firmware form, the aircraft filters the pivot's pitch rate at its "
                          "built-in 5 Hz");
  }

  // Containers for the missing values.
  const pugi::xml_node root = d.doc.child("airframe");
  // A section of the define's name whose prefix begins its C name (another prefix cannot hold it).
  auto find_section = [&](const FirmwareDefine& def) -> pugi::xml_node {
    for (pugi::xml_node s : root.children("section"))
      if (def.section == s.attribute("name").value() && def.name.rfind(s.attribute("prefix").value(), 0) == 0) return s;
    return {};
  };
  pugi::xml_node guidance_module;
  for (pugi::xpath_node xn : d.doc.select_nodes("//module[@name='guidance']")) {
    guidance_module = xn.node();
    break;
  }
  pugi::xml_node firmware = root.child("firmware");
  // Missing values grouped by container (existing element) or new section.
  std::map<size_t, std::vector<const FirmwareDefine*>> into;  // container name offset -> values
  std::map<size_t, pugi::xml_node> containers;
  std::vector<std::pair<std::string, std::string>> new_sections;
  std::map<std::string, std::vector<const FirmwareDefine*>> new_section_defs;
  for (const FirmwareDefine* def : missing) {
    pugi::xml_node c;
    if (def->configure) {
      c = firmware;
      if (!c) {
        res.changes.push_back(origin + ": " + def->name + ": not added (no <firmware> element)");
        continue;
      }
    } else if (def->section == kGuidSec && guidance_module) {
      c = guidance_module;
    } else {
      c = find_section(*def);
    }
    if (c) {
      into[c.offset_debug()].push_back(def);
      containers[c.offset_debug()] = c;
    } else {
      if (!new_section_defs.count(def->section)) new_sections.emplace_back(def->section, def->prefix);
      new_section_defs[def->section].push_back(def);
    }
  }
  auto element = [](const FirmwareDefine& def, const std::string& prefix) {
    std::string s = def.configure ? "<configure" : "<define";
    s += " name=\"" + def.name.substr(prefix.size()) + "\" value=\"" + FormatValue(def) + "\"";
    if (!def.unit.empty()) s += " unit=\"" + def.unit + "\"";
    if (!def.text.empty()) s += " type=\"string\"";
    return s + "/>";
  };
  // Appends `block` to the content of element `c`: before its end tag (at the newline before it
  // when the end tag stands on its own line), or opening it when it is self-closing.
  auto append = [&](const pugi::xml_node& c, const std::string& block, const std::string& end_indent) {
    const size_t off = c.offset_debug();
    const StartTag st = ScanStartTag(t, off);
    if (st.end == std::string::npos) throw ConfigError(d.Where(c) + ": cannot read the start tag of <" + c.name() + ">");
    if (st.self_closing) {
      edits.push_back({st.end - 2, st.end, ">" + block + "\n" + end_indent + "</" + c.name() + ">"});
      return;
    }
    const size_t end_lt = EndTagOffset(t, st);
    if (end_lt == std::string::npos) throw ConfigError(d.Where(c) + ": cannot find the end tag of <" + c.name() + ">");
    size_t b = end_lt;
    while (b > 0 && (t[b - 1] == ' ' || t[b - 1] == '\t')) --b;
    const size_t at = (b > 0 && t[b - 1] == '\n') ? b - 1 : end_lt;
    edits.push_back({at, at, block});
  };
  for (const auto& [off, list] : into) {
    const pugi::xml_node c = containers[off];
    const std::string prefix = std::string(c.name()) == "section" ? c.attribute("prefix").value() : "";
    std::string indent = "  ";
    pugi::xml_node last;
    for (pugi::xml_node ch : c.children())
      if (ch.type() == pugi::node_element) last = ch;
    const auto cont_indent = LineIndent(t, off - 1);
    if (last) {
      if (auto li = LineIndent(t, last.offset_debug() - 1)) indent = *li;
    } else if (cont_indent) {
      indent = *cont_indent + "  ";
    }
    std::string block;
    for (const FirmwareDefine* def : list) {
      block += "\n" + indent + element(*def, prefix);
      res.changes.push_back(d.Where(c) + ": + " + def->name + " = " + FormatValue(*def) + " (in <" + c.name() +
                            " name=\"" + c.attribute("name").value() + "\">)");
    }
    append(c, block, cont_indent.value_or(""));
  }
  if (!new_sections.empty()) {
    std::string indent = "  ";
    if (pugi::xml_node s = root.child("section")) {
      if (auto li = LineIndent(t, s.offset_debug() - 1)) indent = *li;
    }
    std::string block;
    for (const auto& [sec, pre] : new_sections) {
      block += "\n\n" + indent + "<section name=\"" + sec + "\"" + (pre.empty() ? "" : " prefix=\"" + pre + "\"") + ">";
      for (const FirmwareDefine* def : new_section_defs[sec]) {
        block += "\n" + indent + "  " + element(*def, pre);
        res.changes.push_back(origin + ": + " + def->name + " = " + FormatValue(*def) + " (new section " + sec + ")");
      }
      block += "\n" + indent + "</section>";
    }
    append(root, block, LineIndent(t, root.offset_debug() - 1).value_or(""));
  }
  std::stable_sort(edits.begin(), edits.end(), [](const Edit& a, const Edit& b) { return a.begin < b.begin; });
  std::string out;
  size_t pos = 0;
  for (const auto& e : edits) {
    out.append(t, pos, e.begin - pos);
    out += e.text;
    pos = e.end;
  }
  out.append(t, pos, std::string::npos);
  // The result must parse again (the edits only touch attribute values and whole elements).
  Doc check;
  check.text = out;
  check.origin = origin + " (merged)";
  Parse(check);
  res.text = std::move(out);
  return res;
}

// ------------------------------------------------------------------- import
namespace {

class Importer {
 public:
  Importer(const std::string& xml, const std::string& origin, const SimConfig& base) {
    d_.text = xml;
    d_.origin = origin;
    Parse(d_);
    found_ = CollectValues(d_);
    res_.config = base;
  }

  ImportResult Run();

 private:
  // Value in code units (deg -> rad), checked for duplicates with different values.
  std::optional<std::vector<double>> Get(const std::string& name, int n, bool configure = false) {
    const Found* first = nullptr;
    std::vector<double> vals;
    for (const auto& f : found_) {
      if (f.full != name || (std::string(f.node.name()) == "configure") != configure) continue;
      std::vector<double> v;
      bool arr;
      std::string why;
      const std::string what = d_.Where(f.node) + ": " + (configure ? "configure " : "define ") + name +
                               " value \"" + f.value + "\": ";
      if (!ParseNumbers(f.value, v, arr, why)) throw ConfigError(what + why);
      if (n == 1 && (arr || v.size() != 1)) throw ConfigError(what + "must be a single number");
      if (n > 1 && (!arr || static_cast<int>(v.size()) != n))
        throw ConfigError(what + "must be an array of " + std::to_string(n) + " numbers {a, b, ...} (got " +
                          std::to_string(v.size()) + ")");
      if (IsAngleUnit(f.unit)) {
        for (double& x : v) x *= kDegToRad;
      } else if (!f.unit.empty() && !IsSiUnit(f.unit)) {
        throw ConfigError(d_.Where(f.node) + ": define " + name + " unit=\"" + f.unit + "\": unsupported unit");
      }
      if (first) {
        bool same = v.size() == vals.size();
        for (size_t i = 0; same && i < v.size(); ++i) same = Close(v[i], vals[i]);
        if (!same)
          throw ConfigError(what + "differs from the value at line " + std::to_string(d_.Line(first->node.offset_debug())) +
                            ": a define must have one value");
        continue;
      }
      first = &f;
      vals = v;
    }
    if (!first) return std::nullopt;
    where_[name] = d_.Where(first->node);
    return vals;
  }
  std::optional<double> Num(const std::string& name) {
    auto v = Get(name, 1);
    if (!v) return std::nullopt;
    return (*v)[0];
  }
  std::optional<std::string> Text(const std::string& name) {
    for (const auto& f : found_)
      if (f.full == name && std::string(f.node.name()) == "define") {
        where_[name] = d_.Where(f.node);
        return Trim(f.value);
      }
    return std::nullopt;
  }
  std::string At(const std::string& name) const {
    auto it = where_.find(name);
    return it == where_.end() ? d_.origin : it->second;
  }
  [[noreturn]] void Fail(const std::string& name, double v, const std::string& rule) const {
    throw ConfigError(At(name) + ": define " + name + " value " + FormatNumber(v) + ": " + rule);
  }
  double Positive(const std::string& name, double v) const {
    if (!(v > 0)) Fail(name, v, "must be > 0");
    return v;
  }
  // Reads a scalar into `dst` (SI = file value / divisor) and records the path.
  // A divisor, not a reciprocal factor: 1 / divisor can overflow where the
  // quotient does not (a subnormal mapping).
  void Set(const std::string& name, double& dst, const std::string& path, bool positive = false,
           double divisor = 1.0) {
    if (auto v = Num(name)) {
      if (positive) Positive(name, *v);
      dst = divisor == 1.0 ? *v
                           : ShortestPreimage(*v / divisor, 1.0, [&](double x) { return Round15(x * divisor); }, *v);
      Imported(name, {path});
    } else {
      res_.notes.push_back(name + ": not in the file, " + path + " kept");
    }
  }
  void Note(const std::string& s) { res_.notes.push_back(s); }
  // One error line: `body` at the one define it comes from, or listing them.
  std::string Attributed(const std::string& body, const std::set<std::string>& defines) const {
    if (defines.size() == 1) return At(*defines.begin()) + ": " + body + " [define " + *defines.begin() + "]";
    std::string from;
    for (const auto& name : defines) from += (from.empty() ? "" : ", ") + name + " at " + At(name);
    return d_.origin + ": " + body + (from.empty() ? " [not set by the file]" : " [defines " + from + "]");
  }
  // Records the SimConfig paths set from define `name` (Source: a further define they depend on).
  void Source(const std::string& name, std::initializer_list<std::string> paths) {
    for (const auto& p : paths) source_[p].insert(name);
  }
  void Imported(const std::string& name, std::initializer_list<std::string> paths) {
    res_.imported.insert(res_.imported.end(), paths);
    Source(name, paths);
  }
  void ValidateImported() const;
  void CheckExportable() const;
  void ReadPivotGains();
  void ReadSchedule();
  void CheckActuators();

  Doc d_;
  std::vector<Found> found_;
  std::map<std::string, std::string> where_;
  std::map<std::string, std::set<std::string>> source_;  // SimConfig path -> defines it was read from
  ImportResult res_;
};

// Validates the imported values. Each error line names the define (with its
// line) that the offending value was read from, or says that the value is not
// from the file.
void Importer::ValidateImported() const {
  SimConfig check = res_.config;
  const std::vector<Violation> violations = Violations(check, d_.origin);
  if (violations.empty()) return;
  std::string msg = d_.origin + ": the imported values violate a parameter rule:";
  const std::string lead = d_.origin + ": ";
  for (const Violation& v : violations) {
    const std::string body = v.message.rfind(lead, 0) == 0 ? v.message.substr(lead.size()) : v.message;
    // The defines behind the keys the range or rule names.
    std::set<std::string> defines;
    for (const auto& key : v.keys)
      for (const auto& [path, from] : source_)
        if (key.Names(path)) defines.insert(from.begin(), from.end());
    msg += "\n" + Attributed(body, defines);
  }
  throw ConfigError(msg);
}

// The export of the imported values must import again: a value the exporter
// computes (e.g. ACT_RATE_LIMIT, divided by MAPPING; the pivot torque gains from
// k1, k2 and the inertia) must be one the importer takes.
void Importer::CheckExportable() const {
  const auto defs = ComputeDefines(res_.config);  // validated: ComputeDefines' own checks hold
  const Unexportable u = FirstUnexportable(defs);
  if (!u.define) return;
  std::set<std::string> defines;
  for (const auto& key : u.define->from)
    for (const auto& [path, from] : source_)
      if (path == key || (key.back() == '.' && path.rfind(key, 0) == 0)) defines.insert(from.begin(), from.end());
  throw ConfigError(Attributed("the imported values do not export: " + UnexportableText(u), defines));
}

void Importer::CheckActuators() {
  static const std::array<std::set<std::string>, 6> kAliases = {
      std::set<std::string>{"tilt_left", "tilt_l"},
      {"tilt_right", "tilt_r"},
      {"mot_right", "motor_right", "motor_r", "rm"},
      {"mot_left", "motor_left", "motor_l", "lm"},
      {"ele_left", "elevon_left", "elevon_l"},
      {"ele_right", "elevon_right", "elevon_r"}};
  if (auto names = Text("NPS_ACTUATOR_NAMES")) {
    std::vector<std::string> list;
    std::stringstream ss(*names);
    std::string tok;
    while (std::getline(ss, tok, ',')) {
      tok = Trim(tok);
      std::transform(tok.begin(), tok.end(), tok.begin(), [](unsigned char ch) { return std::tolower(ch); });
      list.push_back(tok);
    }
    const std::string what = At("NPS_ACTUATOR_NAMES") + ": define NPS_ACTUATOR_NAMES value \"" + *names + "\": ";
    if (list.size() != 6) throw ConfigError(what + "must name 6 actuators (got " + std::to_string(list.size()) + ")");
    for (size_t i = 0; i < 6; ++i) {
      int slot = -1;
      for (int s = 0; s < 6; ++s)
        if (kAliases[s].count(list[i])) slot = s;
      if (slot < 0)
        throw ConfigError(what + "unknown actuator '" + list[i] +
                          "' (expected tilt_left, tilt_right, mot_right, mot_left, ele_left, ele_right)");
      if (slot != static_cast<int>(i))
        throw ConfigError(what + "actuator " + std::to_string(i) + " is '" + list[i] + "', the firmware order must be " +
                          "tilt_L, tilt_R, motor_R, motor_L, elevon_L, elevon_R");
    }
  }
  if (auto n = Get("INDI_NUM_ACT", 1, true)) {
    if ((*n)[0] != 6) throw ConfigError(At("INDI_NUM_ACT") + ": configure INDI_NUM_ACT value " +
                                        FormatNumber((*n)[0]) + ": must be 6 (tilt_L, tilt_R, motor_R, motor_L, elevon_L, elevon_R)");
  }
  if (auto s = Get(kIndiPre + "ACT_IS_SERVO", 6)) {
    const std::vector<double> want = {1, 1, 0, 0, 1, 1};
    if (*s != want)
      throw ConfigError(At(kIndiPre + "ACT_IS_SERVO") + ": define " + kIndiPre + "ACT_IS_SERVO: must be {1, 1, 0, 0, 1, 1} " +
                        "(actuators tilt_L, tilt_R, motor_R, motor_L, elevon_L, elevon_R)");
  }
}

// PIVOT_GAIN_THETA, _Q, _I and TAKEOFF_CUTOFF_Q (after L2 and the model: I' needs them).
void Importer::ReadPivotGains() {
  auto& pp = res_.config.controller.pivot;
  const std::string I = kIndiPre;
  const std::string nt = I + "PIVOT_GAIN_THETA", nq = I + "PIVOT_GAIN_Q", ni = I + "PIVOT_GAIN_I";
  auto gain = [&](const std::string& name) -> std::optional<double> {
    auto v = Num(name);
    if (v && !(*v >= 0 && *v <= kMaxPivotTorqueGain))
      Fail(name, *v, "must be in [0, " + FormatNumber(kMaxPivotTorqueGain) + "] (N m per rad or rad/s)");
    return v;
  };
  const auto gt = gain(nt), gq = gain(nq), gi = gain(ni);
  if (gt && gq) {
    double giv = 0;
    if (gi) {
      giv = *gi;
    } else {
      Note(ni + ": not in the file: taken as 0 (the firmware compiles in a fallback of 1.0 when it is absent; "
           "define it)");
    }
    // Paper form when it reproduces the file's values (the export then writes them back unchanged):
    // no integral gain and real roots k1 <= k2 of k1 k2 = GAIN_THETA / I', k1 + k2 = GAIN_Q / I'.
    const double ipiv = PivotInertia(res_.config);
    const double prod = *gt / ipiv, sum = *gq / ipiv;
    const double disc = sum * sum - 4.0 * prod;
    bool paper = false;
    if (giv == 0 && prod > 0) {
      const double r = std::sqrt(std::max(disc, 0.0));  // rounding may leave a critically damped pair at -0
      const double k1 = Round15(0.5 * (sum - r)), k2 = Round15(0.5 * (sum + r));
      if (k1 > 0 && Close(Round15(ipiv * k1 * k2), *gt) && Close(Round15(ipiv * (k1 + k2)), *gq)) {
        pp.k1 = k1;
        pp.k2 = k2;
        paper = true;
      }
    }
    if (paper) {
      pp.gains = "paper";
      Imported(nt, {"controller.pivot.gains", "controller.pivot.k1", "controller.pivot.k2"});
      Source(nq, {"controller.pivot.gains", "controller.pivot.k1", "controller.pivot.k2"});
    } else {
      if (!(*gt + giv > 0)) Fail(nt, *gt, "GAIN_THETA + GAIN_I must be > 0 (no pitch stiffness otherwise)");
      pp.gains = "firmware";
      pp.gain_theta = *gt;
      pp.gain_q = *gq;
      pp.gain_i = giv;
      Imported(nt, {"controller.pivot.gains", "controller.pivot.gain_theta"});
      Imported(nq, {"controller.pivot.gain_q"});
      Source(nq, {"controller.pivot.gains"});
      if (gi) {
        Imported(ni, {"controller.pivot.gain_i"});
      } else {
        res_.imported.push_back("controller.pivot.gain_i");  // taken as 0
      }
      char buf[300];
      if (giv != 0) {
        std::snprintf(buf, sizeof buf, "%s = %s: pivot gains imported as given (controller.pivot.gains = \"firmware\")",
                      ni.c_str(), FormatNumber(giv).c_str());
      } else {
        // zeta with two decimals by to_chars: the C form whatever the process's locale.
        char zeta[32];
        const auto zr = std::to_chars(zeta, zeta + sizeof zeta - 1, prod > 0 ? sum / (2.0 * std::sqrt(prod)) : 0.0,
                                      std::chars_format::fixed, 2);
        *zr.ptr = '\0';
        std::snprintf(buf, sizeof buf,
                      "%s, %s: no real k1, k2 (zeta %s): pivot gains imported as given "
                      "(controller.pivot.gains = \"firmware\")",
                      nt.c_str(), nq.c_str(), zeta);
      }
      Note(buf);
    }
  } else if (gt || gq) {
    throw ConfigError(d_.origin + ": defines " + nt + " and " + nq + ": both or neither must be given");
  } else if (gi) {
    // Without the pair it would be ignored, and the file would mean a gain it does not hold.
    throw ConfigError(At(ni) + ": define " + ni + " value " + FormatNumber(*gi) + ": given without " + nt + " and " +
                      nq + " (it adds to GAIN_THETA: give it with both, or leave it out)");
  } else {
    // None of the three: the aircraft would fly the firmware's compiled-in 1.0 for each.
    Note(nt + ", " + nq + ", " + ni + ": not in the file: the pivot gains are kept (controller.pivot.gains = \"" +
         pp.gains + "\"); the firmware compiles in 1.0 for each when they are absent, which the simulator does "
         "not fly");
  }
  const std::string nc = I + "TAKEOFF_CUTOFF_Q";
  if (auto fc = Num(nc)) {
    const double rate = res_.config.controller.indi.rate;
    if (!(*fc > 0 && *fc < 0.5 * rate))
      Fail(nc, *fc, "must be in (0, " + FormatNumber(0.5 * rate) + ") Hz (0 < cutoff < PERIODIC_FREQUENCY / 2)");
    pp.rate_cutoff = *fc;
    Imported(nc, {"controller.pivot.rate_cutoff"});
  } else {
    Note(nc + ": not in the file: controller.pivot.rate_cutoff kept (" + FormatNumber(pp.rate_cutoff) +
         " Hz, 0: unfiltered); the firmware filters the pivot's pitch rate at a built-in 5 Hz when it is absent");
  }
}

void Importer::ReadSchedule() {
  auto& sp = res_.config.controller.schedule;
  bool present = false;
  for (const auto& f : found_) present |= f.full.rfind(kSchedPre, 0) == 0;
  if (!present) {
    Note("no " + kSchedSec + " section: controller.schedule kept (WLS_WU tilt/elevon entries checked against it)");
    return;
  }
  const std::string P = kSchedPre;
  Set(P + "HOVER_END", sp.hover_end, "controller.schedule.hover_end_deg");
  Set(P + "FWD_START", sp.fwd_start, "controller.schedule.fwd_start_deg");
  Set(P + "W_MIN", sp.w_min, "controller.schedule.w_min", true);
  Set(P + "W_MAX", sp.w_max, "controller.schedule.w_max", true);
  Set(P + "TABLE_MIN", sp.table_min, "controller.schedule.table_min_deg");
  Set(P + "TABLE_MAX", sp.table_max, "controller.schedule.table_max_deg");
  Set(P + "TABLE_STEP", sp.table_step, "controller.schedule.table_step_deg", true);
  for (const auto& [key, curve] : {std::pair<std::string, CurveParams*>{"TILT", &sp.tilt}, {"ELEVON", &sp.elevon}}) {
    const std::string lower = key == "TILT" ? "tilt" : "elevon";
    auto shape = Text(P + key + "_SHAPE");
    if (!shape) continue;
    if (*shape != "cosine" && *shape != "smoothstep" && *shape != "pchip")
      throw ConfigError(At(P + key + "_SHAPE") + ": define " + P + key + "_SHAPE value \"" + *shape +
                        "\": must be one of cosine smoothstep pchip");
    curve->shape = *shape;
    Imported(P + key + "_SHAPE", {"controller.schedule." + lower + ".shape"});
    if (*shape == "smoothstep") {
      Set(P + key + "_CENTER", curve->center, "controller.schedule." + lower + ".center_deg");
      Set(P + key + "_WIDTH", curve->width, "controller.schedule." + lower + ".width_deg", true);
      Set(P + key + "_LOG10_FWD", curve->log10_fwd, "controller.schedule." + lower + ".log10_fwd");
      Set(P + key + "_LOG10_HOVER", curve->log10_hover, "controller.schedule." + lower + ".log10_hover");
    } else if (*shape == "pchip") {
      // Length from the file itself (2..8 knots).
      const std::string pn = P + key + "_KNOT_PITCH_DEG", wn = P + key + "_KNOT_LOG10_W";
      std::optional<std::string> praw = Text(pn);
      if (!praw) throw ConfigError(d_.origin + ": define " + pn + " missing for the pchip shape");
      const int k = static_cast<int>(std::count(praw->begin(), praw->end(), ',')) + 1;
      if (k < 2 || k > kMaxScheduleKnots)
        throw ConfigError(At(pn) + ": define " + pn + " value \"" + *praw + "\": must have 2.." +
                          std::to_string(kMaxScheduleKnots) + " knots");
      // The name gives the unit (the exporter writes none): a unit attribute would convert twice or not at all.
      for (const auto& f : found_)
        if (f.full == pn && !f.unit.empty())
          throw ConfigError(d_.Where(f.node) + ": define " + pn + " unit=\"" + f.unit +
                            "\": the knot pitches are in deg by the name; no unit attribute");
      auto p = Get(pn, k);
      auto w = Get(wn, k);
      if (!w) throw ConfigError(d_.origin + ": define " + wn + " missing for the pchip shape");
      curve->knots = k;
      for (int i = 0; i < k; ++i) {
        curve->knot_pitch[i] = ShortestPreimage((*p)[i] * kDegToRad, kDegToRad,
                                                [](double x) { return Round15(x * kRadToDeg); }, (*p)[i]);
        curve->knot_log10_w[i] = (*w)[i];
      }
      const std::string sec = "controller.schedule." + lower + ".";
      Imported(pn, {sec + "knots"});
      for (int i = 0; i < k; ++i) {
        Imported(pn, {sec + "pitch" + std::to_string(i) + "_deg"});
        Imported(wn, {sec + "log10_w" + std::to_string(i)});
      }
    }
  }
  // The table in the file must be the one these parameters give (the firmware flies the table).
  ValidateImported();
  const WeightSchedule ws(sp);
  const int n = static_cast<int>(ws.breakpoints().size());
  if (auto nn = Num(P + "N")) {
    if (*nn != n) Fail(P + "N", *nn, "must be " + std::to_string(n) + " for TABLE_MIN/MAX/STEP");
  }
  for (const auto& [name, table] : {std::pair<std::string, const std::vector<double>*>{P + "TILT", &ws.tilt_table()},
                                    {P + "ELEVON", &ws.elevon_table()}}) {
    auto v = Get(name, n);
    if (!v) continue;
    for (int i = 0; i < n; ++i) {
      if (std::abs((*v)[i] - (*table)[i]) > 1e-9 * std::max(1.0, std::abs((*table)[i])))
        throw ConfigError(At(name) + ": define " + name + " element " + std::to_string(i) + " = " +
                          FormatNumber((*v)[i]) + ": does not match the schedule parameters (expected " +
                          FormatNumber((*table)[i]) + "); re-export the table with tiltsitter export");
    }
  }
}

ImportResult Importer::Run() {
  const pugi::xml_node root = d_.doc.child("airframe");
  for (const auto& [sec, pre] : {std::pair<std::string, std::string>{kIndiSec, kIndiPre}, {kEffSec, kEffPre}}) {
    bool ok = false;
    for (pugi::xml_node s : root.children("section")) ok |= sec == s.attribute("name").value();
    if (!ok)
      throw ConfigError(d_.origin + ": missing section <section name=\"" + sec + "\" prefix=\"" + pre + "\">");
  }
  CheckActuators();
  auto& c = res_.config.controller;
  auto& m = c.model;
  auto& r = res_.config.airframe.rotor;
  const std::string E = kEffPre, I = kIndiPre;

  // Vehicle model and servo mapping first: the conversions need them.
  auto mapping = Num(E + "MAPPING");
  if (!mapping) throw ConfigError(d_.origin + ": define " + E + "MAPPING missing (servo rad per PPRZ)");
  Positive(E + "MAPPING", *mapping);
  const double M = *mapping;
  m.max_tilt = m.max_elevon =
      ShortestPreimage(M * kPprzMax, kDegToRad, [](double x) { return Round15(x / kPprzMax); }, M);
  Imported(E + "MAPPING", {"controller.model.max_tilt_deg", "controller.model.max_elevon_deg"});
  Set(E + "MASS", m.mass, "controller.model.mass", true);
  Set(E + "I_XX", m.ixx, "controller.model.ixx", true);
  Set(E + "I_YY", m.iyy, "controller.model.iyy", true);
  Set(E + "I_ZZ", m.izz, "controller.model.izz", true);
  Set(E + "Y_DIST", m.arm_y, "controller.model.arm_y", true);
  Set(E + "Z_DIST", m.arm_z, "controller.model.arm_z", true);
  const double base_full_thrust = r.max_thrust();
  Set(E + "K1", r.k1, "rotor.k1");
  Set(E + "K2", r.k2, "rotor.k2");
  Set(E + "K3", r.k3, "rotor.k3");
  // The controller's thrust limit is the curve's full-throttle thrust: a curve other than the
  // base's moves it along (the base's own limit, 7.6 N against its curve's 7.637, is kept when
  // the curve is the same).
  if (r.max_thrust() != base_full_thrust && std::isfinite(r.max_thrust())) {
    m.max_thrust = Round15(r.max_thrust());
    for (const char* k : {"K1", "K2", "K3"})
      if (Num(E + k)) Source(E + k, {"controller.model.max_thrust"});
    res_.imported.push_back("controller.model.max_thrust");
    Note("controller.model.max_thrust = " + ShortestDecimal(m.max_thrust) + " N: the full-throttle thrust of " + E +
         "K1..K3 (the base's curve gives " + ShortestDecimal(base_full_thrust) + " N)");
  }
  // (x M) kG, as the export computes them, with the mapping it computes from max_tilt.
  for (auto [name, dst, path] : {std::tuple<std::string, double*, const char*>{
                                     E + "PITCH_EFF_AT_60", &c.elevon_eff.pitch_fwd, "controller.elevon_eff.pitch_fwd"},
                                 {E + "YAW_EFF_AT_60", &c.elevon_eff.yaw_fwd, "controller.elevon_eff.yaw_fwd"}}) {
    if (auto v = Num(name)) {
      const double Mx = m.max_tilt / kPprzMax;
      *dst = ShortestPreimage(*v / (kGScaling * Mx), 1.0, [&](double x) { return Round15(x * Mx * kGScaling); }, *v);
      Imported(name, {path});
    } else {
      Note(name + ": not in the file, " + path + " kept");
    }
  }
  // Values converted with the servo mapping (PPRZ -> rad) come from it too.
  for (const char* p : {"controller.elevon_eff.pitch_fwd", "controller.elevon_eff.yaw_fwd"})
    if (source_.count(p)) Source(E + "MAPPING", {p});

  if (auto f = Get("PERIODIC_FREQUENCY", 1, true)) {
    c.indi.rate = Positive("PERIODIC_FREQUENCY", (*f)[0]);
    Imported("PERIODIC_FREQUENCY", {"controller.indi.rate"});
    // The controller runs every whole number of physics steps: a frequency that is no whole
    // fraction of the base's physics rate (512 Hz on 1 ms) takes the physics step with it.
    double& dt = res_.config.sim.physics_dt;
    const double steps = PhysicsStepsPerControl(c.indi.rate, dt);
    if (std::isfinite(steps) && std::abs(steps - std::round(steps)) > 1e-9 * steps) {
      const double k = std::max(1.0, std::round(steps));
      const double old_dt = dt;
      dt = 1.0 / (c.indi.rate * k);
      Imported("PERIODIC_FREQUENCY", {"sim.physics_dt"});
      Note("PERIODIC_FREQUENCY " + ShortestDecimal(c.indi.rate) + ": sim.physics_dt set to " + ShortestDecimal(dt) +
           " s (" + ShortestDecimal(k) + " physics steps per control step; the base's " + ShortestDecimal(old_dt) +
           " s gives " + ShortestDecimal(steps) + ")");
    }
  }
  auto& ip = c.indi;
  Set(I + "REF_ERR_P", ip.ref_err_p, "controller.indi.ref_err_p");
  Set(I + "REF_ERR_Q", ip.ref_err_q, "controller.indi.ref_err_q");
  Set(I + "REF_ERR_R", ip.ref_err_r, "controller.indi.ref_err_r");
  Set(I + "REF_RATE_P", ip.ref_rate_p, "controller.indi.ref_rate_p", true);
  Set(I + "REF_RATE_Q", ip.ref_rate_q, "controller.indi.ref_rate_q", true);
  Set(I + "REF_RATE_R", ip.ref_rate_r, "controller.indi.ref_rate_r", true);
  // MAX_* are read in rad/s (converted from deg/s by unit); round like the other conversions.
  for (auto [name, dst, path] : {std::tuple<std::string, double*, std::string>{I + "MAX_P", &ip.max_rate_p, "controller.indi.max_rate_p_deg"},
                                 {I + "MAX_Q", &ip.max_rate_q, "controller.indi.max_rate_q_deg"},
                                 {I + "MAX_R", &ip.max_rate_r, "controller.indi.max_rate_r_deg"}}) {
    if (auto v = Num(name)) {
      const double rad = Positive(name, *v);
      *dst = ShortestPreimage(rad, kDegToRad, [](double x) { return Round15(x * kRadToDeg); }, Round15(rad * kRadToDeg));
      Imported(name, {path});
    }
  }
  auto same_entries = [&](const std::string& name, const std::vector<double>& v, std::initializer_list<int> idx,
                          const char* what) {
    const double first = v[*idx.begin()];
    for (int i : idx)
      if (v[i] != first)
        throw ConfigError(At(name) + ": define " + name + " entries " + kFirmwareActuatorNames[*idx.begin()] + " = " +
                          FormatNumber(first) + " and " + kFirmwareActuatorNames[i] + " = " + FormatNumber(v[i]) +
                          ": must be equal (the controller models one " + what + ")");
    return first;
  };
  if (auto v = Get(I + "ACT_FREQ", 6)) {
    const double fs = Positive(I + "ACT_FREQ", same_entries(I + "ACT_FREQ", *v, {0, 1, 4, 5}, "servo time constant"));
    const double fm = Positive(I + "ACT_FREQ", same_entries(I + "ACT_FREQ", *v, {2, 3}, "motor time constant"));
    auto tau = [](double f) { return ShortestPreimage(1.0 / f, 1.0, [](double x) { return Round15(1.0 / x); }, f); };
    m.servo_tau = tau(fs);
    m.motor_tau = tau(fm);
    Imported(I + "ACT_FREQ", {"controller.model.servo_tau", "controller.model.motor_tau"});
  }
  if (auto v = Get(I + "ACT_RATE_LIMIT", 6)) {
    const double rl = Positive(I + "ACT_RATE_LIMIT", same_entries(I + "ACT_RATE_LIMIT", *v, {0, 1, 4, 5}, "servo rate limit"));
    const double Mx = m.max_tilt / kPprzMax;  // the mapping the export computes
    m.servo_rate = ShortestPreimage(rl * Mx * ip.rate, 1.0, [&](double x) { return Round15(x / ip.rate / Mx); }, rl);
    Imported(I + "ACT_RATE_LIMIT", {"controller.model.servo_rate"});
    Source(E + "MAPPING", {"controller.model.servo_rate"});
    if (where_.count("PERIODIC_FREQUENCY")) Source("PERIODIC_FREQUENCY", {"controller.model.servo_rate"});
    if ((*v)[2] < kPprzMax || (*v)[3] < kPprzMax)
      Note(I + "ACT_RATE_LIMIT: motor entries below 9600: the controller models no motor rate limit (ignored)");
  }
  if (auto v = Get(I + "WLS_PRIORITIES", 4)) {
    for (int i = 0; i < 4; ++i) ip.wv[i] = Positive(I + "WLS_PRIORITIES", (*v)[i]);
    Imported(I + "WLS_PRIORITIES",
             {"controller.indi.wv_p", "controller.indi.wv_q", "controller.indi.wv_r", "controller.indi.wv_thrust"});
  }
  std::optional<std::vector<double>> wu = Get(I + "WLS_WU", 6);
  if (wu) {
    ip.wu_thrust = Positive(I + "WLS_WU", same_entries(I + "WLS_WU", *wu, {2, 3}, "thrust weight"));
    Imported(I + "WLS_WU", {"controller.indi.wu_thrust"});
  }
  auto& pp = c.pivot;
  Set(I + "L1", pp.l1, "controller.pivot.l1", true);
  Set(I + "L2", pp.l2, "controller.pivot.l2", true);
  Set(I + "WEIGHT_T", pp.weight_t, "controller.pivot.weight_t", true);
  if (auto v = Num(I + "WEIGHT_S")) {
    const double ws = Positive(I + "WEIGHT_S", *v);
    pp.weight_tilt = ShortestPreimage(kFirmwarePivotTiltScale / std::sqrt(ws), kDegToRad, [](double x) {
      const double wsc = kFirmwarePivotTiltScale / x;
      return Round15(wsc * wsc);
    }, ws);
    Imported(I + "WEIGHT_S", {"controller.pivot.weight_tilt_deg"});
  }
  Set(I + "WU_ALPHA", c.schedule.smoothing, "controller.schedule.smoothing");
  ReadPivotGains();
  // Guidance
  auto& g = c.guidance;
  Set("GUIDANCE_INDI_POS_GAIN", g.pos_gain, "controller.guidance.pos_gain");
  Set("GUIDANCE_INDI_SPEED_GAIN", g.speed_gain, "controller.guidance.speed_gain");
  Set("GUIDANCE_INDI_POS_GAINZ", g.pos_gainz, "controller.guidance.pos_gainz");
  Set("GUIDANCE_INDI_SPEED_GAINZ", g.speed_gainz, "controller.guidance.speed_gainz");
  Set("GUIDANCE_INDI_MAX_AIRSPEED", g.max_airspeed, "controller.guidance.max_airspeed", true);
  Set("GUIDANCE_INDI_FILTER_CUTOFF", g.accel_cutoff, "controller.guidance.accel_cutoff", true);
  Set("FWD_SIDESLIP_GAIN", g.fwd_sideslip_gain, "controller.guidance.fwd_sideslip_gain");
  if (auto v = Get("GUIDANCE_INDI_HYBRID_WLS_PRIORITIES", 3)) {
    for (int i = 0; i < 3; ++i) g.wv[i] = Positive("GUIDANCE_INDI_HYBRID_WLS_PRIORITIES", (*v)[i]);
    Imported("GUIDANCE_INDI_HYBRID_WLS_PRIORITIES",
             {"controller.guidance.wv_north", "controller.guidance.wv_east", "controller.guidance.wv_down"});
  }
  if (auto v = Get("GUIDANCE_INDI_HYBRID_WLS_WU", 3)) {
    for (int i = 0; i < 3; ++i) g.wu[i] = Positive("GUIDANCE_INDI_HYBRID_WLS_WU", (*v)[i]);
    Imported("GUIDANCE_INDI_HYBRID_WLS_WU",
             {"controller.guidance.wu_roll", "controller.guidance.wu_pitch", "controller.guidance.wu_thrust"});
  }
  Set("NAV_CLIMB_VSPEED", c.nav.climb_speed, "controller.nav.climb_speed", true);
  if (auto v = Num("NAV_DESCEND_VSPEED")) {
    if (!(*v < 0)) Fail("NAV_DESCEND_VSPEED", *v, "must be < 0 (the firmware's descent speed is negative)");
    c.nav.descend_speed = -*v;
    Imported("NAV_DESCEND_VSPEED", {"controller.nav.descend_speed"});
  }
  ReadSchedule();

  // G1: the elevon columns are the hover elevon effectiveness; the rotor columns follow from the model.
  const char* rows[4] = {"G1_ROLL", "G1_PITCH", "G1_YAW", "G1_THRUST"};
  std::array<std::optional<std::vector<double>>, 4> g1;
  for (int row = 0; row < 4; ++row) g1[row] = Get(I + rows[row], 6);
  auto elevon_eff = [&](int row, double& dst, const char* path) {
    if (!g1[row]) return;
    // Core G(row, elevon_L) = +e (pitch) / +e (yaw); G(row, elevon_R) = +e (pitch) / -e (yaw).
    const double core_sign_r = row == 1 ? 1.0 : -1.0;
    const double eL = (*g1[row])[4] / (kGScaling * kRowSign[row] * kServoDirection[4] * M);
    const double eR = (*g1[row])[5] / (kGScaling * kRowSign[row] * kServoDirection[5] * M * core_sign_r);
    const std::string name = I + rows[row];
    if (eL < 0 || eR < 0)
      throw ConfigError(At(name) + ": define " + name + " elevon entries " + FormatNumber((*g1[row])[4]) + ", " +
                        FormatNumber((*g1[row])[5]) + ": signs disagree with the actuator convention (elevon_L " +
                        "mirrored, see docs/paparazzi.md)");
    if (!Close(eL, eR) && std::abs(eL - eR) > 1e-3 * std::max(eL, eR))
      Note(name + ": elevon_L and elevon_R entries differ (" + FormatNumber(eL) + ", " + FormatNumber(eR) +
           "): imported their mean");
    // The shortest decimal whose export gives the file's elevon_L entry again (-1.8, not
    // -1.80000000000001 from a 15-digit quotient); when the two entries differ, their mean.
    // The search starts from the quotient by the mapping the export multiplies with (the servo
    // range's, which can differ from the file's MAPPING by an ulp) and its neighbours.
    const double file_value = (*g1[row])[4];
    const double mean = 0.5 * (eL + eR);
    const auto exported = [&](double x) {
      const double kept = dst;
      dst = x;
      const double v = FirmwareG1(res_.config)[row][4];
      dst = kept;
      return v;
    };
    std::optional<double> found;
    if (Close(eL, eR)) {
      const double centre = file_value / (kGScaling * kRowSign[row] * UnitPerPprz(res_.config, 4));
      double below = centre, above = centre;
      for (int step = 0; step < 9 && !found; ++step) {
        // centre, then one ulp further down and up in turn: centre, -1, +1, -2, +2, ...
        double& side = step % 2 == 1 ? below : above;
        if (step > 0) side = std::nextafter(side, step % 2 == 1 ? -INFINITY : INFINITY);
        const double x = ShortestPreimage(side, 1.0, exported, file_value);
        if (exported(x) == file_value) found = x;
      }
    }
    dst = found.value_or(Round15(mean));  // none: the 15-digit value, as before
    Imported(name, {path});
    Source(E + "MAPPING", {path});
  };
  elevon_eff(1, c.elevon_eff.pitch_hover, "controller.elevon_eff.pitch_hover");
  elevon_eff(2, c.elevon_eff.yaw_hover, "controller.elevon_eff.yaw_hover");
  if (auto g2 = Get(I + "G2", 6)) {
    for (double v : *g2)
      if (v != 0) {
        Note(I + "G2: non-zero: the controller does not model rotor spin-up torque (ignored; exports as 0)");
        break;
      }
  }

  ValidateImported();
  // Derived values: compare the file's with what the imported model gives.
  const auto derived = FirmwareG1(res_.config);
  for (int row = 0; row < 4; ++row) {
    if (!g1[row]) continue;
    for (int f = 0; f < 4; ++f) {
      const double a = (*g1[row])[f], b = derived[row][f];
      if (std::abs(a - b) > 0.01 * std::max(std::abs(a), std::abs(b)) && std::abs(a - b) > 1e-9)
        Note(I + rows[row] + "[" + kFirmwareActuatorNames[f] + "] = " + FormatNumber(a) + " in the file, " +
             FormatNumber(b) + " from the model (CTRL_EFF_CALC_*): derived, not imported");
    }
  }
  if (wu) {
    const WeightSchedule ws(c.schedule);
    const double wt = ws.TiltWeight(0.0), we = ws.ElevonWeight(0.0);
    for (int f : {0, 1, 4, 5}) {
      const double want = f < 2 ? wt : we;
      if (!Close((*wu)[f], want))
        Note(I + "WLS_WU[" + kFirmwareActuatorNames[f] + "] = " + FormatNumber((*wu)[f]) +
             " in the file, the weight schedule gives " + FormatNumber(want) + " at hover: derived, not imported");
    }
  }
  CheckExportable();
  return std::move(res_);
}

}  // namespace

ImportResult ImportAirframe(const std::string& xml, const std::string& origin, const SimConfig& base) {
  Importer im(xml, origin, base);
  return im.Run();
}

}  // namespace tiltsitter::paparazzi
