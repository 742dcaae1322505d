// Shared by the sweep (tuner.cc) and calibration (calibration.cc) readers:
// the TOML reader that collects every problem with file, line, key, value and
// rule; the NLopt algorithms accepted by name; the [params.NAME] tables of a
// parameter space; the base parameter file. Internal to tiltsitter::optim.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include <nlopt.hpp>
#include <toml++/toml.h>

#include "tiltsitter/optim/space.h"

namespace tiltsitter::optim::internal {

struct AlgorithmInfo {
  const char* name;
  nlopt::algorithm alg;
  bool constraints;  // accepts inequality constraints
  bool local;        // usable as G_MLSL_LDS's local optimizer
  bool uses_start = true;  // starts from the given point (GN_DIRECT_L: the cube's centre, no random numbers)
};

// nullptr for an unknown name.
const AlgorithmInfo* FindAlgorithm(const std::string& name);
const std::vector<AlgorithmInfo>& Algorithms();
// Comma-separated names (local ones only if `local_only`).
std::string AlgorithmChoices(bool local_only = false);
// NLopt result code -> text.
const char* ResultName(nlopt::result r);
// opt.optimize from u (unit cube; the best point on return); a forced stop or
// a roundoff limit is returned as its result code instead of thrown.
nlopt::result Optimize(nlopt::opt& opt, std::vector<double>& u);
// Shortest text that reads back to v.
std::string Num(double v);

// Reads a TOML document, collecting every problem.
class Reader {
 public:
  explicit Reader(std::string origin) : origin_(std::move(origin)) {}
  std::vector<std::string> errors;

  const std::string& origin() const { return origin_; }
  // "origin:line: key msg" (the line of `n` when known).
  void Error(const toml::node* n, const std::string& key, const std::string& msg);
  // " = value" as written (for messages).
  static std::string Show(const toml::node& n);
  // Rejects keys of `t` outside `allowed`.
  void Keys(const toml::table& t, const std::string& prefix, std::initializer_list<const char*> allowed);
  // Typed fields: false (and an error if required or mistyped) when absent or invalid.
  bool Real(const toml::table& t, const std::string& prefix, const char* key, double& out, bool required = false);
  bool Int(const toml::table& t, const std::string& prefix, const char* key, std::int64_t& out, std::int64_t lo,
           std::int64_t hi);
  bool Str(const toml::table& t, const std::string& prefix, const char* key, std::string& out, bool required = false);
  void Seeds(const toml::table& t, const std::string& prefix, const char* key, std::vector<std::uint64_t>& out);
  // Throws ConfigError with every collected problem, one per line.
  void ThrowIfErrors() const;

 private:
  std::string origin_;
};

// Parses `text` (ConfigError with origin:line on a syntax error).
toml::table ParseDocument(const std::string& text, const std::string& origin);

// `section`.base = "FILE" (relative to the spec file): reads and validates the
// base parameter file into base_path, base_toml and base (left unchanged if absent).
void ReadBase(Reader& r, const toml::table& section, const std::string& prefix, std::string& base_path,
              std::string& base_toml, SimConfig& base);

// The [params.NAME] tables of `doc` (path, lower, upper, scale, initial)
// against the real-valued fields of `base`: unknown or non-real paths, a path
// given twice, lower >= upper, log scale with lower <= 0, bounds the field
// rejects, an initial (default: the base value) outside the bounds.
ParameterSpace ReadParams(Reader& r, const toml::table& doc, const SimConfig& base);

}  // namespace tiltsitter::optim::internal
