#include "tiltsitter/model/config_io.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "tiltsitter/math/rotation.h"

namespace tiltsitter {

// Text from the input made safe for a one-line message: control characters escaped.
std::string Printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else if (u < 0x20 || u == 0x7F) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

namespace {

// Shortest round-trip text of a double.
std::string Shortest(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string Join(const std::vector<std::string>& path, std::string_view key) {
  std::string out;
  for (const auto& p : path) out += p + ".";
  out += key;
  return out;
}

// Section names may be dotted ("sensors.gyro"): the path holds one entry per table level.
// "[a.b] " for a rule met in section a.b (its keys are named relative to it), "" at the top.
std::string InSection(const std::vector<std::string>& path) {
  if (path.empty()) return "";
  std::string s = "[";
  for (size_t i = 0; i < path.size(); ++i) s += (i ? "." : "") + path[i];
  return s + "] ";
}

struct SectionPath {
  std::vector<std::string> parts;
  std::vector<size_t> counts;
  void Push(std::string_view name) {
    size_t n = 0, start = 0;
    while (true) {
      const size_t dot = name.find('.', start);
      parts.emplace_back(name.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start));
      ++n;
      if (dot == std::string_view::npos) break;
      start = dot + 1;
    }
    counts.push_back(n);
  }
  void Pop() {
    parts.resize(parts.size() - counts.back());
    counts.pop_back();
  }
};

// Reads values from a parsed TOML table into the visited struct.
class TomlReader : public ParamVisitor {
 public:
  TomlReader(const toml::table& root, std::string origin) : root_(root), origin_(std::move(origin)) {}

  void BeginSection(std::string_view name, std::string_view) override {
    sp_.Push(name);
    std::string prefix;
    for (const auto& p : path_) {
      prefix += (prefix.empty() ? "" : ".") + p;
      sections_.insert(prefix);
    }
  }
  void EndSection() override { sp_.Pop(); }

  void Real(const FieldSpec& spec, double& value) override {
    const toml::node* n = Find(spec.key);
    if (!n) return;
    double v;
    if (auto d = n->value_exact<double>()) {
      v = *d;
    } else if (auto i = n->value_exact<int64_t>()) {
      v = static_cast<double>(*i);
    } else {
      Error(spec.key, *n, "must be a number");
      return;
    }
    if (std::isnan(v)) return Error(spec.key, *n, "must not be NaN");
    if (std::isinf(v)) return Error(spec.key, *n, "must be finite");
    if (!InRange(spec, v)) return Error(spec.key, *n, RuleText(spec));
    value = v * spec.scale;
  }
  void Integer(const FieldSpec& spec, int& value) override {
    const toml::node* n = Find(spec.key);
    if (!n) return;
    auto i = n->value_exact<int64_t>();
    if (!i) return Error(spec.key, *n, "must be an integer");
    if (!InRange(spec, static_cast<double>(*i))) return Error(spec.key, *n, RuleText(spec));
    if (*i < std::numeric_limits<int>::min() || *i > std::numeric_limits<int>::max()) {
      return Error(spec.key, *n, "must fit in a 32-bit integer");
    }
    value = static_cast<int>(*i);
  }
  void Choice(const FieldSpec& spec, std::string& value,
              std::initializer_list<std::string_view> choices) override {
    const toml::node* n = Find(spec.key);
    if (!n) return;
    auto s = n->value_exact<std::string>();
    if (!s) return Error(spec.key, *n, "must be a string");
    for (auto c : choices) {
      if (c == *s) {
        value = *s;
        return;
      }
    }
    std::string rule = "must be one of";
    for (auto c : choices) rule += std::string(" ") + std::string(c);
    Error(spec.key, *n, rule);
  }
  // Rules are judged on the merged values afterwards (ValidateParams), not while reading.
  void Rule(bool, std::string_view, std::string_view) override {}

  // After the visit: reports keys and tables that no field consumed.
  void CheckUnknown(const toml::table& t, const std::string& prefix) {
    for (const auto& [k, node] : t) {
      const std::string full = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
      if (const toml::table* sub = node.as_table()) {
        if (!sections_.count(full)) {
          errors_.push_back(Where(node) + ": unknown section [" + Printable(full) + "]");
          continue;
        }
        CheckUnknown(*sub, full);
      } else if (sections_.count(full)) {
        errors_.push_back(Where(node) + ": " + Printable(full) + ": is a section: must be a table ([" +
                          Printable(full) + "]), not a value or an array of tables");
      } else if (!used_.count(full)) {
        errors_.push_back(Where(node) + ": " + Printable(full) + ": unknown key");
      }
    }
  }
  std::vector<std::string> errors_;

