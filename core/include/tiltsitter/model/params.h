// One visitor over every parameter struct: the TOML loader, the TOML writer,
// the validator and the documentation all walk the same field list, so a field
// is declared once with its key, unit, source and valid range.
#pragma once

#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace tiltsitter {

// Thrown at API boundaries for invalid user input; the message names the
// file, the key, the value and the violated rule.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Description of one scalar parameter.
struct FieldSpec {
  std::string_view key;     // key inside its TOML section (ends in _deg when the file uses degrees)
  std::string_view unit;    // SI unit of the value in the file ("deg" for _deg keys)
  std::string_view source;  // paper | airframe | estimate | fit | convention
  std::string_view doc;     // one line
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  bool max_exclusive = false;
  double scale = 1.0;  // internal value = file value * scale (deg -> rad)
};

// Range helpers for FieldSpec.
struct Range {
  double min, max;
  bool min_exclusive = false, max_exclusive = false;
  static Range Positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Range NonNegative() { return {0.0, std::numeric_limits<double>::infinity()}; }
  static Range Closed(double lo, double hi) { return {lo, hi}; }
  static Range Any() {
    return {-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  }
};

// Human-readable rule of a spec, e.g. "must be > 0" or "must be in [0, 1]".
std::string RuleText(const FieldSpec& spec);
// Shortest decimal that reads back to v (for messages that quote a value).
std::string ShortestDecimal(double v);
// The values a rule links, for its message: " (key = value, key = value)", in file units (a key
// ending in _deg takes its value in rad and shows degrees).
std::string RuleValues(std::initializer_list<std::pair<std::string_view, double>> values);
// True when the (file-unit) value satisfies the spec's range.
bool InRange(const FieldSpec& spec, double file_value);

class ParamVisitor {
 public:
  virtual ~ParamVisitor() = default;
  virtual void BeginSection(std::string_view name, std::string_view doc) = 0;
  virtual void EndSection() = 0;
  // A real value stored internally in SI (file value * spec.scale).
  virtual void Real(const FieldSpec& spec, double& value) = 0;
  // An integer value.
  virtual void Integer(const FieldSpec& spec, int& value) = 0;
  // A string restricted to a set of choices.
  virtual void Choice(const FieldSpec& spec, std::string& value,
                      std::initializer_list<std::string_view> choices) = 0;
  // A cross-field rule (triangle inequality, ...). `keys` names the fields involved.
  virtual void Rule(bool holds, std::string_view keys, std::string_view rule) = 0;
};

// Convenience for declaring fields.
inline FieldSpec Spec(std::string_view key, std::string_view unit, std::string_view source,
                      std::string_view doc, Range r = Range::Any()) {
  return FieldSpec{key, unit, source, doc, r.min, r.max, r.min_exclusive, r.max_exclusive, 1.0};
}
// A field stored in rad, written in degrees under a key ending in _deg.
FieldSpec DegSpec(std::string_view key, std::string_view source, std::string_view doc,
                  Range deg_range = Range::Any());

// Anything with `void Visit(ParamVisitor&)` can be loaded, written and validated.
template <class T>
concept Visitable = requires(T& t, ParamVisitor& v) { t.Visit(v); };

}  // namespace tiltsitter
