// Airframe parameters: embedded defaults, the shipped TOML file, and input validation.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <sys/stat.h>
#include <unistd.h>

#include "tiltsitter/model/airframe.h"
#include "tiltsitter/model/config_io.h"
#include "tiltsitter/sim/simulator.h"

namespace tiltsitter {
namespace {

const std::string kAirframeFile = std::string(TILTSITTER_SOURCE_DIR) + "/experiments/airframes/tre_tailsitter.toml";

TEST(Params, DefaultsAreValid) {
  SimConfig c;
  EXPECT_NO_THROW(Validate(c));
}

TEST(Params, EveryFieldHasUnitAndSource) {
  SimConfig c;
  for (const auto& f : FlattenParams(c)) {
    EXPECT_FALSE(f.unit.empty()) << f.path;
    EXPECT_TRUE(f.source == "paper" || f.source == "airframe" || f.source == "estimate" || f.source == "fit" ||
                f.source == "convention")
        << f.path << " source " << f.source;
  }
}

TEST(Params, ShippedAirframeFileEqualsEmbeddedDefaults) {
  // The file must state every field (not rely on defaults) and agree with them.
  const std::string text = ReadTextFile(kAirframeFile);
  SimConfig defaults;
  SimConfig loaded;
  LoadToml(text, kAirframeFile, loaded);
  const auto a = FlattenParams(defaults);
  const auto b = FlattenParams(loaded);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].path, b[i].path);
    if (std::isnan(a[i].value)) {
      EXPECT_EQ(a[i].text, b[i].text) << a[i].path;
    } else {
      // Degrees round-trip through one multiplication: 1e-12 relative covers it.
      EXPECT_NEAR(a[i].value, b[i].value, 1e-12 * std::max(1.0, std::abs(a[i].value))) << a[i].path;
    }
  }
  // And every key of the embedded defaults appears in the file text.
  for (const auto& f : a) {
    const std::string key = f.path.substr(f.path.rfind('.') + 1);
    EXPECT_NE(text.find("\n" + key + " "), std::string::npos) << "missing in file: " << f.path;
  }
}

TEST(Params, InertiaMatchesComponentBreakdown) {
  Airframe a;
  const InertiaBreakdown b = InertiaFromComponents(a);
  EXPECT_NEAR(b.mass, a.mass.mass, 1e-12);
  EXPECT_NEAR(b.cg_B.norm(), 0.0, 1e-3);  // the battery position balances the CG
  // Defaults are the breakdown rounded to 3 significant digits.
  EXPECT_NEAR(a.mass.ixx, b.diag.x(), 0.01 * b.diag.x());
  EXPECT_NEAR(a.mass.iyy, b.diag.y(), 0.01 * b.diag.y());
  EXPECT_NEAR(a.mass.izz, b.diag.z(), 0.01 * b.diag.z());
  // A thin wing: the normal axis carries (almost) the sum of the other two.
  EXPECT_NEAR(a.mass.ixx, a.mass.iyy + a.mass.izz, 0.05 * a.mass.ixx);
}

