// Helpers of the tests that check a parser's contract on its fuzzing seed
// corpus (tests/fuzz/corpus/<harness>): valid_* seeds load, invalid_* seeds
// fail, and every line of every error names the file.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "tiltsitter/model/config_io.h"

namespace tiltsitter::testing {

// Every line of a ConfigError starts with the origin (one problem per line).
inline void ExpectEveryLineNames(const std::string& msg, const std::string& origin) {
  std::istringstream lines(msg);
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    ++n;
    EXPECT_EQ(line.rfind(origin, 0), 0u) << "line " << n << " of:\n" << msg;
  }
  EXPECT_GT(n, 0);
}

// load(text, origin) returns "" on success, else the error message.
using LoadFn = std::function<std::string(const std::string& text, const std::string& origin)>;

// Every seed of `dir` (at least min_valid valid_* and min_invalid invalid_*
// ones) keeps the contract; `each` (if set) runs on every seed's text too.
inline void ExpectSeedCorpusContract(const std::string& dir, const LoadFn& load, int min_valid, int min_invalid,
                                     const std::function<void(const std::string&)>& each = {}) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  int valid = 0, invalid = 0;
  for (const auto& path : files) {
    const std::string name = path.filename().string();
    const std::string text = ReadTextFile(path.string());
    const std::string msg = load(text, path.string());
    if (name.rfind("valid_", 0) == 0) {
      EXPECT_EQ(msg, "") << name;
      ++valid;
    } else if (name.rfind("invalid_", 0) == 0) {
      EXPECT_NE(msg, "") << name << " was accepted";
      ++invalid;
    }
    if (!msg.empty()) ExpectEveryLineNames(msg, path.string());
    if (each) each(text);
  }
  EXPECT_GE(valid, min_valid) << dir;
  EXPECT_GE(invalid, min_invalid) << dir;
}

// Each listed seed of `dir` fails with a message containing its fragment.
inline void ExpectSeedsFailFor(const std::string& dir, const LoadFn& load,
                               const std::vector<std::pair<std::string, std::string>>& expected) {
  for (const auto& [file, fragment] : expected) {
    const std::string path = dir + "/" + file;
    const std::string msg = load(ReadTextFile(path), path);
    EXPECT_NE(msg.find(fragment), std::string::npos) << file << ":\n" << msg;
  }
}

}  // namespace tiltsitter::testing
