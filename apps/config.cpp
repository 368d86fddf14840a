#include "config.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string_view>

// toml++ (fuzzed upstream) is the parser only, compiled into this file (header-only): the
// layers are merged, renamed and read as the Node tree below.
#define TOML_ENABLE_FORMATTERS 0
#include <toml++/toml.h>

#include "config_presets.hpp"
#include "config_schema.hpp"
#include "grainpile/core/error.hpp"

namespace grainpile::app {

namespace {

using nlohmann::json;

/// One TOML value, with where it was written.
struct Node {
  enum class Kind { Table, Array, Integer, Floating, Boolean, String, Other };
  Kind kind = Kind::Table;
  std::map<std::string, Node> table;
  std::vector<Node> array;
  std::int64_t integer = 0;
  double floating = 0;
  bool boolean = false;
  std::string string;
  std::string typeName;   ///< Other: "local_date", "local_time", "local_datetime", "offset_datetime"
  std::string file;       ///< the text it was read from ("" when built from JSON)
  std::uint32_t line = 0;
  /// A number written past what 64 bits hold (an integer past INT64, a float past a
  /// double): its text as written; integer or floating is then 0.
  std::optional<std::string> tooLarge;

  bool isTable() const { return kind == Kind::Table; }
  static Node makeTable() { return Node{}; }
  static Node makeString(const std::string& s) {
    Node n;
    n.kind = Kind::String;
    n.string = s;
    return n;
  }
};

std::string typeName(const Node& v) {
  switch (v.kind) {
    case Node::Kind::Table: return "table";
    case Node::Kind::Array: return "array";
    case Node::Kind::Integer: return "integer";
    case Node::Kind::Floating: return "floating";
    case Node::Kind::Boolean: return "boolean";
    case Node::Kind::String: return "string";
    case Node::Kind::Other: return v.typeName;
  }
  return "unknown";
}

std::string where(const Node& v) {
  if (v.line == 0 || v.file.empty() || v.file.rfind("preset", 0) == 0 || v.file == "--set") return "";
  return " (" + v.file + " line " + std::to_string(v.line) + ")";
}

void mergeInto(Node& base, const Node& overlay) {
  for (const auto& [key, value] : overlay.table) {
    auto it = base.table.find(key);
    if (it != base.table.end() && it->second.isTable() && value.isTable()) mergeInto(it->second, value);
    else base.table[key] = value;
  }
}

/// (line, column) of a number past 64 bits -> its text.
using TooLarge = std::map<std::pair<std::uint32_t, std::uint32_t>, std::string>;

Node fromToml(const toml::node& n, const std::string& name, const TooLarge& tooLarge) {
  Node out;
  out.file = name;
  out.line = n.source().begin.line;
  switch (n.type()) {
    case toml::node_type::table:
      for (auto&& [k, child] : *n.as_table()) out.table.emplace(std::string(k.str()), fromToml(child, name, tooLarge));
      break;
    case toml::node_type::array:
      out.kind = Node::Kind::Array;
      for (const toml::node& child : *n.as_array()) out.array.push_back(fromToml(child, name, tooLarge));
      break;
    case toml::node_type::integer: out.kind = Node::Kind::Integer; out.integer = n.as_integer()->get(); break;
    case toml::node_type::floating_point: out.kind = Node::Kind::Floating; out.floating = n.as_floating_point()->get(); break;
    case toml::node_type::boolean: out.kind = Node::Kind::Boolean; out.boolean = n.as_boolean()->get(); break;
    case toml::node_type::string: out.kind = Node::Kind::String; out.string = n.as_string()->get(); break;
    case toml::node_type::date: out.kind = Node::Kind::Other; out.typeName = "local_date"; break;
    case toml::node_type::time: out.kind = Node::Kind::Other; out.typeName = "local_time"; break;
    case toml::node_type::date_time:
      out.kind = Node::Kind::Other;
      out.typeName = n.as_date_time()->get().offset ? "offset_datetime" : "local_datetime";
      break;
    default: out.kind = Node::Kind::Other; out.typeName = "empty"; break;
  }
  if (out.kind == Node::Kind::Integer || out.kind == Node::Kind::Floating) {
    auto it = tooLarge.find({n.source().begin.line, n.source().begin.column});
    if (it != tooLarge.end()) out.tooLarge = it->second;
  }
  return out;
}

/// The byte offset of (line, column) in text (both from 1; columns count code points), or
/// npos when the text has no such place.
std::size_t offsetOf(const std::string& text, std::uint32_t line, std::uint32_t column) {
  std::size_t pos = 0;
  for (std::uint32_t l = 1; l < line; ++l) {
    pos = text.find('\n', pos);
    if (pos == std::string::npos) return pos;
    ++pos;
  }
  for (std::uint32_t c = 1; c < column; ++c) {
    if (pos >= text.size() || text[pos] == '\n') return std::string::npos;
    ++pos;
    while (pos < text.size() && (std::uint8_t(text[pos]) & 0xC0) == 0x80) ++pos;
  }
  return pos;
}

/// toml++ refuses a number that 64 bits cannot hold ("'...' is not representable in 64 bits",
/// or for a float "could not be interpreted as a value"); the keys' messages name such a
/// value instead, with its key and range ("past 64 bits"). The number ends just before the error's
/// column: it is blanked to a 0 of its type, padded to its length so that later columns do
/// not move, and its text and place are recorded. Returns false when the error is not that.
bool blankTooLarge(std::string& text, const toml::parse_error& e, TooLarge& tooLarge) {
  const std::string_view what = e.description();
  const bool integer = what.find("integer: '") != std::string_view::npos &&
                       what.find("' is not representable in 64 bits") != std::string_view::npos;
  const bool floating = what.find("floating-point: '") != std::string_view::npos &&
                        what.find("' could not be interpreted as a value") != std::string_view::npos;
  if (!integer && !floating) return false;
  const std::uint32_t line = e.source().begin.line, column = e.source().begin.column;
  if (column < 2) return false;
  const std::size_t end = offsetOf(text, line, column);
  if (end == std::string::npos || end == 0) return false;
  auto numeric = [](char c) { return std::isalnum(std::uint8_t(c)) || c == '_' || c == '+' || c == '-' || c == '.'; };
  std::size_t begin = end;
  while (begin > 0 && numeric(text[begin - 1])) --begin;
  const std::size_t length = end - begin;
  const std::string zero = integer ? "0" : "0.0";
  if (length < zero.size()) return false;
  // The token's column: code points from the line's start.
  const std::size_t lineStart = text.rfind('\n', begin == 0 ? 0 : begin - 1);
  std::uint32_t beginColumn = 1;
  for (std::size_t p = lineStart == std::string::npos || begin == 0 ? 0 : lineStart + 1; p < begin; ++p)
    if ((std::uint8_t(text[p]) & 0xC0) != 0x80) ++beginColumn;
  if (!tooLarge.emplace(std::make_pair(line, beginColumn), text.substr(begin, length)).second) return false;
  text.replace(begin, length, zero + std::string(length - zero.size(), ' '));
  return true;
}

/// Whether text is valid UTF-8 without control characters other than tab.
bool printableUtf8(const std::string& text) {
  for (std::size_t i = 0; i < text.size();) {
    const auto c = std::uint8_t(text[i]);
    std::size_t extra = 0;
    if (c < 0x80) {
      if ((c < 0x20 && c != '\t') || c == 0x7F) return false;
    } else if ((c & 0xE0) == 0xC0 && c >= 0xC2) {
      extra = 1;
    } else if ((c & 0xF0) == 0xE0) {
      extra = 2;
    } else if ((c & 0xF8) == 0xF0 && c <= 0xF4) {
      extra = 3;
    } else {
      return false;
    }
    for (std::size_t k = 1; k <= extra; ++k)
      if (i + k >= text.size() || (std::uint8_t(text[i + k]) & 0xC0) != 0x80) return false;
    i += 1 + extra;
  }
  return true;
}

/// "malformed TOML in NAME line L column C: <cause>", then the line with a caret under the column.
[[noreturn]] void malformed(const std::string& name, const std::string& text, std::uint32_t line, std::uint32_t column,
                            const std::string& cause) {
  std::ostringstream out;
  out << "malformed TOML in " << name;
  if (line > 0) out << " line " << line << " column " << column;
  out << ": " << cause;
  const std::size_t start = line > 0 ? offsetOf(text, line, 1) : std::string::npos;
  if (start != std::string::npos) {
    std::string source = text.substr(start, text.find('\n', start) == std::string::npos ? std::string::npos
                                                                                        : text.find('\n', start) - start);
    if (!source.empty() && source.back() == '\r') source.pop_back();
    // Only a printable line is shown (no control characters, valid UTF-8), whole up to 200 bytes.
    if (printableUtf8(source) && source.size() <= 200) {
      const std::string number = std::to_string(line);
      out << "\n " << number << " | " << source << "\n " << std::string(number.size(), ' ') << " | "
          << std::string(column > 0 ? column - 1 : 0, ' ') << "^";
    }
  }
  throw ConfigError(out.str());
}

[[noreturn]] void malformed(const std::string& name, const std::string& text, const toml::parse_error& e) {
  std::string cause(e.description());
  // toml++ says "Error while parsing <what>: <cause>".
  const std::string prefix = "Error while parsing ";
  if (cause.rfind(prefix, 0) == 0 && cause.find(": ") != std::string::npos) {
    const std::string what = cause.substr(prefix.size(), cause.find(": ") - prefix.size());
    cause = cause.substr(cause.find(": ") + 2) + " (in a " + what + ")";
  }
  malformed(name, text, e.source().begin.line, e.source().begin.column, cause);
}

/**
 * toml++ 3.3 asks whether a non-ASCII code point is whitespace wherever whitespace may be,
 * and that test reaches __builtin_unreachable (undefined behaviour) for most of them
 * (marzer/tomlplusplus issues 190 and 295, fixed upstream after 3.3; found by fuzz_config).
 * So the text never reaches toml++ with a non-ASCII byte outside a string or a comment (no
 * TOML 1.0 document has one there), nor, in a multi-line basic string, right after a
 * backslash or as the first character after a line-ending backslash: those are refused here
 * as malformed, at their line and column.
 */
void refuseUnsafeNonAscii(const std::string& text, const std::string& name) {
  enum class State { Normal, Comment, Basic, Literal, MultiBasic, MultiLiteral };
  State state = State::Normal;
  auto refuse = [&](std::size_t at, const std::string& why) {
    std::uint32_t line = 1, column = 1;
    for (std::size_t p = 0; p < at; ++p) {
      if (text[p] == '\n') ++line, column = 1;
      else if ((std::uint8_t(text[p]) & 0xC0) != 0x80) ++column;
    }
    malformed(name, text, line, column, why);
  };
  auto nonAscii = [&](std::size_t at) { return at < text.size() && (std::uint8_t(text[at]) & 0x80) != 0; };
  auto starts = [&](std::size_t at, const char* token) { return text.compare(at, std::strlen(token), token) == 0; };
  const std::size_t n = text.size();
  for (std::size_t i = starts(0, "\xEF\xBB\xBF") ? 3 : 0; i < n; ++i) {  // after a UTF-8 byte order mark
    const char c = text[i];
    switch (state) {
      case State::Normal:
        if (nonAscii(i)) refuse(i, "a non-ASCII character outside a string or comment");
        if (c == '#') state = State::Comment;
        else if (starts(i, "\"\"\"")) state = State::MultiBasic, i += 2;
        else if (c == '"') state = State::Basic;
        else if (starts(i, "'''")) state = State::MultiLiteral, i += 2;
        else if (c == '\'') state = State::Literal;
        break;
      case State::Comment:
        if (c == '\n') state = State::Normal;
        break;
      case State::Basic:
        if (c == '\\') ++i;  // an escape (toml++ refuses a bad one)
        else if (c == '"' || c == '\n') state = State::Normal;
        break;
      case State::Literal:
        if (c == '\'' || c == '\n') state = State::Normal;
        break;
      case State::MultiBasic:
        if (c == '\\') {
          if (nonAscii(i + 1)) refuse(i + 1, "a non-ASCII character right after a backslash in a multi-line string");
          if (i + 1 < n && (text[i + 1] == ' ' || text[i + 1] == '\t' || text[i + 1] == '\r' || text[i + 1] == '\n')) {
            std::size_t j = i + 1;
            while (j < n && (text[j] == ' ' || text[j] == '\t' || text[j] == '\r' || text[j] == '\n')) ++j;
            if (nonAscii(j))
              refuse(j, "toml++ 3.3 cannot read a non-ASCII character as the first after a line-ending backslash "
                        "(escape it as \\uXXXX)");
            i = j - 1;
          } else {
            ++i;
          }
        } else if (starts(i, "\"\"\"")) {
          std::size_t j = i;
          while (j < n && j < i + 5 && text[j] == '"') ++j;
          state = State::Normal, i = j - 1;
        }
        break;
      case State::MultiLiteral:
        if (starts(i, "'''")) {
          std::size_t j = i;
          while (j < n && j < i + 5 && text[j] == '\'') ++j;
          state = State::Normal, i = j - 1;
        }
        break;
    }
  }
}

Node parseText(std::string text, const std::string& name) {
  refuseUnsafeNonAscii(text, name);
  const std::string original = text;
  TooLarge tooLarge;
  while (true) {
    try {
      return fromToml(toml::parse(std::string_view(text), std::string_view(name)), name, tooLarge);
    } catch (const toml::parse_error& e) {
      // At most one blanking per number: the loop ends.
      if (!blankTooLarge(text, e, tooLarge)) malformed(name, original, e);
    }
  }
}

/// "a.b.c" -> {"a", "b", "c"}.
std::vector<std::string> splitKey(const std::string& key) {
  std::vector<std::string> parts;
  std::size_t pos = 0;
  while (true) {
    const std::size_t dot = key.find('.', pos);
    parts.push_back(key.substr(pos, dot == std::string::npos ? std::string::npos : dot - pos));
    if (dot == std::string::npos) return parts;
    pos = dot + 1;
  }
}

const Node* findIn(const Node& root, const std::string& key) {
  const Node* v = &root;
  for (const std::string& part : splitKey(key)) {
    if (!v->isTable()) return nullptr;
    auto it = v->table.find(part);
    if (it == v->table.end()) return nullptr;
    v = &it->second;
  }
  return v;
}

/// Moves the keys of one layer (a preset, a file, one --set, a saved configuration) from
/// their old names to the new ones, and records which were moved.
void renameOldKeys(Node& layer, const std::string& layerName, std::vector<RenamedKey>& renamed) {
  for (const RenamedKey& r : renamedKeys()) {
    const std::vector<std::string> from = splitKey(r.oldKey), to = splitKey(r.newKey);
    if (!layer.isTable() || !layer.table.count(from[0])) continue;
    Node& section = layer.table.at(from[0]);
    if (!section.isTable() || !section.table.count(from[1])) continue;
    if (findIn(layer, r.newKey))
      throw ConfigError(layerName + " sets both " + r.newKey + " and its old name " + r.oldKey);
    Node value = section.table.at(from[1]);
    section.table.erase(from[1]);
    if (section.table.empty()) layer.table.erase(from[0]);
    Node& target = layer.table[to[0]];
    if (!target.isTable()) target = Node::makeTable();
    target.table[to[1]] = value;
    renamed.push_back(r);
  }
}

/// The same renaming on a resolved configuration (JSON).
json renameOldKeys(json resolved) {
  for (const RenamedKey& r : renamedKeys()) {
    const std::vector<std::string> from = splitKey(r.oldKey), to = splitKey(r.newKey);
    if (!resolved.contains(from[0]) || !resolved[from[0]].is_object() || !resolved[from[0]].contains(from[1])) continue;
    resolved[to[0]][to[1]] = resolved[from[0]][from[1]];
    resolved[from[0]].erase(from[1]);
    if (resolved[from[0]].empty()) resolved.erase(from[0]);
  }
  return resolved;
}

/// One stderr line per old name and process.
void noteRenamed(const std::vector<RenamedKey>& renamed, const std::string& what) {
  static std::mutex mutex;
  static std::set<std::string> noted;
  const std::lock_guard<std::mutex> lock(mutex);
  for (const RenamedKey& r : renamed)
    if (noted.insert(r.oldKey).second)
      std::cerr << "grainpile: note: " << r.oldKey << " (in " << what << ") is the old name of " << r.newKey
                << "; read as " << r.newKey << std::endl;
}

/// Reads every key of the schema from the merged table, and finds keys it does not know.
class Reader {
 public:
  Reader(const Node& root, bool resolvedInput) : root_(root), resolvedInput_(resolvedInput) {}