 private:
  const toml::node* Find(std::string_view key) {
    const toml::table* t = &root_;
    for (const auto& p : path_) {
      const toml::node* n = t->get(p);
      if (!n) return nullptr;
      t = n->as_table();
      if (!t) return nullptr;  // reported as wrong type by CheckUnknown's caller
    }
    const std::string full = Join(path_, key);
    used_.insert(full);
    return t->get(key);
  }
  std::string Where(const toml::node& n) const {
    const auto& src = n.source();
    return origin_ + ":" + std::to_string(src.begin.line);
  }
  void Error(std::string_view key, const toml::node& n, const std::string& rule) {
    std::ostringstream val;
    if (auto s = n.value_exact<std::string>()) {
      val << '"' << Printable(*s) << '"';
    } else if (n.is_table()) {
      val << "<table>";
    } else if (n.is_array()) {
      val << "<array>";
    } else {
      n.visit([&](const auto& x) { val << x; });
    }
    errors_.push_back(Where(n) + ": " + Join(path_, key) + " = " + val.str() + ": " + rule);
  }

  const toml::table& root_;
  std::string origin_;
  SectionPath sp_;
  std::vector<std::string>& path_ = sp_.parts;
  std::set<std::string> sections_;
  std::set<std::string> used_;
};

class Validator : public ParamVisitor {
 public:
  explicit Validator(std::string origin) : origin_(std::move(origin)) {}
  void BeginSection(std::string_view name, std::string_view) override { sp_.Push(name); }
  void EndSection() override { sp_.Pop(); }
  void Real(const FieldSpec& spec, double& value) override {
    const double fv = value / spec.scale;
    if (!InRange(spec, fv)) Fail(spec.key, Shortest(fv), std::isnan(fv) ? "must not be NaN" : RuleText(spec));
  }
  void Integer(const FieldSpec& spec, int& value) override {
    if (!InRange(spec, value)) Fail(spec.key, std::to_string(value), RuleText(spec));
  }
  void Choice(const FieldSpec& spec, std::string& value,
              std::initializer_list<std::string_view> choices) override {
    for (auto c : choices)
      if (c == value) return;
    Fail(spec.key, "\"" + value + "\"", "is not an allowed choice");
  }
  // `keys` lists the rule's keys, comma separated: a dotted key is a full path, a bare one is
  // in the current section; a key with ".." or "{" is a pattern (the knots' pitches).
  void Rule(bool holds, std::string_view keys, std::string_view rule) override {
    if (holds) return;
    Violation v;
    v.rule = true;
    v.message = origin_ + ": " + InSection(path_) + std::string(keys) + ": " + std::string(rule);
    size_t start = 0;
    while (start <= keys.size()) {
      const size_t comma = std::min(keys.find(',', start), keys.size());
      std::string_view k = keys.substr(start, comma - start);
      while (!k.empty() && k.front() == ' ') k.remove_prefix(1);
      while (!k.empty() && k.back() == ' ') k.remove_suffix(1);
      if (!k.empty()) {
        Violation::Key key;
        key.pattern = k.find("..") != std::string_view::npos || k.find('{') != std::string_view::npos;
        if (key.pattern) k = k.substr(0, k.find_first_of("0123456789{."));  // its stem ("pitch")
        key.path = k.find('.') == std::string_view::npos || key.pattern ? Join(path_, k) : std::string(k);
        v.keys.push_back(std::move(key));
      }
      start = comma + 1;
    }
    out_.push_back(std::move(v));
  }
  std::vector<Violation> out_;

