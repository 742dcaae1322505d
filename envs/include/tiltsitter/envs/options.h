// Overriding the fields of a Visit()-able parameter struct from a flat
// key -> value map (python kwargs such as task_options={...}), with the same
// range checks as the TOML loader.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "tiltsitter/model/config_io.h"

namespace tiltsitter::envs {

// key -> value in file units (degrees for keys ending in _deg).
using OptionMap = std::map<std::string, double>;

// Sets every field of `root` named in `values` (keys without section; an
// integer field takes a value with no fractional part). Throws ConfigError
// naming `what`, the key, the value and the rule, or listing the valid keys
// for an unknown one; `root` is unchanged on error.
void ApplyOptions(const OptionMap& values, const std::string& what, VisitFn root);

template <Visitable T>
void ApplyOptions(const OptionMap& values, const std::string& what, T& root) {
  T scratch = root;
  ApplyOptions(values, what, VisitFn::Of(scratch));
  root = scratch;
}

// The keys of `root` in declaration order (for docs and error messages).
std::vector<std::string> OptionKeys(VisitFn root);

}  // namespace tiltsitter::envs
