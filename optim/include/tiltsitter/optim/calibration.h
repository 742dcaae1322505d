// Calibration of the force model: a targets file declares free parameters
// (config paths with bounds, as a sweep's [params]) and control-effectiveness
// targets (entries of G at trim points, identification.h); NLopt minimises
// the weighted sum of squared log errors log(model / target) over the unit
// cube of the parameters.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "tiltsitter/optim/space.h"

namespace tiltsitter::optim {

// Rows of G by name: p, q, r ((rad/s^2)/unit), thrust ((m/s^2)/unit).
inline constexpr const char* kEffectivenessRows[4] = {"p", "q", "r", "thrust"};

// Bounds of a target's |value| and weight: beyond them the weighted squared log
// errors overflow or vanish in double precision, and the fit has nothing to compare.
inline constexpr double kCalibrationMinValue = 1e-6, kCalibrationMaxValue = 1e6;
inline constexpr double kCalibrationMinWeight = 1e-6, kCalibrationMaxWeight = 1e6;

struct CalibrationTarget {
  std::string description;
  double airspeed = 0.0;   // m/s, trim point (SolveTrim)
  double pitch_deg = 0.0;  // deg, trim point (0 hover, -90 forward flight)
  int actuator = 0;        // column of G (kActuatorNames order)
  int row = 0;             // row of G (kEffectivenessRows order)
  double value = 1.0;      // target entry of G in G's units, |value| in [kCalibrationMinValue, kCalibrationMaxValue]
  double weight = 1.0;     // in [kCalibrationMinWeight, kCalibrationMaxWeight]
};

struct CalibrationSpec {
  std::string origin;                    // file name used in messages
  std::string base_path, base_toml;      // [fit] base parameter file ("" = embedded defaults) and its text
  SimConfig base;                        // defaults overridden by the base file
  ParameterSpace space;                  // the free parameters
  std::vector<CalibrationTarget> targets;
  std::string algorithm = "LN_BOBYQA";   // a name of TunerAlgorithms()
  int maxeval = 500;                     // cost evaluations (> 0)
  double xtol = 1e-6;                    // stop when a step moves every unit-cube coordinate less than this
  std::uint64_t seed = 0;                // NLopt's generator (GN_CRS2_LM, GN_ISRES, G_MLSL_LDS)
};

// Settings given on the command line; empty: the file's (or the default).
struct CalibrationOverrides {
  std::string algorithm;           // --algorithm
  std::optional<int> maxeval;      // --maxeval
  std::string base;       // --params: base parameter file (replaces [fit] base)
};

// Parses and validates a targets file. `origin` names the file in messages
// and locates the base file. Throws ConfigError listing every problem
// (file:line, key, value, rule).
CalibrationSpec LoadCalibration(const std::string& text, const std::string& origin,
                                const CalibrationOverrides& overrides = {});
CalibrationSpec LoadCalibrationFile(const std::string& path, const CalibrationOverrides& overrides = {});

// Entries of G at the targets (one trim per distinct operating point) for `config`. A point that
// no thrust trims is taken at SolveTrim's bound; the fit rejects such points (Calibrate).
std::vector<double> CalibrationModelValues(const SimConfig& config, const std::vector<CalibrationTarget>& targets);

// Residual of one target: log(model / target) while model / target >
// kCalibrationMinRatio; below (the wrong sign or about zero) continued as
// log(kCalibrationMinRatio) - log(1 + (kCalibrationMinRatio - model / target) / kCalibrationMinRatio):
// smooth at the switch (value and slope), finite, larger the further the model
// is from the target's sign, and below kCalibrationRejectedResidual in magnitude
// for every finite model and target within the targets' bounds (under 760), so a
// rejected point always costs more.
inline constexpr double kCalibrationMinRatio = 1e-6;
double CalibrationResidual(double model, double target);
// Sum of weight * residual^2 over the targets.
double CalibrationCost(const std::vector<double>& model, const std::vector<CalibrationTarget>& targets);
// Residual assigned to every target at a point the config rejects, where a
// target's operating point has no trim, or where the model is not finite
// (Calibrate never takes such a point as the fit).
inline constexpr double kCalibrationRejectedResidual = 1e3;
// Cost at x (file units, space order).
double CalibrationCostAt(const CalibrationSpec& spec, const std::vector<double>& x);

struct CalibrationResult {
  std::vector<double> initial_x, x;            // file units: the start and the fit
  std::vector<double> initial_model, model;    // entries of G per target at initial_x and at x
  double initial_cost = 0.0, cost = 0.0;
  int evaluations = 0;
  std::string stop_reason;                     // NLopt's result
  bool kept_start = false;                     // no accepted evaluation cost less than the start: x = initial_x
};

// Minimises CalibrationCostAt from the parameters' initial point; the fit is
// the lowest-cost evaluation the model accepts (valid config, every target's
// point trimmed; the earliest on ties), or the start if none costs less.
// Deterministic.
CalibrationResult Calibrate(const CalibrationSpec& spec);

// The base file with the fitted values x, loadable by `fly --params`.
std::string FittedToml(const CalibrationSpec& spec, const std::vector<double>& x, const std::string& header);

}  // namespace tiltsitter::optim