 private:
  void Fail(std::string_view key, const std::string& v, const std::string& rule) {
    Violation x;
    x.keys.push_back({Join(path_, key), false});
    x.message = origin_ + ": " + Join(path_, key) + " = " + v + ": " + rule;
    out_.push_back(std::move(x));
  }
  std::string origin_;
  SectionPath sp_;
  std::vector<std::string>& path_ = sp_.parts;
};

class Writer : public ParamVisitor {
 public:
  void BeginSection(std::string_view name, std::string_view doc) override {
    sp_.Push(name);
    if (!doc.empty()) out_ << "\n# " << doc;
    out_ << "\n[" << Join(path_, "").substr(0, Join(path_, "").size() - 1) << "]\n";
  }
  void EndSection() override { sp_.Pop(); }
  void Real(const FieldSpec& spec, double& value) override {
    Line(spec, Shortest(FileValue(value, spec.scale)));  // 60.0, not 59.99999999999999
  }
  void Integer(const FieldSpec& spec, int& value) override { Line(spec, std::to_string(value)); }
  void Choice(const FieldSpec& spec, std::string& value,
              std::initializer_list<std::string_view>) override {
    Line(spec, "\"" + value + "\"");
  }
  void Rule(bool, std::string_view, std::string_view) override {}
  std::ostringstream out_;

 private:
  void Line(const FieldSpec& spec, const std::string& v) {
    std::string lhs = std::string(spec.key) + " = " + v;
    if (lhs.size() < 34) lhs.resize(34, ' ');
    out_ << lhs << " # " << spec.unit << "; source: " << spec.source << "; " << spec.doc << "\n";
  }
  SectionPath sp_;
  std::vector<std::string>& path_ = sp_.parts;
};

class Flattener : public ParamVisitor {
 public:
  void BeginSection(std::string_view name, std::string_view) override { sp_.Push(name); }
  void EndSection() override { sp_.Pop(); }
  void Real(const FieldSpec& s, double& v) override { Add(s, v / s.scale, ""); }
  void Integer(const FieldSpec& s, int& v) override { Add(s, v, ""); }
  void Choice(const FieldSpec& s, std::string& v, std::initializer_list<std::string_view>) override {
    Add(s, std::nan(""), v);
  }
  void Rule(bool, std::string_view, std::string_view) override {}
  std::vector<FlatField> out_;

 private:
  void Add(const FieldSpec& s, double v, const std::string& text) {
    out_.push_back({Join(path_, s.key), v, text, std::string(s.unit), std::string(s.source),
                    std::string(s.doc), RuleText(s)});
  }
  SectionPath sp_;
  std::vector<std::string>& path_ = sp_.parts;
};

bool IsBareKeyChar(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
}

// Guards for defects of toml++ 3.3 (the Debian version), found by
// tests/fuzz/fuzz_toml; upstream fixed them later:
//  - it classifies a non-ASCII character met where whitespace may stand
//    (after a value, at the start of a statement, after a line-ending
//    backslash) through a lookup that reaches __builtin_unreachable for
//    U+00A1..U+0499 and other ranges: undefined behaviour on "x = 1 é";
//  - it asserts (or, compiled by clang with NDEBUG, assumes) that a key
//    follows "[" / "[[" in a table header ("[[[1]]]", "[" NUL "x]"), that an
//    array element starts with a value ("x = [}"), and that a date-time goes
//    on with a digit ("1979-05-27T" 0x1C "7:32", "1978-02-27 3" at a line end).
// So, before parsing, refuse: control characters other than tab and line
// breaks (TOML forbids them everywhere); non-ASCII outside comments; a line
// opening with "[" that does not go on with a key, a quote or "]"; "["
// elsewhere (an array); ':' outside strings and comments (a time) and '-'
// right after a digit there (a date; numbers put '-' first or after 'e'). No rule
// rejects a document that could load: keys, numbers and choices of ours are
// ASCII, no field takes an array, a date or a time, and no choice contains
// "[" or a line break; no key of ours holds a digit before a '-'. A small
// lexer tells comments from strings ("#", "[", ':' or '-' inside a string are
// none of those).
//
// Other documents (sweeps, calibration targets: `arrays` true) take arrays and
// strings of any text: there "[" opens an array whose first element (and each
// after a comma) must start like a value, and non-ASCII stands only inside
// single-line or literal strings (a multi-line basic string can trim
// whitespace after a line-ending backslash, where the defect above bites).
void CheckBeforeParsing(const std::string& text, const std::string& origin, bool arrays) {
  auto fail = [&](size_t pos, const std::string& what) {
    const size_t line_begin = pos == 0 ? 0 : text.rfind('\n', pos - 1);
    const size_t col = pos - (line_begin == std::string::npos || pos == 0 ? 0 : line_begin + 1) + 1;
    const long line = 1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(pos), '\n');
    throw ConfigError(origin + ":" + std::to_string(line) + ":" + std::to_string(col) + ": TOML syntax error: " +
                      what);
  };
  const size_t n = text.size();
  const size_t start = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;  // UTF-8 byte order mark

