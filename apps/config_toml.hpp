#pragma once
/**
 * The TOML layer of the configuration (apps/config.cpp): text to a tree of Nodes that
 * remember where each value was written, with the parser's refusals turned into messages
 * that name the file, line and column. toml++ (fuzzed upstream) is the parser only,
 * compiled into config_toml.cpp (header-only); nothing else includes it.
 */
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace grainpile::app {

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

/// "table", "integer", "floating", ... of a Node, for messages.
std::string typeName(const Node& v);
/// " (FILE line L)" where v was written; "" for presets, --set and Nodes built from JSON.
std::string where(const Node& v);
/// Overlays one layer on another: tables merge key by key, anything else replaces.
void mergeInto(Node& base, const Node& overlay);
/// Parses TOML text (name: for messages).
/// @throws ConfigError "malformed TOML in NAME line L column C: ..." and the refusals of
///   unsafe characters
Node parseText(std::string text, const std::string& name);
/// "a.b.c" -> {"a", "b", "c"}.
std::vector<std::string> splitKey(const std::string& key);
/// The Node at a dotted key, or nullptr.
const Node* findIn(const Node& root, const std::string& key);

}  // namespace grainpile::app