  bool has(const std::string& key) const { return findIn(root_, key) != nullptr; }
  /// Set by the user (a file or --set), not by the preset; never for a resolved configuration.
  bool userSet(const std::string& key) const {
    if (resolvedInput_) return false;
    const Node* v = findIn(root_, key);
    return v != nullptr && v->file.rfind("preset ", 0) != 0;
  }

  RunConfig readAll() {
    RunConfig c;
    for (const KeySpec& spec : schema()) {
      const Node* v = findIn(root_, spec.key);
      if (spec.model && *spec.model != c.model.type) {
        if (v) {
          const bool forA = *spec.model == ModelType::A;
          throw ConfigError(spec.key + " applies to model " + (forA ? "A" : "B") + " only (model.type = \"" +
                            (forA ? "B" : "A") + "\")");
        }
        continue;
      }
      const json value = v ? convert(spec, *v) : spec.get(builtInDefaults(c.model.type, c.model.grain.radius));
      spec.set(c, value);
      read_.push_back(&spec);
    }
    c.pile.seed = c.seed;
    for (const KeySpec* spec : read_) {
      json* node = &resolved;
      const std::vector<std::string> parts = splitKey(spec->key);
      for (std::size_t i = 0; i + 1 < parts.size(); ++i) node = &(*node)[parts[i]];
      (*node)[parts.back()] = spec->get(c);
    }
    return c;
  }