std::string LoadError(const std::string& toml) {
  SimConfig c;
  try {
    LoadToml(toml, "test.toml", c);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Params, PartialOverride) {
  SimConfig c;
  LoadToml("[mass]\nmass = 0.4561\n[actuators]\nmax_tilt_deg = 45\n", "x.toml", c);
  EXPECT_DOUBLE_EQ(c.airframe.mass.mass, 0.4561);
  EXPECT_DOUBLE_EQ(c.airframe.actuators.max_tilt, 45 * kDegToRad);
  EXPECT_DOUBLE_EQ(c.airframe.mass.ixx, MassParams{}.ixx);  // untouched
}

TEST(Params, ErrorsNameFileKeyValueRule) {
  std::string e = LoadError("[mass]\nmass = -1\n");
  EXPECT_NE(e.find("test.toml"), std::string::npos) << e;
  EXPECT_NE(e.find("mass.mass"), std::string::npos) << e;
  EXPECT_NE(e.find("-1"), std::string::npos) << e;
  EXPECT_NE(e.find("must be > 0"), std::string::npos) << e;

  e = LoadError("[mass]\nmas = 1\n");
  EXPECT_NE(e.find("mass.mas: unknown key"), std::string::npos) << e;
  e = LoadError("[masss]\nmass = 1\n");
  EXPECT_NE(e.find("unknown section [masss]"), std::string::npos) << e;
  e = LoadError("[mass]\nmass = \"heavy\"\n");
  EXPECT_NE(e.find("must be a number"), std::string::npos) << e;
  e = LoadError("[mass]\nmass = nan\n");
  EXPECT_NE(e.find("NaN"), std::string::npos) << e;
  e = LoadError("[mass]\nmass = inf\n");
  EXPECT_NE(e.find("finite"), std::string::npos) << e;
  e = LoadError("[wing]\nstrips_per_half = 2.5\n");
  EXPECT_NE(e.find("must be an integer"), std::string::npos) << e;
  e = LoadError("[actuators]\nmax_tilt_deg = 120\n");
  EXPECT_NE(e.find("actuators.max_tilt_deg = 120"), std::string::npos) << e;
  e = LoadError("[mass]\nixx = 0.001\niyy = 0.002\nizz = 0.01\n");
  EXPECT_NE(e.find("triangle inequality"), std::string::npos) << e;
  // Finite, but its weight overflows (it ended in "non-finite initial actuator state").
  e = LoadError("[mass]\nmass = 1e308\n");
  EXPECT_NE(e.find("mass.mass: 1e+308 kg: the weight m g must be finite"), std::string::npos) << e;
  EXPECT_EQ(LoadError("[mass]\nmass = 1e300\n"), "");
  e = LoadError("[mass\nmass = 1\n");
  EXPECT_NE(e.find("TOML syntax error"), std::string::npos) << e;
  EXPECT_NE(e.find("test.toml:1"), std::string::npos) << e;
  e = LoadError("[wind]\npreset = \"hurricane\"\n");
  EXPECT_NE(e.find("wind.preset"), std::string::npos) << e;
}

// ac_from_le is the paper's figure of where the planform puts the aerodynamic centre, which
// the strips take from the chords: another value the planform does not give is refused (it used
// to be accepted and ignored); the paper's own figure stands through planform edits.
TEST(Params, AerodynamicCentreIsCheckedAgainstThePlanform) {
  const WingParams w;
  // Independent: a quarter of the mean aerodynamic chord of the centre section + taper,
  // integrated numerically over the half span.
  double num = 0, den = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double y = (i + 0.5) / n * 0.5 * w.span, c = w.ChordAt(y);
    num += c * c;
    den += c;
  }
  EXPECT_NEAR(w.PlanformAerodynamicCentre(), 0.25 * num / den, 1e-9);
  EXPECT_NEAR(w.ac_from_le, w.PlanformAerodynamicCentre(), 5e-4);  // the paper's 0.0357 vs 0.03588
  std::string e = LoadError("[wing]\nac_from_le = 0.05\n");
  EXPECT_NE(e.find("wing.ac_from_le"), std::string::npos) << e;
  EXPECT_NE(e.find("is 0.05 m"), std::string::npos) << e;
  EXPECT_NE(e.find("0.03588"), std::string::npos) << e;
  EXPECT_NE(e.find("move it with the chords"), std::string::npos) << e;
  // A planform edit alone keeps the paper's figure and loads (the planform's centre moves to
  // 0.03248 m); a value set with it must then be the new planform's.
  EXPECT_EQ(LoadError("[wing]\ntip_chord = 0.08\n"), "");
  EXPECT_EQ(LoadError("[wing]\ntip_chord = 0.08\nac_from_le = 0.0325\n"), "");
  e = LoadError("[wing]\ntip_chord = 0.08\nac_from_le = 0.0359\n");
  EXPECT_NE(e.find("0.03247863"), std::string::npos) << e;
  EXPECT_NE(e.find("wing.tip_chord"), std::string::npos) << e;  // the rule names the chords
}

