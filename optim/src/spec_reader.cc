#include "spec_reader.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "tiltsitter/model/config_io.h"

namespace tiltsitter::optim::internal {

const std::vector<AlgorithmInfo>& Algorithms() {
  static const std::vector<AlgorithmInfo> kAlgorithms = {
      {"LN_BOBYQA", nlopt::LN_BOBYQA, false, true},     {"LN_SBPLX", nlopt::LN_SBPLX, false, true},
      {"LN_COBYLA", nlopt::LN_COBYLA, true, true},      {"LN_NELDERMEAD", nlopt::LN_NELDERMEAD, false, true},
      {"GN_DIRECT_L", nlopt::GN_DIRECT_L, false, false, false}, {"GN_CRS2_LM", nlopt::GN_CRS2_LM, false, false},
      {"GN_ISRES", nlopt::GN_ISRES, true, false},       {"G_MLSL_LDS", nlopt::G_MLSL_LDS, false, false},
  };
  return kAlgorithms;
}

const AlgorithmInfo* FindAlgorithm(const std::string& name) {
  for (const auto& a : Algorithms())
    if (name == a.name) return &a;
  return nullptr;
}

std::string AlgorithmChoices(bool local_only) {
  std::string s;
  for (const auto& a : Algorithms())
    if (!local_only || a.local) s += (s.empty() ? "" : ", ") + std::string(a.name);
  return s;
}

const char* ResultName(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "success";
    case nlopt::STOPVAL_REACHED: return "stopval reached";
    case nlopt::FTOL_REACHED: return "ftol reached";
    case nlopt::XTOL_REACHED: return "xtol reached";
    case nlopt::MAXEVAL_REACHED: return "maxeval reached";
    case nlopt::MAXTIME_REACHED: return "maxtime reached";
    case nlopt::ROUNDOFF_LIMITED: return "roundoff limited";
    case nlopt::FORCED_STOP: return "forced stop";
    default: return "failure";
  }
}

nlopt::result Optimize(nlopt::opt& opt, std::vector<double>& u) {
  double f = 0;
  try {
    return opt.optimize(u, f);
  } catch (const nlopt::forced_stop&) {
    return nlopt::FORCED_STOP;
  } catch (const nlopt::roundoff_limited&) {
    return nlopt::ROUNDOFF_LIMITED;
  }
}

std::string Num(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round trip
  return std::string(buf, r.ptr);
}

void Reader::Error(const toml::node* n, const std::string& key, const std::string& msg) {
  std::string where = origin_;
  if (n && n->source().begin.line > 0) where.append(":").append(std::to_string(n->source().begin.line));
  errors.push_back(where + ": " + Printable(key) + msg);  // a key may be any quoted text
}

std::string Reader::Show(const toml::node& n) {
  if (auto s = n.value<std::string>()) return " = \"" + Printable(*s) + "\"";
  if (n.is_integer()) return " = " + std::to_string(*n.value<std::int64_t>());
  if (n.is_floating_point()) {
    const double d = *n.value<double>();
    std::string t = Num(d);
    // A whole float as the file wrote it (5.0, not 5: an integer key refuses it for being a float).
    if (std::isfinite(d) && t.find_first_of(".eE") == std::string::npos) t += ".0";
    return " = " + t;
  }
  if (n.is_boolean()) return *n.value<bool>() ? " = true" : " = false";
  if (n.is_array()) return " = [...]";
  if (n.is_table()) return " = {...}";
  if (n.is_date()) return " = (a date)";
  if (n.is_time()) return " = (a time)";
  if (n.is_date_time()) return " = (a date-time)";
  return "";
}

void Reader::Keys(const toml::table& t, const std::string& prefix, std::initializer_list<const char*> allowed) {
  for (auto&& [k, v] : t) {
    bool ok = false;
    for (const char* a : allowed) ok = ok || k.str() == a;
    if (!ok) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      Error(&v, prefix + std::string(k.str()), ": unknown key (allowed: " + list + ")");
    }
  }
}

bool Reader::Real(const toml::table& t, const std::string& prefix, const char* key, double& out, bool required) {
  const toml::node* n = t.get(key);
  if (!n) {
    if (required) Error(&t, prefix + key, ": missing (a number is required)");
    return false;
  }
  if (!(n->is_integer() || n->is_floating_point())) {
    Error(n, prefix + key, Show(*n) + ": must be a number");
    return false;
  }
  const double v = *n->value<double>();
  if (!std::isfinite(v)) {
    Error(n, prefix + key, Show(*n) + ": must be finite");
    return false;
  }
  out = v;
  return true;
}