  /// Throws for the first key in the table that the schema does not hold.
  void finish() const {
    std::vector<std::string> unknown;
    collect(root_, "", unknown);
    if (unknown.empty()) return;
    std::sort(unknown.begin(), unknown.end());
    const std::string& key = unknown.front();
    std::string msg = "unknown configuration key " + key;
    if (const Node* v = findIn(root_, key)) msg += where(*v);
    const std::string best = suggestKey(key);
    if (!best.empty()) msg += "; did you mean " + best + "?";
    throw ConfigError(msg);
  }

  json resolved = json::object();

 private:
  /// The TOML value as JSON of the key's type, in its range.
  static json convert(const KeySpec& spec, const Node& v) {
    const std::string allowed = spec.allowed().empty() ? "" : " " + spec.allowed();
    auto wrongType = [&](const std::string& what) -> ConfigError {
      return ConfigError(spec.key + " must be " + what + where(v) + " (got " + typeName(v) + ")");
    };
    auto outOfRange = [&](const std::string& got) -> ConfigError {
      return ConfigError(spec.key + " must be " + (spec.allowed().empty() ? "finite" : spec.allowed()) + where(v) +
                         " (got " + got + ")");
    };
    auto number = [](double x) {
      std::ostringstream out;
      out.precision(10);
      out << x;
      return out.str();
    };
    switch (spec.type) {
      case KeyType::Float: {
        if (v.kind != Node::Kind::Floating && v.kind != Node::Kind::Integer) throw wrongType("a number" + allowed);
        if (v.tooLarge) throw outOfRange(*v.tooLarge + ", past 64 bits");
        const double x = v.kind == Node::Kind::Floating ? v.floating : double(v.integer);
        if (!spec.range.contains(x)) throw outOfRange(number(x));
        return x;
      }
      case KeyType::Integer: {
        if (v.kind != Node::Kind::Integer) throw wrongType("an integer" + allowed);
        if (v.tooLarge) throw outOfRange(*v.tooLarge + ", past 64 bits");
        if (!spec.range.containsInteger(v.integer)) throw outOfRange(std::to_string(v.integer));
        return v.integer;
      }
      case KeyType::Boolean:
        if (v.kind != Node::Kind::Boolean) throw wrongType("true or false");
        return v.boolean;
      case KeyType::String: {
        if (v.kind != Node::Kind::String) throw wrongType(spec.choices.empty() ? "a string" : "one of" + allowed);
        const std::string& s = v.string;
        if (!spec.choices.empty() && std::find(spec.choices.begin(), spec.choices.end(), s) == spec.choices.end())
          throw ConfigError(spec.key + " must be one of" + allowed + where(v) + " (got \"" + s + "\")");
        return s;
      }
      case KeyType::IntList: {
        if (v.kind != Node::Kind::Array) throw wrongType("a list of integers");
        std::vector<int> out;
        for (const Node& e : v.array) {
          if (e.kind != Node::Kind::Integer) throw ConfigError(spec.key + " must be a list of integers" + where(e));
          if (e.tooLarge) throw outOfRange(*e.tooLarge + ", past 64 bits");
          if (!spec.range.containsInteger(e.integer)) throw outOfRange(std::to_string(e.integer));
          out.push_back(int(e.integer));
        }
        if (out.empty() && !spec.emptyListAllowed) throw outOfRange("[]");
        return out;
      }
    }
    throw ConfigError(spec.key + ": unknown type");
  }

