// TOML loading, writing and validation of parameter structs through ParamVisitor.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tiltsitter/model/params.h"

namespace tiltsitter {

// Type-erased callback over a root struct.
struct VisitFn {
  void* obj;
  void (*fn)(void*, ParamVisitor&);
  void operator()(ParamVisitor& v) const { fn(obj, v); }
  template <Visitable T>
  static VisitFn Of(T& t) {
    return {&t, [](void* o, ParamVisitor& v) { static_cast<T*>(o)->Visit(v); }};
  }
};

// Overrides the fields of `root` with the values in the TOML document `text`
// (partial overrides allowed). `origin` names the file in error messages.
// Throws ConfigError listing every problem (unknown key, wrong type, NaN,
// out of range, violated rule); `root` is left unchanged on error.
void LoadTomlString(const std::string& text, const std::string& origin, VisitFn root);
// The pre-parse guards of LoadTomlString for other TOML documents (sweeps, calibration
// targets: arrays and strings of any text allowed); throws ConfigError naming
// origin:line:column and the defect.
void CheckTomlDocument(const std::string& text, const std::string& origin);

template <Visitable T>
void LoadToml(const std::string& text, const std::string& origin, T& root) {
  T scratch = root;
  LoadTomlString(text, origin, VisitFn::Of(scratch));
  root = scratch;
}

// Reads a file and overrides `root` from it; errors name the file.
std::string ReadTextFile(const std::string& path);
template <Visitable T>
void LoadTomlFile(const std::string& path, T& root) {
  LoadToml(ReadTextFile(path), path, root);
}

// Validates ranges and rules of `root`; throws ConfigError naming `origin`.
void ValidateParams(VisitFn root, const std::string& origin);

// One broken range or rule of a validation, as data: the dotted paths of the keys it names (a
// range: its field; a rule: every key the rule links) and the message line ValidateParams throws
// for it. A key pattern such as "pitch0_deg.. pitch{knots-1}_deg" is kept as its stem
// ("controller.schedule.tilt.pitch") with `pattern` set.
struct Violation {
  struct Key {
    std::string path;  // full dotted path (the section's path prefixed to a bare key); a pattern's stem
    bool pattern = false;
    // True when the key names the config path `p` (a pattern: p starts with its stem).
    bool Names(const std::string& p) const;
  };
  bool rule = false;  // a rule linking fields (false: one value out of its range or choices)
  std::vector<Key> keys;
  std::string message;
};
std::vector<Violation> FindViolations(VisitFn root, const std::string& origin);
template <Visitable T>
std::vector<Violation> Violations(T& root, const std::string& origin) {
  return FindViolations(VisitFn::Of(root), origin);
}
template <Visitable T>
void Validate(T& root, const std::string& origin = "<defaults>") {
  ValidateParams(VisitFn::Of(root), origin);
}

// Text from an input made safe for a one-line message: control characters escaped (\n, \x01).
std::string Printable(std::string_view text);

// Writes `root` as a commented TOML document (unit and source on every key), after `header`
// (comment lines: a line with text that does not start with '#' gets "# ").
std::string ToTomlString(VisitFn root, const std::string& header);
template <Visitable T>
std::string ToToml(T& root, const std::string& header = "") {
  return ToTomlString(VisitFn::Of(root), header);
}

// Flat list of every field: "section.key" -> value in file units; for tests and docs.
struct FlatField {
  std::string path;    // section.key
  double value;        // file units (degrees for _deg keys); NaN for choices
  std::string text;    // value of a choice field
  std::string unit, source, doc, rule;
};
std::vector<FlatField> Flatten(VisitFn root);
template <Visitable T>
std::vector<FlatField> FlattenParams(T& root) {
  return Flatten(VisitFn::Of(root));
}

// Writes `content` to `path` atomically (temporary file + rename).
void WriteFileAtomic(const std::string& path, const std::string& content);

// The value a parameter file shows for a field stored as (file value) x scale: the shortest
// decimal that reads back to `stored` exactly (60 for 60 deg stored in rad, not
// 59.99999999999999); stored / scale when no decimal of up to 17 digits does.
double FileValue(double stored, double scale);

// The shortest decimal text of `v` (1 to 17 significant digits), as a double, for which
// `accept` holds; nullopt when none does.
std::optional<double> ShortestDecimalWhere(double v, const std::function<bool(double)>& accept);

}  // namespace tiltsitter