  // Table headers, line by line (whatever the lexical state: conservative).
  for (size_t line_start = start; line_start < n;) {
    size_t i = line_start;
    while (i < n && (text[i] == ' ' || text[i] == '\t')) ++i;
    if (i < n && text[i] == '[') {
      ++i;
      if (i < n && text[i] == '[') ++i;
      while (i < n && (text[i] == ' ' || text[i] == '\t')) ++i;
      if (i < n && !IsBareKeyChar(text[i]) && text[i] != '"' && text[i] != '\'' && text[i] != ']') {
        fail(i, "expected a key in the table header");
      }
    }
    const size_t nl = text.find('\n', line_start);
    if (nl == std::string::npos) break;
    line_start = nl + 1;
  }

  // The other rules need the lexical state; it follows TOML 1.0's strings.
  enum { kCode, kComment, kBasic, kLiteral, kMultiBasic, kMultiLiteral } state = kCode;
  // A '[' that only blanks precede on its line (or "[[" at that place) opens a table header.
  auto AtHeaderStart = [&](size_t i) {
    size_t j = i;
    if (j > start && text[j - 1] == '[') --j;
    while (j > start && (text[j - 1] == ' ' || text[j - 1] == '\t')) --j;
    return j == start || text[j - 1] == '\n';
  };
  auto run = [&](size_t i, char q) {  // length of the run of q starting at i
    size_t j = i;
    while (j < n && text[j] == q) ++j;
    return j - i;
  };
  bool escaped = false;  // the previous character was a backslash inside a basic string
  std::vector<char> nest;  // open arrays '[' and inline tables '{' (documents with arrays)
  // Whether a quote at i (in code) starts a string for the parser: at the start of a value or a
  // key (after a blank, '=', '[', ',', '{' or a line break) or of a dotted key's part (after
  // '.', unless the dot is inside a value, "x = 1.\"..."). Glued to any other character it is
  // part of a malformed value the parser scans on through.
  auto QuoteOpensString = [&](size_t i) {
    if (i == start) return true;
    const char p = text[i - 1];
    if (p == ' ' || p == '\t' || p == '\n' || p == '\r' || p == '=' || p == '[' || p == ',' || p == '{') return true;
    if (p != '.') return false;
    if (!nest.empty() && nest.back() == '[') return false;  // an array holds values only
    size_t j = i - 1;
    while (j > start && (IsBareKeyChar(text[j - 1]) || text[j - 1] == '.' || text[j - 1] == '+')) --j;
    while (j > start && (text[j - 1] == ' ' || text[j - 1] == '\t')) --j;
    return !(j > start && text[j - 1] == '=');
  };
  for (size_t i = start; i < n; ++i) {
    const char c = text[i];
    const auto u = static_cast<unsigned char>(c);
    if ((u < 0x20 && c != '\t' && c != '\n' && c != '\r') || u == 0x7F) {
      char buf[48];
      std::snprintf(buf, sizeof buf, "control character 0x%02X", u);
      fail(i, buf);
    }
    if (state == kComment) {
      if (c == '\n') state = kCode;
      continue;
    }
    if (u >= 0x80 && !(arrays && (state == kBasic || state == kLiteral || state == kMultiLiteral)))
      fail(i, arrays ? "non-ASCII character outside a comment or a string" : "non-ASCII character outside a comment");
    switch (state) {
      case kCode:
        if (c == '[' && !AtHeaderStart(i) && !arrays) {
          fail(i, "'[' opens an array here, and no field takes an array");
        } else if (arrays && (c == '{' || c == '}' || c == ']')) {
          if (c == '{') nest.push_back('{');
          else if (!nest.empty()) nest.pop_back();
        } else if (arrays && c == ',' && !nest.empty() && nest.back() == '{') {
          // Inside an inline table a key follows.
          size_t j = i + 1;
          while (j < n && (text[j] == ' ' || text[j] == '\t')) ++j;
          const char v = j < n ? text[j] : '\0';
          if (!(IsBareKeyChar(v) || v == '"' || v == '\'')) fail(j < n ? j : i, "expected a key in the inline table");
        } else if (arrays && (c == ',' || (c == '[' && !AtHeaderStart(i)))) {
          if (c == '[') nest.push_back('[');
          // The next element must start like a value (or the array close): "[}" and "[,"
          // trip an assertion of the parser. Blanks, line breaks and comments may come between.
          size_t j = i + 1;
          while (j < n) {
            if (text[j] == ' ' || text[j] == '\t' || text[j] == '\n' || text[j] == '\r') {
              ++j;
            } else if (text[j] == '#') {
              while (j < n && text[j] != '\n') ++j;
            } else {
              break;
            }
          }
          const char v = j < n ? text[j] : '\0';
          const bool starts_value = (v >= '0' && v <= '9') || v == '+' || v == '-' || v == '"' || v == '\'' ||
                                    v == '[' || v == '{' || v == ']' || v == 't' || v == 'f' || v == 'i' ||
                                    v == 'n';
          if (!starts_value) fail(j < n ? j : i, "expected a value in the array");
        } else if (c == ':') {
          fail(i, "':' of a time here, and no field takes a date or time");
        } else if (c == '-' && i > start && text[i - 1] >= '0' && text[i - 1] <= '9') {
          fail(i, "'-' after a digit makes a date here, and no field takes a date or time");
        } else if (c == '#') {
          state = kComment;
        } else if ((c == '"' || c == '\'') && !QuoteOpensString(i)) {
          // A quote glued to a value's text ("1'78-02-27 3", "+++\"x") opens no string: the
          // parser reads on past it as the value, so the rules of code text go on applying.
        } else if (c == '"' || c == '\'') {
          const bool multi = run(i, c) >= 3;
          if (multi) i += 2;
          state = c == '"' ? (multi ? kMultiBasic : kBasic) : (multi ? kMultiLiteral : kLiteral);
        }
        break;
      case kBasic:
        if (escaped) {
          escaped = false;  // the escaped character (toml++ rejects invalid escapes)
        } else if (c == '\\') {
          escaped = true;
        } else if (c == '"' || c == '\n') {
          state = kCode;  // a newline is an error for toml++, which stops there
        }
        break;
      case kLiteral:
        if (c == '\'' || c == '\n') state = kCode;
        break;
      case kMultiBasic:
      case kMultiLiteral: {
        const char q = state == kMultiBasic ? '"' : '\'';
        if (escaped) {
          escaped = false;
        } else if (state == kMultiBasic && c == '\\') {
          escaped = true;
        } else if (c == q) {
          const size_t r = run(i, q);
          if (r >= 3) {  // up to two quotes before the closing three belong to the string
            i += r - 1;
            state = kCode;
          }
        }
        break;
      }
      case kComment:
        break;
    }
  }
}

[[noreturn]] void Throw(const std::vector<std::string>& errors) {
  std::string msg;
  for (size_t i = 0; i < errors.size(); ++i) msg += (i ? "\n" : "") + errors[i];
  throw ConfigError(msg);
}

}  // namespace

