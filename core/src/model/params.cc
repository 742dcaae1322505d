#include "tiltsitter/model/params.h"

#include <charconv>
#include <cmath>
#include <sstream>

#include "tiltsitter/math/rotation.h"

namespace tiltsitter {

namespace {
std::string Num(double v) {
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}
}  // namespace

std::string ShortestDecimal(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string RuleText(const FieldSpec& s) {
  const bool has_min = std::isfinite(s.min);
  const bool has_max = std::isfinite(s.max);
  if (has_min && has_max) {
    return std::string("must be in ") + (s.min_exclusive ? "(" : "[") + Num(s.min) + ", " +
           Num(s.max) + (s.max_exclusive ? ")" : "]");
  }
  if (has_min) return std::string("must be ") + (s.min_exclusive ? "> " : ">= ") + Num(s.min);
  if (has_max) return std::string("must be ") + (s.max_exclusive ? "< " : "<= ") + Num(s.max);
  return "must be finite";
}

bool InRange(const FieldSpec& s, double v) {
  if (!std::isfinite(v)) return false;
  if (s.min_exclusive ? !(v > s.min) : !(v >= s.min)) return false;
  if (s.max_exclusive ? !(v < s.max) : !(v <= s.max)) return false;
  return true;
}

FieldSpec DegSpec(std::string_view key, std::string_view source, std::string_view doc,
                  Range deg_range) {
  // A rate (a key ending in rate_deg or a rate limit max_rate_*_deg) is in deg/s in the file.
  const bool rate = key.find("rate") != std::string_view::npos;
  FieldSpec s = Spec(key, rate ? "deg/s" : "deg", source, doc, deg_range);
  s.scale = kDegToRad;
  return s;
}

}  // namespace tiltsitter
