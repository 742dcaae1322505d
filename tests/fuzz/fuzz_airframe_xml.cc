// libFuzzer harness for the Paparazzi airframe importer (ImportAirframe) and
// the merge of parameters into a user's airframe file (MergeAirframe, the
// `export --airframe` path).
//
// Contract checked on every input:
//  - import, export and merge either succeed or throw tiltsitter::ConfigError
//    (any other exception, crash, hang or sanitizer report is a finding);
//    every line of a ConfigError begins with the file name (and, for an
//    element, its line: "fuzz.xml:<line>: ...");
//  - an imported config passes Validate, has only finite values, exports to
//    XML and a C header, and its XML export imports again to the same
//    firmware values;
//  - merging parameters (the defaults, and the imported ones) into the input
//    gives a document in which every exported value is present: with the
//    exported value, or with its original text where the parameters mean the
//    same as the file (its own import on top of them, exported: docs/
//    paparazzi.md, Merge); checked on the tree, independently of the merge's
//    own bookkeeping; merging the same parameters again changes nothing.
// A violation aborts, which libFuzzer records as a crash with its input.
#include <pugixml.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_util.h"
#include "tiltsitter/optim/paparazzi.h"

namespace {

using tiltsitter::ConfigError;
using tiltsitter::SimConfig;
namespace pz = tiltsitter::paparazzi;

constexpr const char* kHarness = "fuzz_airframe_xml";
constexpr const char* kOrigin = "fuzz.xml";

[[noreturn]] void Finding(const std::string& what, std::string_view detail = {}) {
  tiltsitter::fuzz::Finding(kHarness, what, detail);
}

// Runs `f`; returns false on a ConfigError every line of which begins with
// `origin`; any other exception, or an error line without it, is a finding.
template <class F>
bool Attempt(const char* what, const std::string& origin, F&& f) {
  try {
    f();
    return true;
  } catch (const ConfigError& e) {
    const std::string_view msg = e.what();
    size_t start = 0;
    while (start <= msg.size()) {
      const size_t end = std::min(msg.find('\n', start), msg.size());
      const std::string_view line = msg.substr(start, end - start);
      // Errors in the merge's own output are reported against "<origin> (merged)"
      // at the start of a line (the input's text can quote that string too).
      if (line.rfind(origin + " (merged)", 0) == 0)
        Finding(std::string(what) + ": the merge wrote a document that does not parse", msg);
      if (line.rfind(origin, 0) != 0 || line.size() == origin.size() ||
          (line[origin.size()] != ':' && line[origin.size()] != ' '))
        Finding(std::string(what) + ": error line without the file name", msg);
      start = end + 1;
    }
    return false;
  } catch (const std::exception& e) {
    Finding(std::string(what) + ": exception other than ConfigError", e.what());
  } catch (...) {
    Finding(std::string(what) + ": non-standard exception");
  }
}

std::string Trim(std::string_view s) {
  const size_t b = s.find_first_not_of(" \t\r\n");
  if (b == std::string_view::npos) return "";
  return std::string(s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1));
}

// The numbers of a value attribute ("x" or "{a, b, ...}"); false if it is not one.
bool Numbers(const std::string& raw, std::vector<double>& out) {
  std::string s = Trim(raw);
  out.clear();
  if (!s.empty() && s.front() == '{') {
    if (s.size() < 2 || s.back() != '}') return false;
    s = s.substr(1, s.size() - 2);
  }
  std::stringstream ss(s);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    tok = Trim(tok);
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (tok.empty() || end != tok.c_str() + tok.size()) return false;
    out.push_back(v);
  }
  return !out.empty();
}

bool Near(double a, double b, double rel) {
  return a == b || std::abs(a - b) <= rel * std::max(std::abs(a), std::abs(b)) + 1e-300;
}

// Firmware values of a config (code units, rad), by name.
std::map<std::string, pz::FirmwareDefine> DefinesOf(const SimConfig& c) {
  std::map<std::string, pz::FirmwareDefine> m;
  for (auto& d : pz::FirmwareDefines(c)) m[d.name] = d;
  return m;
}

// Every <define>/<configure> of the airframe document, by full C name (section prefix + name).
struct Element {
  bool configure;
  std::string value, unit;
};
std::multimap<std::string, Element> ElementsOf(const std::string& xml) {
  pugi::xml_document doc;
  if (!doc.load_buffer(xml.data(), xml.size(), pugi::parse_default, pugi::encoding_utf8))
    Finding("a merged (or merge input) document does not parse", xml);
  std::multimap<std::string, Element> out;
  std::vector<pugi::xml_node> stack = {doc.child("airframe")};
  while (!stack.empty()) {
    const pugi::xml_node n = stack.back();
    stack.pop_back();
    for (pugi::xml_node c : n.children()) {
      if (c.type() != pugi::node_element) continue;
      const std::string name = c.name();
      if (name == "define" || name == "configure") {
        const std::string prefix = std::string(n.name()) == "section" ? n.attribute("prefix").value() : "";
        out.insert({prefix + c.attribute("name").value(),
                    {name == "configure", c.attribute("value").value(), c.attribute("unit").value()}});
      } else {
        stack.push_back(c);
      }
    }
  }
  return out;
}

