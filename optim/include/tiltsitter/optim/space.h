// Parameter spaces of a sweep: named, bounded parameters that map onto config
// paths (the TOML keys of SimConfig, in file units: degrees for _deg keys).
// The optimiser works on the unit cube; each parameter maps [0, 1] onto its
// bounds linearly or logarithmically.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "tiltsitter/sim/simulator.h"

namespace tiltsitter::optim {

enum class Scale { kLinear, kLog };

struct Parameter {
  std::string name;      // sweep name (history column)
  std::string path;      // config path, e.g. controller.pivot.k1 (file units)
  double lower = 0.0;    // file units
  double upper = 1.0;    // file units, > lower
  Scale scale = Scale::kLinear;  // kLog needs lower > 0
  double initial = 0.0;  // file units, in [lower, upper]: first point of start 0
  double base = 0.0;     // file units: the field's value in the base config (may lie outside the bounds)
};

// One value to set: config path -> value in file units.
using Override = std::pair<std::string, double>;

class ParameterSpace {
 public:
  ParameterSpace() = default;
  explicit ParameterSpace(std::vector<Parameter> params) : params_(std::move(params)) {}

  int size() const { return static_cast<int>(params_.size()); }
  const std::vector<Parameter>& params() const { return params_; }

  // Unit-cube coordinate of x (file units, size()) and back. FromUnit clamps u to [0, 1].
  std::vector<double> ToUnit(const std::vector<double>& x) const;
  std::vector<double> FromUnit(const std::vector<double>& u) const;
  // The initial point (file units).
  std::vector<double> Initial() const;
  // The base config's values of the parameters (file units): the baseline's point.
  std::vector<double> Base() const;
  // path -> value of x.
  std::vector<Override> Overrides(const std::vector<double>& x) const;

 private:
  std::vector<Parameter> params_;
};

// The real-valued fields of SimConfig: path -> current value in file units.
std::vector<Override> RealConfigFields(SimConfig& config);

// Why the real-valued field `path` changes no flight of `config` ("" when it can): a gain of the
// pivot-law form the config does not use, or a weight-curve key its curve's shape does not read.
std::string UnusedFieldReason(const SimConfig& config, const std::string& path);

// Sets the fields named by `overrides` (file units) on a copy of `base` and
// validates it. Throws ConfigError naming `origin`, the path, the value and
// the rule (unknown path, integer or choice field, violated range or rule).
SimConfig ApplyOverrides(const SimConfig& base, const std::vector<Override>& overrides,
                         const std::string& origin);
// ApplyOverrides without the validation of ranges and rules (Violations gives them as data);
// unknown paths and non-real fields are still refused.
SimConfig SetOverrides(const SimConfig& base, const std::vector<Override>& overrides,
                       const std::string& origin);

// A parameter file: the base file's text (may be empty) with `overrides` (file
// units) set, `header` as comment lines at the top; loadable by `fly --params`.
// Checked to read back to exactly ApplyOverrides(base, overrides) (`name`
// names the file in messages).
std::string ParameterFileToml(const std::string& base_toml, const std::string& base_path, const SimConfig& base,
                              const std::vector<Override>& overrides, const std::string& header,
                              const std::string& name);

}  // namespace tiltsitter::optim
