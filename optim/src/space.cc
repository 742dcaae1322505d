#include "tiltsitter/optim/space.h"

#include <algorithm>
#include <cmath>
#include <charconv>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

#include <toml++/toml.h>

#include "tiltsitter/control/schedule.h"
#include "tiltsitter/model/config_io.h"

namespace tiltsitter::optim {

namespace {

// Walks SimConfig keeping the dotted section path.
class PathVisitor : public ParamVisitor {
 public:
  void BeginSection(std::string_view name, std::string_view) override {
    size_t n = 0, start = 0;
    while (true) {
      const size_t dot = name.find('.', start);
      parts_.emplace_back(name.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start));
      ++n;
      if (dot == std::string_view::npos) break;
      start = dot + 1;
    }
    counts_.push_back(n);
  }
  void EndSection() override {
    parts_.resize(parts_.size() - counts_.back());
    counts_.pop_back();
  }
  void Rule(bool, std::string_view, std::string_view) override {}

 protected:
  std::string Path(std::string_view key) const {
    std::string p;
    for (const auto& s : parts_) p += s + ".";
    return p + std::string(key);
  }

 private:
  std::vector<std::string> parts_;
  std::vector<size_t> counts_;
};

class RealLister : public PathVisitor {
 public:
  // In file units, as the parameter file shows it (60, not 59.99999999999999): read back through
  // the scale it is the stored value exactly.
  void Real(const FieldSpec& s, double& v) override { out.emplace_back(Path(s.key), FileValue(v, s.scale)); }
  void Integer(const FieldSpec&, int&) override {}
  void Choice(const FieldSpec&, std::string&, std::initializer_list<std::string_view>) override {}
  std::vector<Override> out;
};

class Setter : public PathVisitor {
 public:
  explicit Setter(const std::map<std::string, double>& values) : values_(values) {}
  void Real(const FieldSpec& s, double& v) override {
    const std::string p = Path(s.key);
    auto it = values_.find(p);
    if (it == values_.end()) return;
    set_[p] = true;
    if (!InRange(s, it->second)) {
      errors.push_back(p + " = " + Num(it->second) + ": " + RuleText(s));
      return;
    }
    // The current value given back (e.g. a base value in degrees) leaves the
    // field bit-exact: deg -> rad -> deg need not round-trip.
    if (it->second == v / s.scale) return;
    v = it->second * s.scale;
  }
  void Integer(const FieldSpec& s, int&) override { NotReal(s, "an integer"); }
  void Choice(const FieldSpec& s, std::string&, std::initializer_list<std::string_view>) override {
    NotReal(s, "a choice");
  }
  std::map<std::string, bool> set_;
  std::vector<std::string> errors;

 private:
  void NotReal(const FieldSpec& s, const char* what) {
    const std::string p = Path(s.key);
    if (values_.count(p)) {
      set_[p] = true;
      errors.push_back(p + ": is " + what + " field; only real-valued fields can be tuned");
    }
  }
  static std::string Num(double v) {
    char buf[64];
    auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
  }
  const std::map<std::string, double>& values_;
};

}  // namespace

namespace {

double UnitOf(const Parameter& p, double x) {
  const double u = p.scale == Scale::kLog ? std::log(x / p.lower) / std::log(p.upper / p.lower)
                                          : (x - p.lower) / (p.upper - p.lower);
  return std::clamp(u, 0.0, 1.0);
}

}  // namespace

std::vector<double> ParameterSpace::ToUnit(const std::vector<double>& x) const {
  std::vector<double> u(params_.size());
  for (size_t i = 0; i < params_.size(); ++i) u[i] = UnitOf(params_[i], x[i]);
  return u;
}

std::vector<double> ParameterSpace::FromUnit(const std::vector<double>& u) const {
  std::vector<double> x(params_.size());
  for (size_t i = 0; i < params_.size(); ++i) {
    const Parameter& p = params_[i];
    const double t = std::clamp(u[i], 0.0, 1.0);
    x[i] = p.scale == Scale::kLog ? p.lower * std::exp(t * std::log(p.upper / p.lower))
                                  : p.lower + t * (p.upper - p.lower);
    x[i] = std::clamp(x[i], p.lower, p.upper);  // rounding of exp/log at the ends
    // The initial point is flown exactly (exp(log(x)) may differ from x in the last bit).
    if (t == UnitOf(p, p.initial)) x[i] = p.initial;
  }
  return x;
}

std::vector<double> ParameterSpace::Initial() const {
  std::vector<double> x;
  for (const auto& p : params_) x.push_back(p.initial);
  return x;
}

std::vector<double> ParameterSpace::Base() const {
  std::vector<double> x;
  for (const auto& p : params_) x.push_back(p.base);
  return x;
}

std::vector<Override> ParameterSpace::Overrides(const std::vector<double>& x) const {
  // A point from outside (python, a test) of another length read past the vector or was cut short.
  if (x.size() != params_.size()) {
    std::string names;
    for (const auto& p : params_) names += (names.empty() ? "" : ", ") + p.name;
    throw std::invalid_argument("x has " + std::to_string(x.size()) + " value(s), the parameter space " +
                                std::to_string(params_.size()) + " (in its order: " + names + ")");
  }
  for (size_t i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i]))
      throw std::invalid_argument("x[" + std::to_string(i) + "] (" + params_[i].name + ") = " + ShortestDecimal(x[i]) +
                                  ": must be finite");
  std::vector<Override> o;
  for (size_t i = 0; i < params_.size(); ++i) o.emplace_back(params_[i].path, x[i]);
  return o;
}