  void collect(const Node& v, const std::string& prefix, std::vector<std::string>& unknown) const {
    for (const auto& [k, child] : v.table) {
      const std::string key = prefix.empty() ? k : prefix + "." + k;
      const bool known = findKey(key) != nullptr;
      if (child.isTable() && !known) collect(child, key, unknown);
      else if (!known) unknown.push_back(key);
    }
  }

  const Node& root_;
  bool resolvedInput_;
  std::vector<const KeySpec*> read_;
};

/// Refuses keys the user set that the rest of the configuration ignores, and choices that
/// cannot measure anything.
void checkCombinations(const Reader& r, const RunConfig& c) {
  auto refuse = [](const std::string& key, const std::string& why) { throw ConfigError(key + " " + why); };
  if (c.integrator.kind == protocol::IntegratorKind::Verlet) {
    for (const char* k : {"integrator.fixed_step", "integrator.rtol", "integrator.atol_position", "integrator.atol_velocity",
                          "integrator.table", "integrator.max_step"})
      if (r.userSet(k)) refuse(k, "applies to integrator.method = \"arkode\" only (integrator.method is \"verlet\", whose step is integrator.dt)");
  } else {
    if (c.integrator.verlet.threads != 1)
      refuse("integrator.threads", "applies to integrator.method = \"verlet\" only (ARKODE's steps run on one thread)");
    if (r.userSet("integrator.dt"))
      refuse("integrator.dt", "applies to integrator.method = \"verlet\" only (ARKODE's steps follow integrator.rtol, or integrator.fixed_step)");
    if (c.integrator.arkode.fixedStep > 0)
      for (const char* k : {"integrator.rtol", "integrator.atol_position", "integrator.atol_velocity"})
        if (r.userSet(k)) refuse(k, "has no effect with integrator.fixed_step > 0 (the error control is off)");
  }
  if (findKey("observe.displacement")->get(c) == "net" && r.userSet("observe.path_resolution"))
    refuse("observe.path_resolution", "applies to observe.displacement = \"path\" only (it is \"net\")");
  if (c.integrator.verlet.threads == 2 && c.initialState.empty() && !c.pile.orderAlongX)
    refuse("integrator.threads", "= 2 needs pile.order = \"x\": numbered layer by layer, the two threads' grains interleave along every layer and the step runs about 2 times slower than with one thread");
  if (c.model.base.type == BaseType::ImmobileRow && r.userSet("base.amplitude"))
    refuse("base.amplitude", "applies to base.type = \"cosine\" only (it is \"row\")");
  if (c.model.type == ModelType::B && c.model.hertz.tsujiDamping && r.userSet("model.reference_speed"))
    refuse("model.reference_speed", "has no effect with model.tsuji = true (Tsuji damping gives the same restitution at every speed)");
  if (c.protocol.settleTime == 0 && c.protocol.quenchTime == 0 && c.model.settlingDragRate > 0 &&
      r.userSet("model.settling_drag_rate"))
    refuse("model.settling_drag_rate",
           "acts during settling and quenches only, and protocol.settle_time = 0 and protocol.quench_time = 0 turn both off");
  if (!c.initialState.empty()) {
    for (const char* k : {"pile.layers", "pile.box_width", "pile.spacing_factor", "pile.displacement_amplitude", "pile.velocity_amplitude",
                          "pile.vacancy_fraction", "pile.size_spread", "pile.order"})
      if (r.userSet(k)) refuse(k, "has no effect with pile.initial_state (the grains come from the file)");
  } else if (!c.pile.layerCounts.empty()) {
    const int longest = *std::max_element(c.pile.layerCounts.begin(), c.pile.layerCounts.end());
    const double width = c.pile.boxWidthSigma > 0 ? c.pile.boxWidthSigma : double(longest);
    if (c.observe.onsetDistance >= width) {
      std::ostringstream why;
      why << "= " << c.observe.onsetDistance << " sigma can never be reached: the box is " << width << " sigma wide";
      refuse("observe.onset_distance", why.str());
    }
  }
  std::ostringstream tMax;
  tMax << c.protocol.tiltDuration;
  if (c.observe.roughnessWindow > c.protocol.tiltDuration)
    refuse("observe.roughness_window", "is longer than protocol.t_max = " + tMax.str() + " s: W of Eq. 6-7 would never be computed");
  if (c.observe.sampleInterval > c.protocol.tiltDuration)
    refuse("observe.sample_interval", "is longer than protocol.t_max = " + tMax.str() + " s: D(s) would never be sampled");
}

Node presetTable(const std::string& preset) {
  auto it = presets().find(preset);
  if (it == presets().end()) {
    std::string list;
    for (const auto& n : presetNames()) list += (list.empty() ? "" : ", ") + n;
    throw ConfigError("unknown preset \"" + preset + "\" (presets: " + list + ")");
  }
  return parseText(it->second, "preset " + preset);
}

void applySets(Node& root, const std::vector<std::string>& sets, std::vector<RenamedKey>& renamed) {
  for (const std::string& s : sets) {
    const std::size_t eq = s.find('=');
    if (eq == std::string::npos || eq == 0)
      throw ConfigError("--set expects key=value (got \"" + s + "\")");
    const std::string key = s.substr(0, eq), value = s.substr(eq + 1);
    if (key.front() == '.' || key.back() == '.' || key.find("..") != std::string::npos)
      throw ConfigError("--set: malformed key \"" + key + "\"");
    Node parsed = Node::makeString(value);  // a bare word: a string
    try {
      const Node v = parseText("v = " + value, "--set");
      if (v.table.size() == 1 && v.table.count("v")) parsed = v.table.at("v");
    } catch (const ConfigError&) {
    }
    // Build the nested table for "a.b.c" and merge it.
    Node overlay;
    Node* node = &overlay;
    const std::vector<std::string> parts = splitKey(key);
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) node = &(node->table[parts[i]] = Node::makeTable());
    node->table[parts.back()] = parsed;
    renameOldKeys(overlay, "--set " + key, renamed);
    mergeInto(root, overlay);
  }
}

RunConfig finishConfig(const Node& root, const std::string& preset, const std::optional<std::string>& file,
                       bool resolvedInput, const std::vector<RenamedKey>& renamed) {
  Reader reader(root, resolvedInput);
  RunConfig c = reader.readAll();
  checkCombinations(reader, c);
  c.model.validate();
  c.pile.validate();
  c.protocol.validate();
  c.observe.validate();
  reader.finish();
  c.preset = preset;
  c.resolved = reader.resolved;
  c.resolved["preset"] = preset;
  if (file) c.resolved["config_file"] = *file;
  if (!renamed.empty()) {
    json& record = c.resolved["deprecated_keys"];
    for (const RenamedKey& r : renamed) record[r.oldKey] = r.newKey;
  }
  return c;
}

/// A JSON value (a resolved configuration) as TOML.
Node fromJson(const json& j, const std::string& key) {
  Node n;
  switch (j.type()) {
    case json::value_t::object:
      for (const auto& [k, v] : j.items()) n.table[k] = fromJson(v, key.empty() ? k : key + "." + k);
      return n;
    case json::value_t::array:
      n.kind = Node::Kind::Array;
      for (const auto& v : j) n.array.push_back(fromJson(v, key));
      return n;
    case json::value_t::string: return Node::makeString(j.get<std::string>());
    case json::value_t::boolean:
      n.kind = Node::Kind::Boolean;
      n.boolean = j.get<bool>();
      return n;
    case json::value_t::number_integer:
      n.kind = Node::Kind::Integer;
      n.integer = j.get<std::int64_t>();
      return n;
    case json::value_t::number_unsigned: {
      const auto u = j.get<std::uint64_t>();
      if (u > std::uint64_t(std::numeric_limits<std::int64_t>::max())) throw ConfigError(key + " is too large");
      n.kind = Node::Kind::Integer;
      n.integer = std::int64_t(u);
      return n;
    }
    case json::value_t::number_float:
      n.kind = Node::Kind::Floating;
      n.floating = j.get<double>();
      return n;
    default: throw ConfigError(key + " has a value TOML cannot hold (" + std::string(j.type_name()) + ")");
  }
}

/// The entries of a resolved configuration that are not keys.
const char* const kResolvedRecords[] = {"preset", "config_file", "deprecated_keys"};

}  // namespace