void CheckTomlDocument(const std::string& text, const std::string& origin) { CheckBeforeParsing(text, origin, true); }

void LoadTomlString(const std::string& text, const std::string& origin, VisitFn root) {
  CheckBeforeParsing(text, origin, false);
  toml::table table;
  try {
    table = toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << origin << ":" << e.source().begin.line << ":" << e.source().begin.column
       << ": TOML syntax error: " << Printable(e.description());
    throw ConfigError(os.str());
  }
  TomlReader reader(table, origin);
  root(reader);
  reader.CheckUnknown(table, "");
  if (!reader.errors_.empty()) Throw(reader.errors_);
  // Cross-field rules are checked on the merged values (defaults + file).
  ValidateParams(root, origin);
}

std::string ReadTextFile(const std::string& path) {
  // Regular files only: a FIFO would block until a writer comes (a sweep's `base` naming one hung
  // the command), /dev/zero never ends, /dev/null read as an empty file of defaults.
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (std::filesystem::is_directory(st)) throw ConfigError(path + ": is a directory, not a file");
  if (std::filesystem::exists(st) && !std::filesystem::is_regular_file(st)) {
    const char* what = std::filesystem::is_fifo(st)              ? "a named pipe (FIFO)"
                       : std::filesystem::is_character_file(st) ? "a character device"
                       : std::filesystem::is_block_file(st)     ? "a block device"
                       : std::filesystem::is_socket(st)         ? "a socket"
                                                                : "a special file";
    throw ConfigError(path + ": is " + what + ", not a regular file");
  }
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw ConfigError(path + ": cannot open file (" + std::strerror(errno) + ")");
  std::string text;
  char buf[1 << 16];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
  // A read error (EIO, a file in /proc that refuses reads) is not the end of the file.
  const bool failed = std::ferror(f) != 0;
  const int err = errno;
  std::fclose(f);
  if (failed) throw ConfigError(path + ": cannot read file (" + std::strerror(err) + ")");
  return text;
}

