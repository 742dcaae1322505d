// The airframe importer's and merge's contract on hostile input (every input
// imports or throws a ConfigError whose every line names the file), checked
// on the fuzzing seed corpus and on the inputs tests/fuzz/fuzz_airframe_xml
// found (scripts/fuzz.sh).
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../fuzz/corpus_test_util.h"
#include "tiltsitter/model/config_io.h"
#include "tiltsitter/optim/paparazzi.h"

namespace tiltsitter::paparazzi {
namespace {

const std::string kCorpusDir = std::string(TILTSITTER_SOURCE_DIR) + "/tests/fuzz/corpus/airframe_xml";

// The base of the imports and merges below: the defaults with the paper-form pivot law (k1, k2, no rate
// filter), the defaults when these findings were made: a file without pivot gains then keeps k1, k2, whose
// export computes torque gains from the file's inertia. The seed-corpus test also runs every seed on the
// defaults themselves (the firmware form), which the fuzzing harness uses.
SimConfig Base() {
  SimConfig c;
  c.controller.pivot.gains = "paper";
  c.controller.pivot.rate_cutoff = 0.0;
  return c;
}

// Imports `xml`; returns "" on success, else the ConfigError message. Any other
// exception fails the test (and escapes, naming itself).
std::string Import(const std::string& xml, const std::string& origin = "f.xml") {
  try {
    ImportAirframe(xml, origin, Base());
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

std::string Merge(const std::string& xml, const SimConfig& cfg, std::string* merged = nullptr) {
  try {
    const MergeResult m = MergeAirframe(xml, "f.xml", cfg);
    if (merged) *merged = m.text;
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

using tiltsitter::testing::ExpectEveryLineNames;

int LineOf(const std::string& text, const std::string& needle) {
  const size_t at = text.find(needle);
  EXPECT_NE(at, std::string::npos) << needle;
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + std::min(at, text.size()), '\n'));
}

// The exporter's file with the first `from` replaced by `to`.
std::string Edited(const std::string& from, const std::string& to) {
  std::string s = ExportAirframeXml(Base());
  const size_t p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  return p == std::string::npos ? s : s.replace(p, from.size(), to);
}

// `xml` without the lines of the defines `names` (each must be there).
std::string WithoutDefines(std::string xml, const std::vector<std::string>& names) {
  for (const auto& name : names) {
    const size_t line = xml.find("<define name=\"" + name + "\"");
    EXPECT_NE(line, std::string::npos) << name;
    if (line != std::string::npos) xml.erase(line, xml.find('\n', line) + 1 - line);
  }
  return xml;
}

TEST(PaparazziFuzzRegressions, SeedCorpusKeepsTheContract) {
  // The merge of the defaults into every seed: a document, or an error naming the file.
  // And on the defaults (the firmware-form pivot): an import and a merge give a result or an error naming the file.
  auto merge = [](const std::string& text) {
    for (const SimConfig& base : {Base(), SimConfig{}}) {
      const std::string msg = Merge(text, base);
      if (!msg.empty()) ExpectEveryLineNames(msg, "f.xml");
    }
    try {
      ImportAirframe(text, "g.xml", SimConfig{});
    } catch (const ConfigError& e) {
      ExpectEveryLineNames(e.what(), "g.xml");
    }
  };
  tiltsitter::testing::ExpectSeedCorpusContract(kCorpusDir, Import, 10, 20, merge);
}

// Each invalid seed fails for the reason it was written for.
TEST(PaparazziFuzzRegressions, InvalidSeedsFailForTheirReason) {
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"invalid_missing_indi_section.xml", ": missing section <section name=\"STABILIZATION_ATTITUDE_INDI\""},
      {"invalid_missing_effectiveness_section.xml", ": missing section <section name=\"CONTROL_EFFECTIVENESS\""},
      {"invalid_missing_mapping.xml", ": define CTRL_EFF_CALC_MAPPING missing"},
      {"invalid_nan_value.xml", ":17: define STABILIZATION_INDI_REF_ERR_Q value \"nan\": must not be NaN"},
      {"invalid_inf_in_array.xml", "STABILIZATION_INDI_WLS_PRIORITIES value \"{10, inf, 0.1, 1}\": must be finite"},
      {"invalid_not_a_number.xml", "CTRL_EFF_CALC_MASS value \"0.45 kg\": '0.45 kg' is not a number"},
      {"invalid_array_too_short.xml", "must be an array of 6 numbers {a, b, ...} (got 5)"},
      {"invalid_array_for_scalar.xml", "STABILIZATION_INDI_L1 value \"{0.23}\": must be a single number"},
      {"invalid_scalar_for_array.xml", "STABILIZATION_INDI_G2 value \"0\": must be an array of 6"},
      {"invalid_empty_array_element.xml", "has an empty element"},
      {"invalid_unclosed_array.xml", "must be a number or an array"},
      {"invalid_unknown_actuator.xml", "unknown actuator 'flap'"},
      {"invalid_actuator_order.xml", "actuator 0 is 'tilt_right'"},
      {"invalid_num_act.xml", ":8: configure INDI_NUM_ACT value 5: must be 6"},
      {"invalid_servo_flags.xml", "STABILIZATION_INDI_ACT_IS_SERVO: must be {1, 1, 0, 0, 1, 1}"},
      {"invalid_unit_unsupported.xml", "STABILIZATION_INDI_MAX_P unit=\"rpm\": unsupported unit"},
      {"invalid_duplicate_different.xml", ":18: define STABILIZATION_INDI_REF_ERR_Q value \"91\": differs from the value at line 17"},
      {"invalid_huge_number.xml", "CTRL_EFF_CALC_I_XX value \"1e400\": must be finite"},
      {"invalid_negative_mass.xml", "CTRL_EFF_CALC_MASS value -1: must be > 0"},
      {"invalid_descend_positive.xml", "NAV_DESCEND_VSPEED value 0.8: must be < 0"},
      {"invalid_pivot_gain_alone.xml", "PIVOT_GAIN_THETA and STABILIZATION_INDI_PIVOT_GAIN_Q: both or neither"},
      {"invalid_pivot_gain_out_of_range.xml", ":30: define STABILIZATION_INDI_PIVOT_GAIN_THETA value 11: must be in [0, 10]"},
      {"invalid_takeoff_cutoff.xml", ":33: define STABILIZATION_INDI_TAKEOFF_CUTOFF_Q value 300: must be in (0, 250) Hz"},
      {"invalid_shape.xml", "WEIGHT_SCHEDULE_TILT_SHAPE value \"sigmoid\": must be one of"},
      {"invalid_schedule_table_mismatch.xml", "WEIGHT_SCHEDULE_TILT element 0 = 0.5: does not match"},
      {"invalid_schedule_n.xml", "WEIGHT_SCHEDULE_N value 3: must be 61"},
      {"invalid_elevon_signs.xml", "G1_PITCH elevon entries 1.50043774132388, 1.50043774132388: signs disagree"},
      {"invalid_max_tilt_rule.xml", "controller.model.max_tilt_deg = 5500.3948332559: must be in (0, 90] [define CTRL_EFF_CALC_MAPPING]"},
      {"invalid_tiny_number.xml", "controller.elevon_eff.pitch_fwd = inf"},
      {"invalid_define_without_value.xml", "define STABILIZATION_INDI_L2 value \"\": is empty"},
      {"invalid_doctype_entities.xml", "CTRL_EFF_CALC_MASS value \"&mass;\": '&mass;' is not a number"},
      {"invalid_not_an_airframe.xml", ": not an airframe file"},
      {"invalid_malformed_mismatched.xml", ": malformed XML: Start-end tags mismatch"},
      {"invalid_malformed_unclosed.xml", ": malformed XML"},
      {"invalid_empty.xml", ":1: malformed XML: No document element found"},
      {"invalid_deep_nesting.xml", ": missing section"},
      // Found by the fuzzer: an import error quoting this value once looked to the
      // harness like an error in the merge's own output ("fuzz.xml (merged)").
      {"invalid_value_quotes_merge_origin.xml",
       ":21: define STABILIZATION_INDI_REF_RATE_R value \"8fuzz.xml (merged)\": '8fuzz.xml (merged)' is not a number"},
      // Found by the fuzzer: imported, but its export did not import (ACT_RATE_LIMIT = inf).
      {"invalid_subnormal_mapping_does_not_export.xml",
       "the imported values do not export: STABILIZATION_INDI_ACT_RATE_LIMIT = {inf, inf, 9600, 9600, inf, inf}"},
      // Found by the fuzzer: no pivot gains in the file and I_YY = 1.0031, so the base's
      // k1, k2 exported as PIVOT_GAIN_THETA = 30.4, beyond the importer's [0, 10].
      {"invalid_pivot_inertia_gains_do_not_export.xml",
       "the imported values do not export: STABILIZATION_INDI_PIVOT_GAIN_THETA = 30.4432848: must be in [0, 10]"},
      // Found by the fuzzer: an export followed by text and a second <airframe>; the
      // merge edited defines of the second one while the check read the first.
      {"invalid_second_root_element.xml", ":94: malformed XML: a second root element <airframe>"},
      // Found by the fuzzer: GAIN_I alone was ignored, so the merge kept its text,
      // and the next merge (now with GAIN_THETA and GAIN_Q) changed it.
      {"invalid_pivot_gain_i_alone.xml",
       ":13: define STABILIZATION_INDI_PIVOT_GAIN_I value 0.2: given without STABILIZATION_INDI_PIVOT_GAIN_THETA"},
  };
  tiltsitter::testing::ExpectSeedsFailFor(kCorpusDir, Import, expected);
}

// Found by the fuzzer (seed invalid_max_tilt_rule.xml): a value that breaks a
// parameter rule only after conversion was reported as "imported weight
// schedule is invalid: ...", not beginning with the file and naming no define.
TEST(PaparazziFuzzRegressions, RuleViolationNamesTheFileLineAndDefine) {
  const std::string xml = Edited("name=\"MAPPING\" value=\"0.000114537232162128\"", "name=\"MAPPING\" value=\"0.01\"");
  const std::string msg = Import(xml);
  ASSERT_NE(msg, "");
  ExpectEveryLineNames(msg, "f.xml");
  const std::string line = "f.xml:" + std::to_string(LineOf(xml, "name=\"MAPPING\"")) + ": ";
  EXPECT_NE(msg.find(line + "controller.model.max_tilt_deg = 5500.3948332559: must be in (0, 90] "
                            "[define CTRL_EFF_CALC_MAPPING]"),
            std::string::npos)
      << msg;
  EXPECT_EQ(msg.find("weight schedule"), std::string::npos) << msg;
}

// Found by the fuzzer (seed invalid_tiny_number.xml): a value derived from two
// defines names both, each with its line.
TEST(PaparazziFuzzRegressions, DerivedValueViolationNamesEveryDefineItComesFrom) {
  const std::string xml =
      Edited("name=\"MAPPING\" value=\"0.000114537232162128\"", "name=\"MAPPING\" value=\"4.9e-324\"");
  const std::string msg = Import(xml);
  ASSERT_NE(msg, "");
  ExpectEveryLineNames(msg, "f.xml");
  EXPECT_NE(msg.find("controller.elevon_eff.pitch_fwd = inf"), std::string::npos) << msg;
  EXPECT_NE(msg.find("CTRL_EFF_CALC_MAPPING at f.xml:" + std::to_string(LineOf(xml, "name=\"MAPPING\""))),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("CTRL_EFF_CALC_PITCH_EFF_AT_60 at f.xml:" + std::to_string(LineOf(xml, "name=\"PITCH_EFF_AT_60\""))),
            std::string::npos)
      << msg;
}

// A rule between two fields (w_min <= w_max) names the defines of both.
TEST(PaparazziFuzzRegressions, RuleBetweenFieldsNamesBothDefines) {
  std::string xml = Edited("name=\"W_MIN\" value=\"0.001\"", "name=\"W_MIN\" value=\"2\"");
  const std::string msg = Import(xml);
  ExpectEveryLineNames(msg, "f.xml");
  EXPECT_NE(msg.find("w_min, w_max: w_min <= w_max (w_min = 2, w_max = 1) [defines WEIGHT_SCHEDULE_W_MAX at f.xml:" +
                     std::to_string(LineOf(xml, "name=\"W_MAX\"")) + ", WEIGHT_SCHEDULE_W_MIN at f.xml:" +
                     std::to_string(LineOf(xml, "name=\"W_MIN\"")) + "]"),
            std::string::npos)
      << msg;
}

// Found by the fuzzer: pugixml accepts an attribute given twice and reads the
// first; the merge edited the last one, so the merged file kept the old value.
TEST(PaparazziFuzzRegressions, AttributeGivenTwiceIsMalformed) {
  const std::string xml =
      Edited("<define name=\"WEIGHT_T\" value=\"8.56\"/>", "<define name=\"WEIGHT_T\" value=\"8.60\" value=\"1\"/>");
  const std::string line = "f.xml:" + std::to_string(LineOf(xml, "name=\"WEIGHT_T\"")) + ": ";
  for (const std::string& msg : {Import(xml), Merge(xml, Base())}) {
    EXPECT_NE(msg.find(line + "malformed XML: attribute value given twice in <define>"), std::string::npos) << msg;
    ExpectEveryLineNames(msg, "f.xml");
  }
}

// Found by the fuzzer (seed invalid_wrong_prefix_section.xml): merging into a
// section of the right name but another prefix cut the prefix's length off
// the C name ("CTRL_EFF_CALC_MASS" became EFF_ + "EFF_CALC_MASS"); now the
// values go to a new section with the firmware's prefix.
TEST(PaparazziFuzzRegressions, MergeIntoASectionWithAnotherPrefixKeepsTheNames) {
  const std::string xml = Edited("prefix=\"CTRL_EFF_CALC_\"", "prefix=\"EFF_\"");
  ASSERT_NE(Import(xml).find("define CTRL_EFF_CALC_MAPPING missing"), std::string::npos);
  std::string merged;
  ASSERT_EQ(Merge(xml, Base(), &merged), "");
  EXPECT_EQ(merged.find("EFF_CALC_MASS\""), std::string::npos) << merged;
  const ImportResult r = ImportAirframe(merged, "merged.xml", Base());
  EXPECT_EQ(r.config.controller.model.mass, Base().controller.model.mass);
  EXPECT_EQ(r.config.airframe.rotor.k3, Base().airframe.rotor.k3);
  // The section of the other prefix is kept as it was.
  EXPECT_NE(merged.find("<section name=\"CONTROL_EFFECTIVENESS\" prefix=\"EFF_\">\n    <define name=\"MASS\""),
            std::string::npos);
}

// Found by the fuzzer: the merge's scan for the end tag took "<!-->" for a
// whole comment (pugixml, like XML, reads on to the next "-->"), lost count of
// the nesting and ran past the end of the text (std::out_of_range escaped).
TEST(PaparazziFuzzRegressions, MergeScansCommentsThatBeginWithAnAngleBracket) {
  const std::string xml = Edited("<section name=\"MISC\">\n",
                                 "<section name=\"MISC\">\n    <!--><module name=\"m\"><module name=\"m\"> -->\n");
  ASSERT_EQ(Import(xml), "");
  SimConfig tuned;
  tuned.controller.guidance.fwd_sideslip_gain = 0.5;
  std::string without;
  {  // the define goes missing from MISC: the merge must add it before </section>, after the comment
    const std::string from = "    <define name=\"FWD_SIDESLIP_GAIN\" value=\"0.06\"/> <!-- rad/s per m/s^2 -->\n";
    without = xml;
    const size_t p = without.find(from);
    ASSERT_NE(p, std::string::npos);
    without.erase(p, from.size());
  }
  std::string merged;
  ASSERT_EQ(Merge(without, tuned, &merged), "");
  EXPECT_NE(merged.find("<module name=\"m\"> -->\n    <define name=\"FWD_SIDESLIP_GAIN\" value=\"0.5\"/>\n  </section>"),
            std::string::npos)
      << merged;
  EXPECT_EQ(ImportAirframe(merged, "merged.xml", Base()).config.controller.guidance.fwd_sideslip_gain, 0.5);
}

// A self-closing <airframe/> root (its end tag was searched for and not found:
// a read before the text) and a define without a name attribute (the value
// was inserted after the missing name: std::out_of_range escaped).
TEST(PaparazziFuzzRegressions, MergeOpensASelfClosingRootAndHandlesNamelessDefines) {
  std::string merged;
  ASSERT_EQ(Merge("<airframe name=\"x\"/>", Base(), &merged), "");
  EXPECT_EQ(merged.rfind("<airframe name=\"x\">\n\n  <section name=\"STABILIZATION_ATTITUDE_INDI\"", 0), 0u) << merged;
  EXPECT_EQ(Import(merged), "");
  const std::string nameless =
      "<airframe>\n  <section name=\"S\" prefix=\"CTRL_EFF_CALC_MASS\">\n    <define/>\n  </section>\n</airframe>\n";
  ASSERT_EQ(Merge(nameless, Base(), &merged), "");
  EXPECT_NE(merged.find("<define value=\"0.4561\"/>"), std::string::npos) << merged;
}

// The export of a pchip tilt curve with the start of its knot pitch define replaced by `to`.
const std::string kKnotPitch = "<define name=\"TILT_KNOT_PITCH_DEG\"";
std::string PchipExportWith(const std::string& to) {
  SimConfig c;
  c.controller.schedule.tilt.shape = "pchip";
  std::string xml = ExportAirframeXml(c);
  EXPECT_EQ(Import(xml), "");
  const size_t p = xml.find(kKnotPitch);
  EXPECT_NE(p, std::string::npos);
  return p == std::string::npos ? xml : xml.replace(p, kKnotPitch.size(), to);
}

// A <configure> named like the pchip knot define was taken for it by the
// length check and then missing for the read (an empty optional dereferenced).
TEST(PaparazziFuzzRegressions, ConfigureIsNotTakenForAScheduleDefine) {
  const std::string msg = Import(PchipExportWith("<configure name=\"TILT_KNOT_PITCH_DEG\""));
  EXPECT_NE(msg.find("f.xml: define WEIGHT_SCHEDULE_TILT_KNOT_PITCH_DEG missing for the pchip shape"), std::string::npos)
      << msg;
}

// The knot pitch define has its unit in its name: with unit="deg" the
// importer converted deg -> rad twice (without the table in the file the wrong
// curve was imported silently; with it, the error blamed the table).
TEST(PaparazziFuzzRegressions, KnotPitchesTakeNoUnitAttribute) {
  const std::string xml = PchipExportWith(kKnotPitch + " unit=\"deg\"");
  const std::string msg = Import(xml);
  ExpectEveryLineNames(msg, "f.xml");
  EXPECT_NE(msg.find("f.xml:" + std::to_string(LineOf(xml, kKnotPitch)) +
                     ": define WEIGHT_SCHEDULE_TILT_KNOT_PITCH_DEG unit=\"deg\": the knot pitches are in deg by the name"),
            std::string::npos)
      << msg;
}

// A servo mapping of 4.9e-324 rad per PPRZ (the smallest double) imported: the
// deflection limits come out as 4.7e-320 rad, and with no ACT_RATE_LIMIT in
// the file (nor the elevon effectiveness rows) the model's servo rate is kept, which the export divides by the
// mapping: ACT_RATE_LIMIT = inf, so the export did not import again. The
// import now checks its values export, naming the defines the value comes from.
TEST(PaparazziFuzzRegressions, ImportedValuesMustExport) {
  const std::string mapping = "<define name=\"MAPPING\" value=\"";
  // The default export with that mapping, without `drop` and the defines whose
  // import divides by the mapping (those fail the parameter rules first).
  auto tiny_mapping = [&](std::vector<std::string> drop) {
    std::string xml = ExportAirframeXml(Base());
    const size_t at = xml.find(mapping) + mapping.size();
    xml.replace(at, xml.find('"', at) - at, "4.9e-324");
    for (const char* name : {"PITCH_EFF_AT_60", "YAW_EFF_AT_60", "G1_PITCH", "G1_YAW"}) drop.push_back(name);
    return WithoutDefines(xml, drop);
  };
  const std::string xml = tiny_mapping({"ACT_RATE_LIMIT"});
  const std::string msg = Import(xml);
  ExpectEveryLineNames(msg, "f.xml");
  EXPECT_NE(msg.find("f.xml: the imported values do not export: STABILIZATION_INDI_ACT_RATE_LIMIT = {inf, inf, 9600, "
                     "9600, inf, inf}: must be finite (computed from controller.model.servo_rate, controller.indi.rate, "
                     "controller.model.max_tilt_deg"),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("CTRL_EFF_CALC_MAPPING at f.xml:" + std::to_string(LineOf(xml, mapping))), std::string::npos)
      << msg;
  EXPECT_NE(msg.find("PERIODIC_FREQUENCY at f.xml:" + std::to_string(LineOf(xml, "PERIODIC_FREQUENCY"))),
            std::string::npos)
      << msg;
  // With the file's rate limit the same mapping exports: the servo rate comes
  // from the file through the mapping, and the export divides it back out.
  const std::string with_limit = tiny_mapping({});
  ASSERT_EQ(Import(with_limit), "");
  const ImportResult r = ImportAirframe(with_limit, "f.xml", Base());
  EXPECT_EQ(Import(ExportAirframeXml(r.config)), "");
}

// The exporter's own check, for a config from TOML: a value computed from
// valid parameters that leaves the range of a double is an error naming the
// define and the keys, not "inf" written into the firmware file.
TEST(PaparazziFuzzRegressions, ExportRejectsAComputedValueThatIsNotFinite) {
  SimConfig c;
  c.controller.pivot.weight_tilt = 1e-160;  // WEIGHT_S = (63 deg / weight_tilt)^2 = 1.2e320
  ASSERT_NO_THROW(Validate(c, "x.toml"));
  std::string msg;
  try {
    ExportAirframeXml(c);
  } catch (const ConfigError& e) {
    msg = e.what();
  }
  EXPECT_EQ(msg, "<export>: STABILIZATION_INDI_WEIGHT_S = inf: must be finite (computed from "
                 "controller.pivot.weight_tilt_deg)");
  EXPECT_THROW(ExportCHeader(c), ConfigError);
}

// Found by the fuzzer: a file with PIVOT_GAIN_I but neither GAIN_THETA nor
// GAIN_Q imported with GAIN_I ignored; its import, exported, has GAIN_I = 0 (the
// paper form), so the merge of the same values took the file's 0.2 as meaning 0
// and kept it, while adding GAIN_THETA and GAIN_Q; merging again then read the
// three gains and changed GAIN_I. GAIN_I alone is now an import error, and the
// merge writes every value into such a file, the same both times.
TEST(PaparazziFuzzRegressions, PivotIntegralGainAloneIsAnErrorAndMergesOnce) {
  std::string xml = WithoutDefines(ExportAirframeXml(Base()), {"PIVOT_GAIN_THETA", "PIVOT_GAIN_Q"});
  const std::string gi = "<define name=\"PIVOT_GAIN_I\" value=\"0\"";
  ASSERT_NE(xml.find(gi), std::string::npos);
  xml.replace(xml.find(gi), gi.size(), "<define name=\"PIVOT_GAIN_I\" value=\"0.2\"");
  const std::string msg = Import(xml);
  EXPECT_EQ(msg.rfind("f.xml:" + std::to_string(LineOf(xml, "PIVOT_GAIN_I")) +
                          ": define STABILIZATION_INDI_PIVOT_GAIN_I value 0.2: given without",
                      0),
            0u)
      << msg;
  std::string once, twice;
  ASSERT_EQ(Merge(xml, Base(), &once), "");
  ASSERT_EQ(Merge(once, Base(), &twice), "");
  EXPECT_EQ(once, twice);
  EXPECT_NE(once.find("<define name=\"PIVOT_GAIN_I\" value=\"0\""), std::string::npos);
  EXPECT_EQ(Import(once), "");
}

// Found by the fuzzer: a file without pivot gains keeps the base's k1, k2 (the
// paper form), which the export writes as torque gains I' k1 k2 and I' (k1 + k2)
// with the file's inertia; with I_YY = 1.0031 kg m^2, GAIN_THETA = 30.4, which
// the importer refuses (the firmware-form bound [0, 10]). The import now names
// the defines the gains come from; the export of such a TOML config names the keys.
TEST(PaparazziFuzzRegressions, PivotTorqueGainsThatExportOutOfBoundsAreAnError) {
  const std::string xml = WithoutDefines(Edited("name=\"I_YY\" value=\"0.0031\"", "name=\"I_YY\" value=\"1.0031\""),
                                         {"PIVOT_GAIN_THETA", "PIVOT_GAIN_Q", "PIVOT_GAIN_I"});
  const std::string msg = Import(xml);
  ExpectEveryLineNames(msg, "f.xml");
  EXPECT_NE(msg.find("f.xml: the imported values do not export: STABILIZATION_INDI_PIVOT_GAIN_THETA = 30.4432848: "
                     "must be in [0, 10] as a firmware-form gain (computed from controller.model.iyy, "
                     "controller.model.mass, controller.pivot.l2, controller.pivot.k1, controller.pivot.k2)"),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("CTRL_EFF_CALC_I_YY at f.xml:" + std::to_string(LineOf(xml, "name=\"I_YY\""))),
            std::string::npos)
      << msg;
  SimConfig c = Base();
  c.controller.model.iyy = 1.0031;
  ASSERT_NO_THROW(Validate(c, "x.toml"));
  try {
    ExportAirframeXml(c);
    ADD_FAILURE() << "exported a pivot gain beyond the bound";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("<export>: STABILIZATION_INDI_PIVOT_GAIN_THETA = 30.4432848: must be in "
                                          "[0, 10]",
                                          0),
              0u)
        << e.what();
  }
}

// Found by the fuzzer: pugixml parses a document with two top-level elements
// (here the exporter's file, then text and a hand-written skeleton). The merge
// found the guidance <module> of the second <airframe> by an XPath search of the
// whole document and edited its defines, while the sections it added and the
// harness's check used the first: a value went missing. XML allows one root
// element: a second one is now malformed XML, at its line.
TEST(PaparazziFuzzRegressions, OneRootElementOnly) {
  const std::string xml = ExportAirframeXml(Base());
  const std::string doc = xml + "<airframe name=\"other\">\n  <firmware name=\"rotorcraft\"/>\n</airframe>\n";
  const int second = 1 + static_cast<int>(std::count(xml.begin(), xml.end(), '\n'));
  const std::string want = "f.xml:" + std::to_string(second) + ": malformed XML: a second root element <airframe>";
  EXPECT_EQ(Import(doc).rfind(want, 0), 0u) << Import(doc);
  EXPECT_EQ(Merge(doc, Base()).rfind(want, 0), 0u) << Merge(doc, Base());
  // Comments, processing instructions and white space around the root stay allowed.
  EXPECT_EQ(Import("<!-- before -->\n" + xml + "\n<!-- after -->\n<?pi x?>\n  \n"), "");
}

// Found by the fuzzer (seed valid_merge_rounding_rate_limit.xml): a file at
// PERIODIC_FREQUENCY 250 with a motor entry of ACT_RATE_LIMIT below 9600 (ignored
// on import). Merging the defaults: the file's servo rate limit means the same
// as theirs, so its text (with the 6900) stayed, and the rate became 500; merging
// again, the same limit reached through the servo rate at 500 Hz differed from
// the defaults' in the last digit (the merge compared with ==), so the define was
// rewritten. The merge now takes values within 1e-12 as the same, as it does for
// the text.
TEST(PaparazziFuzzRegressions, MergeOfAValueReachedByAnotherRoundingIsStable) {
  std::ifstream f(kCorpusDir + "/valid_merge_rounding_rate_limit.xml");
  std::stringstream ss;
  ss << f.rdbuf();
  ASSERT_FALSE(ss.str().empty());
  std::string once, twice;
  ASSERT_EQ(Merge(ss.str(), Base(), &once), "");
  ASSERT_EQ(Merge(once, Base(), &twice), "");
  EXPECT_EQ(once, twice);
  EXPECT_NE(once.find("9600, 6900,"), std::string::npos);  // the ignored motor entry kept as written
  EXPECT_NE(once.find("<configure name=\"PERIODIC_FREQUENCY\" value=\"500\""), std::string::npos);
}

}  // namespace
}  // namespace tiltsitter::paparazzi
