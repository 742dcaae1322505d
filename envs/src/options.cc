#include "tiltsitter/envs/options.h"

#include <cmath>
#include <set>
#include <sstream>

namespace tiltsitter::envs {
namespace {

std::string Format(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Assigns the fields named in the map; records problems and the keys seen.
class Setter final : public ParamVisitor {
 public:
  Setter(const OptionMap& values, const std::string& what) : values_(values), what_(what) {}
  void BeginSection(std::string_view, std::string_view) override {}
  void EndSection() override {}
  void Real(const FieldSpec& spec, double& value) override {
    const auto it = Find(spec);
    if (it == values_.end()) return;
    if (!std::isfinite(it->second) || !InRange(spec, it->second)) {
      Problem(spec, it->second, RuleText(spec));
      return;
    }
    value = it->second * spec.scale;
  }
  void Integer(const FieldSpec& spec, int& value) override {
    const auto it = Find(spec);
    if (it == values_.end()) return;
    if (!std::isfinite(it->second) || std::floor(it->second) != it->second) {
      Problem(spec, it->second, "must be an integer");
      return;
    }
    if (!InRange(spec, it->second)) {
      Problem(spec, it->second, RuleText(spec));
      return;
    }
    value = static_cast<int>(it->second);
  }
  void Choice(const FieldSpec& spec, std::string&, std::initializer_list<std::string_view>) override {
    if (Find(spec) != values_.end()) Problem(spec, values_.at(std::string(spec.key)), "is not numeric");
  }
  void Rule(bool holds, std::string_view keys, std::string_view rule) override {
    if (!holds) errors_ += "\n  " + what_ + ": " + std::string(keys) + ": " + std::string(rule);
  }

  std::string Finish() {
    std::string unknown;
    for (const auto& [k, v] : values_) {
      if (!seen_.count(k)) unknown += (unknown.empty() ? "" : ", ") + k;
    }
    if (!unknown.empty()) {
      std::string valid;
      for (const auto& k : keys_) valid += (valid.empty() ? "" : ", ") + k;
      errors_ += "\n  " + what_ + ": unknown key(s) " + unknown + "; valid keys: " + valid;
    }
    return errors_;
  }

 private:
  OptionMap::const_iterator Find(const FieldSpec& spec) {
    keys_.emplace_back(spec.key);
    const auto it = values_.find(std::string(spec.key));
    if (it != values_.end()) seen_.insert(it->first);
    return it;
  }
  void Problem(const FieldSpec& spec, double v, const std::string& rule) {
    errors_ += "\n  " + what_ + ": " + std::string(spec.key) + " = " + Format(v) + ": " + rule;
  }

  const OptionMap& values_;
  std::string what_;
  std::set<std::string> seen_;
  std::vector<std::string> keys_;
  std::string errors_;
};

class KeyLister final : public ParamVisitor {
 public:
  void BeginSection(std::string_view, std::string_view) override {}
  void EndSection() override {}
  void Real(const FieldSpec& spec, double&) override { keys.emplace_back(spec.key); }
  void Integer(const FieldSpec& spec, int&) override { keys.emplace_back(spec.key); }
  void Choice(const FieldSpec& spec, std::string&, std::initializer_list<std::string_view>) override {
    keys.emplace_back(spec.key);
  }
  void Rule(bool, std::string_view, std::string_view) override {}
  std::vector<std::string> keys;
};

}  // namespace

void ApplyOptions(const OptionMap& values, const std::string& what, VisitFn root) {
  Setter setter(values, what);
  root(setter);
  const std::string errors = setter.Finish();
  if (!errors.empty()) throw ConfigError("invalid options:" + errors);
}

std::vector<std::string> OptionKeys(VisitFn root) {
  KeyLister lister;
  root(lister);
  return lister.keys;
}

}  // namespace tiltsitter::envs