std::vector<Override> RealConfigFields(SimConfig& config) {
  RealLister l;
  config.Visit(l);
  return l.out;
}

std::string UnusedFieldReason(const SimConfig& config, const std::string& path) {
  const std::string& gains = config.controller.pivot.gains;
  const bool paper_key = path == "controller.pivot.k1" || path == "controller.pivot.k2";
  const bool firmware_key = path == "controller.pivot.gain_theta" || path == "controller.pivot.gain_q" ||
                            path == "controller.pivot.gain_i";
  if ((paper_key && gains != "paper") || (firmware_key && gains != "firmware"))
    return "has no effect with controller.pivot.gains = \"" + gains + "\" (the base's; set gains = \"" +
           (paper_key ? "paper" : "firmware") + "\" in the sweep's base file to tune it)";
  // The weight curves: each shape reads its own keys (the cosine's are shared by both curves).
  const auto& sc = config.controller.schedule;
  for (const auto* curve : {&sc.tilt, &sc.elevon}) {
    const std::string pre = std::string("controller.schedule.") + (curve == &sc.tilt ? "tilt." : "elevon.");
    if (path.rfind(pre, 0) != 0) continue;
    const std::string key = path.substr(pre.size());
    const std::string other =
        "has no effect with " + pre + "shape = \"" + curve->shape + "\" (the base's; set shape = \"";
    if ((key == "center_deg" || key == "width_deg" || key == "log10_fwd" || key == "log10_hover") &&
        curve->shape != "smoothstep")
      return other + "smoothstep\" in the sweep's base file to tune it)";
    for (int k = 0; k < kMaxScheduleKnots; ++k) {
      if (key != "pitch" + std::to_string(k) + "_deg" && key != "log10_w" + std::to_string(k)) continue;
      if (curve->shape != "pchip") return other + "pchip\" in the sweep's base file to tune it)";
      if (k >= curve->knots)
        return "has no effect: knot " + std::to_string(k) + " is beyond " + pre + "knots = " +
               std::to_string(curve->knots) + " (the base's; the first `knots` knots are used)";
    }
  }
  const bool cosine_key = path == "controller.schedule.hover_end_deg" || path == "controller.schedule.fwd_start_deg" ||
                          path == "controller.schedule.w_min" || path == "controller.schedule.w_max";
  if (cosine_key && sc.tilt.shape != "cosine" && sc.elevon.shape != "cosine")
    return "has no effect: it shapes the cosine curves, and neither controller.schedule.tilt.shape (\"" +
           sc.tilt.shape + "\") nor controller.schedule.elevon.shape (\"" + sc.elevon.shape +
           "\") is \"cosine\" in the base";
  return "";
}

SimConfig ApplyOverrides(const SimConfig& base, const std::vector<Override>& overrides, const std::string& origin) {
  SimConfig c = SetOverrides(base, overrides, origin);
  Validate(c, origin);
  return c;
}

SimConfig SetOverrides(const SimConfig& base, const std::vector<Override>& overrides, const std::string& origin) {
  std::map<std::string, double> values;
  for (const auto& [p, v] : overrides) values[p] = v;
  SimConfig c = base;
  Setter s(values);
  c.Visit(s);
  for (const auto& [p, v] : values)
    if (!s.set_.count(p)) s.errors.push_back(p + ": unknown config path (see `tiltsitter airframe` for the keys)");
  if (!s.errors.empty()) {
    std::string msg;
    for (const auto& e : s.errors) msg += (msg.empty() ? "" : "\n") + origin + ": " + e;
    throw ConfigError(msg);
  }
  return c;
}

std::string ParameterFileToml(const std::string& base_toml, const std::string& base_path, const SimConfig& base,
                              const std::vector<Override>& overrides, const std::string& header,
                              const std::string& name) {
  toml::table doc;
  if (!base_toml.empty()) doc = toml::parse(base_toml, base_path);
  for (const auto& [path, v] : overrides) {
    toml::table* t = &doc;
    size_t start = 0;
    while (true) {
      const size_t dot = path.find('.', start);
      if (dot == std::string::npos) {
        t->insert_or_assign(path.substr(start), v);
        break;
      }
      const std::string part = path.substr(start, dot - start);
      if (!t->get(part) || !t->get(part)->is_table()) t->insert_or_assign(part, toml::table{});
      t = t->get(part)->as_table();
      start = dot + 1;
    }
  }
  std::ostringstream out;
  std::istringstream h(header);
  for (std::string line; std::getline(h, line);) out << "# " << line << "\n";
  if (!header.empty()) out << "\n";
  out << doc << "\n";
  // The text must read back to exactly the configuration it stands for.
  SimConfig check;
  LoadToml(out.str(), name, check);
  const SimConfig want = ApplyOverrides(base, overrides, name);
  SimConfig a = check, b = want;
  const auto fa = RealConfigFields(a), fb = RealConfigFields(b);
  for (size_t i = 0; i < fa.size(); ++i)
    if (fa[i].second != fb[i].second && !(std::isnan(fa[i].second) && std::isnan(fb[i].second)))
      throw std::runtime_error(name + ": " + fa[i].first + " does not read back exactly");
  return out.str();
}

}  // namespace tiltsitter::optim