std::vector<std::string> presetNames() {
  std::vector<std::string> names;
  for (const auto& [name, text] : presets()) names.push_back(name);
  return names;
}

RunConfig loadConfigText(const std::string& preset, const std::string& text, const std::string& name,
                         const std::vector<std::string>& sets) {
  Node root = presetTable(preset);
  std::vector<RenamedKey> renamed;
  Node layer = parseText(text, name);
  renameOldKeys(layer, name, renamed);
  mergeInto(root, layer);
  applySets(root, sets, renamed);
  noteRenamed(renamed, "the configuration");
  return finishConfig(root, preset, name, false, renamed);
}

RunConfig loadConfig(const std::string& preset, const std::optional<std::string>& file,
                     const std::vector<std::string>& sets) {
  Node root = presetTable(preset);
  std::vector<RenamedKey> renamed;
  if (file) {
    if (std::filesystem::is_directory(*file))
      throw ConfigError("configuration file " + *file + " is a directory, not a TOML file");
    if (!std::filesystem::exists(*file)) throw ConfigError("configuration file not found: " + *file);
    if (!std::filesystem::is_regular_file(*file))
      throw ConfigError("configuration file " + *file + " is not a regular file");
    std::ifstream in(*file, std::ios::binary);
    if (!in) throw ConfigError("configuration file cannot be read: " + *file);
    std::ostringstream text;
    text << in.rdbuf();
    Node layer = parseText(text.str(), *file);
    renameOldKeys(layer, *file, renamed);
    mergeInto(root, layer);
  }
  applySets(root, sets, renamed);
  noteRenamed(renamed, "the configuration");
  return finishConfig(root, preset, file, false, renamed);
}