// Violations gives each broken range or rule as data: the full paths of the keys it names (a
// bare key takes its section's path, a key pattern its stem) and the line the validator throws.
TEST(Params, ViolationsNameTheirKeysAsFullPaths) {
  SimConfig c;
  c.airframe.mass.mass = -1;                                         // a range, top-level section
  c.airframe.wing.tip_chord = c.airframe.wing.root_chord + 0.01;     // a rule with dotted keys
  c.controller.indi.filt_cutoff = 0.6 * c.controller.indi.rate;      // a rule with bare keys
  c.controller.schedule.tilt.shape = "pchip";
  c.controller.schedule.tilt.knot_pitch[2] = c.controller.schedule.tilt.knot_pitch[1];  // a key pattern
  const auto v = Violations(c, "x.toml");
  auto find = [&](const std::string& text) {
    for (const auto& x : v)
      if (x.message.find(text) != std::string::npos) return &x;
    ADD_FAILURE() << "no violation with " << text;
    return static_cast<const Violation*>(nullptr);
  };
  const Violation* range = find("mass.mass = -1");
  const Violation* chords = find("tip chord must be <= root chord");
  const Violation* nyquist = find("filt_cutoff < rate / 2");
  const Violation* knots = find("knot pitches must be strictly increasing");
  ASSERT_TRUE(range && chords && nyquist && knots);
  EXPECT_FALSE(range->rule);
  ASSERT_EQ(range->keys.size(), 1u);
  EXPECT_EQ(range->keys[0].path, "mass.mass");
  EXPECT_TRUE(chords->rule);
  ASSERT_EQ(chords->keys.size(), 2u);
  EXPECT_EQ(chords->keys[0].path, "wing.tip_chord");
  EXPECT_EQ(chords->keys[1].path, "wing.root_chord");
  ASSERT_EQ(nyquist->keys.size(), 2u);
  EXPECT_EQ(nyquist->keys[0].path, "controller.indi.filt_cutoff");
  EXPECT_EQ(nyquist->keys[1].path, "controller.indi.rate");
  ASSERT_EQ(knots->keys.size(), 1u);
  EXPECT_TRUE(knots->keys[0].pattern);
  EXPECT_TRUE(knots->keys[0].Names("controller.schedule.tilt.pitch3_deg"));
  EXPECT_FALSE(knots->keys[0].Names("controller.schedule.elevon.pitch3_deg"));
  EXPECT_FALSE(chords->keys[0].Names("wing.tip_chord_x"));
  // The thrown error is these lines, in order.
  std::string joined;
  for (const auto& x : v) joined += (joined.empty() ? "" : "\n") + x.message;
  try {
    Validate(c, "x.toml");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), joined);
  }
  SimConfig ok;
  EXPECT_TRUE(Violations(ok, "x.toml").empty());
}

// A [wind] table that names a preset starts from its values (it used to be informative only:
// `preset = "paper_outdoor"` alone flew in calm air); the keys it gives override them.
TEST(Params, AWindPresetInAFileLoadsItsValues) {
  SimConfig c;
  LoadToml("[wind]\npreset = \"paper_outdoor\"\n", "w.toml", c);
  const WindParams outdoor = WindPreset("paper_outdoor");
  EXPECT_EQ(c.wind.mean_speed, outdoor.mean_speed);
  EXPECT_EQ(c.wind.turbulence_sigma_u, outdoor.turbulence_sigma_u);
  EXPECT_EQ(c.wind.gust_amplitude, outdoor.gust_amplitude);
  EXPECT_EQ(c.wind.from_direction, outdoor.from_direction);
  SimConfig d;
  LoadToml("[wind]\nmean_speed = 5.0\npreset = \"north_4\"\n", "w.toml", d);
  EXPECT_EQ(d.wind.mean_speed, 5.0);  // given: overrides the preset's 4
  EXPECT_EQ(d.wind.turbulence_sigma_u, WindPreset("north_4").turbulence_sigma_u);
  EXPECT_EQ(d.wind.roughness_length, WindPreset("north_4").roughness_length);
  // Written out and read back: the same values.
  SimConfig e;
  LoadToml(ToToml(d), "again.toml", e);
  EXPECT_EQ(ToToml(e), ToToml(d));
  // "custom" and no preset key keep what is there.
  SimConfig f;
  f.wind = WindPreset("north_4");
  LoadToml("[wind]\npreset = \"custom\"\n", "w.toml", f);
  EXPECT_EQ(f.wind.mean_speed, 4.0);
  LoadToml("[wind]\ngust_amplitude = 0.5\n", "w.toml", f);
  EXPECT_EQ(f.wind.mean_speed, 4.0);
  EXPECT_EQ(f.wind.gust_amplitude, 0.5);
}

