#include "tiltsitter/sim/flight.h"

#include <algorithm>
#include <limits>
#include <array>
#include <chrono>
#include <cmath>
#include <string>

#include "tiltsitter/control/effectiveness.h"
#include "tiltsitter/math/rotation.h"
#include "tiltsitter/model/identification.h"

namespace tiltsitter {

namespace {

Leg MakeLeg(Leg::Kind k, const char* name, double n, double e, double d, double duration = 0,
            double speed = 0) {
  Leg l;
  l.kind = k;
  l.name = name;
  l.target_W = Eigen::Vector3d(n, e, d);
  l.duration = duration;
  l.speed = speed;
  return l;
}

using K = Leg::Kind;

// Upright ground start: tilted this far from upright while touching the ground = tipped over.
constexpr double kTipOverAngle = 60.0 * kDegToRad;  // rad
// Upright ground start: off the ground this long = lifted off.
constexpr double kLiftoffClearTime = 0.2;  // s

}  // namespace

std::vector<std::pair<std::string, std::string>> ScenarioList() {
  return {
      {"mission", "full envelope: pivot take-off, climb, transition, 4 waypoints at 16 m/s, "
                  "back-transition, descent, pivot landing"},
      {"pivot_takeoff", "pivot take-off from lying flat, then a short hover"},
      {"hover", "hover hold at 10 m for 20 s"},
      {"climb_descent", "8 m climb and descent at 1 m/s (paper Fig. 12), north_4 wind on the belly"},
      {"climb_descent_back", "as climb_descent with the back (upper surface) into the wind"},
      {"climb_descent_span", "as climb_descent with the wind along the span"},
      {"sharp_turn", "'stop and go' turn with a 12.3 deg apex angle (paper Fig. 13)"},
      {"pivot_gusts", "pivot take-off facing the paper_outdoor wind (leading edge to the west), then a short hover"},
      {"e_takeoff", "E-tailsitter take-off: standing upright on the tail, belly into the paper_outdoor wind, "
                    "spool-up, climb to 2 m, hover"},
      {"e_takeoff_crosswind", "as e_takeoff with the heading of pivot_takeoff (paper_outdoor wind along the span)"},
      {"transitions", "hover -> forward flight -> hover on one straight line at 15 m (calm by default)"},
      {"roll_zigzag", "forward-flight zig-zag at 16 m/s: four bank reversals (roll authority, TRE vs TR)"},
  };
}

Scenario MakeScenario(const std::string& name) {
  Scenario s;
  s.name = name;
  for (const auto& [n, d] : ScenarioList())
    if (n == name) s.description = d;
  const double alt = -15.0;
  if (name == "mission") {
    s.on_ground = true;
    s.expect_landing = true;
    s.max_time = 240;
    s.plan.legs = {
        MakeLeg(K::kVertical, "climb", 0, 0, alt),
        MakeLeg(K::kHover, "hover", 0, 0, alt, 2.0),
        MakeLeg(K::kRoute, "WP1", 150, 0, alt),
        MakeLeg(K::kRoute, "WP2", 150, 150, alt),
        MakeLeg(K::kRoute, "WP3", -50, 150, alt),
        MakeLeg(K::kRoute, "WP4", -50, 0, alt),
        MakeLeg(K::kGoto, "home", 0, 0, alt),
        MakeLeg(K::kHover, "hover_home", 0, 0, alt, 2.0),
        MakeLeg(K::kLand, "land", 0, 0, 0),
    };
  } else if (name == "pivot_takeoff") {
    s.on_ground = true;
    s.max_time = 15;
    s.plan.legs = {MakeLeg(K::kVertical, "climb", 0, 0, -2.0), MakeLeg(K::kHover, "hover", 0, 0, -2.0, 3.0)};
  } else if (name == "hover") {
    s.start_W = Eigen::Vector3d(0, 0, -10);
    s.max_time = 25;
    s.plan.legs = {MakeLeg(K::kHover, "hover", 0, 0, -10, 20.0)};
  } else if (name == "climb_descent" || name == "climb_descent_back" || name == "climb_descent_span") {
    // Upright at yaw 0 the belly (x_B) faces north, into the north_4 wind; at 180 deg the back
    // does, at 90 deg the wind blows along the span (the paper does not give its heading).
    s.start_yaw = name == "climb_descent" ? 0.0 : name == "climb_descent_back" ? kPi : 0.5 * kPi;
    s.start_W = Eigen::Vector3d(0, 0, -3);
    s.default_wind = "north_4";
    s.max_time = 60;
    s.plan.legs = {
        MakeLeg(K::kHover, "hover_low", 0, 0, -3, 3.0),
        MakeLeg(K::kVertical, "climb", 0, 0, -11, 0, 1.0),
        MakeLeg(K::kHover, "hover_high", 0, 0, -11, 3.0),
        MakeLeg(K::kVertical, "descent", 0, 0, -3, 0, 1.0),
        MakeLeg(K::kHover, "hover_end", 0, 0, -3, 2.0),
    };
  } else if (name == "sharp_turn") {
    s.start_W = Eigen::Vector3d(0, 0, alt);
    s.max_time = 90;
    const double apex = 12.3 * kDegToRad, L = 120.0;
    s.plan.legs = {
        MakeLeg(K::kRoute, "go", L, 0, alt),
        MakeLeg(K::kGoto, "stop", L, 0, alt),
        MakeLeg(K::kHover, "apex", L, 0, alt, 1.0),
        MakeLeg(K::kRoute, "back", L - L * std::cos(apex), L * std::sin(apex), alt),
        MakeLeg(K::kGoto, "end", L - L * std::cos(apex), L * std::sin(apex), alt),
    };
  } else if (name == "pivot_gusts") {
    // Lying at yaw -90 deg the leading edge points west, into the paper_outdoor wind.
    s.on_ground = true;
    s.start_yaw = -0.5 * kPi;
    s.max_time = 15;
    s.plan.legs = {MakeLeg(K::kVertical, "climb", 0, 0, -2.0), MakeLeg(K::kHover, "hover", 0, 0, -2.0, 3.0)};
  } else if (name == "e_takeoff" || name == "e_takeoff_crosswind") {
    // Upright at yaw -90 deg the belly (x_B) faces west, into the paper_outdoor wind;
    // at yaw 0 (as pivot_takeoff) that wind blows along the span.
    s.upright_on_ground = true;
    s.start_yaw = name == "e_takeoff" ? -0.5 * kPi : 0.0;
    s.max_time = 15;
    s.plan.legs = {MakeLeg(K::kVertical, "climb", 0, 0, -2.0), MakeLeg(K::kHover, "hover", 0, 0, -2.0, 3.0)};
  } else if (name == "transitions") {
    s.start_W = Eigen::Vector3d(0, 0, alt);
    s.default_wind = "calm";
    s.max_time = 90;
    s.plan.legs = {
        MakeLeg(K::kHover, "hover", 0, 0, alt, 3.0),
        MakeLeg(K::kRoute, "forward", 250, 0, alt),
        MakeLeg(K::kGoto, "stop", 250, 0, alt),
        MakeLeg(K::kHover, "hover_end", 250, 0, alt, 3.0),
    };
  } else if (name == "roll_zigzag") {
    s.start_W = Eigen::Vector3d(0, 0, alt);
    s.default_wind = "calm";
    s.max_time = 120;
    s.plan.legs = {
        MakeLeg(K::kRoute, "run_in", 150, 0, alt),
        MakeLeg(K::kRoute, "Z1", 220, 60, alt),
        MakeLeg(K::kRoute, "Z2", 290, -60, alt),
        MakeLeg(K::kRoute, "Z3", 360, 60, alt),
        MakeLeg(K::kRoute, "Z4", 430, -60, alt),
        MakeLeg(K::kGoto, "stop", 430, -60, alt),
        MakeLeg(K::kHover, "hover_end", 430, -60, alt, 2.0),
    };
  } else {
    std::string choices;
    for (const auto& [n, d] : ScenarioList()) choices += (choices.empty() ? "" : ", ") + n;
    throw ConfigError("unknown scenario '" + name + "' (choices: " + choices + ")");
  }
  return s;
}

int FlightLog::column(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

namespace {

class LogWriter {
 public:
  explicit LogWriter(FlightLog& log) : log_(log) {}
  void Add(const char* name, double v) {
    if (first_row_) {
      log_.names.emplace_back(name);
      log_.columns.emplace_back();
    }
    log_.columns[col_++].push_back(v);
  }
  void EndRow() {
    first_row_ = false;
    col_ = 0;
  }

 private:
  FlightLog& log_;
  bool first_row_ = true;
  size_t col_ = 0;
};

// Log column names cmd_*, act_*, sat_* (kind 0, 1, 2), built once instead of per row.
const char* ActuatorColumn(int kind, int i) {
  static const std::array<std::array<std::string, kNumActuators>, 3> names = [] {
    std::array<std::array<std::string, kNumActuators>, 3> n;
    const char* prefix[3] = {"cmd_", "act_", "sat_"};
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < kNumActuators; ++j) n[k][j] = std::string(prefix[k]) + kActuatorNames[j];
    return n;
  }();
  return names[kind][i].c_str();
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double idx = q * (v.size() - 1);
  const size_t i = static_cast<size_t>(idx);
  const double f = idx - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

}  // namespace

FlightResult RunFlight(const SimConfig& config, const Scenario& sc, std::uint64_t seed, const FlightOptions& opt) {
  const auto wall0 = std::chrono::steady_clock::now();
  FlightResult res;
  FlightSummary& S = res.summary;
  Simulator sim(config);
  const ControllerParams& cp = config.controller;

  InitialCondition ic;
  if (sc.on_ground) {
    ic = LyingOnGround(config.airframe, 0.0, sc.start_yaw);
  } else if (sc.upright_on_ground) {
    // Standing on the tail contacts (tail_from_cg below the CG along z_B), motors off.
    ic = HoverAt(Eigen::Vector3d(0, 0, -(config.airframe.wing.tail_from_cg + config.airframe.wing.collision_margin)),
                 sc.start_yaw);
    ic.actuators = {0, 0, 0, 0, 0, 0};
  } else {
    ic = HoverAt(sc.start_W, sc.start_yaw);
    const double t = TrimThrustPerRotor(config.airframe);
    ic.actuators = {0, 0, t, t, 0, 0};
  }
  sim.Reset(seed, ic);

  FlightManager fm(cp, sc.plan);
  const double dt = config.sim.physics_dt;
  const int ctrl_every = ControlEvery(config);
  // Physics steps per log row: at least 1, and saturated below int's range (a tiny rate overflowed
  // the conversion into a row per step).
  const int log_every =
      opt.log_rate > 0
          ? static_cast<int>(std::clamp(std::round(1.0 / (opt.log_rate * dt)), 1.0,
                                        static_cast<double>(std::numeric_limits<int>::max())))
          : 0;
  const double max_time = std::min(opt.max_time > 0 ? opt.max_time : sc.max_time, kMaxFlightTime);
  const std::int64_t max_steps = static_cast<std::int64_t>(std::ceil(max_time / dt));

  // The autopilot's navigation is initialised at arming with the true start (GPS-aligned INS).
  fm.Reset(sim.measurements(), ic.actuators, sc.on_ground, ic.body.p_W, ic.body.v_W, sc.on_ground ? opt.arm_time : 0.0);

  LogWriter lw(res.log);
  ActuatorVector cmd = ic.actuators;
  std::int64_t flight_steps = 0;
  std::array<std::int64_t, 6> sat_count{};
  std::int64_t sat_any = 0, sat_tilt = 0, sat_elev = 0;
  double err_sum = 0, err_sq = 0;
  std::int64_t err_n = 0;
  double climb_sum = 0, descent_sum = 0, climb3_sum = 0, descent3_sum = 0;
  double climb_est_sum = 0, descent_est_sum = 0;
  std::int64_t climb_n = 0, descent_n = 0;
  std::vector<double> cruise;
  double pivot_start = -1, handover_t = -1, overshoot = 0;
  std::string failure;
  double disarm_t = -1;
  // Transition windows (see TransitionStats) and forward-flight roll tracking.
  enum class Side { kUnknown, kHover, kForward };
  Side side = Side::kUnknown, window_from = Side::kUnknown;
  bool in_window = false;
  TransitionStats tr;
  std::int64_t tr_n = 0, tr_sat_t = 0, tr_sat_e = 0;
  double tr_m_tilt = 0, tr_m_elev = 0, tr_v = 0;
  double roll_err_sum = 0, beta_sum = 0;
  std::int64_t fwd_n = 0, fwd_sat_t = 0, fwd_sat_e = 0;
  double no_contact_since = -1;
  // Closes the open transition window into S.transitions (completed: it reached the other side;
  // otherwise it went back or the flight ended inside it).
  auto close_window = [&](bool completed) {
    if (tr_n <= 0) return;
    tr.to_forward = window_from == Side::kHover;
    tr.completed = completed;
    tr.plant_effectiveness = opt.plant_effectiveness;
    tr.t_end = sim.time();
    const double n = static_cast<double>(tr_n);
    tr.plant_tilt_eff /= n;
    tr.plant_elevon_eff /= n;
    tr.model_tilt_eff /= n;
    tr.model_elevon_eff /= n;
    const double m_sum = tr_m_tilt + tr_m_elev;
    tr.tilt_share = m_sum > 0 ? tr_m_tilt / m_sum : 0.0;
    tr.elevon_share = m_sum > 0 ? tr_m_elev / m_sum : 0.0;
    tr.saturation_tilt = tr_sat_t / n;
    tr.saturation_elevon = tr_sat_e / n;
    tr.airspeed_mean = tr_v / n;
    S.transitions.push_back(tr);
  };
  const double upright_hold = sc.upright_on_ground ? opt.arm_time + cp.pivot.spool_time : 0.0;
  bool upright_started = false;

  for (std::int64_t k = 0; k < max_steps; ++k) {
    const Measurements& m = sim.measurements();
    if (k % ctrl_every == 0) {
      // Upright ground start: motors off for arm_time, then thrust ramped to hover over the
      // pivot's spool time with the surfaces neutral (the TRE's timeline), then the flight starts.
      const bool holding = sc.upright_on_ground && sim.time() < upright_hold;
      if (holding) {
        const double frac = std::clamp((sim.time() - opt.arm_time) / std::max(cp.pivot.spool_time, 1e-9), 0.0, 1.0);
        const double t_each = 0.5 * frac * config.airframe.mass.mass * kGravity;
        cmd = {0, 0, t_each, t_each, 0, 0};
      } else {
        if (sc.upright_on_ground && !upright_started) {
          fm.Reset(m, cmd, false, sim.state().p_W, sim.state().v_W, 0.0);
          upright_started = true;
        }
        cmd = fm.Update(m);
      }
      const Phase ph = holding ? Phase::kSpool : fm.phase();
      if (ph == Phase::kPivotTakeoff && pivot_start < 0) pivot_start = sim.time();
      if (ph == Phase::kFlight) {
        if (handover_t < 0 && pivot_start >= 0) handover_t = sim.time();
        ++flight_steps;
        const auto& sat = fm.attitude().saturated();
        bool any = false;
        for (int i = 0; i < 6; ++i) {
          sat_count[i] += sat[i];
          any = any || sat[i];
        }
        sat_any += any;
        sat_tilt += sat[kTiltL] || sat[kTiltR];
        sat_elev += sat[kElevonL] || sat[kElevonR];
        const Eigen::Vector3d& p = sim.state().p_W;
        const Leg* leg = fm.navigator().leg();
        const Eigen::Vector3d pref = fm.navigator().reference_position();
        const double e3 = (p - pref).norm();
        err_sum += e3;
        err_sq += e3 * e3;
        ++err_n;
        if (leg && leg->kind == Leg::Kind::kVertical) {
          const double eh = std::hypot(p.x() - leg->target_W.x(), p.y() - leg->target_W.y());
          const bool up = leg->name.find("climb") != std::string::npos;
          (up ? climb_sum : descent_sum) += eh;
          (up ? climb3_sum : descent3_sum) += e3;
          const Eigen::Vector3d& p_est = fm.guidance().ins().p_W();
          (up ? climb_est_sum : descent_est_sum) +=
              std::hypot(p_est.x() - leg->target_W.x(), p_est.y() - leg->target_W.y());
          (up ? climb_n : descent_n) += 1;
        }
        const EulerZXY e_true = EulerZXYFromQuat(sim.state().q_WB);
        const double pitch_true = e_true.pitch;
        if (pitch_true < kTransitionForwardPitch) {
          const double er = std::abs(e_true.roll -
                                     EulerZXYFromQuat(fm.attitude_setpoint().q_WB).roll);
          roll_err_sum += er;
          S.roll_error_max = std::max(S.roll_error_max, er);
          ++fwd_n;
          fwd_sat_t += sat[kTiltL] || sat[kTiltR];
          fwd_sat_e += sat[kElevonL] || sat[kElevonR];
          const Vector3d va = sim.v_air_B();
          const double beta = std::abs(std::asin(std::clamp(va.y() / std::max(va.norm(), 1e-9), -1.0, 1.0)));
          beta_sum += beta;
          S.sideslip_max = std::max(S.sideslip_max, beta);
        }
        {
          const Side now = pitch_true > kTransitionHoverPitch    ? Side::kHover
                           : pitch_true < kTransitionForwardPitch ? Side::kForward
                                                                  : Side::kUnknown;
          if (now != Side::kUnknown) {
            if (in_window) close_window(now != window_from);  // back to where it came from: an aborted attempt
            in_window = false;
            side = now;
          } else {
            if (!in_window && side != Side::kUnknown) {
              in_window = true;
              window_from = side;
              tr = TransitionStats{};
              tr.t_start = sim.time();
              tr_n = tr_sat_t = tr_sat_e = 0;
              tr_m_tilt = tr_m_elev = tr_v = 0;
            }
            if (in_window) {
              const auto& Gm = fm.attitude().G();
              tr.model_tilt_eff += std::abs(Gm(1, kTiltL) + Gm(1, kTiltR));
              tr.model_elevon_eff += std::abs(Gm(1, kElevonL) + Gm(1, kElevonR));
              if (opt.plant_effectiveness) {
                TrimPoint here;
                here.body = sim.state();
                here.body.v_W -= sim.wind_W();  // the force model sees only the air-relative velocity
                here.actuators = sim.actuator_state();
                // Only the pitch row of the tilt and elevon columns is used: 4 of the 6 columns.
                Eigen::Matrix<double, 4, 6> Gp = Eigen::Matrix<double, 4, 6>::Zero();
                for (int j : {kTiltL, kTiltR, kElevonL, kElevonR}) Gp.col(j) = EffectivenessColumn(sim.aero(), here, j);
                const auto& u = here.actuators;
                tr.plant_tilt_eff += std::abs(Gp(1, kTiltL) + Gp(1, kTiltR));
                tr.plant_elevon_eff += std::abs(Gp(1, kElevonL) + Gp(1, kElevonR));
                tr_m_tilt += std::abs(Gp(1, kTiltL) * u[kTiltL] + Gp(1, kTiltR) * u[kTiltR]);
                tr_m_elev += std::abs(Gp(1, kElevonL) * u[kElevonL] + Gp(1, kElevonR) * u[kElevonR]);
              }
              tr_sat_t += sat[kTiltL] || sat[kTiltR];
              tr_sat_e += sat[kElevonL] || sat[kElevonR];
              tr_v += sim.v_air_B().norm();
              ++tr_n;
            }
          }
        }
        if (leg && leg->kind == Leg::Kind::kRoute) {
          const int li = fm.navigator().leg_index();
          const double since = sim.time() - fm.navigator().leg_start_times()[li];
          const double to_go = std::hypot(leg->target_W.x() - p.x(), leg->target_W.y() - p.y());
          if (since > 5.0 && fm.navigator().cross_track_error() < 5.0 && to_go > 30.0)
            cruise.push_back(sim.v_air_B().norm());
        }
      }
      if (pivot_start >= 0 && (handover_t < 0 || sim.time() < handover_t + 0.5)) {
        // Past the take-off target, or after the hand-over past the attitude
        // reference when that leans further (a commanded lean into the wind is not an overshoot).
        double ref = cp.pivot.theta_ref_takeoff;
        if (handover_t >= 0) ref = std::max(ref, EulerZXYFromQuat(fm.attitude_setpoint().q_WB).pitch);
        overshoot = std::max(overshoot, EulerZXYFromQuat(sim.state().q_WB).pitch - ref);
      }
      if (ph != Phase::kFlight) in_window = false;  // a transition is judged in flight only
      if (sc.upright_on_ground) {
        const Eigen::Matrix3d R = sim.state().q_WB.toRotationMatrix();
        const double tilt_from_upright = std::acos(std::clamp(R(2, 2), -1.0, 1.0));
        if (sim.contacts().any) {
          no_contact_since = -1;
          if (S.liftoff_time < 0 && tilt_from_upright > kTipOverAngle) {
            S.tipped_over = true;
            failure = "tipped over on the ground";
          }
        } else {
          if (no_contact_since < 0) no_contact_since = sim.time();
          if (S.liftoff_time < 0 && sim.time() - no_contact_since >= kLiftoffClearTime)
            S.liftoff_time = no_contact_since;
        }
      }
      if (ph == Phase::kFlight && sim.contacts().any && !(fm.navigator().leg() &&
                                                           fm.navigator().leg()->kind == Leg::Kind::kLand)) {
        if (sim.time() - (handover_t < 0 ? 0 : handover_t) > 3.0) failure = "crash: ground contact in flight";
      }
    }
    if (opt.progress && k % 1000 == 0) opt.progress(sim.time(), PhaseName(fm.phase()));
    if (log_every && k % log_every == 0) {
      const BodyState& b = sim.state();
      const EulerZXY e = EulerZXYFromQuat(b.q_WB);
      const EulerZXY em = EulerZXYFromQuat(m.q_WB_est);
      const EulerZXY er = fm.phase() == Phase::kFlight ? EulerZXYFromQuat(fm.attitude_setpoint().q_WB)
                                                       : EulerZXY{0.0, fm.pitch_reference(), em.yaw};
      const Eigen::Vector3d pref = fm.navigator().reference_position();
      const auto& act = sim.actuator_state();
      const Vector3d wind = sim.wind_W();
      lw.Add("t", sim.time());
      lw.Add("phase", static_cast<double>(fm.phase()));
      lw.Add("leg", fm.navigator().leg_index());
      lw.Add("p_N", b.p_W.x()); lw.Add("p_E", b.p_W.y()); lw.Add("p_D", b.p_W.z());
      lw.Add("v_N", b.v_W.x()); lw.Add("v_E", b.v_W.y()); lw.Add("v_D", b.v_W.z());
      lw.Add("roll", e.roll); lw.Add("pitch", e.pitch); lw.Add("yaw", e.yaw);
      lw.Add("p", b.w_B.x()); lw.Add("q", b.w_B.y()); lw.Add("r", b.w_B.z());
      lw.Add("airspeed", sim.v_air_B().norm());
      lw.Add("wind_N", wind.x()); lw.Add("wind_E", wind.y()); lw.Add("wind_D", wind.z());
      {
        const Eigen::Vector3d& we = fm.guidance().wind_estimate();
        lw.Add("wind_est_N", we.x()); lw.Add("wind_est_E", we.y());
      }
      lw.Add("meas_roll", em.roll); lw.Add("meas_pitch", em.pitch); lw.Add("meas_yaw", em.yaw);
      lw.Add("meas_p", m.gyro_B.x()); lw.Add("meas_q", m.gyro_B.y()); lw.Add("meas_r", m.gyro_B.z());
      lw.Add("meas_airspeed", m.airspeed); lw.Add("meas_airspeed_valid", m.airspeed_valid);
      lw.Add("ins_N", fm.guidance().ins().p_W().x()); lw.Add("ins_E", fm.guidance().ins().p_W().y());
      lw.Add("ins_D", fm.guidance().ins().p_W().z());
      lw.Add("lidar", m.lidar_valid ? m.lidar_range : std::nan(""));
      lw.Add("ref_N", pref.x()); lw.Add("ref_E", pref.y()); lw.Add("ref_D", pref.z());
      lw.Add("ref_roll", er.roll); lw.Add("ref_pitch", er.pitch); lw.Add("ref_yaw", er.yaw);
      lw.Add("ref_thrust_z", fm.attitude_setpoint().thrust_z);
      for (int i = 0; i < 6; ++i) lw.Add(ActuatorColumn(0, i), cmd[i]);
      for (int i = 0; i < 6; ++i) lw.Add(ActuatorColumn(1, i), act[i]);
      for (int i = 0; i < 6; ++i)
        lw.Add(ActuatorColumn(2, i),
               fm.phase() == Phase::kFlight && fm.attitude().saturated()[i]);
      lw.Add("w_tilt", fm.attitude().tilt_weight()); lw.Add("w_elevon", fm.attitude().elevon_weight());
      lw.Add("contact", sim.contacts().any); lw.Add("tail_contact", sim.contacts().tail);
      lw.EndRow();
    }
    if (!failure.empty()) break;
    if (fm.phase() == Phase::kDisarmed) {
      if (disarm_t < 0) disarm_t = sim.time();
      if (sim.time() - disarm_t >= opt.settle_time) break;  // let it settle before judging the rest
    }
    if (!sc.expect_landing && fm.mission_done()) break;
    sim.Step(cmd);
    if (sim.diverged()) {
      failure = std::string("diverged: ") + sim.divergence_reason();
      break;
    }
    const BodyState& b = sim.state();
    if (!b.p_W.allFinite() || !b.v_W.allFinite() || b.v_W.norm() > 100.0 || b.w_B.norm() > 100.0) {
      failure = "diverged: non-finite or out-of-bound state";
      break;
    }
  }

  if (in_window) close_window(false);  // the flight ended inside a transition
  // A window that reached the other side less than kTransitionHoldTime before the flight failed
  // was the tumble into the failure, not a completed transition.
  if (!failure.empty())
    for (TransitionStats& w : S.transitions)
      if (w.completed && sim.time() - w.t_end < kTransitionHoldTime) w.completed = false;
  S.duration = sim.time();
  S.physics_steps = sim.steps();
  S.events = fm.events();
  // Phase times from the events.
  {
    double t_prev = 0;
    Phase ph = sc.on_ground ? Phase::kGround : Phase::kFlight;
    for (const auto& ev : S.events) {
      S.phase_time[PhaseName(ph)] += ev.t - t_prev;
      t_prev = ev.t;
      ph = ev.to;
    }
    S.phase_time[PhaseName(ph)] += S.duration - t_prev;
  }
  const auto& plan = fm.navigator().plan();
  for (size_t i = 0; i < plan.legs.size(); ++i) {
    if (plan.legs[i].kind != Leg::Kind::kRoute) continue;
    S.waypoint_names.push_back(plan.legs[i].name);
    const double miss = fm.navigator().closest_approach()[i];
    S.waypoint_miss.push_back(std::isfinite(miss) ? miss : -1.0);
    S.waypoint_reached.push_back(std::isfinite(miss) && miss <= cp.nav.arrival_radius);
  }
  S.cruise_samples = static_cast<int>(cruise.size());
  if (!cruise.empty()) {
    double sum = 0;
    for (double v : cruise) sum += v;
    S.cruise_airspeed_mean = sum / cruise.size();
    S.cruise_airspeed_p05 = Percentile(cruise, 0.05);
    S.cruise_airspeed_p95 = Percentile(cruise, 0.95);
    S.cruise_airspeed_min = *std::min_element(cruise.begin(), cruise.end());
    S.cruise_airspeed_max = *std::max_element(cruise.begin(), cruise.end());
  }
  if (flight_steps > 0) {
    for (int i = 0; i < 6; ++i) S.saturation[i] = static_cast<double>(sat_count[i]) / flight_steps;
    S.saturation_any = static_cast<double>(sat_any) / flight_steps;
    S.saturation_tilt = static_cast<double>(sat_tilt) / flight_steps;
    S.saturation_elevon = static_cast<double>(sat_elev) / flight_steps;
  }
  S.forward_samples = static_cast<int>(fwd_n);
  if (fwd_n > 0) {
    S.roll_error_mean = roll_err_sum / fwd_n;
    S.sideslip_mean = beta_sum / fwd_n;
    S.forward_saturation_tilt = static_cast<double>(fwd_sat_t) / fwd_n;
    S.forward_saturation_elevon = static_cast<double>(fwd_sat_e) / fwd_n;
  }
  if (err_n > 0) {
    S.pos_error_mean = err_sum / err_n;
    S.pos_error_rms = std::sqrt(err_sq / err_n);
  }
  if (climb_n > 0) {
    S.climb_error_mean = climb_sum / climb_n;
    S.climb_error3d_mean = climb3_sum / climb_n;
    S.climb_error_est_mean = climb_est_sum / climb_n;
  }
  if (descent_n > 0) {
    S.descent_error_mean = descent_sum / descent_n;
    S.descent_error3d_mean = descent3_sum / descent_n;
    S.descent_error_est_mean = descent_est_sum / descent_n;
  }
  S.handover_time = (handover_t >= 0 && pivot_start >= 0) ? handover_t - pivot_start : -1;
  S.takeoff_overshoot = pivot_start >= 0 ? std::max(0.0, overshoot) : 0.0;
  S.final_speed = sim.state().v_W.norm();
  S.final_pitch = EulerZXYFromQuat(sim.state().q_WB).pitch;
  S.landed_at_rest = fm.phase() == Phase::kDisarmed && S.final_speed < 0.2 && sim.contacts().any;

  if (failure.empty()) {
    if (sc.on_ground && handover_t < 0) failure = "pivot take-off did not reach hand-over";
    else if (!fm.mission_done() && !(sc.expect_landing && fm.phase() == Phase::kDisarmed))
      failure = "mission not completed within " + std::to_string(static_cast<int>(max_time)) + " s";
    else if (sc.expect_landing && !S.landed_at_rest) failure = "not landed at rest";
    else
      for (size_t i = 0; i < S.waypoint_reached.size(); ++i)
        if (!S.waypoint_reached[i]) {
          failure = "waypoint " + S.waypoint_names[i] + " missed";
          break;
        }
    if (failure.empty()) {
      const auto& timed_out = fm.navigator().hover_timed_out();
      for (size_t i = 0; i < timed_out.size(); ++i)
        if (timed_out[i]) {
          failure = "hover " + plan.legs[i].name + " not held: the leg timed out away from its point";
          break;
        }
    }
  }
  S.failure = failure;
  S.success = failure.empty();
  S.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

}  // namespace tiltsitter
