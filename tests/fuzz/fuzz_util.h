// Helpers shared by the libFuzzer harnesses: reporting a broken contract and
// the field values of a config.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "tiltsitter/model/config_io.h"
#include "tiltsitter/sim/simulator.h"

namespace tiltsitter::fuzz {

// Reports a broken contract and aborts, which libFuzzer records as a crash with its input.
[[noreturn]] inline void Finding(const char* harness, const std::string& what, std::string_view detail = {}) {
  std::fprintf(stderr, "%s contract violation: %s\n%.*s\n", harness, what.c_str(), static_cast<int>(detail.size()),
               detail.data());
  std::abort();
}

// A ConfigError keeps its contract: not empty, and every line names the input (`origin`) and says
// something after it (`file` says which input in the report: "sweep file", "targets file").
inline void CheckErrorNamesOrigin(const char* harness, const std::string& origin, const char* file,
                                  const std::string& msg) {
  if (msg.empty()) Finding(harness, "empty ConfigError");
  std::istringstream lines(msg);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind(origin, 0) != 0 || line.size() <= origin.size() + 2)
      Finding(harness, std::string("a ConfigError line does not name the ") + file, msg);
  }
}

// Every field value in visit order (reals in file units, integers, choice strings): cheaper than Flatten.
class Values : public ParamVisitor {
 public:
  void BeginSection(std::string_view, std::string_view) override {}
  void EndSection() override {}
  void Real(const FieldSpec& spec, double& v) override { reals.push_back(v / spec.scale); }
  void Integer(const FieldSpec&, int& v) override { ints.push_back(v); }
  void Choice(const FieldSpec&, std::string& v, std::initializer_list<std::string_view>) override {
    texts.push_back(v);
  }
  void Rule(bool, std::string_view, std::string_view) override {}
  std::vector<double> reals;  // file units (degrees for _deg keys)
  std::vector<int> ints;
  std::vector<std::string> texts;
};

inline Values Collect(SimConfig& c) {
  Values v;
  c.Visit(v);
  return v;
}

}  // namespace tiltsitter::fuzz
