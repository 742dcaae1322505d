// Closed-loop flights: the simulator stepped with the baseline controller
// (FlightManager) over a built-in scenario, with a log and a summary.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "tiltsitter/control/flight_manager.h"
#include "tiltsitter/math/rotation.h"
#include "tiltsitter/sim/simulator.h"

namespace tiltsitter {

// s, the longest flight RunFlight flies (a day: far beyond any scenario; bounds the step count).
inline constexpr double kMaxFlightTime = 86400.0;

struct Scenario {
  std::string name;
  std::string description;
  bool on_ground = false;           // start lying on the ground (pivot take-off)
  Eigen::Vector3d start_W = Eigen::Vector3d::Zero();  // m, hover start position (airborne)
  double start_yaw = 0.0;           // rad
  FlightPlan plan;
  std::string default_wind = "paper_outdoor";
  double max_time = 200.0;          // s, flight ends (failure) if not completed
  bool expect_landing = false;      // success requires a pivot landing at rest
  // Start standing upright on the tail contacts, motors off (pitch 0, the E-tailsitter's
  // take-off): FlightOptions::arm_time still, then the thrust ramps to hover over the
  // pivot's spool_time with the surfaces neutral, then the flight starts; tipping over
  // (more than 60 deg from upright while touching the ground) is a failure.
  bool upright_on_ground = false;
};

// Names of the built-in scenarios, in display order, and their descriptions.
std::vector<std::pair<std::string, std::string>> ScenarioList();
// Throws ConfigError naming the scenario and the choices when unknown.
Scenario MakeScenario(const std::string& name);

// Column-wise flight log (one row per log period).
struct FlightLog {
  std::vector<std::string> names;            // column names
  std::vector<std::vector<double>> columns;  // columns[i][row]
  int column(const std::string& name) const;  // -1 if absent
  size_t rows() const { return columns.empty() ? 0 : columns[0].size(); }
};

// One transition: in flight, the true pitch crossing the band
// (kTransitionForwardPitch, kTransitionHoverPitch) from one side to the other.
// A window that goes back to the side it came from, is open when the flight
// ends, or reaches the other side less than kTransitionHoldTime before the
// flight fails (a crash, a divergence), is kept as an attempt (completed =
// false, direction = the attempted one).
// "Pitch effectiveness" of a pair = |dq_dot/du_L + dq_dot/du_R|, the pitch
// acceleration per rad of a symmetric deflection of both tilts (or both
// elevons), in (rad/s^2)/rad, averaged over the window's control steps.
struct TransitionStats {
  bool to_forward = true;                 // hover -> forward flight (false: forward -> hover)
  bool completed = true;                  // false: went back, or the flight ended inside the window
  double t_start = 0, t_end = 0;          // s
  // Of the plant: central differences of the force model at the instantaneous
  // air-relative state and actuator state, plant inertia. Computed only with
  // FlightOptions::plant_effectiveness (plant_effectiveness = true here);
  // otherwise these and the shares below stay 0.
  bool plant_effectiveness = false;
  double plant_tilt_eff = 0, plant_elevon_eff = 0;
  // Of the controller's own model (the G the WLS allocator used).
  double model_tilt_eff = 0, model_elevon_eff = 0;
  // Share of the pitch acceleration carried by each pair, sum_t |G_qL u_L + G_qR u_R|
  // (plant G, actuator state) over the sum of both pairs; tilt + elevon = 1.
  double tilt_share = 0, elevon_share = 0;
  double saturation_tilt = 0, saturation_elevon = 0;  // fraction of the window's control steps
  double airspeed_mean = 0;               // m/s, true airspeed
};
constexpr double kTransitionHoverPitch = -20.0 * kDegToRad;    // rad
constexpr double kTransitionForwardPitch = -70.0 * kDegToRad;  // rad
constexpr double kTransitionHoldTime = 1.0;                     // s, see TransitionStats

struct FlightSummary {
  bool success = false;
  std::string failure;               // empty on success
  double duration = 0.0;             // s, simulated
  std::map<std::string, double> phase_time;   // s per phase name
  std::vector<PhaseEvent> events;
  // Waypoints (route legs): closest horizontal approach and whether it is within the arrival radius.
  std::vector<std::string> waypoint_names;
  std::vector<double> waypoint_miss;
  std::vector<bool> waypoint_reached;
  // True airspeed on the straight parts of the route legs.
  double cruise_airspeed_mean = 0, cruise_airspeed_p05 = 0, cruise_airspeed_p95 = 0;
  double cruise_airspeed_min = 0, cruise_airspeed_max = 0;
  int cruise_samples = 0;
  // Saturation: fraction of in-flight control steps with the command on a limit.
  std::array<double, 6> saturation{};  // per actuator
  double saturation_any = 0;           // any actuator
  double saturation_elevon = 0, saturation_tilt = 0;
  // Tracking in flight: |p - p_ref| (m), p_ref the navigator's reference point (route leg: the
  // nearest track point at the leg's height; vertical leg: the ramped point; hover / goto leg:
  // the target itself, so an approach counts its distance to go).
  double pos_error_mean = 0, pos_error_rms = 0;
  // Vertical legs: mean horizontal distance from the vertical path (m).
  double climb_error_mean = 0, descent_error_mean = 0;
  double climb_error3d_mean = 0, descent_error3d_mean = 0;
  // The same horizontal distance for the autopilot's position estimate (the guidance's INS, from
  // GPS and accelerometers), which is what a flight log records: an outdoor flight test has no
  // other position to compute its error from.
  double climb_error_est_mean = 0, descent_error_est_mean = 0;
  // Pivot take-off.
  double handover_time = -1;         // s after the pivot started, -1: none
  double takeoff_overshoot = 0;      // rad, largest pitch past the take-off target (after the hand-over: past the attitude reference where it leans further) from pivot start to 0.5 s after hand-over
  // Landing.
  bool landed_at_rest = false;
  double final_speed = 0;            // m/s
  double final_pitch = 0;            // rad
  // Transitions, in order of occurrence.
  std::vector<TransitionStats> transitions;
  // Forward flight (in flight, true pitch below kTransitionForwardPitch): bank
  // (ZXY roll) error |roll - roll_ref| (rad) and the fraction of those steps
  // with a tilt / an elevon command on a limit.
  double roll_error_mean = 0, roll_error_max = 0;
  // |sideslip| (rad) of the air-relative velocity (its span-wise y_B part) in those steps.
  double sideslip_mean = 0, sideslip_max = 0;
  double forward_saturation_tilt = 0, forward_saturation_elevon = 0;
  int forward_samples = 0;           // control steps in forward flight
  // Upright ground start: first lift-off (s, -1: none) and tipping over on the ground.
  double liftoff_time = -1;
  bool tipped_over = false;
  // Performance.
  double wall_time = 0;              // s
  std::int64_t physics_steps = 0;
};

struct FlightOptions {
  double log_rate = 100.0;  // Hz (0: no log)
  double arm_time = 0.5;    // s on the ground before spooling up
  double max_time = 0.0;    // s, override of the scenario's (0: keep); at most kMaxFlightTime
  double settle_time = 2.0; // s simulated after disarming before the landing is judged
  // Transition windows also record the plant's pitch effectiveness and the
  // tilt/elevon shares (TransitionStats): 8 extra force-model evaluations per
  // control step inside a window (about 16 % of a mission's run time), so off
  // unless asked for (`tiltsitter reproduce` asks).
  bool plant_effectiveness = false;
  // Called about once per simulated second with (time, phase name); may be empty.
  std::function<void(double, const char*)> progress;
};

struct FlightResult {
  FlightLog log;
  FlightSummary summary;
};

// Flies `scenario` with `config` (its controller section included) and `seed`.
FlightResult RunFlight(const SimConfig& config, const Scenario& scenario, std::uint64_t seed,
                       const FlightOptions& opt = {});

}  // namespace tiltsitter