// A rule between fields names the values it compared, in file units (degrees for _deg keys).
TEST(Params, RuleErrorsGiveTheirValues) {
  std::string e = LoadError("[sensors.lidar]\nmin_range = 20.0\n");
  EXPECT_NE(e.find("min_range must be < max_range (min_range = 20, max_range = "), std::string::npos) << e;
  e = LoadError("[controller.schedule]\nfwd_start_deg = -40\n");
  EXPECT_NE(e.find("fwd_start_deg < hover_end_deg (fwd_start_deg = -40, hover_end_deg = -45)"), std::string::npos) << e;
  e = LoadError("[rotor]\nspin_left = 0\n");
  EXPECT_NE(e.find("must be +1 or -1 (spin_left = 0)"), std::string::npos) << e;
  e = LoadError("[mass]\nizz = 0.5\n");
  EXPECT_NE(e.find("not a physical rigid body (ixx = 0.00952, iyy = 0.00206, izz = 0.5)"), std::string::npos) << e;
  e = LoadError("[wing]\ntip_chord = 0.2\n");
  EXPECT_NE(e.find("tip chord must be <= root chord (tip_chord = 0.2, root_chord = 0.16)"), std::string::npos) << e;
}

TEST(Params, WindEstimatorNoisesAreBoundedAndTheOldGainIsGone) {
  // Bounded so the estimator's covariance (squares of these) stays finite.
  std::string e = LoadError("[controller.guidance]\nwind_prior_sigma = 500\n");
  EXPECT_NE(e.find("test.toml:2: controller.guidance.wind_prior_sigma = 500: must be in [0.001, 100]"),
            std::string::npos) << e;
  e = LoadError("[controller.guidance]\nwind_meas_noise = 0\n");
  EXPECT_NE(e.find("controller.guidance.wind_meas_noise = 0: must be in [0.001, 100]"), std::string::npos) << e;
  e = LoadError("[controller.guidance]\nwind_process_noise = -1\n");
  EXPECT_NE(e.find("controller.guidance.wind_process_noise = -1: must be in [0, 100]"), std::string::npos) << e;
  e = LoadError("[controller.guidance]\nwind_gain = 0.05\n");
  EXPECT_NE(e.find("controller.guidance.wind_gain: unknown key"), std::string::npos) << e;
}

