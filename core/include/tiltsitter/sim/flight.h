// Closed-loop flights: the simulator stepped with the baseline controller
// (FlightManager) over a built-in scenario, with a log and a summary.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "tiltsitter/control/flight_manager.h"
#include "tiltsitter/sim/simulator.h"

namespace tiltsitter {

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
  // Tracking in flight: |p - p_ref| (m).
  double pos_error_mean = 0, pos_error_rms = 0;
  // Vertical legs: mean horizontal distance from the vertical path (m).
  double climb_error_mean = 0, descent_error_mean = 0;
  double climb_error3d_mean = 0, descent_error3d_mean = 0;
  // Pivot take-off.
  double handover_time = -1;         // s after the pivot started, -1: none
  double takeoff_overshoot = 0;      // rad, largest pitch past the take-off target from pivot start to 0.5 s after hand-over
  // Landing.
  bool landed_at_rest = false;
  double final_speed = 0;            // m/s
  double final_pitch = 0;            // rad
  // Performance.
  double wall_time = 0;              // s
  std::int64_t physics_steps = 0;
};

struct FlightOptions {
  double log_rate = 100.0;  // Hz (0: no log)
  double arm_time = 0.5;    // s on the ground before spooling up
  double max_time = 0.0;    // s, override of the scenario's (0: keep)
  double settle_time = 2.0; // s simulated after disarming before the landing is judged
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