std::vector<Violation> FindViolations(VisitFn root, const std::string& origin) {
  Validator v(origin);
  root(v);
  return std::move(v.out_);
}

bool Violation::Key::Names(const std::string& p) const { return pattern ? p.rfind(path, 0) == 0 : p == path; }

void ValidateParams(VisitFn root, const std::string& origin) {
  std::vector<std::string> errors;
  for (const auto& v : FindViolations(root, origin)) errors.push_back(v.message);
  if (!errors.empty()) Throw(errors);
}

std::string ToTomlString(VisitFn root, const std::string& header) {
  Writer w;
  root(w);
  // The header is comment text: a line with text that is not a comment yet becomes one, so that
  // the document loads back whatever the caller wrote there; comment and blank lines stay as they
  // are (a CR before the line break too), a lone CR inside a line is a blank.
  std::string out;
  for (size_t start = 0; start < header.size();) {
    const size_t end = header.find('\n', start);
    std::string line = header.substr(start, end == std::string::npos ? std::string::npos : end - start);
    start = end == std::string::npos ? header.size() : end + 1;
    const bool crlf = !line.empty() && line.back() == '\r';
    if (crlf) line.pop_back();
    std::replace(line.begin(), line.end(), '\r', ' ');
    const size_t first = line.find_first_not_of(" \t");
    if (first != std::string::npos && line[first] != '#') line = "# " + line;
    out += line + (crlf ? "\r\n" : "\n");
  }
  return out + w.out_.str();
}

std::vector<FlatField> Flatten(VisitFn root) {
  Flattener f;
  root(f);
  return f.out_;
}

namespace {

// The descriptor number when `link` is one of this process's descriptor links
// (/proc/self/fd/N, /proc/<pid>/fd/N, /proc/thread-self/fd/N, which /dev/fd/N and
// /dev/stdout lead to), else -1.
int OwnDescriptorLink(const std::filesystem::path& link) {
  std::error_code ec;
  const std::filesystem::path dir = std::filesystem::canonical(link.parent_path(), ec);
  if (ec) return -1;
  const std::string d = dir.string(), pid = "/proc/" + std::to_string(::getpid());
  const bool own = d == pid + "/fd" ||
                   (d.rfind(pid + "/task/", 0) == 0 && d.size() > 3 && d.compare(d.size() - 3, 3, "/fd") == 0);
  if (!own) return -1;
  const std::string name = link.filename().string();
  int fd = -1;
  const auto r = std::from_chars(name.data(), name.data() + name.size(), fd);
  return r.ec == std::errc() && r.ptr == name.data() + name.size() && fd >= 0 ? fd : -1;
}

// Writes all of `content` to the open descriptor `fd` at its own offset (an append stays an
// append); false (errno set) on failure. On a regular file the text is all that follows the
// offset (what the file held beyond it is cut off: `3<>f` does not truncate), and a failed write
// (a full disk) cuts the file back to where it began, leaving no partial text.
bool WriteToDescriptor(int fd, const std::string& content) {
  struct stat st {};
  const bool regular = ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode);
  const int flags = ::fcntl(fd, F_GETFL);
  const bool append = flags >= 0 && (flags & O_APPEND) != 0;
  const off_t start = !regular ? -1 : append ? st.st_size : ::lseek(fd, 0, SEEK_CUR);
  const char* p = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      if (start >= 0) (void)!::ftruncate(fd, start);
      errno = err;
      return false;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (start >= 0 && !append && ::ftruncate(fd, start + static_cast<off_t>(content.size())) != 0) return false;
  return true;
}