// Merges `cfg` into `xml`; on success checks the merged document against the export of `cfg`.
void MergeAndCheck(const std::string& xml, const SimConfig& cfg, const char* what) {
  pz::MergeResult m;
  if (!Attempt(what, kOrigin, [&] { m = pz::MergeAirframe(xml, kOrigin, cfg); })) return;
  const auto elements = ElementsOf(m.text), original = ElementsOf(xml);
  // The file's own meaning for these parameters; a define that means the same keeps its text.
  std::map<std::string, pz::FirmwareDefine> meant;
  try {
    meant = DefinesOf(pz::ImportAirframe(xml, kOrigin, cfg).config);
  } catch (const ConfigError&) {
    meant.clear();  // not this aircraft's file: every value is exported
  }
  bool has_firmware = false;
  {
    pugi::xml_document doc;
    doc.load_buffer(m.text.data(), m.text.size(), pugi::parse_default, pugi::encoding_utf8);
    has_firmware = doc.child("airframe").child("firmware");
  }
  for (const auto& d : pz::FirmwareDefines(cfg)) {
    const auto [b, e] = elements.equal_range(d.name);
    std::vector<std::string> kept;  // original value texts when the file means the same
    // "Means the same": within 1e-12 (values reached by different roundings), as the merge decides.
    auto same_values = [](const std::vector<double>& a, const std::vector<double>& b) {
      bool same = a.size() == b.size();
      for (size_t i = 0; same && i < a.size(); ++i) same = Near(a[i], b[i], 1e-12);
      return same;
    };
    if (const auto m = meant.find(d.name); m != meant.end() && m->second.configure == d.configure &&
                                           same_values(m->second.values, d.values) && m->second.text == d.text &&
                                           m->second.unit == d.unit) {
      const auto [ob, oe] = original.equal_range(d.name);
      for (auto it = ob; it != oe; ++it)
        if (it->second.configure == d.configure) kept.push_back(it->second.value);
    }
    int seen = 0;
    for (auto it = b; it != e; ++it) {
      const Element& el = it->second;
      if (el.configure != d.configure) continue;
      ++seen;
      if (!kept.empty()) {
        if (seen > static_cast<int>(kept.size()) || el.value != kept[seen - 1])
          Finding(std::string(what) + ": a define that means the same was rewritten", d.name + " = \"" + el.value + "\"");
        continue;
      }
      const std::string where = d.name + " = \"" + el.value + "\" unit \"" + el.unit + "\"";
      if (d.values.empty()) {
        if (Trim(el.value) != d.text) Finding(std::string(what) + ": merged text value differs", where + " vs " + d.text);
        continue;
      }
      // The element's unit: deg / deg/s as exported, else code units (rad); SI units as they are.
      const bool deg = el.unit == "deg" || el.unit == "deg/s";
      const std::vector<double> want = deg ? d.values : d.CodeValues();
      std::vector<double> got;
      if (!Numbers(el.value, got) || got.size() != want.size())
        Finding(std::string(what) + ": merged value is not the exported one", where + " vs " + pz::FormatValue(d));
      for (size_t i = 0; i < got.size(); ++i)
        if (!Near(got[i], want[i], 1e-12))
          Finding(std::string(what) + ": merged value is not the exported one", where + " vs " + pz::FormatValue(d));
    }
    if (seen == 0 && !(d.configure && !has_firmware)) Finding(std::string(what) + ": value missing after the merge", d.name);
  }
  pz::MergeResult again;
  if (!Attempt(what, kOrigin, [&] { again = pz::MergeAirframe(m.text, kOrigin, cfg); }))
    Finding(std::string(what) + ": the merged document does not merge again", m.text);
  if (again.text != m.text) Finding(std::string(what) + ": merging twice changes the document", m.text);
}

// An imported config: valid, finite, exportable, and its export imports to the same firmware values.
void CheckImported(SimConfig config) {
  try {
    tiltsitter::Validate(config, "imported");
  } catch (const ConfigError& e) {
    Finding("an imported config does not validate", e.what());
  }
  for (double v : tiltsitter::fuzz::Collect(config).reals)
    if (!std::isfinite(v)) Finding("non-finite imported value");
  std::string xml;
  if (!Attempt("export", "<export>", [&] { xml = pz::ExportAirframeXml(config); }) ||
      !Attempt("export", "<export>", [&] { (void)pz::ExportCHeader(config); }))
    Finding("an imported config does not export");
  pz::ImportResult back;
  if (!Attempt("re-import", kOrigin, [&] { back = pz::ImportAirframe(xml, kOrigin, SimConfig{}); }))
    Finding("the export of an imported config does not import", xml);
  const auto a = DefinesOf(config), b = DefinesOf(back.config);
  for (const auto& [name, d] : a) {
    const auto it = b.find(name);
    if (it == b.end() || it->second.values.size() != d.values.size() || it->second.text != d.text)
      Finding("export/import changed a define", name);
    // Conversions go through 15 significant digits (and the pivot gains through k1, k2).
    for (size_t i = 0; i < d.values.size(); ++i)
      if (!Near(d.values[i], it->second.values[i], 1e-9))
        Finding("export/import changed a value", name + ": " + pz::FormatValue(d) + " -> " + pz::FormatValue(it->second));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const SimConfig defaults;
  pz::ImportResult r;
  const bool imported = Attempt("import", kOrigin, [&] { r = pz::ImportAirframe(text, kOrigin, defaults); });
  if (imported) CheckImported(r.config);
  MergeAndCheck(text, defaults, "merge of the defaults");
  if (imported) MergeAndCheck(text, r.config, "merge of the imported values");
  return 0;
}
