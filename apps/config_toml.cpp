#include "config_toml.hpp"

#include <sstream>
#include <string_view>

// toml++ (fuzzed upstream) is the parser only, compiled into this file (header-only): the
// layers are merged, renamed and read as the Node tree of config_toml.hpp.
#define TOML_ENABLE_FORMATTERS 0
#include <toml++/toml.h>

#include "grainpile/core/error.hpp"

namespace grainpile::app {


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

namespace {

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

}  // namespace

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

}  // namespace grainpile::app