RunConfig configFromResolved(const json& resolved) {
  if (!resolved.is_object() || !resolved.contains("preset") || !resolved["preset"].is_string())
    throw ConfigError("the saved configuration has no preset");
  const std::string preset = resolved["preset"].get<std::string>();
  std::optional<std::string> file;
  if (resolved.contains("config_file") && resolved["config_file"].is_string())
    file = resolved["config_file"].get<std::string>();
  json keys = resolved;
  for (const char* record : kResolvedRecords) keys.erase(record);
  Node saved = fromJson(keys, "");
  std::vector<RenamedKey> renamed;
  renameOldKeys(saved, "the saved configuration", renamed);
  noteRenamed(renamed, "the saved configuration");
  Node root = presetTable(preset);
  mergeInto(root, saved);
  RunConfig c = finishConfig(root, preset, file, true, {});
  if (resolved.contains("deprecated_keys")) c.resolved["deprecated_keys"] = resolved["deprecated_keys"];
  if (c.resolved != renameOldKeys(resolved))
    throw ConfigError("the saved configuration does not read back the same (" + c.resolved.dump() + " vs " +
                      resolved.dump() + ")");
  // A configuration saved with old key names keeps them: the run's summary and checkpoints
  // go on naming one configuration.
  c.resolved = resolved;
  return c;
}

bool sameConfiguration(const json& a, const json& b) {
  if (!a.is_object() || !b.is_object()) return a == b;
  json x = renameOldKeys(a), y = renameOldKeys(b);
  x.erase("deprecated_keys");
  y.erase("deprecated_keys");
  return x == y;
}

}  // namespace grainpile::app