TEST(Params, PivotGainFormsAreValidated) {
  SimConfig c;
  LoadToml("[controller.pivot]\ngains = \"firmware\"\ngain_theta = 0.5\ngain_q = 0.1\ngain_i = 0.0\n"
           "rate_cutoff = 5.0\n", "ok.toml", c);
  EXPECT_EQ(c.controller.pivot.gains, "firmware");
  EXPECT_EQ(c.controller.pivot.gain_theta, 0.5);
  EXPECT_EQ(c.controller.pivot.rate_cutoff, 5.0);
  std::string e = LoadError("[controller.pivot]\ngains = \"lqr\"\n");
  EXPECT_NE(e.find("test.toml:2: controller.pivot.gains = \"lqr\": must be one of paper firmware"), std::string::npos)
      << e;
  e = LoadError("[controller.pivot]\ngain_q = -0.5\n");
  EXPECT_NE(e.find("test.toml:2: controller.pivot.gain_q = -0.5: must be in [0, 10]"), std::string::npos) << e;
  e = LoadError("[controller.pivot]\ngain_theta = 12\n");
  EXPECT_NE(e.find("controller.pivot.gain_theta = 12: must be in [0, 10]"), std::string::npos) << e;
  e = LoadError("[controller.pivot]\ngain_i = \"0.1\"\n");
  EXPECT_NE(e.find("controller.pivot.gain_i = \"0.1\": must be a number"), std::string::npos) << e;
  e = LoadError("[controller.pivot]\ngain_thetta = 1\n");
  EXPECT_NE(e.find("controller.pivot.gain_thetta: unknown key"), std::string::npos) << e;
  e = LoadError("[controller.pivot]\nrate_cutoff = -1\n");
  EXPECT_NE(e.find("controller.pivot.rate_cutoff = -1: must be >= 0"), std::string::npos) << e;
  // Cross-field rules: stiffness in the firmware form (zero gains are fine while unused), Nyquist.
  e = LoadError("[controller.pivot]\ngains = \"firmware\"\ngain_theta = 0\ngain_i = 0\n");
  EXPECT_NE(e.find("gain_theta + gain_i = 0 + 0: must be > 0"), std::string::npos) << e;
  EXPECT_EQ(LoadError("[controller.pivot]\ngains = \"paper\"\ngain_theta = 0\ngain_i = 0\n"), "");
  e = LoadError("[controller.pivot]\nrate_cutoff = 250\n");
  EXPECT_NE(e.find("rate_cutoff = 250 Hz, rate = 500 Hz: must be rate_cutoff < rate / 2"), std::string::npos) << e;
}

TEST(Params, FailedLoadLeavesTargetUnchanged) {
  SimConfig c;
  EXPECT_THROW(LoadToml("[mass]\nmass = 0.3\nixx = -1\n", "t.toml", c), ConfigError);
  EXPECT_DOUBLE_EQ(c.airframe.mass.mass, MassParams{}.mass);
}

TEST(Params, WriteThenLoadRoundTrips) {
  SimConfig c;
  c.airframe.mass.mass = 0.5123456789012345;
  c.airframe.actuators.max_elevon = 0.7;
  const std::string text = ToToml(c);
  SimConfig d;
  LoadToml(text, "roundtrip.toml", d);
  EXPECT_EQ(d.airframe.mass.mass, c.airframe.mass.mass);  // shortest round-trip text: exact
  EXPECT_NEAR(d.airframe.actuators.max_elevon, 0.7, 1e-15);
}

// Files are read only when regular: a FIFO blocked the read until a writer came (a sweep's or a
// targets file's `base` naming one hung the command), /dev/null was a file of defaults; and a
// read error was taken for the end of the file (/proc/self/mem read as empty, so defaults).
TEST(Params, ReadTextFileRefusesSpecialFilesAndReportsReadErrors) {
  const std::string fifo = (std::filesystem::temp_directory_path() /
                            ("tiltsitter_fifo_" + std::to_string(::getpid()))).string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  auto message = [](const std::string& path) {
    try {
      ReadTextFile(path);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("read");
  };
  EXPECT_EQ(message(fifo), fifo + ": is a named pipe (FIFO), not a regular file");
  std::filesystem::remove(fifo);
  EXPECT_EQ(message("/dev/null"), "/dev/null: is a character device, not a regular file");
  EXPECT_EQ(message("/proc/self/mem"), "/proc/self/mem: cannot read file (Input/output error)");
  const std::string regular = (std::filesystem::temp_directory_path() /
                               ("tiltsitter_text_" + std::to_string(::getpid()))).string();
  std::string big(200000, 'x');
  big += "end";
  { std::ofstream(regular, std::ios::binary) << big; }
  EXPECT_EQ(ReadTextFile(regular), big);  // beyond one read's buffer
  std::filesystem::remove(regular);
}

}  // namespace
}  // namespace tiltsitter
