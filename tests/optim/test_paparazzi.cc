// Paparazzi export / import / merge: conventions against the reference
// airframe, round trips, DTD validity, the C header against the simulator's
// schedule, and clear errors on bad input.
#include <gtest/gtest.h>

#include <cstring>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "tiltsitter/control/schedule.h"
#include "tiltsitter/model/config_io.h"
#include "tiltsitter/model/wind.h"
#include "tiltsitter/optim/paparazzi.h"
#include "tiltsitter/sim/flight.h"

namespace tiltsitter::paparazzi {
namespace {

namespace fs = std::filesystem;
const fs::path kRefDir = "/work/shared/reference/paparazzi";
// Conversions go through 15 significant decimal digits (Round15) in both directions.
constexpr double kRel = 1e-12;

bool Near(double a, double b) { return std::abs(a - b) <= kRel * std::max({1.0, std::abs(a), std::abs(b)}); }

std::string ReadRef(const std::string& name) {
  std::ifstream in(kRefDir / name, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

#define SKIP_WITHOUT_REF()                                                                   \
  if (!fs::exists(kRefDir / "example_airframe.xml"))                                       \
  GTEST_SKIP() << "reference airframe absent: " << (kRefDir / "example_airframe.xml")

fs::path TmpDir() {
  fs::path d = fs::temp_directory_path() / ("tiltsitter_optim_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

void WriteFile(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary);
  out << s;
}

// Every scalar of the flattened config, by path.
std::map<std::string, FlatField> Fields(SimConfig c) {
  std::map<std::string, FlatField> m;
  for (auto& f : FlattenParams(c)) m[f.path] = f;
  return m;
}

std::map<std::string, std::vector<double>> DefineMap(const SimConfig& c) {
  std::map<std::string, std::vector<double>> m;
  for (const auto& d : FirmwareDefines(c)) m[d.name] = d.CodeValues();
  return m;
}

SimConfig TunedConfig() {
  SimConfig c;
  auto& p = c.controller;
  p.indi.ref_err_q = 123.5;
  p.indi.ref_rate_p = 9.25;
  p.indi.max_rate_r = 80 * kDegToRad;
  p.indi.wv = {20, 15, 0.2, 2};
  p.indi.wu_thrust = 0.002;
  p.indi.rate = 250;  // a whole fraction of the 1 kHz physics step
  p.model.mass = 0.5;
  p.model.iyy = 0.0035;
  p.model.servo_tau = 0.004;
  p.model.servo_rate = 10.0;
  p.model.max_tilt = p.model.max_elevon = 60 * kDegToRad;
  p.elevon_eff.pitch_hover = 14.2;
  p.elevon_eff.yaw_fwd = 27.5;
  p.pivot.gains = "paper";  // the paper form (the default is the firmware form)
  p.pivot.rate_cutoff = 0.0;
  p.pivot.k1 = 2.0;
  p.pivot.k2 = 5.0;
  p.pivot.weight_tilt = 50 * kDegToRad;
  p.guidance.pos_gain = 0.8;
  p.guidance.wu = {1.5, 2.0, 0.5};
  p.nav.descend_speed = 1.1;
  p.schedule.smoothing = 0.01;
  p.schedule.table_step = 2.0 * kDegToRad;
  p.schedule.tilt.shape = "smoothstep";
  p.schedule.tilt.center = -55 * kDegToRad;
  p.schedule.tilt.log10_hover = -2.5;
  p.schedule.elevon.shape = "pchip";
  p.schedule.elevon.knots = 5;
  p.schedule.elevon.knot_pitch = {-85 * kDegToRad, -70 * kDegToRad, -55 * kDegToRad, -45 * kDegToRad,
                                  -30 * kDegToRad, 0, 0, 0};
  p.schedule.elevon.knot_log10_w = {-3, -2, -0.5, -0.1, 0, 0, 0, 0};
  c.airframe.rotor.k1 = 6e-8;
  return c;
}

TEST(Paparazzi, G1SignsMatchTheReferenceAirframe) {
  SKIP_WITHOUT_REF();
  // The reference's G1 (flight-tuned magnitudes) fixes the firmware's sign conventions.
  const auto ref = ImportAirframe(ReadRef("example_airframe.xml"), "ref.xml", SimConfig{});
  const auto g1 = FirmwareG1(SimConfig{});
  const double ref_g1[4][6] = {{0.0, 0.0, -12.7, 12.7, 0.0, 0.0},
                               {7.3, 7.3, 0.0, 0.0, -1.5, 1.5},
                               {-2.9, 2.9, 0.0, 0.0, -1.8, -1.8},
                               {0.0, 0.0, -0.8, -0.8, 0.0, 0.0}};
  for (int r = 0; r < 4; ++r)
    for (int f = 0; f < 6; ++f) {
      if (ref_g1[r][f] == 0.0) {
        EXPECT_NEAR(g1[r][f], 0.0, 1e-9) << r << "," << f;
      } else {
        EXPECT_EQ(std::signbit(g1[r][f]), std::signbit(ref_g1[r][f])) << r << "," << f;
        // Same order of magnitude as the flight-tuned values (the model is not tuned to them).
        EXPECT_LT(std::abs(std::log(std::abs(g1[r][f] / ref_g1[r][f]))), std::log(2.5)) << r << "," << f;
      }
    }
}

TEST(Paparazzi, G1ElevonColumnsAreTheHoverElevonEffectiveness) {
  // Independent: G_E25 per rad times rad per PPRZ times 1000.
  SimConfig c;
  const double M = c.controller.model.max_tilt / kPprzMax;
  const auto g1 = FirmwareG1(c);
  EXPECT_TRUE(Near(g1[1][5], c.controller.elevon_eff.pitch_hover * M * 1000));
  EXPECT_TRUE(Near(g1[1][4], -c.controller.elevon_eff.pitch_hover * M * 1000));
  EXPECT_TRUE(Near(g1[2][4], -c.controller.elevon_eff.yaw_hover * M * 1000));
  // Roll by a motor: b / Ixx times dT/dx at hover (T = K1 x^2 + K2 x + K3 = m g / 2).
  const auto& r = c.airframe.rotor;
  const double t = 0.5 * c.controller.model.mass * kGravity;
  const double x = (-r.k2 + std::sqrt(r.k2 * r.k2 - 4 * r.k1 * (r.k3 - t))) / (2 * r.k1);
  const double slope = 2 * r.k1 * x + r.k2;
  EXPECT_NEAR(g1[0][3], c.controller.model.arm_y / c.controller.model.ixx * slope * 1000, 1e-6);
  EXPECT_NEAR(g1[3][2], -slope / c.controller.model.mass * 1000, 1e-6);
}

// The controller's thrust limit follows the imported thrust curve: a curve other than the
// base's sets it to the curve's full-throttle thrust (the firmware's limit), the base's own
// curve keeps the base's limit (the default's 7.6 N, against its curve's 7.637 N).
TEST(Paparazzi, ImportedThrustCurveSetsTheControllersThrustLimit) {
  const SimConfig base;
  const auto same = ImportAirframe(ExportAirframeXml(base), "x.xml", SimConfig{});
  EXPECT_EQ(same.config.controller.model.max_thrust, base.controller.model.max_thrust);
  SimConfig weak = base;
  weak.airframe.rotor.k1 = 3e-8;  // 3e-8 x 9600^2 + 3e-4 x 9600 + 0.1486 = 5.7934 N at full throttle
  const auto got = ImportAirframe(ExportAirframeXml(weak), "x.xml", SimConfig{});
  EXPECT_NEAR(got.config.controller.model.max_thrust, 3e-8 * 9600 * 9600 + 3e-4 * 9600 + 0.1486, 1e-12);
  bool noted = false;
  for (const auto& n : got.notes) noted = noted || n.find("controller.model.max_thrust = 5.7934") != std::string::npos;
  EXPECT_TRUE(noted);
}

// The controller runs every whole number of physics steps: an airframe at 512 Hz (a common
// PERIODIC_FREQUENCY) on the base's 1 ms step takes a physics step of 1/1024 s with it, noted;
// a config that pairs them otherwise is refused naming both keys.
TEST(Paparazzi, AControlRateOffThePhysicsStepTakesTheStepWithIt) {
  SimConfig at512;
  at512.controller.indi.rate = 512;
  at512.sim.physics_dt = 1.0 / 1024;
  const auto got = ImportAirframe(ExportAirframeXml(at512), "x.xml", SimConfig{});
  EXPECT_EQ(got.config.controller.indi.rate, 512.0);
  EXPECT_EQ(got.config.sim.physics_dt, 1.0 / 1024);
  bool noted = false;
  for (const auto& n : got.notes)
    noted = noted || (n.find("PERIODIC_FREQUENCY 512: sim.physics_dt set to 0.0009765625 s") != std::string::npos &&
                      n.find("1.953125") != std::string::npos);
  EXPECT_TRUE(noted);
  EXPECT_NE(std::find(got.imported.begin(), got.imported.end(), "sim.physics_dt"), got.imported.end());
  // At 500 Hz the base's step stays.
  const auto same = ImportAirframe(ExportAirframeXml(SimConfig{}), "x.xml", SimConfig{});
  EXPECT_EQ(same.config.sim.physics_dt, SimConfig{}.sim.physics_dt);
  SimConfig off;
  off.controller.indi.rate = 512;
  try {
    Validate(off, "off.toml");
    ADD_FAILURE() << "512 Hz on a 1 ms step accepted";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("controller.indi.rate, sim.physics_dt"), std::string::npos) << m;
    EXPECT_NE(m.find("rate = 512 Hz and physics_dt = 0.001 s give 1.953125 physics steps"), std::string::npos) << m;
  }
}

// Values the import computes (the servo range from MAPPING, time constants from ACT_FREQ,
// rates from deg/s, the elevon effectiveness from PPRZ units) come back as the decimals the
// parameters were written in: the default's export imports to the default bitwise (63 deg,
// not 63.00000000000014), and its parameter file shows them so.
TEST(Paparazzi, ImportOfTheDefaultsExportGivesTheDefaultsBitwise) {
  const SimConfig d;
  const auto back = ImportAirframe(ExportAirframeXml(d), "x.xml", SimConfig{});
  auto a = Fields(d), b = Fields(back.config);
  int compared = 0;
  for (const auto& path : back.imported) {
    ASSERT_TRUE(a.count(path)) << path;
    EXPECT_EQ(a[path].text, b[path].text) << path;
    if (a[path].text.empty()) {  // choices have a NaN value
      EXPECT_EQ(a[path].value, b[path].value) << path;
    }
    ++compared;
  }
  EXPECT_GT(compared, 50);
  SimConfig imported = back.config;
  const std::string toml = ToToml(imported);
  for (const char* line : {"max_tilt_deg = 63.0 ", "servo_tau = 0.00325 ", "motor_tau = 0.00707 ",
                           "max_rate_p_deg = 100.0 ", "weight_tilt_deg = 63.0 "})
    EXPECT_NE(toml.find(line), std::string::npos) << line;
}

TEST(Paparazzi, RoundTripExportImportEqualsTheParameters) {
  const SimConfig p = TunedConfig();
  const std::string xml = ExportAirframeXml(p);
  const auto back = ImportAirframe(xml, "export.xml", SimConfig{});
  auto a = Fields(p), b = Fields(back.config);
  ASSERT_GT(back.imported.size(), 50u);
  int compared = 0;
  for (const auto& path : back.imported) {
    // Imported paths name TOML keys; the flattened map uses the same names.
    ASSERT_TRUE(a.count(path)) << path;
    if (!a[path].text.empty() || !b[path].text.empty()) {
      EXPECT_EQ(a[path].text, b[path].text) << path;
    } else if (path == "controller.model.max_thrust") {
      // The file carries the thrust curve, not the controller's limit: the import takes the
      // curve's full-throttle thrust (this config's curve, rotor.k1 6e-8, is not the default's).
      EXPECT_NEAR(b[path].value, p.airframe.rotor.max_thrust(), 1e-12) << path;
      EXPECT_NE(p.airframe.rotor.max_thrust(), SimConfig{}.airframe.rotor.max_thrust());
    } else {
      EXPECT_TRUE(Near(a[path].value, b[path].value)) << path << ": " << a[path].value << " vs " << b[path].value;
    }
    ++compared;
  }
  EXPECT_GT(compared, 50);
  // The knots of the pchip curve (imported as a group).
  for (int i = 0; i < 5; ++i) {
    EXPECT_TRUE(Near(back.config.controller.schedule.elevon.knot_pitch[i], p.controller.schedule.elevon.knot_pitch[i]));
    EXPECT_EQ(back.config.controller.schedule.elevon.knot_log10_w[i], p.controller.schedule.elevon.knot_log10_w[i]);
  }
  // And the whole export is reproduced from the imported parameters.
  auto da = DefineMap(p), db = DefineMap(back.config);
  for (const auto& [name, v] : da) {
    ASSERT_EQ(v.size(), db[name].size()) << name;
    for (size_t i = 0; i < v.size(); ++i) EXPECT_TRUE(Near(v[i], db[name][i])) << name << "[" << i << "]";
  }
}

// The pivot keys of a config and of its export-import round trip.
void ExpectPivotRoundTrip(const SimConfig& p, const std::string& form) {
  const auto back = ImportAirframe(ExportAirframeXml(p), "export.xml", SimConfig{});
  const auto& a = p.controller.pivot;
  const auto& b = back.config.controller.pivot;
  EXPECT_EQ(b.gains, form);
  if (form == "paper") {
    EXPECT_TRUE(Near(a.k1, b.k1)) << a.k1 << " vs " << b.k1;
    EXPECT_TRUE(Near(a.k2, b.k2)) << a.k2 << " vs " << b.k2;
  } else {
    EXPECT_EQ(a.gain_theta, b.gain_theta);
    EXPECT_EQ(a.gain_q, b.gain_q);
    EXPECT_EQ(a.gain_i, b.gain_i);
  }
  // An unfiltered pivot (rate_cutoff = 0) writes no TAKEOFF_CUTOFF_Q (the firmware always filters), so the
  // import keeps the base's value; a filtered one comes back exactly.
  EXPECT_EQ(b.rate_cutoff, a.rate_cutoff > 0 ? a.rate_cutoff : SimConfig{}.controller.pivot.rate_cutoff);
  // And the export of the imported parameters writes the same pivot defines.
  auto da = DefineMap(p), db = DefineMap(back.config);
  for (const char* n : {"STABILIZATION_INDI_PIVOT_GAIN_THETA", "STABILIZATION_INDI_PIVOT_GAIN_Q",
                        "STABILIZATION_INDI_PIVOT_GAIN_I"})
    EXPECT_TRUE(Near(da.at(n)[0], db.at(n)[0])) << n;
  EXPECT_EQ(da.count("STABILIZATION_INDI_TAKEOFF_CUTOFF_Q"), a.rate_cutoff > 0 ? 1u : 0u);
  if (a.rate_cutoff > 0) {
    EXPECT_EQ(da.at("STABILIZATION_INDI_TAKEOFF_CUTOFF_Q"), db.at("STABILIZATION_INDI_TAKEOFF_CUTOFF_Q"));
  }
}

TEST(Paparazzi, PivotGainsRoundTripInBothForms) {
  SimConfig paper = TunedConfig();  // k1 = 2, k2 = 5
  ExpectPivotRoundTrip(paper, "paper");
  paper.controller.pivot.k1 = paper.controller.pivot.k2 = 4.5;  // critically damped: still the paper form
  ExpectPivotRoundTrip(paper, "paper");
  paper.controller.pivot.rate_cutoff = 12.5;
  ExpectPivotRoundTrip(paper, "paper");
  // Firmware form: underdamped, with an integral gain, filtered; and one with real roots but GAIN_I != 0.
  SimConfig fw = TunedConfig();
  fw.controller.pivot.gains = "firmware";
  fw.controller.pivot.gain_theta = 0.6;
  fw.controller.pivot.gain_q = 0.07;
  fw.controller.pivot.gain_i = 0.2;
  fw.controller.pivot.rate_cutoff = 8.0;
  ExpectPivotRoundTrip(fw, "firmware");
  fw.controller.pivot.gain_i = 0.0;  // underdamped without integral: still no (k1, k2)
  ExpectPivotRoundTrip(fw, "firmware");
  const double I = PivotInertia(fw);
  fw.controller.pivot.gain_theta = I * 2.0 * 5.0;  // real roots, but an integral gain
  fw.controller.pivot.gain_q = I * 7.0;
  fw.controller.pivot.gain_i = 0.05;
  ExpectPivotRoundTrip(fw, "firmware");
  // Firmware-form gains that are a (k1, k2) pair import as the paper form (same law, see the
  // control tests), with the roots.
  fw.controller.pivot.gain_i = 0.0;
  const auto back = ImportAirframe(ExportAirframeXml(fw), "export.xml", SimConfig{});
  EXPECT_EQ(back.config.controller.pivot.gains, "paper");
  EXPECT_TRUE(Near(back.config.controller.pivot.k1, 2.0));
  EXPECT_TRUE(Near(back.config.controller.pivot.k2, 5.0));
}

TEST(Paparazzi, ImportsTheReferenceAirframeInSi) {
  SKIP_WITHOUT_REF();
  const auto r = ImportAirframe(ReadRef("example_airframe.xml"), "ref.xml", SimConfig{});
  const auto& c = r.config.controller;
  EXPECT_EQ(c.model.mass, 0.4561);
  EXPECT_EQ(c.model.ixx, 0.0072);
  EXPECT_EQ(c.indi.ref_err_q, 90.0);
  EXPECT_EQ(c.pivot.l1, 0.23);
  EXPECT_EQ(c.pivot.l2, 0.16);
  EXPECT_EQ(c.indi.rate, 500.0);
  EXPECT_TRUE(Near(c.model.max_tilt, 0.0001148 * 9600));
  EXPECT_TRUE(Near(c.indi.max_rate_q, 100.0 * kDegToRad));
  EXPECT_TRUE(Near(c.model.servo_tau, 1.0 / 51.0));
  EXPECT_TRUE(Near(c.model.motor_tau, 1.0 / 23.3));
  EXPECT_TRUE(Near(c.model.servo_rate, 250 * 0.0001148 * 500));
  EXPECT_TRUE(Near(c.elevon_eff.pitch_hover, 1.5 / 1000 / 0.0001148));  // about the paper's 13.10
  EXPECT_NEAR(c.elevon_eff.pitch_hover, 13.10, 0.1);
  EXPECT_NEAR(c.elevon_eff.yaw_hover, 15.72, 0.1);
  EXPECT_NEAR(c.elevon_eff.pitch_fwd, 21.83, 0.1);
  EXPECT_EQ(c.guidance.pos_gain, 0.6);
  EXPECT_EQ(c.guidance.fwd_sideslip_gain, 0.06);
  EXPECT_EQ(c.nav.descend_speed, 0.8);
  EXPECT_EQ(c.schedule.smoothing, 0.005);
  EXPECT_EQ(r.config.airframe.rotor.k3, 0.1486);
  // The reference pivot gains (underdamped, and with PIVOT_GAIN_I) have no (k1, k2): they are
  // imported exactly in the firmware form, with the firmware's pitch-rate filter.
  EXPECT_EQ(c.pivot.gains, "firmware");
  EXPECT_EQ(c.pivot.gain_theta, 0.77);
  EXPECT_EQ(c.pivot.gain_q, 0.16);
  EXPECT_EQ(c.pivot.gain_i, 0.14);
  EXPECT_EQ(c.pivot.rate_cutoff, 5.0);
  EXPECT_EQ(c.pivot.k1, SimConfig{}.controller.pivot.k1);  // the other form's values stay the base's
  for (const auto& n : r.notes) {
    EXPECT_EQ(n.find("ignored"), std::string::npos) << n;
    EXPECT_EQ(n.find("underdamped"), std::string::npos) << n;
  }
}

TEST(Paparazzi, ExportOfTheImportedReferenceReproducesItsSupportedDefines) {
  SKIP_WITHOUT_REF();
  const auto r = ImportAirframe(ReadRef("example_airframe.xml"), "ref.xml", SimConfig{});
  const auto d = DefineMap(r.config);
  const std::map<std::string, std::vector<double>> ref = {
      {"STABILIZATION_INDI_REF_ERR_P", {80}}, {"STABILIZATION_INDI_REF_ERR_Q", {90}},
      {"STABILIZATION_INDI_REF_RATE_R", {8}}, {"STABILIZATION_INDI_MAX_P", {100 * kDegToRad}},
      {"STABILIZATION_INDI_ACT_FREQ", {51, 51, 23.3, 23.3, 51, 51}},
      {"STABILIZATION_INDI_ACT_RATE_LIMIT", {250, 250, 9600, 9600, 250, 250}},
      {"STABILIZATION_INDI_ACT_IS_SERVO", {1, 1, 0, 0, 1, 1}},
      {"STABILIZATION_INDI_WLS_PRIORITIES", {10, 10, 0.1, 1}},
      {"STABILIZATION_INDI_WLS_WU", {0.001, 0.001, 0.001, 0.001, 1, 1}},
      {"STABILIZATION_INDI_G2", {0, 0, 0, 0, 0, 0}},
      {"STABILIZATION_INDI_WU_ALPHA", {0.005}}, {"STABILIZATION_INDI_L1", {0.23}}, {"STABILIZATION_INDI_L2", {0.16}},
      {"STABILIZATION_INDI_WEIGHT_T", {8.56}}, {"STABILIZATION_INDI_WEIGHT_S", {1.0}},
      {"STABILIZATION_INDI_PIVOT_GAIN_THETA", {0.77}},
      {"CTRL_EFF_CALC_MASS", {0.4561}}, {"CTRL_EFF_CALC_I_YY", {0.0031}}, {"CTRL_EFF_CALC_K1", {5e-8}},
      {"CTRL_EFF_CALC_K2", {0.0003}}, {"CTRL_EFF_CALC_K3", {0.1486}}, {"CTRL_EFF_CALC_MAPPING", {0.0001148}},
      {"CTRL_EFF_CALC_Y_DIST", {0.16}}, {"CTRL_EFF_CALC_Z_DIST", {0.075}},
      {"CTRL_EFF_CALC_PITCH_EFF_AT_60", {2.5}}, {"CTRL_EFF_CALC_YAW_EFF_AT_60", {3.0}},
      {"GUIDANCE_INDI_POS_GAIN", {0.6}}, {"GUIDANCE_INDI_SPEED_GAINZ", {2.8}},
      {"GUIDANCE_INDI_MAX_AIRSPEED", {16}},
      {"GUIDANCE_INDI_FILTER_CUTOFF", {1.0}},
      {"FWD_SIDESLIP_GAIN", {0.06}}, {"NAV_CLIMB_VSPEED", {1.5}}, {"NAV_DESCEND_VSPEED", {-0.8}},
      {"PERIODIC_FREQUENCY", {500}}};
  // Defines whose firmware meaning is not the simulator's parameter of a similar name are not
  // written (docs/paparazzi.md): the lift derivative's form differs (eff V^2 against the firmware's
  // (V - 8.5) eff 180/pi), the heading gain is another quantity.
  EXPECT_FALSE(d.count("GUIDANCE_INDI_PITCH_LIFT_EFF"));
  EXPECT_FALSE(d.count("GUIDANCE_INDI_HEADING_BANK_GAIN"));
  for (const auto& [name, v] : ref) {
    ASSERT_TRUE(d.count(name)) << name;
    ASSERT_EQ(d.at(name).size(), v.size()) << name;
    for (size_t i = 0; i < v.size(); ++i) EXPECT_TRUE(Near(d.at(name)[i], v[i])) << name << "[" << i << "] = " << d.at(name)[i];
  }
  // The pivot gains and the rate filter are written back as they are in the file (no rounding at all).
  for (const auto& [name, v] : std::map<std::string, double>{{"STABILIZATION_INDI_PIVOT_GAIN_THETA", 0.77},
                                                             {"STABILIZATION_INDI_PIVOT_GAIN_Q", 0.16},
                                                             {"STABILIZATION_INDI_PIVOT_GAIN_I", 0.14},
                                                             {"STABILIZATION_INDI_TAKEOFF_CUTOFF_Q", 5.0}}) {
    ASSERT_TRUE(d.count(name)) << name;
    ASSERT_EQ(d.at(name).size(), 1u) << name;
    EXPECT_EQ(d.at(name)[0], v) << name;
  }
  const std::string xml = ExportAirframeXml(r.config);
  EXPECT_NE(xml.find("<define name=\"PIVOT_GAIN_THETA\" value=\"0.77\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<define name=\"PIVOT_GAIN_Q\" value=\"0.16\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<define name=\"PIVOT_GAIN_I\" value=\"0.14\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<define name=\"TAKEOFF_CUTOFF_Q\" value=\"5\"/>"), std::string::npos);
  // Elevon columns of G1 too.
  EXPECT_TRUE(Near(d.at("STABILIZATION_INDI_G1_PITCH")[4], -1.5));
  EXPECT_TRUE(Near(d.at("STABILIZATION_INDI_G1_PITCH")[5], 1.5));
  EXPECT_TRUE(Near(d.at("STABILIZATION_INDI_G1_YAW")[4], -1.8));
  EXPECT_TRUE(Near(d.at("STABILIZATION_INDI_G1_YAW")[5], -1.8));
}

TEST(Paparazzi, ExportedAndMergedFilesValidateAgainstTheDtd) {
  const fs::path dtd = kRefDir / "airframe.dtd";
  if (!fs::exists(dtd)) GTEST_SKIP() << "airframe.dtd absent: " << dtd;
  if (std::system("command -v xmllint >/dev/null 2>&1") != 0) GTEST_SKIP() << "xmllint not installed (libxml2-utils)";
  const fs::path dir = TmpDir();
  WriteFile(dir / "export.xml", ExportAirframeXml(TunedConfig()));
  const std::string cmd = "xmllint --noout --dtdvalid " + dtd.string() + " ";
  EXPECT_EQ(std::system((cmd + (dir / "export.xml").string()).c_str()), 0);
  SimConfig fw = TunedConfig();  // firmware-form pivot gains and the rate filter define
  fw.controller.pivot.gains = "firmware";
  fw.controller.pivot.rate_cutoff = 6.0;
  WriteFile(dir / "export_fw.xml", ExportAirframeXml(fw));
  EXPECT_EQ(std::system((cmd + (dir / "export_fw.xml").string()).c_str()), 0);
  if (fs::exists(kRefDir / "example_airframe.xml")) {
    const std::string ref = ReadRef("example_airframe.xml");
    WriteFile(dir / "merged.xml", MergeAirframe(ref, "ref.xml", TunedConfig()).text);
    EXPECT_EQ(std::system((cmd + (dir / "merged.xml").string()).c_str()), 0);
    const auto imported = ImportAirframe(ref, "ref.xml", SimConfig{}).config;
    WriteFile(dir / "merged_ref.xml", MergeAirframe(ref, "ref.xml", imported).text);
    EXPECT_EQ(std::system((cmd + (dir / "merged_ref.xml").string()).c_str()), 0);
  }
  fs::remove_all(dir);
}

TEST(Paparazzi, MergeChangesOnlyValuesAndIsIdempotent) {
  SKIP_WITHOUT_REF();
  const std::string ref = ReadRef("example_airframe.xml");
  const auto imported = ImportAirframe(ref, "ref.xml", SimConfig{}).config;
  SimConfig tuned = imported;
  tuned.controller.indi.ref_err_q = 100.0;
  const auto m = MergeAirframe(ref, "ref.xml", tuned);
  // REF_ERR_Q changed in place: the line differs only inside the value attribute.
  EXPECT_NE(m.text.find("<define name=\"REF_ERR_Q\" value=\"100\"/> <!-- was 100 105 110-->"), std::string::npos);
  bool reported = false;
  for (const auto& c : m.changes) reported |= c.find("STABILIZATION_INDI_REF_ERR_Q: 90 -> 100") != std::string::npos;
  EXPECT_TRUE(reported);
  // Merging the same parameters again changes nothing.
  const auto again = MergeAirframe(m.text, "merged.xml", tuned);
  EXPECT_TRUE(again.changes.empty()) << again.changes.front();
  EXPECT_EQ(again.text, m.text);
  // And the merged file imports to the merged parameters.
  const auto back = ImportAirframe(m.text, "merged.xml", SimConfig{});
  EXPECT_EQ(back.config.controller.indi.ref_err_q, 100.0);
  // Line by line: every original line is kept, except define lines whose value attribute changed;
  // the other merged lines are added define elements.
  auto lines = [](const std::string& s) {
    std::vector<std::string> v;
    std::stringstream ss(s);
    std::string l;
    while (std::getline(ss, l)) v.push_back(l);
    return v;
  };
  auto strip_value = [](std::string l) {
    const size_t a = l.find("value=\"");
    if (a == std::string::npos) return l;
    const size_t b = l.find('"', a + 7);
    return l.erase(a, b - a + 1);
  };
  const auto o = lines(ref), n = lines(m.text);
  size_t i = 0, j = 0, changed = 0, added = 0;
  while (i < o.size() && j < n.size()) {
    if (o[i] == n[j]) {
      ++i, ++j;
    } else if (strip_value(o[i]) == strip_value(n[j]) && o[i].find("<define") != std::string::npos) {
      ++i, ++j, ++changed;
    } else {
      ASSERT_TRUE(n[j].find("<define") != std::string::npos || n[j].find("section") != std::string::npos ||
                  n[j].empty())
          << "unexpected merged line " << j + 1 << ": " << n[j] << "\noriginal line " << i + 1 << ": " << o[i];
      ++j, ++added;
    }
  }
  EXPECT_EQ(i, o.size());
  EXPECT_GT(changed, 0u);
  EXPECT_GT(added, 0u);
}

TEST(Paparazzi, MergingTheUnmodifiedImportChangesNoExistingValue) {
  SKIP_WITHOUT_REF();
  // import -> merge back without changes: no existing define changes, also not the G1 rotor entries
  // the exporter derives from CTRL_EFF_CALC_* (the file's are flight-tuned) or the derived WLS_WU
  // entries; only missing defines are added. Every original line survives, in order.
  const std::string ref = ReadRef("example_airframe.xml");
  const auto imported = ImportAirframe(ref, "ref.xml", SimConfig{}).config;
  const auto m = MergeAirframe(ref, "ref.xml", imported);
  int added = 0;
  for (const auto& c : m.changes) {
    if (c.find(": + ") != std::string::npos || c.find("not added") != std::string::npos) {
      ++added;
      continue;
    }
    ADD_FAILURE() << "changed: " << c;
  }
  EXPECT_GT(added, 0);
  std::istringstream orig(ref), merged(m.text);
  std::string want, got;
  int lines = 0;
  while (std::getline(orig, want)) {
    ++lines;
    bool found = false;
    while (std::getline(merged, got)) {
      if (got == want) {
        found = true;
        break;
      }
    }
    ASSERT_TRUE(found) << "original line " << lines << " missing or out of order: " << want;
  }
  // With one tuned value, exactly that define changes, in place.
  SimConfig tuned = imported;
  tuned.controller.indi.ref_err_q *= 1.5;
  const auto m2 = MergeAirframe(ref, "ref.xml", tuned);
  int value_changes = 0;
  for (const auto& c : m2.changes) {
    if (c.find(": + ") != std::string::npos || c.find("not added") != std::string::npos) continue;
    ++value_changes;
    EXPECT_NE(c.find("STABILIZATION_INDI_REF_ERR_Q: 90 -> 135"), std::string::npos) << c;
  }
  EXPECT_EQ(value_changes, 1);
  EXPECT_NEAR(ImportAirframe(m2.text, "merged.xml", SimConfig{}).config.controller.indi.ref_err_q,
              tuned.controller.indi.ref_err_q, 1e-12 * tuned.controller.indi.ref_err_q);
}

TEST(Paparazzi, MergeNotesWhatItCouldNotDoAsAsked) {
  SKIP_WITHOUT_REF();
  const std::string ref = ReadRef("example_airframe.xml");
  const auto imported = ImportAirframe(ref, "ref.xml", SimConfig{}).config;
  // The reference imports: merging its own import back has nothing to note.
  EXPECT_TRUE(MergeAirframe(ref, "ref.xml", imported).notes.empty());
  // This aircraft's file with a value the import does not read (a C float suffix): the merge
  // writes every value from the parameters, the flight-tuned G1 rows included, and says so and why.
  std::string bad = ref;
  const size_t k3 = bad.find("<define name=\"K3\" value=\"0.1486\"/>");
  ASSERT_NE(k3, std::string::npos);
  bad.replace(k3, std::strlen("<define name=\"K3\" value=\"0.1486\"/>"), "<define name=\"K3\" value=\"0.1486f\"/>");
  const auto m = MergeAirframe(bad, "bad.xml", imported);
  ASSERT_EQ(m.notes.size(), 1u);
  EXPECT_EQ(m.notes[0].rfind("bad.xml: does not import as this aircraft's airframe (bad.xml:", 0), 0u) << m.notes[0];
  EXPECT_NE(m.notes[0].find("K3"), std::string::npos) << m.notes[0];
  bool g1 = false;
  for (const auto& c : m.changes) g1 |= c.find("STABILIZATION_INDI_G1_ROLL") != std::string::npos;
  EXPECT_TRUE(g1);  // what the note warns of
  // An unfiltered pivot (rate_cutoff 0) has no firmware form: the file's TAKEOFF_CUTOFF_Q stays, noted.
  SimConfig unfiltered = imported;
  unfiltered.controller.pivot.rate_cutoff = 0.0;
  const auto u = MergeAirframe(ref, "ref.xml", unfiltered);
  ASSERT_EQ(u.notes.size(), 1u);
  EXPECT_NE(u.notes[0].find("STABILIZATION_INDI_TAKEOFF_CUTOFF_Q = 5.0 kept"), std::string::npos) << u.notes[0];
  EXPECT_NE(u.text.find("<define name=\"TAKEOFF_CUTOFF_Q\" value=\"5.0\"/>"), std::string::npos);
  // And where the file has none, none is written: the aircraft flies its built-in 5 Hz, noted too.
  std::string no_cutoff = ref;
  const std::string cut = "<define name=\"TAKEOFF_CUTOFF_Q\" value=\"5.0\"/>";
  no_cutoff.erase(no_cutoff.find(cut), cut.size());
  const auto n = MergeAirframe(no_cutoff, "nc.xml", unfiltered);
  ASSERT_EQ(n.notes.size(), 1u);
  EXPECT_NE(n.notes[0].find("TAKEOFF_CUTOFF_Q not written"), std::string::npos) << n.notes[0];
  EXPECT_EQ(n.text.find("TAKEOFF_CUTOFF_Q\" value"), std::string::npos);
}

TEST(Paparazzi, ImportNotesAbsentPivotDefines) {
  SKIP_WITHOUT_REF();
  // Without any of the pivot gains and the rate filter the firmware flies its compiled-in
  // fallbacks (1.0 each, a 5 Hz filter): the import keeps the simulator's and says so.
  std::string ref = ReadRef("example_airframe.xml");
  for (const std::string e : {"<define name=\"PIVOT_GAIN_Q\" value=\"0.16\"/>",
                              "<define name=\"PIVOT_GAIN_THETA\" value=\"0.77\"/>",
                              "<define name=\"PIVOT_GAIN_I\" value=\"0.14\"/>",
                              "<define name=\"TAKEOFF_CUTOFF_Q\" value=\"5.0\"/>"}) {
    const size_t at = ref.find(e);  // the live ones (the file also has commented-out pivot gains)
    ASSERT_NE(at, std::string::npos) << e;
    ref.erase(at, e.size());
  }
  const auto r = ImportAirframe(ref, "ref.xml", SimConfig{});
  bool gains = false, cutoff = false;
  for (const auto& n : r.notes) {
    gains |= n.find("PIVOT_GAIN_I: not in the file: the pivot gains are kept") != std::string::npos &&
             n.find("compiles in 1.0") != std::string::npos;
    cutoff |= n.find("TAKEOFF_CUTOFF_Q: not in the file") != std::string::npos;
  }
  EXPECT_TRUE(gains);
  EXPECT_TRUE(cutoff);
  EXPECT_EQ(r.config.controller.pivot.gain_theta, SimConfig{}.controller.pivot.gain_theta);
}

TEST(Paparazzi, GuidanceDefinesAreTheOnesTheFirmwareReads) {
  // guidance_indi_hybrid reads its WLS input weights from GUIDANCE_INDI_HYBRID_WLS_WU.
  SimConfig c;
  c.controller.guidance.wu = {1.0, 5.0, 2.0};
  const auto d = DefineMap(c);
  EXPECT_EQ(d.count("GUIDANCE_INDI_HYBRID_WU"), 0u);
  ASSERT_EQ(d.count("GUIDANCE_INDI_HYBRID_WLS_WU"), 1u);
  EXPECT_EQ(d.at("GUIDANCE_INDI_HYBRID_WLS_WU"), (std::vector<double>{1.0, 5.0, 2.0}));
  EXPECT_EQ(ImportAirframe(ExportAirframeXml(c), "x.xml", SimConfig{}).config.controller.guidance.wu, c.controller.guidance.wu);
  // The simulator's heading_bank_gain is a hover yaw-rate limit; the firmware's HEADING_BANK_GAIN
  // is a forward-flight lateral-acceleration gain: neither written nor read.
  EXPECT_EQ(d.count("GUIDANCE_INDI_HEADING_BANK_GAIN"), 0u);
  SKIP_WITHOUT_REF();
  std::string ref = ReadRef("example_airframe.xml");
  const std::string hb = "<define name=\"GUIDANCE_INDI_HEADING_BANK_GAIN\" value=\"15.0\"/>";
  const size_t at = ref.find(hb);
  ASSERT_NE(at, std::string::npos);
  ref.replace(at, hb.size(), "<define name=\"GUIDANCE_INDI_HEADING_BANK_GAIN\" value=\"3.0\"/>");
  SimConfig base;
  base.controller.guidance.heading_bank_gain = 7.0;
  EXPECT_EQ(ImportAirframe(ref, "ref.xml", base).config.controller.guidance.heading_bank_gain, 7.0);
}

TEST(Paparazzi, ImportedReferenceAirframeFliesTheMission) {
  SKIP_WITHOUT_REF();
  // The acceptance flight: the reference airframe's values (pivot gains in the firmware form with its
  // rate filter) fly the full-envelope mission in the simulator, in the paper's outdoor wind and calm.
  const auto r = ImportAirframe(ReadRef("example_airframe.xml"), "ref.xml", SimConfig{});
  ASSERT_EQ(r.config.controller.pivot.gains, "firmware");
  for (const char* wind : {"paper_outdoor", "calm"}) {
    SimConfig c = r.config;
    c.wind = WindPreset(wind);
    FlightOptions no_log;
    no_log.log_rate = 0.0;
    const auto f = RunFlight(c, MakeScenario("mission"), 0, no_log);
    EXPECT_TRUE(f.summary.success) << wind << ": " << f.summary.failure;
    EXPECT_GE(f.summary.handover_time, 0) << wind;
    EXPECT_TRUE(f.summary.landed_at_rest) << wind;
    for (bool b : f.summary.waypoint_reached) EXPECT_TRUE(b) << wind;
  }
}

TEST(Paparazzi, CHeaderCompilesAndMatchesTheSimulatorBitwise) {
  if (std::system("command -v gcc >/dev/null 2>&1") != 0) GTEST_SKIP() << "gcc not installed";
  SimConfig c = TunedConfig();  // smoothstep tilt, pchip elevon
  const fs::path dir = TmpDir();
  WriteFile(dir / "params.h", ExportCHeader(c));
  // Included alone, and after an airframe header that defines some of the same names with
  // other values (as generated/airframe.h of an older merge would): no redefinition, the
  // airframe's values stay, the schedule lookup is the exported one.
  for (const std::string& prelude : {std::string(),
                                    std::string("#define STABILIZATION_INDI_REF_ERR_Q 123\n"
                                                "#define WEIGHT_SCHEDULE_N 7\n"
                                                "#define WEIGHT_SCHEDULE_PITCH_FIRST 0.5\n"
                                                "#define WEIGHT_SCHEDULE_PITCH_LAST 0.6\n")}) {
    SCOPED_TRACE(prelude.empty() ? "alone" : "after airframe defines");
    const double ref_err_q = prelude.empty() ? c.controller.indi.ref_err_q : 123.0;
    WriteFile(dir / "main.c",
              "#include <stdio.h>\n#include <stdlib.h>\n" + prelude + "#include \"params.h\"\n"
              "int main(int argc, char **argv) {\n  int i;\n  (void)argc;\n"
              "  printf(\"%a %a\\n\", (double)STABILIZATION_INDI_REF_ERR_Q, (double)STABILIZATION_INDI_REF_ERR_P);\n"
              "  for (i = 1; i < argc; ++i) { double p = strtod(argv[i], 0);\n"
              "    printf(\"%a %a\\n\", tiltsitter_tilt_weight(p), tiltsitter_elevon_weight(p)); }\n  return 0;\n}\n");
    const std::string exe = (dir / "eval").string();
    ASSERT_EQ(std::system(("gcc -std=c99 -pedantic -Wall -Wextra -Werror -O2 -o " + exe + " " +
                           (dir / "main.c").string()).c_str()), 0);
    const WeightSchedule ws(c.controller.schedule);
    // The whole pitch range and beyond, including breakpoints and the ends.
    std::vector<double> pitches;
    for (double deg = -180.0; deg <= 180.0; deg += 0.37) pitches.push_back(deg * kDegToRad);
    for (double p : ws.breakpoints()) pitches.push_back(p);
    std::string args;
    char buf[64];
    for (double p : pitches) {
      std::snprintf(buf, sizeof buf, " %a", p);
      args += buf;
    }
    FILE* f = ::popen((exe + args).c_str(), "r");
    ASSERT_NE(f, nullptr);
    size_t k = 0;
    double wt, we;
    char a[64], b[64];
    ASSERT_EQ(std::fscanf(f, "%63s %63s", a, b), 2);
    EXPECT_EQ(std::strtod(a, nullptr), ref_err_q);
    EXPECT_EQ(std::strtod(b, nullptr), c.controller.indi.ref_err_p);
    while (std::fscanf(f, "%63s %63s", a, b) == 2) {
      wt = std::strtod(a, nullptr);
      we = std::strtod(b, nullptr);
      ASSERT_LT(k, pitches.size());
      EXPECT_EQ(wt, ws.TiltWeight(pitches[k])) << pitches[k];
      EXPECT_EQ(we, ws.ElevonWeight(pitches[k])) << pitches[k];
      ++k;
    }
    ::pclose(f);
    EXPECT_EQ(k, pitches.size());
  }
  fs::remove_all(dir);
}

// Error: message must name the file, the line and the element; nothing else checked here.
void ExpectImportError(const std::string& xml, const std::vector<std::string>& needles) {
  try {
    ImportAirframe(xml, "bad.xml", SimConfig{});
    ADD_FAILURE() << "expected ConfigError for\n" << xml;
  } catch (const ConfigError& e) {
    for (const auto& n : needles) EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << e.what() << " lacks " << n;
  }
}

TEST(Paparazzi, BadAirframesGiveClearErrors) {
  SimConfig paper_form;  // PIVOT_GAIN_I = 0 and no TAKEOFF_CUTOFF_Q: the edits below add or change them
  paper_form.controller.pivot.gains = "paper";
  paper_form.controller.pivot.rate_cutoff = 0.0;
  const std::string good = ExportAirframeXml(paper_form);
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const size_t p = s.find(from);
    EXPECT_NE(p, std::string::npos) << from;
    return s.replace(p, from.size(), to);
  };
  ExpectImportError("<airframe>\n<section name=\"X\">\n</airframe>\n", {"bad.xml:", "malformed XML"});
  ExpectImportError(replace("name=\"CONTROL_EFFECTIVENESS\"", "name=\"CONTROL_EFF\""),
                    {"bad.xml", "missing section", "CONTROL_EFFECTIVENESS"});
  ExpectImportError(replace("name=\"REF_ERR_Q\" value=\"90\"", "name=\"REF_ERR_Q\" value=\"fast\""),
                    {"bad.xml:", "STABILIZATION_INDI_REF_ERR_Q", "fast", "not a number"});
  ExpectImportError(replace("name=\"REF_ERR_Q\" value=\"90\"", "name=\"REF_ERR_Q\" value=\"nan\""),
                    {"STABILIZATION_INDI_REF_ERR_Q", "NaN"});
  ExpectImportError(replace("name=\"ACT_IS_SERVO\" value=\"{1, 1, 0, 0, 1, 1}\"",
                            "name=\"ACT_IS_SERVO\" value=\"{1, 1, 0, 0, 1}\""),
                    {"STABILIZATION_INDI_ACT_IS_SERVO", "array of 6", "got 5"});
  ExpectImportError(replace("name=\"ACT_IS_SERVO\" value=\"{1, 1, 0, 0, 1, 1}\"",
                            "name=\"ACT_IS_SERVO\" value=\"{1, 0, 1, 0, 1, 1}\""),
                    {"ACT_IS_SERVO", "tilt_L, tilt_R, motor_R"});
  ExpectImportError(replace("</airframe>",
                            "<section name=\"SIMULATOR\" prefix=\"NPS_\"><define name=\"ACTUATOR_NAMES\" "
                            "value=\"tilt_left, tilt_right, mot_right, mot_left, flap, ele_right\" type=\"string[]\"/>"
                            "</section></airframe>"),
                    {"bad.xml:", "unknown actuator 'flap'"});
  ExpectImportError(replace("name=\"MASS\" value=\"0.4561\"", "name=\"MASS\" value=\"-1\""),
                    {"CTRL_EFF_CALC_MASS", "-1", "> 0"});
  ExpectImportError(replace("name=\"PIVOT_GAIN_Q\" value=\"", "name=\"PIVOT_GAIN_Q\" value=\"-"),
                    {"bad.xml:", "STABILIZATION_INDI_PIVOT_GAIN_Q", "must be in [0, 10]"});
  ExpectImportError(replace("name=\"PIVOT_GAIN_I\" value=\"0\"", "name=\"PIVOT_GAIN_I\" value=\"abc\""),
                    {"bad.xml:", "STABILIZATION_INDI_PIVOT_GAIN_I", "abc", "not a number"});
  ExpectImportError(replace("name=\"PIVOT_GAIN_I\" value=\"0\"/>",
                            "name=\"PIVOT_GAIN_I\" value=\"0\"/><define name=\"TAKEOFF_CUTOFF_Q\" value=\"400\"/>"),
                    {"bad.xml:", "STABILIZATION_INDI_TAKEOFF_CUTOFF_Q", "400", "PERIODIC_FREQUENCY / 2"});
  {
    std::string s = replace("name=\"PIVOT_GAIN_THETA\" value=\"", "name=\"PIVOT_GAIN_THETA\" value=\"0\" x=\"");
    ExpectImportError(s, {"bad.xml:", "STABILIZATION_INDI_PIVOT_GAIN_THETA", "GAIN_THETA + GAIN_I must be > 0"});
  }
  // Line numbers: the value error names the define's line.
  const std::string bad = replace("name=\"REF_ERR_Q\" value=\"90\"", "name=\"REF_ERR_Q\" value=\"x\"");
  const size_t at = bad.find("name=\"REF_ERR_Q\"");
  const int line = 1 + static_cast<int>(std::count(bad.begin(), bad.begin() + at, '\n'));
  ExpectImportError(bad, {"bad.xml:" + std::to_string(line) + ":"});
}

TEST(Paparazzi, ExportRejectsUnrepresentableParameters) {
  SimConfig c;
  c.controller.model.max_elevon = 50 * kDegToRad;
  EXPECT_THROW(FirmwareDefines(c), ConfigError);
}

}  // namespace
}  // namespace tiltsitter::paparazzi