bool Reader::Int(const toml::table& t, const std::string& prefix, const char* key, std::int64_t& out,
                 std::int64_t lo, std::int64_t hi) {
  const toml::node* n = t.get(key);
  if (!n) return false;
  if (!n->is_integer() || *n->value<std::int64_t>() < lo || *n->value<std::int64_t>() > hi) {
    Error(n, prefix + key,
          Show(*n) + ": must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return false;
  }
  out = *n->value<std::int64_t>();
  return true;
}

bool Reader::Str(const toml::table& t, const std::string& prefix, const char* key, std::string& out, bool required) {
  const toml::node* n = t.get(key);
  if (!n) {
    if (required) Error(&t, prefix + key, ": missing (a string is required)");
    return false;
  }
  if (!n->is_string()) {
    Error(n, prefix + key, Show(*n) + ": must be a string");
    return false;
  }
  out = *n->value<std::string>();
  // Names, paths and choices are one line; a description may be any text.
  if (std::string_view(key) != "description" &&
      std::any_of(out.begin(), out.end(), [](char c) { return static_cast<unsigned char>(c) < 0x20 || c == 0x7F; })) {
    Error(n, prefix + key, Show(*n) + ": must not contain control characters (a newline, a tab, ...)");
    return false;
  }
  return true;
}

void Reader::Seeds(const toml::table& t, const std::string& prefix, const char* key, std::vector<std::uint64_t>& out) {
  const toml::node* n = t.get(key);
  if (!n) {
    Error(&t, prefix + key, ": missing (a non-empty array of seeds is required)");
    return;
  }
  const toml::array* a = n->as_array();
  if (!a || a->empty()) {
    Error(n, prefix + key, Show(*n) + ": must be a non-empty array of integers >= 0");
    return;
  }
  std::set<std::uint64_t> seen;
  for (const auto& e : *a) {
    if (!e.is_integer() || *e.value<std::int64_t>() < 0) {
      Error(&e, prefix + key, Show(e) + ": seeds must be integers >= 0");
      continue;
    }
    const auto s = static_cast<std::uint64_t>(*e.value<std::int64_t>());
    if (!seen.insert(s).second) Error(&e, prefix + key, Show(e) + ": duplicate seed");
    out.push_back(s);
  }
}

void Reader::ThrowIfErrors() const {
  if (errors.empty()) return;
  std::string msg;
  for (const auto& e : errors) msg += (msg.empty() ? "" : "\n") + e;
  throw ConfigError(msg);
}

toml::table ParseDocument(const std::string& text, const std::string& origin) {
  CheckTomlDocument(text, origin);  // toml++ 3.3's defects (see config_io.cc)
  try {
    return toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    throw ConfigError(origin + ":" + std::to_string(e.source().begin.line) + ": " + Printable(e.description()));
  }
}

void ReadBase(Reader& r, const toml::table& section, const std::string& prefix, std::string& base_path,
              std::string& base_toml, SimConfig& base) {
  std::string path;
  if (!r.Str(section, prefix, "base", path) || path.empty()) return;
  std::filesystem::path bp(path);
  if (bp.is_relative()) bp = std::filesystem::path(r.origin()).parent_path() / bp;
  base_path = bp.string();
  try {
    base_toml = ReadTextFile(base_path);
    LoadToml(base_toml, base_path, base);
    Validate(base, base_path);
  } catch (const ConfigError& e) {
    r.Error(section.get("base"), prefix + "base", " = \"" + base_path + "\": " + e.what());
  }
}

namespace {

}  // namespace

ParameterSpace ReadParams(Reader& r, const toml::table& doc, const SimConfig& base) {
  std::map<std::string, double> fields;
  {
    SimConfig c = base;
    for (const auto& [p, v] : RealConfigFields(c)) fields[p] = v;
  }
  std::vector<Parameter> params;
  const toml::table* pt = doc["params"].as_table();
  if (!pt || pt->empty()) {
    r.Error(doc.get("params"), "[params]", ": missing or empty (at least one [params.NAME] table with path, lower, upper)");
    return ParameterSpace(params);
  }
  std::set<std::string> paths;
  // Every tuned path, for the bound check below: a rule across two tuned fields is judged per
  // evaluation (a point that breaks it fails at t = 0), not against the other's base value.
  std::set<std::string> tuned;
  for (auto&& [k, v] : *pt)
    if (const toml::table* t = v.as_table())
      if (auto path = (*t)["path"].value<std::string>()) tuned.insert(*path);
  for (auto&& [k, v] : *pt) {
    const std::string P = "params." + std::string(k.str()) + ".";
    const toml::table* t = v.as_table();
    if (!t) {
      r.Error(&v, "params." + std::string(k.str()), ": must be a table (path, lower, upper, scale, initial)");
      continue;
    }
    r.Keys(*t, P, {"path", "lower", "upper", "scale", "initial"});
    Parameter p;
    p.name = std::string(k.str());
    bool ok = r.Str(*t, P, "path", p.path, true);
    if (ok && !fields.count(p.path)) {
      r.Error(t->get("path"), P + "path", " = \"" + p.path + "\": not a real-valued config path "
              "(see `tiltsitter airframe`; e.g. controller.pivot.k1, aero.flap_efficiency)");
      ok = false;
    }
    if (ok) {
      const std::string why = UnusedFieldReason(base, p.path);
      if (!why.empty()) {
        r.Error(t->get("path"), P + "path", " = \"" + p.path + "\": " + why);
        ok = false;
      }
    }
    if (ok && !paths.insert(p.path).second) {
      r.Error(t->get("path"), P + "path", " = \"" + p.path + "\": given by two parameters");
      ok = false;
    }
    ok = r.Real(*t, P, "lower", p.lower, true) & ok;
    ok = r.Real(*t, P, "upper", p.upper, true) & ok;
    std::string scale = "lin";
    if (r.Str(*t, P, "scale", scale)) {
      if (scale != "lin" && scale != "log") {
        r.Error(t->get("scale"), P + "scale", " = \"" + scale + "\": must be \"lin\" or \"log\"");
        ok = false;
      }
    }
    p.scale = scale == "log" ? Scale::kLog : Scale::kLinear;
    if (ok && !(p.lower < p.upper)) {
      r.Error(t->get("lower"), P + "lower", " = " + Num(p.lower) + ": must be < upper = " + Num(p.upper));
      ok = false;
    }
    if (ok && p.scale == Scale::kLog && !(p.lower > 0)) {
      r.Error(t->get("lower"), P + "lower", " = " + Num(p.lower) + ": must be > 0 for scale = \"log\"");
      ok = false;
    }
    if (!ok) continue;
    p.base = fields[p.path];
    if (r.Real(*t, P, "initial", p.initial)) {
      if (p.initial < p.lower || p.initial > p.upper) {
        r.Error(t->get("initial"), P + "initial",
                " = " + Num(p.initial) + ": must be in [lower, upper] = [" + Num(p.lower) + ", " + Num(p.upper) + "]");
        continue;
      }
    } else {
      p.initial = fields[p.path];
      if (p.initial < p.lower || p.initial > p.upper) {
        r.Error(t, P + "lower", " = " + Num(p.lower) + ", upper = " + Num(p.upper) + ": the base value " + p.path +
                " = " + Num(p.initial) + " is outside the bounds (widen them or set initial)");
        continue;
      }
    }
    // Each bound must itself be a valid value of the field.
    // A rule that links this field to another tuned field is judged per evaluation instead.
    for (double b : {p.lower, p.upper}) {
      std::string why;
      try {
        SimConfig cfg = SetOverrides(base, {{p.path, b}}, r.origin());
        for (const Violation& v : Violations(cfg, r.origin())) {
          bool other = false;  // a rule that links this field to another tuned one
          for (const auto& key : v.keys)
            for (const auto& f : tuned) other = other || (f != p.path && key.Names(f));
          if (v.rule && other) continue;
          const size_t colon = v.message.find(": ");
          why += (why.empty() ? "" : "; ") + (colon == std::string::npos ? v.message : v.message.substr(colon + 2));
        }
      } catch (const ConfigError& e) {
        why = e.what();
      }
      if (!why.empty())
        r.Error(t, P + (b == p.lower ? "lower" : "upper"), " = " + Num(b) + ": invalid value of " + p.path + " (" + why + ")");
    }
    params.push_back(p);
  }
  return ParameterSpace(params);
}

}  // namespace tiltsitter::optim::internal