// Writes `content` to `path` (created or truncated); false (errno set) on failure.
bool WriteAll(const std::string& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return false;
  out << content;
  out.flush();
  return static_cast<bool>(out);
}

}  // namespace

std::optional<double> ShortestDecimalWhere(double v, const std::function<bool(double)>& accept) {
  if (!std::isfinite(v)) return std::nullopt;
  char buf[64];
  for (int digits = 1; digits <= 17; ++digits) {
    auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, digits);
    double d = 0;
    std::from_chars(buf, r.ptr, d);
    if (accept(d)) return d;
  }
  return std::nullopt;
}

std::string RuleValues(std::initializer_list<std::pair<std::string_view, double>> values) {
  std::string out;
  for (const auto& [key, v] : values) {
    const bool deg = key.size() > 4 && key.substr(key.size() - 4) == "_deg";
    out += (out.empty() ? " (" : ", ") + std::string(key) + " = " + ShortestDecimal(deg ? FileValue(v, kDegToRad) : v);
  }
  return out.empty() ? out : out + ")";
}

double FileValue(double stored, double scale) {
  if (scale == 1.0) return stored / scale;
  return ShortestDecimalWhere(stored / scale, [&](double d) { return d * scale == stored; }).value_or(stored / scale);
}

void WriteFileAtomic(const std::string& path, const std::string& content) {
  std::error_code ec;
  // A symbolic link is written through: the file it names is replaced and the link kept
  // (renaming over the link itself would turn it into a regular file).
  // A dangling link creates the file it names.
  // A link to one of this process's open descriptors (/dev/stdout, /dev/fd/N, /proc/self/fd/N)
  // names the open file itself, not a path (a pipe's reads "pipe:[N]"; a redirected file's is
  // open in its own mode): the text is written to the descriptor, so `-o /dev/stdout | ...`
  // and `-o /dev/stdout >> log` do what the shell set up.
  std::filesystem::path target = path;
  for (int hops = 0; std::filesystem::is_symlink(std::filesystem::symlink_status(target, ec)); ++hops) {
    if (hops == 40) throw ConfigError(path + ": too many levels of symbolic links");
    if (const int fd = OwnDescriptorLink(target); fd >= 0) {
      if (!WriteToDescriptor(fd, content))
        throw ConfigError(path + ": cannot write to the open file descriptor " + std::to_string(fd) + " (" +
                          std::strerror(errno) + ")");
      return;
    }
    const std::filesystem::path next = std::filesystem::read_symlink(target, ec);
    if (ec) throw ConfigError(path + ": cannot read the symbolic link (" + ec.message() + ")");
    target = next.is_absolute() ? next : target.parent_path() / next;
  }
  if (const int fd = OwnDescriptorLink(target); fd >= 0)  // /dev/fd/N of a descriptor that is not open
    throw ConfigError(path + ": file descriptor " + std::to_string(fd) + " is not open");
  const auto st = std::filesystem::status(target, ec);
  if (std::filesystem::is_directory(st)) throw ConfigError(path + ": is a directory, not a file");
  if (std::filesystem::exists(st) && !std::filesystem::is_regular_file(st)) {
    // A device, FIFO or socket (/dev/stdout, /dev/null, a pipe): write to it; renaming a
    // temporary file over it would replace the special file with a regular one.
    if (!WriteAll(target.string(), content)) throw ConfigError(path + ": cannot write (" + std::strerror(errno) + ")");
    return;
  }
  const std::string via = target.string() == path ? "" : " (via the link to " + target.string() + ")";
  const std::string tmp = target.string() + ".tmp." + std::to_string(::getpid());
  if (!WriteAll(tmp, content)) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw ConfigError(path + via + ": cannot write file (" + why + ")");
  }
  // A file that is replaced keeps its permissions (the temporary file has the umask's).
  if (std::filesystem::is_regular_file(st))
    std::filesystem::permissions(tmp, st.permissions(), std::filesystem::perm_options::replace, ec);
  if (std::rename(tmp.c_str(), target.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw ConfigError(path + via + ": cannot rename the temporary file into place (" + why + ")");
  }
}

}  // namespace tiltsitter
