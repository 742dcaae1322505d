// The TOML loader's contract on hostile input (every input loads or throws a
// ConfigError whose every line names the file), checked on the fuzzing seed
// corpus and on the inputs tests/fuzz/fuzz_toml found (scripts/fuzz.sh).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "../fuzz/corpus_test_util.h"
#include "tiltsitter/model/config_io.h"
#include "tiltsitter/sim/simulator.h"

namespace tiltsitter {
namespace {

const std::string kCorpusDir = std::string(TILTSITTER_SOURCE_DIR) + "/tests/fuzz/corpus/toml";

// Loads `text`; returns "" on success, else the ConfigError message. Any other
// exception fails the test (and escapes, naming itself).
std::string Load(const std::string& text, const std::string& origin = "f.toml") {
  SimConfig c;
  try {
    LoadToml(text, origin, c);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

using testing::ExpectEveryLineNames;

void ExpectError(const std::string& text, const std::string& fragment) {
  const std::string msg = Load(text);
  ASSERT_FALSE(msg.empty()) << "accepted: " << text;
  EXPECT_NE(msg.find(fragment), std::string::npos) << msg;
  ExpectEveryLineNames(msg, "f.toml");
}

TEST(ConfigFuzzRegressions, SeedCorpusKeepsTheContract) {
  testing::ExpectSeedCorpusContract(kCorpusDir, Load, 3, 5);
}

// Each invalid seed fails for the reason it was written for.
TEST(ConfigFuzzRegressions, InvalidSeedsFailForTheirReason) {
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"invalid_unknown_key.toml", ":3: mass.masss: unknown key"},
      {"invalid_unknown_section.toml", ":1: unknown section [rotors]"},
      {"invalid_wrong_types.toml", ":2: mass.mass = \"heavy\": must be a number"},
      {"invalid_wrong_types.toml", "wing.strips_per_half = 8.5: must be an integer"},
      {"invalid_out_of_range.toml", "sim.max_speed = 0: must be > 0"},
      {"invalid_nan_inf.toml", "mass.mass = nan: must not be NaN"},
      {"invalid_nan_inf.toml", "mass.ixx = inf: must be finite"},
      {"invalid_rule.toml", "aero.stall_exponent: must be even"},
      {"invalid_syntax.toml", ":1:"},
      {"invalid_duplicate_key.toml", ":3:"},
      {"invalid_big_integer.toml", "wing.strips_per_half = 9223372036854775807: must be in [2, 64]"},
      {"invalid_choice.toml", "wind.preset = \"hurricane\": must be one of calm"},
      {"invalid_date.toml", ":2:12: TOML syntax error: '-' after a digit makes a date"},
      {"invalid_time.toml", ":2:16: TOML syntax error: ':' of a time here"},
      {"invalid_control_char.toml", ":2:11: TOML syntax error: control character 0x1C"},
      {"invalid_deep_nesting.toml", "TOML syntax error"},
      {"invalid_bad_utf8.toml", ":3:1: TOML syntax error: non-ASCII character outside a comment"},
  };
  testing::ExpectSeedsFailFor(kCorpusDir, Load, expected);
}

// toml++ 3.3 asserted (or, with clang -DNDEBUG, assumed) that a key follows
// "[" / "[[" in a table header.
TEST(ConfigFuzzRegressions, TableHeaderWithoutKeyIsASyntaxError) {
  ExpectError("[[[1]]]\n", "f.toml:1:3: TOML syntax error: expected a key in the table header");
  ExpectError(std::string("[\0\0mass]\nmass = 0.5\n", 20), "f.toml:1:2: TOML syntax error: expected a key");
  ExpectError("[mass]\nmass = 0.5\n  [ =x]\n", "f.toml:3:5: TOML syntax error: expected a key");
  ExpectError("[[=\n", "f.toml:1:3:");
  // Still fine: blanks and quoted keys in headers; "[]" is toml++'s own error.
  EXPECT_EQ(Load("[ mass ]\nmass = 0.5\n[ \"wing\" ]\nspan = 0.5\n"), "");
  ExpectError("[]\n", "f.toml:1:");
}

// toml++ 3.3 reached __builtin_unreachable classifying a non-ASCII character
// (U+00A1..U+0499 and other ranges) where whitespace may stand.
TEST(ConfigFuzzRegressions, NonAsciiOutsideCommentsIsRefused) {
  ExpectError(" \xEF\xBB\xBC=jsct.0\nx", "f.toml:1:2: TOML syntax error: non-ASCII character outside a comment");
  ExpectError("[mass]\nmass = 0.5 \xC3\xA9\n", "f.toml:2:12: TOML syntax error: non-ASCII");
  ExpectError("[wind]\npreset = \"\"\"\\\n\xC2\xA7\"\"\"\n", "f.toml:3:1: TOML syntax error: non-ASCII");
  ExpectError("[wind]\npreset = \"ca\\\"lm \xC3\xA9\"\n", "f.toml:2:18:");  // an escaped quote does not end the string
  ExpectError("[wind]\npreset = 'x\xC3\xA9'\n", "f.toml:2:12:");
  // Comments may hold anything printable, also after strings holding '#' or quotes.
  EXPECT_EQ(Load("\xEF\xBB\xBF# 63\xC2\xB0 tilt \xE2\x80\x94 Nm\xC2\xB2\n[mass]\nmass = 0.5 # kg \xC2\xB1 1 %\n"
                 "[wind]\npreset = \"custom\" # \"\xC3\xA9\"\n"),
            "");
  EXPECT_EQ(Load("[wind]\npreset = 'custom' # it's \xC3\xA9\n[mass]\nmass = 0.5\n"), "");
  EXPECT_EQ(Load("[wind]\npreset = \"\"\"custom\"\"\" # \xC3\xA9\n"), "");
}

// toml++ 3.3's array parser asserted on "x = [}"; no field takes an array, so
// arrays are refused before parsing.
TEST(ConfigFuzzRegressions, ArraysAreRefusedBeforeParsing) {
  ExpectError("x = [[[[}]]]]\n", "f.toml:1:5: TOML syntax error: '[' opens an array here");
  ExpectError("[mass]\nmass = [0.5]\n", "f.toml:2:8: TOML syntax error: '[' opens an array");
  ExpectError("[mass]\nmass = { a = [1] }\n", "f.toml:2:14:");
  // '[' inside strings and comments is no array.
  EXPECT_EQ(Load("[wind] # [not an array]\npreset = 'custom' # x = [1]\n"), "");
  ExpectError("[wind]\npreset = \"[calm]\"\n", "wind.preset = \"[calm]\": must be one of");
}

// toml++ quotes input characters in its messages ("saw 'na<newline>'"), and
// string values are echoed: control characters are escaped so that every
// problem stays on one line that names the file.
TEST(ConfigFuzzRegressions, MessagesStayOneLinePerProblem) {
  ExpectError("[mass]\nmass = na\n i=xxn +inf\ni= -inf\n", "f.toml:2:10: TOML syntax error:");
  ExpectError("[mass]\nmass = na\n", "\\n");
  ExpectError("[wind]\npreset = \"a\\nb\\u0001\"\n", "wind.preset = \"a\\nb\\x01\": must be one of");
  ExpectError("[mass]\n\"ma\\tss\" = 1\n", "mass.ma\\tss: unknown key");
}

// toml++ 3.3 asserted that a digit follows the 'T' of a date-time; no field
// takes a time, and TOML forbids control characters everywhere.
TEST(ConfigFuzzRegressions, TimesAndControlCharactersAreRefusedBeforeParsing) {
  // The fuzzer's inputs, refused at their first '-'.
  ExpectError("[mass]\nmass = 1979-05-27T\x1c" "7:32_from_le = 07:32:00\n", "f.toml:2:12: TOML syntax error:");
  ExpectError("[mass]\nmass = 1979-05-27Tx7:32\n", "f.toml:2:12: TOML syntax error:");
  ExpectError("[mass]\nmass = 07:32\n", "f.toml:2:10: TOML syntax error: ':' of a time");
  ExpectError("[mass]\nmass = 0.5\x1c\n", "f.toml:2:11: TOML syntax error: control character 0x1C");
  ExpectError("[mass]\nmass = 1978-02-27 3\n", "f.toml:2:12: TOML syntax error: '-' after a digit makes a date");
  ExpectError("[mass]\nmass = 1979-05-27\n", "f.toml:2:12: TOML syntax error: '-' after a digit");
  // A quote glued to a digit opens no string (fuzz_toml: the date after it reached the
  // parser's date-time assertion).
  ExpectError("[mass]\nmass = 1'78-02-27 3\n", "f.toml:2:12: TOML syntax error: '-' after a digit makes a date");
  ExpectError("[mass]\nmass = 1\"78-02-27 3\n", "f.toml:2:12: TOML syntax error: '-' after a digit makes a date");
  // Exponents and signs keep their '-'; dates in comments and strings are no dates.
  EXPECT_EQ(Load("[mass]\nmass = 5e-1 # 2024-01-01\n[wind]\npreset = 'custom'\nmean_speed = 1.5E-0\n"), "");
  ExpectError("[wind]\npreset = \"2024-01-01\"\n", "wind.preset = \"2024-01-01\": must be one of");
  ExpectError("[mass]\nmass = -1\n", "mass.mass = -1: must be > 0");
  ExpectError("# a comment with a bell \x07\n", "f.toml:1:25: TOML syntax error: control character 0x07");
  ExpectError(std::string("[mass]\nmass = 0.5\0\n", 18), "f.toml:2:11: TOML syntax error: control character 0x00");
  // ':' inside strings and comments is no time; tabs and CRLF line ends are fine.
  EXPECT_EQ(Load("[wind] # 12:00\r\n\tpreset = 'custom'\r\n"), "");
  ExpectError("[wind]\npreset = \"a:b\"\n", "wind.preset = \"a:b\": must be one of");
}

TEST(ConfigFuzzRegressions, IntegersBeyond32BitsAreRefused) {
  ExpectError("[wing]\nstrips_per_half = 4294967304\n", "wing.strips_per_half = 4294967304: must be");
  ExpectError("[rotor]\nspin_left = -9223372036854775808\n", "rotor.spin_left = -9223372036854775808: must");
}

// A config the loader accepts with absurd but in-range values builds a
// simulator that diverges by name instead of exposing NaN (fuzz_toml flies
// every loaded config briefly).
TEST(ConfigFuzzRegressions, AbsurdButValidConfigDivergesInsteadOfNaN) {
  SimConfig c;
  LoadToml("[wind]\npreset = \"custom\"\nmean_speed = 1e300\n", "f.toml", c);
  Simulator sim(c);
  sim.Reset(0, HoverAt(Vector3d(0, 0, -5)));
  for (int k = 0; k < 10; ++k) sim.Step({0, 0, 1, 1, 0, 0});
  EXPECT_TRUE(sim.diverged());
  EXPECT_TRUE(sim.state().p_W.allFinite());
  EXPECT_TRUE(sim.wrench_B().force_B.allFinite());
}

}  // namespace
}  // namespace tiltsitter
